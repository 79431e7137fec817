"""Compiled loop of the force-velocity curve (numba, ``cache=True``).

:func:`force_velocity_scalar` evaluates
:func:`armrecruit.muscles.curves.force_velocity` for curve constants shared by every muscle
(the presets), element by element, with the operations of its numpy expressions in the same
order: plain IEEE arithmetic, no ``fastmath``, so the values are bitwise the same (the curve
has no transcendental function). It replaces ~20 small array operations whose call overhead
dominated a short motion.

This module imports numba, so :mod:`armrecruit.muscles.force` imports it on first use only.
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["force_velocity_scalar"]


@njit(cache=True, nogil=True)
def force_velocity_scalar(
    velocity: np.ndarray,
    af: float,
    flen: float,
    fv_threshold: float,
    velocity_threshold: float,
    slope_threshold: float,
    out: np.ndarray,
) -> None:
    """Write ``force_velocity(velocity, af=af, flen=flen, ...)`` into ``out`` (same shape).

    Parameters
    ----------
    velocity : ndarray, C-contiguous
        Normalized fiber velocity.
    af, flen : float
        The curve constants.
    fv_threshold, velocity_threshold, slope_threshold : float
        ``fv_linear_extrap_threshold * flen``, the eccentric velocity there and the slope
        ``d(v)/d(fV)`` there, computed as :func:`~armrecruit.muscles.curves.force_velocity`
        computes them.
    out : ndarray, C-contiguous, the shape of ``velocity``
        The multiplier, written in place.
    """
    v_flat = velocity.reshape(-1)
    o_flat = out.reshape(-1)
    gain = 2.0 + 2.0 / af
    flen_m1 = flen - 1.0
    for i in range(v_flat.size):
        v = v_flat[i]
        if v <= 0.0:
            # np.minimum(np.maximum(v, -1.0), 0.0), NaN-propagating (NaN fails v <= 0)
            shortening = -1.0 if v < -1.0 else v
            o_flat[i] = af * (1.0 + shortening) / (af - shortening)
        elif v <= velocity_threshold:
            # np.minimum(np.maximum(v, 0.0), velocity_threshold) is v here
            c = gain * v
            o_flat[i] = (flen_m1 + c * flen) / (flen_m1 + c)
        else:
            o_flat[i] = fv_threshold + (v - velocity_threshold) / slope_threshold
