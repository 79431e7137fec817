"""armrecruit.optimization."""
