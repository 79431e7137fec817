"""armrecruit.model."""
