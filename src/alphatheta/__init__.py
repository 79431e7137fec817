"""alphatheta: alpha/theta EEG analysis before vs after a treatment."""

__version__ = "0.1.0"
