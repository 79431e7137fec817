"""Compiled loop of the holdable load (numba, ``cache=True``, imported on first use).

:func:`holdable_frames` computes, frame by frame, the largest load at which the required
moment stays inside the frame's zonotope (:mod:`armrecruit.uncertainty.holdable`). The
numpy definition with (S, n, 2m, m) temporaries is the tests' reference
(``tests/uncertainty/test_engine.py``); the values agree to rounding (the sums run in a
different order).
"""

from __future__ import annotations

import math

import numpy as np

from armrecruit._numba_cache import njit  # cache=True falls back to no cache (C6)

__all__ = ["holdable_frames"]


@njit(cache=True, nogil=True)
def holdable_frames(
    gx: np.ndarray,
    gy: np.ndarray,
    cx: np.ndarray,
    cy: np.ndarray,
    tau0: np.ndarray,
    tau1: np.ndarray,
    tolerance: float,
    out: np.ndarray,
) -> None:
    """Largest held load per frame into ``out`` (rows,): -1 where the unloaded moment is out.

    Parameters
    ----------
    gx, gy : ndarray, shape (rows, m)
        Generator components (shoulder, elbow), N m.
    cx, cy : ndarray, shape (rows,)
        Zonotope centre, N m.
    tau0, tau1 : ndarray, shape (rows, 2)
        Moment without load and per kg of load.
    tolerance : float
        Distance still counted as inside, N m.
    out : ndarray, shape (rows,)
    """
    rows, m = gx.shape
    for r in range(rows):
        limit = math.inf
        inside = True
        for j in range(2 * m):
            if j < m:
                nx, ny = -gy[r, j], gx[r, j]
            else:
                nx, ny = gx[r, j - m], gy[r, j - m]
            length = math.hypot(nx, ny)
            if length == 0.0:
                continue
            nx /= length
            ny /= length
            half = 0.0
            for i in range(m):
                half += abs(nx * gx[r, i] + ny * gy[r, i])
            half = 0.5 * half + tolerance
            offset = nx * (tau0[r, 0] - cx[r]) + ny * (tau0[r, 1] - cy[r])
            slope = nx * tau1[r, 0] + ny * tau1[r, 1]
            if abs(offset) > half:
                inside = False
                break
            if slope > 0.0:
                limit = min(limit, (half - offset) / slope)
            elif slope < 0.0:
                limit = min(limit, (-half - offset) / slope)
        out[r] = max(limit, 0.0) if inside else -1.0
