"""armrecruit.muscles."""
