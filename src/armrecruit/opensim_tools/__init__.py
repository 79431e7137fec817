"""armrecruit.opensim_tools."""
