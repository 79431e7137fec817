"""The study's finite differences ("first-order and second-order Taylor series approximation").

Two second derivatives are offered, matching the two ``accelerations_from`` choices of
:func:`armrecruit.kinematics.derivatives.compute_kinematics`:

* from the **angles**: the 3-point central formula (second-order Taylor expansion about each
  frame), :func:`second_derivative_central`;
* from the **speeds**: the central difference of the central-difference speeds,
  :func:`second_derivative_of_gradient` (a 5-point stencil of half the resolution).

Both support non-uniform time and are exact on quadratics.
"""

from __future__ import annotations

import numpy as np

from armrecruit.errors import InputError

__all__ = [
    "MIN_DIFFERENCE_FRAMES",
    "first_derivative",
    "second_derivative_central",
    "second_derivative_of_gradient",
]

# Three points fix a quadratic: the fewest for second-order one-sided ends.
MIN_DIFFERENCE_FRAMES = 3


def _check(time_s: np.ndarray, values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    time_s = np.asarray(time_s, dtype=np.float64)
    values = np.asarray(values, dtype=np.float64)
    if time_s.ndim != 1 or values.ndim not in (1, 2) or values.shape[0] != time_s.size:
        raise InputError(
            f"expected time_s (n,) and values (n,) or (n, k) with time on axis 0; found "
            f"{time_s.shape} and {values.shape}; fix: pass matching arrays"
        )
    if time_s.size < MIN_DIFFERENCE_FRAMES:
        raise InputError(
            f"expected at least {MIN_DIFFERENCE_FRAMES} frames for finite differences; found "
            f"{time_s.size}; fix: give a longer trajectory"
        )
    if np.any(np.diff(time_s) <= 0.0):
        raise InputError(
            "expected strictly increasing time for finite differences; found equal or "
            "decreasing steps; fix: sort the frames and drop duplicates"
        )
    return time_s, values


def first_derivative(time_s: np.ndarray, values: np.ndarray) -> np.ndarray:
    """First derivative by second-order central differences, one-sided at the ends.

    Interior: the derivative of the quadratic through each frame and its two neighbours
    (``numpy.gradient``); ends: the one-sided second-order formula (``edge_order=2``).

    Parameters
    ----------
    time_s : ndarray, shape (n,)
        Strictly increasing time (s), ``n >= 3``, uniform or not.
    values : ndarray, shape (n,) or (n, k)
        Samples (unit u), time on axis 0.

    Returns
    -------
    ndarray, same shape as ``values``
        Derivative (u/s); exact for quadratics.

    Raises
    ------
    InputError
        Fewer than 3 frames, shapes disagree, or time not increasing.
    """
    time_s, values = _check(time_s, values)
    return np.gradient(values, time_s, axis=0, edge_order=2)


def second_derivative_central(time_s: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Second derivative by the 3-point central formula (non-uniform steps allowed).

    ``x''_i = 2 [(x_{i+1} - x_i) / h_+ - (x_i - x_{i-1}) / h_-] / (h_+ + h_-)``, second-order
    accurate on a uniform grid. The first and last frames take the value of their neighbour,
    i.e. the second derivative of the quadratic through the three end samples (first-order
    accurate there).

    Parameters
    ----------
    time_s : ndarray, shape (n,)
        Strictly increasing time (s), ``n >= 3``.
    values : ndarray, shape (n,) or (n, k)
        Samples (unit u), time on axis 0.

    Returns
    -------
    ndarray, same shape as ``values``
        Second derivative (u/s^2); exact for quadratics.

    Raises
    ------
    InputError
        Fewer than 3 frames, shapes disagree, or time not increasing.
    """
    time_s, values = _check(time_s, values)
    step_s = np.diff(time_s)
    if values.ndim == 2:
        step_s = step_s[:, np.newaxis]
    slope = np.diff(values, axis=0) / step_s
    interior = 2.0 * np.diff(slope, axis=0) / (step_s[1:] + step_s[:-1])
    return np.concatenate([interior[:1], interior, interior[-1:]], axis=0)


def second_derivative_of_gradient(time_s: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Second derivative as the first derivative of the first derivative.

    Both steps use :func:`first_derivative` (central, second-order one-sided ends).

    Parameters
    ----------
    time_s : ndarray, shape (n,)
        Strictly increasing time (s), ``n >= 3``.
    values : ndarray, shape (n,) or (n, k)
        Samples (unit u), time on axis 0.

    Returns
    -------
    ndarray, same shape as ``values``
        Second derivative (u/s^2); exact for quadratics.

    Raises
    ------
    InputError
        Fewer than 3 frames, shapes disagree, or time not increasing.
    """
    return first_derivative(time_s, first_derivative(time_s, values))
