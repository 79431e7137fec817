"""armrecruit.kinematics."""
