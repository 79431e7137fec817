"""Compiled loop of the arm26 surrogate geometry (numba, ``cache=True``).

:func:`separable_geometry` evaluates, frame by frame, what
:meth:`armrecruit.muscles.arm26_surrogate.Arm26SurrogateGeometry.evaluate` computed with
array operations: the pose clipped to the fitted ranges, every column's piecewise cubics
``u_c(q1)`` and ``v_c(q2)`` (``scipy.interpolate.PPoly``), their products summed per output
key, and the lengthening speed ``-(r_1 qd_1 + r_2 qd_2)``. Each value is computed with the
operations of those calls, in their order, so the results are bitwise the same: PPoly's
interval rule (``x[j] <= x < x[j+1]``, the last interval closed, extrapolation from the end
intervals), its polynomial loop (``res += c[k] * z`` with ``z`` the running power of
``x - x[j]``), plain IEEE arithmetic, no ``fastmath`` (no fused multiply-add). One pass
over the frames replaces ~15 array operations and their (n, columns) temporaries (issue 8,
item 12). ``tests/muscles/test_surrogate_kernel.py`` checks it against scipy's PPoly.

This module imports numba, so :mod:`armrecruit.muscles.arm26_surrogate` imports it on the
first evaluation only.
"""

from __future__ import annotations

import numpy as np

from armrecruit._numba_cache import njit  # cache=True falls back to no cache (C6)

__all__ = ["separable_geometry"]


@njit(cache=True, nogil=True)
def _interval(breakpoints: np.ndarray, x: float, guess: int) -> int:
    """PPoly's interval of ``x``: ``breakpoints[j] <= x < breakpoints[j + 1]``, clamped to
    the end intervals (extrapolation), the last interval closed.

    ``guess`` (the previous frame's interval; a motion is smooth) is tried first, then its
    neighbour, then a binary search: the interval is the same whichever finds it.
    """
    last = breakpoints.size - 2
    if x >= breakpoints[last + 1]:
        return last
    if x < breakpoints[1]:
        return 0
    if breakpoints[guess] <= x:
        if x < breakpoints[guess + 1]:
            return guess
        if guess < last and x < breakpoints[guess + 2]:
            return guess + 1
    elif guess > 0 and breakpoints[guess - 1] <= x:
        return guess - 1
    low = 0
    high = last
    while low < high:  # invariant: breakpoints[low] <= x < breakpoints[high + 1]
        mid = (low + high + 1) // 2
        if x < breakpoints[mid]:
            high = mid - 1
        else:
            low = mid
    return low


@njit(cache=True, nogil=True)
def _cubics(
    coefficients: np.ndarray, interval: int, s: float, powers: np.ndarray, out: np.ndarray
) -> None:
    """Every column's polynomial of ``interval`` at ``s`` (PPoly's loop, ``nu = 0``).

    ``coefficients`` is PPoly's ``c`` as (intervals, columns, order), highest power first.
    PPoly sums ``res = res + c[order - 1 - k] * z`` from ``res = 0``, ``z`` running through
    1, s, s*s, (s*s)*s, ...: the powers are the same for every column, so they are formed
    once (same values, same order of the sums).
    """
    order = coefficients.shape[2]
    z = 1.0
    for kp in range(order):
        powers[kp] = z
        z *= s
    for column in range(out.size):
        value = 0.0
        for kp in range(order):
            value = value + coefficients[interval, column, order - kp - 1] * powers[kp]
        out[column] = value


@njit(cache=True, nogil=True)
def separable_geometry(
    q: np.ndarray,
    qd: np.ndarray,
    q_min: np.ndarray,
    q_max: np.ndarray,
    u_breakpoints: np.ndarray,
    u_coefficients: np.ndarray,
    v_breakpoints: np.ndarray,
    v_coefficients: np.ndarray,
    first: np.ndarray,
    second: np.ndarray,
    length: np.ndarray,
    moment_arm: np.ndarray,
    speed: np.ndarray,
) -> None:
    """Write lengths, moment arms and lengthening speeds of every frame in place.

    Parameters
    ----------
    q, qd : ndarray, shape (n, 2)
        Finite angles (rad, clipped here to ``q_min..q_max``) and speeds (rad/s).
    q_min, q_max : ndarray, shape (2,)
        The fitted ranges (rad).
    u_breakpoints, u_coefficients, v_breakpoints, v_coefficients : ndarray
        ``PPoly.x`` (p + 1,) and ``PPoly.c`` of the q1 and q2 factors, the coefficients as
        (p, columns, order) C-contiguous (``c.transpose(1, 2, 0)``: one interval's
        coefficients side by side in memory).
    first, second : ndarray of int, shape (3 m,)
        The columns summed into each output key (lengths, moment arms about q1, about q2):
        ``first[key]`` (-1: no column, the value is 0) plus ``second[key]`` (-1: none).
    length, speed : ndarray, shape (n, m)
        Muscle-tendon lengths (m) and lengthening speeds (m/s), written.
    moment_arm : ndarray, shape (n, 2, m)
        Moment arms (m), written.
    """
    n_columns = u_coefficients.shape[1]
    m = length.shape[1]
    u = np.empty(n_columns)
    v = np.empty(n_columns)
    products = np.empty(n_columns)
    values = np.empty(3 * m)
    powers = np.empty(max(u_coefficients.shape[2], v_coefficients.shape[2]))
    j1 = 0
    j2 = 0
    for i in range(q.shape[0]):
        # np.minimum(np.maximum(q, q_min), q_max)
        q1 = min(max(q[i, 0], q_min[0]), q_max[0])
        q2 = min(max(q[i, 1], q_min[1]), q_max[1])
        j1 = _interval(u_breakpoints, q1, j1)
        _cubics(u_coefficients, j1, q1 - u_breakpoints[j1], powers, u)
        j2 = _interval(v_breakpoints, q2, j2)
        _cubics(v_coefficients, j2, q2 - v_breakpoints[j2], powers, v)
        for column in range(n_columns):
            products[column] = u[column] * v[column]
        for key in range(3 * m):
            if first[key] < 0:
                values[key] = 0.0
            elif second[key] < 0:
                values[key] = products[first[key]]
            else:
                values[key] = products[first[key]] + products[second[key]]
        qd1 = qd[i, 0]
        qd2 = qd[i, 1]
        for muscle in range(m):
            arm1 = values[m + muscle]
            arm2 = values[2 * m + muscle]
            length[i, muscle] = values[muscle]
            moment_arm[i, 0, muscle] = arm1
            moment_arm[i, 1, muscle] = arm2
            speed[i, muscle] = -(arm1 * qd1 + arm2 * qd2)
