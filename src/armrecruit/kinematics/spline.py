"""Interpolating quintic splines with natural end conditions (OpenSim's ``GCVSpline``).

OpenSim's InverseDynamicsTool and static optimization differentiate coordinates through
``GCVSplineSet(5, storage, 0.0)``: a degree-5 spline through every sample (error variance 0,
so no smoothing). Its end conditions are the natural ones of Woltring's GCVSPL, the 3rd and
4th derivatives vanish at both ends; ``scipy.interpolate.make_interp_spline`` with
``k=5`` and those four extra conditions builds the same spline (agreement with OpenSim 4.6
on the tutorial motion: ~4e-13 rad/s and ~1e-10 rad/s^2, ``tests/kinematics``). scipy's
default ("not-a-knot") end conditions differ by up to ~1.2 rad/s^2 near the ends.
"""

from __future__ import annotations

import numpy as np
from scipy.interpolate import BSpline, make_interp_spline

from armrecruit.errors import InputError

__all__ = [
    "MIN_SPLINE_FRAMES",
    "NATURAL_QUINTIC_BC",
    "natural_quintic_spline",
    "spline_derivatives",
]

SPLINE_DEGREE = 5
MIN_SPLINE_FRAMES = SPLINE_DEGREE + 1
# (derivative order, value) at the left end, then the right end.
NATURAL_QUINTIC_BC = ([(3, 0.0), (4, 0.0)], [(3, 0.0), (4, 0.0)])


def natural_quintic_spline(time_s: np.ndarray, values: np.ndarray) -> BSpline:
    """Quintic spline through every sample, 3rd and 4th derivatives zero at both ends.

    Parameters
    ----------
    time_s : ndarray, shape (n,)
        Strictly increasing sample times (s), ``n >= 6``; need not be uniform.
    values : ndarray, shape (n,) or (n, k)
        Samples (any unit), time on axis 0.

    Returns
    -------
    scipy.interpolate.BSpline
        The spline (vector valued along axis 1 for 2-D ``values``); ``.derivative(j)``
        gives the j-th derivative in unit / s^j.

    Raises
    ------
    InputError
        Fewer than 6 samples, shapes disagree, non-finite input or time not increasing.

    References
    ----------
    Woltring, H. J. (1986). A Fortran package for generalized, cross-validatory spline
    smoothing and differentiation. Adv. Eng. Software 8(2):104-113 (OpenSim's GCVSpline).
    """
    time_s = np.asarray(time_s, dtype=np.float64)
    values = np.asarray(values, dtype=np.float64)
    if time_s.ndim != 1 or values.ndim not in (1, 2) or values.shape[0] != time_s.size:
        raise InputError(
            f"expected time_s (n,) and values (n,) or (n, k) with time on axis 0; found "
            f"{time_s.shape} and {values.shape}; fix: pass matching arrays"
        )
    if time_s.size < MIN_SPLINE_FRAMES:
        raise InputError(
            f"expected at least {MIN_SPLINE_FRAMES} frames for a quintic spline; found "
            f"{time_s.size}; fix: give a longer trajectory or use --derivatives "
            "finite-difference"
        )
    if not (np.all(np.isfinite(time_s)) and np.all(np.isfinite(values))):
        raise InputError(
            "expected finite time and values for the spline; found NaN or inf; fix: fill "
            "missing samples"
        )
    if np.any(np.diff(time_s) <= 0.0):
        raise InputError(
            "expected strictly increasing time for the spline; found equal or decreasing "
            "steps; fix: sort the frames and drop duplicates"
        )
    return make_interp_spline(time_s, values, k=SPLINE_DEGREE, bc_type=NATURAL_QUINTIC_BC, axis=0)


def spline_derivatives(
    time_s: np.ndarray, values: np.ndarray, at_s: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Value, 1st and 2nd derivative of the natural quintic spline through the samples.

    Parameters
    ----------
    time_s : ndarray, shape (n,)
        Strictly increasing sample times (s), ``n >= 6``.
    values : ndarray, shape (n,) or (n, k)
        Samples (unit u), time on axis 0.
    at_s : ndarray, shape (p,), optional
        Where to evaluate (s), inside ``[time_s[0], time_s[-1]]``; default ``time_s``.

    Returns
    -------
    value : ndarray, shape (p,) or (p, k)
        The spline (u); equals ``values`` at the samples.
    first : ndarray, shape (p,) or (p, k)
        First derivative (u/s).
    second : ndarray, shape (p,) or (p, k)
        Second derivative (u/s^2).

    Raises
    ------
    InputError
        As :func:`natural_quintic_spline`, or ``at_s`` outside the sampled range.
    """
    spline = natural_quintic_spline(time_s, values)
    at_s = np.asarray(time_s if at_s is None else at_s, dtype=np.float64)
    t0, t1 = float(np.asarray(time_s)[0]), float(np.asarray(time_s)[-1])
    if at_s.size and (at_s.min() < t0 or at_s.max() > t1):
        raise InputError(
            f"expected evaluation times within the samples [{t0:g}, {t1:g}] s; found "
            f"[{at_s.min():g}, {at_s.max():g}] s; fix: do not extrapolate the spline"
        )
    return spline(at_s), spline.derivative(1)(at_s), spline.derivative(2)(at_s)
