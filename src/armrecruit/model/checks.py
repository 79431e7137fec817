"""Checks of a motion against a model's documented coordinate ranges."""

from __future__ import annotations

import warnings

import numpy as np

from armrecruit.errors import RangeWarning
from armrecruit.io.trajectory import Trajectory
from armrecruit.model.model import ArmModel

__all__ = ["frames_outside_ranges", "warn_outside_ranges"]


def _frame_list(frames: np.ndarray, limit: int = 8) -> str:
    shown = ", ".join(str(int(f)) for f in frames[:limit])
    return shown + (f", ... ({frames.size} frames)" if frames.size > limit else "")


def frames_outside_ranges(model: ArmModel, trajectory: Trajectory) -> dict[str, np.ndarray]:
    """Frames (0-based) where each coordinate leaves the model's range.

    Parameters
    ----------
    model : ArmModel
    trajectory : Trajectory
        Must hold a column per model coordinate, in radians.

    Returns
    -------
    dict
        Coordinate name -> indices of frames outside ``joint.range_rad`` (only coordinates
        with at least one such frame).
    """
    outside: dict[str, np.ndarray] = {}
    for joint in model.joints:
        angles_rad = trajectory.angles_rad[:, trajectory.names.index(joint.coordinate)]
        low_rad, high_rad = joint.range_rad
        frames = np.flatnonzero((angles_rad < low_rad) | (angles_rad > high_rad))
        if frames.size:
            outside[joint.coordinate] = frames
    return outside


def warn_outside_ranges(model: ArmModel, trajectory: Trajectory) -> None:
    """Issue one :class:`RangeWarning` per coordinate that leaves its range, naming frames."""
    outside = frames_outside_ranges(model, trajectory)
    for joint in model.joints:
        frames = outside.get(joint.coordinate)
        if frames is None:
            continue
        low_deg, high_deg = np.rad2deg(joint.range_rad)
        warnings.warn(
            f"{joint.coordinate} leaves the range {low_deg:g}..{high_deg:g} deg of model "
            f"{model.name!r} at frames {_frame_list(frames)}; results there extrapolate the "
            "model",
            RangeWarning,
            stacklevel=3,
        )
