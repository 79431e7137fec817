"""armrecruit.report."""
