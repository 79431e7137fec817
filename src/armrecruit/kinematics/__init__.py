"""armrecruit.kinematics: low-pass filter and differentiate trajectories as OpenSim does.

Importing it does no work.
"""

from __future__ import annotations

from armrecruit.kinematics.derivatives import Kinematics as Kinematics
from armrecruit.kinematics.derivatives import compute_kinematics as compute_kinematics
from armrecruit.kinematics.filter import lowpass_opensim as lowpass_opensim
from armrecruit.kinematics.filter import pad_odd_reflection as pad_odd_reflection
from armrecruit.kinematics.filter import uniform_sample_rate_hz as uniform_sample_rate_hz
from armrecruit.kinematics.finite_difference import first_derivative as first_derivative
from armrecruit.kinematics.finite_difference import (
    second_derivative_central as second_derivative_central,
)
from armrecruit.kinematics.finite_difference import (
    second_derivative_of_gradient as second_derivative_of_gradient,
)
from armrecruit.kinematics.spline import natural_quintic_spline as natural_quintic_spline
from armrecruit.kinematics.spline import spline_derivatives as spline_derivatives

__all__ = [
    "Kinematics",
    "compute_kinematics",
    "first_derivative",
    "lowpass_opensim",
    "natural_quintic_spline",
    "pad_odd_reflection",
    "second_derivative_central",
    "second_derivative_of_gradient",
    "spline_derivatives",
    "uniform_sample_rate_hz",
]
