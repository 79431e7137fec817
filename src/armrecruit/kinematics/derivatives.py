"""From a trajectory to angles, speeds and accelerations (the ``Kinematics`` contract).

Processing, as OpenSim's tools do it (``docs/conventions.md``):

1. optional low-pass (:mod:`armrecruit.kinematics.filter`): pad ``n // 2`` frames at each end
   by odd reflection and filter forward and backward; the padded, filtered record is kept
   for differentiation so that derivatives at the first and last frames see filtered
   neighbours, as in OpenSim;
2. derivatives of that record, by the natural quintic spline (OpenSim) or by the study's
   finite differences;
3. output at the original frames only (OpenSim also reports the padded frames; we do not).

``accelerations_from``:

* ``"angles"``: the second derivative of the angle spline (OpenSim's InverseDynamicsTool);
  with finite differences, the 3-point central second difference of the angles;
* ``"speeds"``: the speeds are sampled at the frames, a second spline is fitted to them and
  differentiated (OpenSim's static optimization); with finite differences, the central
  difference of the central-difference speeds.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from armrecruit.errors import InputError
from armrecruit.io.trajectory import Trajectory
from armrecruit.kinematics.filter import (
    filter_padded_opensim,
    pad_odd_reflection,
    uniform_sample_rate_hz,
)
from armrecruit.kinematics.finite_difference import (
    first_derivative,
    second_derivative_central,
    second_derivative_of_gradient,
)
from armrecruit.kinematics.spline import (
    SPLINE_DEGREE,
    _check_finite_values,
    _checked_factor,
    _derivative,
    _evaluate,
)

__all__ = ["Kinematics", "compute_kinematics"]

DerivativeMethod = Literal["spline", "finite-difference"]
AccelerationSource = Literal["angles", "speeds"]
_METHODS = ("spline", "finite-difference")
_SOURCES = ("angles", "speeds")


@dataclass(frozen=True)
class Kinematics:
    """Joint angles, speeds and accelerations at the trajectory's frames.

    Attributes
    ----------
    time_s : ndarray, shape (n,)
        Time (s). Read-only.
    q_rad : ndarray, shape (n, k)
        Angles (rad), filtered when a low-pass was asked for. Read-only.
    qd_rad_s : ndarray, shape (n, k)
        Angular speeds (rad/s). Read-only.
    qdd_rad_s2 : ndarray, shape (n, k)
        Angular accelerations (rad/s^2). Read-only.
    names : tuple of str
        The k coordinate names.

    Raises
    ------
    InputError
        On construction, when the shapes disagree or a value is not finite.
    """

    time_s: np.ndarray
    q_rad: np.ndarray
    qd_rad_s: np.ndarray
    qdd_rad_s2: np.ndarray
    names: tuple[str, ...]

    def __post_init__(self) -> None:
        time_s = np.array(self.time_s, dtype=np.float64, order="C")
        names = tuple(self.names)
        arrays = {
            key: np.array(getattr(self, key), dtype=np.float64, order="C")
            for key in ("q_rad", "qd_rad_s", "qdd_rad_s2")
        }
        expected = (time_s.size, len(names))
        for key, array in arrays.items():
            if time_s.ndim != 1 or array.shape != expected:
                raise InputError(
                    f"expected {key} of shape {expected} (time on axis 0, one column per "
                    f"name); found {array.shape} with time_s {time_s.shape}; fix: pass "
                    "matching arrays"
                )
            if not np.isfinite(array).all():
                raise InputError(
                    f"expected finite {key}; found NaN or inf; fix: check the trajectory"
                )
        time_s.setflags(write=False)
        object.__setattr__(self, "time_s", time_s)
        object.__setattr__(self, "names", names)
        for key, array in arrays.items():
            array.setflags(write=False)
            object.__setattr__(self, key, array)


def compute_kinematics(
    trajectory: Trajectory,
    *,
    lowpass_hz: float | None = None,
    derivatives: DerivativeMethod = "spline",
    accelerations_from: AccelerationSource = "angles",
) -> Kinematics:
    """Angles, speeds and accelerations of a trajectory, processed as OpenSim does.

    Parameters
    ----------
    trajectory : Trajectory
        Angles (rad) over time (s); uniform sampling is needed only with ``lowpass_hz``.
    lowpass_hz : float, optional
        Cutoff (Hz) of OpenSim's low-pass (3rd-order Butterworth run forward and backward,
        effective order 6, cutoff not corrected for the double pass); None: no filter.
    derivatives : {"spline", "finite-difference"}
        Natural quintic interpolating spline (OpenSim; needs >= 6 frames) or the study's
        central differences (needs >= 3 frames).
    accelerations_from : {"angles", "speeds"}
        Second derivative of the angles (OpenSim's InverseDynamicsTool) or first
        derivative of the speeds (OpenSim's static optimization).

    Returns
    -------
    Kinematics
        At the trajectory's own frames.

    Raises
    ------
    InputError
        An unknown option; too few frames for the method or the filter (>= 6); non-uniform
        sampling or a cutoff outside (0, Nyquist) with ``lowpass_hz``.

    References
    ----------
    OpenSim 4 source: ``InverseDynamicsTool::run`` and ``AnalyzeTool`` /
    ``StaticOptimization`` (https://github.com/opensim-org/opensim-core).

    Examples
    --------
    >>> import numpy as np
    >>> from armrecruit.io.trajectory import Trajectory
    >>> t = np.linspace(0.0, 1.0, 121)
    >>> trajectory = Trajectory(t, np.column_stack([t**2]), ("r_elbow_flex",))
    >>> kin = compute_kinematics(trajectory, derivatives="finite-difference")
    >>> round(float(kin.qd_rad_s[60, 0]), 9), round(float(kin.qdd_rad_s2[0, 0]), 9)
    (1.0, 2.0)
    """
    if derivatives not in _METHODS:
        raise InputError(
            f"expected derivatives 'spline' or 'finite-difference'; found {derivatives!r}; "
            "fix: pass one of those"
        )
    if accelerations_from not in _SOURCES:
        raise InputError(
            f"expected accelerations_from 'angles' or 'speeds'; found "
            f"{accelerations_from!r}; fix: pass one of those"
        )
    time_s = trajectory.time_s
    n_frames = time_s.size
    if lowpass_hz is None:
        record_time_s, record_q_rad, first = time_s, trajectory.angles_rad, 0
    else:
        sample_rate_hz = uniform_sample_rate_hz(time_s)
        record_time_s = pad_odd_reflection(time_s, n_frames // 2)
        record_q_rad = filter_padded_opensim(
            trajectory.angles_rad, sample_rate_hz=sample_rate_hz, cutoff_hz=float(lowpass_hz)
        )
        first = n_frames // 2
    original = slice(first, first + n_frames)
    q_rad = record_q_rad[original]

    if derivatives == "spline":
        # One factorization of the collocation matrix serves both splines (same grid); each
        # step repeats the arithmetic of natural_quintic_spline and BSpline.derivative, so
        # the values are those of natural_quintic_spline(...).derivative(j)(time_s).
        record_time_s = np.asarray(record_time_s, dtype=np.float64)
        record_q_rad = np.asarray(record_q_rad, dtype=np.float64)
        factor = _checked_factor(record_time_s, record_q_rad)
        speed = _derivative(factor.knots, factor.coefficients(record_q_rad), SPLINE_DEGREE)
        if accelerations_from == "angles":
            qd_rad_s = _evaluate(*speed, time_s)
            qdd_rad_s2 = _evaluate(*_derivative(*speed), time_s)
        else:
            # the record's middle frames are the trajectory's own times, bit for bit
            record_speed = _evaluate(*speed, record_time_s)
            qd_rad_s = record_speed[original]
            _check_finite_values(record_speed)  # same grid: the same factorization
            acceleration = _derivative(
                factor.knots, factor.coefficients(record_speed), SPLINE_DEGREE
            )
            qdd_rad_s2 = _evaluate(*acceleration, time_s)
    else:
        qd_record = first_derivative(record_time_s, record_q_rad)
        qd_rad_s = qd_record[original]
        if accelerations_from == "angles":
            qdd_rad_s2 = second_derivative_central(record_time_s, record_q_rad)[original]
        else:
            qdd_rad_s2 = second_derivative_of_gradient(record_time_s, record_q_rad)[original]

    return Kinematics(time_s, q_rad, qd_rad_s, qdd_rad_s2, trajectory.names)
