"""Compiled causal filter and differentiator (numba, ``cache=True``).

One implementation of the arithmetic of :mod:`armrecruit.kinematics.causal`, used by both
:func:`~armrecruit.kinematics.causal.causal_kinematics` (all frames, :func:`causal_frames`)
and the per-frame estimator (:func:`causal_step`, from :mod:`armrecruit.stream._kernels`),
so the two give the same values bit for bit. Plain IEEE arithmetic, no ``fastmath``.

State of one coordinate ``j`` in ``fstate[:, j]``: Butterworth, the two delays of each
section then ``y[n-1]``, ``y[n-2]`` (``2 n_sections + 2`` rows); Savitzky-Golay, the window,
oldest sample first (``W`` rows); Kalman, ``(q, qd, qdd)`` (3 rows).
"""

from __future__ import annotations

import numpy as np

from armrecruit._numba_cache import njit  # cache=True falls back to no cache (C6)

__all__ = ["causal_frames", "causal_step", "state_rows"]


def state_rows(method: int, fcoef: np.ndarray) -> int:
    """Rows of the state of one coordinate (0 Butterworth, 1 Savitzky-Golay, 2 Kalman)."""
    if method == 0:
        return 2 * fcoef.shape[0] + 2
    return fcoef.shape[1] if method == 1 else 3


@njit(cache=True, nogil=True)
def causal_step(method, restart, x, j, fcoef, fstate, rate):
    """Filter sample ``x`` of coordinate ``j``; return ``(q, qd, qdd)``.

    ``restart``: the signal is at rest at ``x`` before this sample (steady state of the
    sections, window filled with ``x``).
    """
    if method == 0:  # sections in direct form II transposed (scipy's sosfilt), differences
        n_sections = fcoef.shape[0]
        if restart:
            for s in range(n_sections):
                fstate[2 * s, j] = fcoef[s, 5] * x
                fstate[2 * s + 1, j] = fcoef[s, 6] * x
        y = x
        for s in range(n_sections):
            xs = y
            y = fcoef[s, 0] * xs + fstate[2 * s, j]
            fstate[2 * s, j] = fcoef[s, 1] * xs - fcoef[s, 3] * y + fstate[2 * s + 1, j]
            fstate[2 * s + 1, j] = fcoef[s, 2] * xs - fcoef[s, 4] * y
        h = 2 * n_sections
        if restart:
            fstate[h, j] = y
            fstate[h + 1, j] = y
        y1 = fstate[h, j]
        y2 = fstate[h + 1, j]
        fstate[h + 1, j] = y1
        fstate[h, j] = y
        return y, (y - y1) * rate, (y - 2.0 * y1 + y2) * (rate * rate)
    if method == 2:  # steady-state Kalman filter: x = A x + K z, at rest x = (z, 0, 0)
        if restart:
            fstate[0, j] = x
            fstate[1, j] = 0.0
            fstate[2, j] = 0.0
        x0 = fstate[0, j]
        x1 = fstate[1, j]
        x2 = fstate[2, j]
        for i in range(3):
            fstate[i, j] = fcoef[i, 0] * x0 + fcoef[i, 1] * x1 + fcoef[i, 2] * x2 + fcoef[i, 3] * x
        return fstate[0, j], fstate[1, j], fstate[2, j]
    window = fcoef.shape[1]
    if restart:
        for w in range(window):
            fstate[w, j] = x
    else:
        for w in range(window - 1):
            fstate[w, j] = fstate[w + 1, j]
        fstate[window - 1, j] = x
    v0 = 0.0
    v1 = 0.0
    v2 = 0.0
    for w in range(window):
        v0 += fcoef[0, w] * fstate[w, j]
        v1 += fcoef[1, w] * fstate[w, j]
        v2 += fcoef[2, w] * fstate[w, j]
    return v0, v1, v2


@njit(cache=True, nogil=True)
def causal_frames(method, fcoef, fstate, rate, angles, q, qd, qdd):
    """Every frame of ``angles`` (n, k), at rest before the first; writes q, qd, qdd."""
    for i in range(angles.shape[0]):
        for j in range(angles.shape[1]):
            q[i, j], qd[i, j], qdd[i, j] = causal_step(
                method, i == 0, angles[i, j], j, fcoef, fstate, rate
            )
