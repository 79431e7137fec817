"""The built-in default motion: elbow flexion 0 -> 90 deg in 1 s at 120 Hz.

OpenSim's tutorial motion may not be shipped with the package, so commands run without a
motion file use this documented, smooth stand-in of the same shape (the study's Fig. 3: the
elbow flexes from full extension to 90 deg in one second while the shoulder stays at 0).
"""

from __future__ import annotations

import numpy as np

from armrecruit.io.trajectory import Trajectory

__all__ = ["BUILTIN_MOTION_NAME", "default_trajectory", "minimum_jerk"]

BUILTIN_MOTION_NAME = "builtin:elbow-flexion-0-90deg-1s-120Hz"


def minimum_jerk(tau: np.ndarray) -> np.ndarray:
    r"""Minimum-jerk position profile on :math:`\tau \in [0, 1]`.

    .. math:: s(\tau) = 10\tau^3 - 15\tau^4 + 6\tau^5

    (Flash & Hogan 1985): zero speed and acceleration at both ends, the smooth point-to-point
    profile of unconstrained human reaching.

    Parameters
    ----------
    tau : ndarray
        Normalized time, 0 at the start and 1 at the end.

    Returns
    -------
    ndarray
        Normalized position, 0 at the start and 1 at the end.
    """
    tau = np.asarray(tau, dtype=float)
    return tau**3 * (10.0 - 15.0 * tau + 6.0 * tau**2)


def default_trajectory(
    *,
    duration_s: float = 1.0,
    sample_rate_hz: float = 120.0,
    elbow_start_deg: float = 0.0,
    elbow_end_deg: float = 90.0,
    shoulder_deg: float = 0.0,
) -> Trajectory:
    """Elbow flexion with a minimum-jerk profile, the shoulder held still.

    Parameters
    ----------
    duration_s : float
        Length of the motion (s); the default 1 s at 120 Hz gives 121 frames like OpenSim's
        tutorial motion.
    sample_rate_hz : float
        Frame rate (Hz).
    elbow_start_deg, elbow_end_deg : float
        Elbow flexion at the start and end (deg; 0 = full extension).
    shoulder_deg : float
        Constant shoulder elevation (deg).

    Returns
    -------
    Trajectory
        Columns ``r_shoulder_elev`` and ``r_elbow_flex`` in radians.
    """
    n_frames = round(duration_s * sample_rate_hz) + 1
    time_s = np.linspace(0.0, duration_s, n_frames)
    elbow_rad = np.deg2rad(
        elbow_start_deg + (elbow_end_deg - elbow_start_deg) * minimum_jerk(time_s / duration_s)
    )
    shoulder_rad = np.full(n_frames, np.deg2rad(shoulder_deg))
    return Trajectory(
        time_s=time_s,
        angles_rad=np.column_stack([shoulder_rad, elbow_rad]),
        names=("r_shoulder_elev", "r_elbow_flex"),
        source=BUILTIN_MOTION_NAME,
    )
