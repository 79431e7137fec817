"""armrecruit.analysis."""
