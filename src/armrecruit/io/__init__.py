"""armrecruit.io."""
