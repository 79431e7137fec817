"""armrecruit.dynamics."""
