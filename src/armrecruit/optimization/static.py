"""Static optimization of muscle activations, frame by frame (OpenSim's criterion).

Per frame, with moment arms ``r`` (k, m), active force capacity ``F_a`` (m,), passive force
``F_p`` (m,) and joint moments ``M`` (k,)::

    minimize    sum_i a_i^p (+ sum_j |u_j|^p with reserves)
    subject to  sum_i r_ji (a_i F_a_i + F_p_i) + T u_j = M_j,   a_min <= a_i <= a_max

i.e. ``A a + T u = b`` with ``A = r F_a`` and ``b = M - r F_p`` (passive force is a fixed
term), solved by :func:`armrecruit.optimization.solver.solve_activations`. Frames whose
moment is out of reach get the least-violation answer (the nearest achievable moment, at
least cost) and are flagged infeasible with their moment deficit.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, fields, replace

import numpy as np

from armrecruit._frozen import freeze_array_fields
from armrecruit.errors import InputError
from armrecruit.optimization.solver import _check_options, _solve

__all__ = ["StaticOptimizationResult", "select_frames", "solve_static_optimization"]

# a >= a_max - _UPPER_ATOL counts as at the upper bound (activations are O(1); 1e-9 is far
# above the solver's rounding and far below any physiological difference).
_UPPER_ATOL = 1e-9


@dataclass(frozen=True)
class StaticOptimizationResult:
    """Muscle activations and forces of a static optimization (``n`` frames).

    Attributes
    ----------
    activation : ndarray, shape (n, m)
    muscle_force_n : ndarray, shape (n, m)
        ``a * active + passive`` (N).
    reserve_n_m : ndarray, shape (n, k)
        Reserve torques ``T u`` (N m); zeros without reserves.
    feasible : ndarray of bool, shape (n,)
    max_residual_n_m : ndarray, shape (n,)
        ``max_j |sum_i r_ji F_i + reserve_j - M_j|`` (N m).
    moment_deficit_n_m : ndarray, shape (n, k)
        ``M_j - achieved`` (N m); zero where feasible.
    at_upper_bound : ndarray of bool, shape (n, m)
    muscle_names, coordinate_names : tuple of str
    converged : ndarray of bool, shape (n,)
        False where no solver method met the KKT tolerance (a few frames per million at
        worst, none seen in tests): that frame holds the best point found, never raises.
    """

    activation: np.ndarray
    muscle_force_n: np.ndarray
    reserve_n_m: np.ndarray
    feasible: np.ndarray
    max_residual_n_m: np.ndarray
    moment_deficit_n_m: np.ndarray
    at_upper_bound: np.ndarray
    muscle_names: tuple[str, ...]
    coordinate_names: tuple[str, ...]
    converged: np.ndarray

    def __post_init__(self) -> None:
        freeze_array_fields(self)


def _as_array(name: str, value: np.ndarray, ndim: int) -> np.ndarray:
    arr = np.asarray(value, dtype=np.float64)
    if arr.ndim != ndim:
        raise InputError(
            f"expected {name} with {ndim} axes (time on axis 0), found shape {arr.shape}; "
            "fix: see docs/architecture.md"
        )
    if not np.isfinite(arr).all():
        raise InputError(f"expected finite {name}, found NaN or inf; fix: clean the input")
    return arr


def solve_static_optimization(
    moment_arm_m: np.ndarray,
    active_force_n: np.ndarray,
    passive_force_n: np.ndarray,
    joint_moment_n_m: np.ndarray,
    *,
    exponent: float = 2.0,
    min_activation: float = 0.0,
    max_activation: float = 1.0,
    reserves_n_m: float | None = None,
    muscle_names: Sequence[str],
    coordinate_names: Sequence[str],
    feasibility_tol_n_m: float = 1e-6,
) -> StaticOptimizationResult:
    """Minimize ``sum a_i^p`` subject to the joint moments, for every frame at once.

    Parameters
    ----------
    moment_arm_m : array_like, shape (n, k, m)
        Moment arms (m), OpenSim sign (positive = positive moment).
    active_force_n : array_like, shape (n, m)
        Force along the tendon at full activation (N).
    passive_force_n : array_like, shape (n, m)
        Passive force (N), a fixed term.
    joint_moment_n_m : array_like, shape (n, k)
        Moments to produce (N m). Load cases may be stacked on axis 0 (more frames).
    exponent : float, optional
        Cost exponent ``p > 1``.
    min_activation, max_activation : float, optional
        Activation box, ``0 <= min_activation <= max_activation``.
    reserves_n_m : float or None, optional
        Optimal torque ``T`` of one reserve actuator per coordinate (N m); its activation
        enters the cost as ``|u|^p`` and is unbounded. ``None``: no reserves.
    muscle_names, coordinate_names : sequence of str
        Labels of the m muscles and k coordinates.
    feasibility_tol_n_m : float, optional
        Largest distance (N m) between the requested and the nearest achievable moment
        still called feasible.

    Returns
    -------
    StaticOptimizationResult

    Raises
    ------
    InputError
        Shapes that disagree, NaN or inf, ``p <= 1``, ``min_activation > max_activation``,
        a negative activation bound, a non-positive reserve torque.
    """
    r = _as_array("moment_arm_m", moment_arm_m, 3)
    fa = _as_array("active_force_n", active_force_n, 2)
    fp = _as_array("passive_force_n", passive_force_n, 2)
    moment = _as_array("joint_moment_n_m", joint_moment_n_m, 2)
    n, k, m = r.shape
    if k not in (1, 2):
        raise InputError(
            f"expected moment_arm_m with 1 or 2 coordinates (axis 1), found {k}; "
            "fix: pass one arm's shoulder and elbow"
        )
    for name, arr, shape in (
        ("active_force_n", fa, (n, m)),
        ("passive_force_n", fp, (n, m)),
        ("joint_moment_n_m", moment, (n, k)),
    ):
        if arr.shape != shape:
            raise InputError(
                f"expected {name} of shape {shape} (from moment_arm_m {r.shape}), found "
                f"{arr.shape}; fix: one row per frame, one column per muscle or coordinate"
            )
    muscle_names = tuple(muscle_names)
    coordinate_names = tuple(coordinate_names)
    if len(muscle_names) != m or len(coordinate_names) != k:
        raise InputError(
            f"expected {m} muscle and {k} coordinate names, found {len(muscle_names)} and "
            f"{len(coordinate_names)}; fix: name every column"
        )
    if reserves_n_m is not None and not reserves_n_m > 0.0:
        raise InputError(
            f"expected a positive reserve torque, found {reserves_n_m}; "
            "fix: pass --reserves with a torque > 0 N m, or leave it out"
        )
    lo = float(min_activation)
    hi = float(max_activation)
    p = float(exponent)
    _check_options(p, lo, hi, reserves_n_m, feasibility_tol_n_m)
    # the inputs are checked above: solve directly, without a second validation pass
    a_matrix = r * fa[:, None, :]
    target = moment - np.einsum("nkm,nm->nk", r, fp)
    sol = _solve(a_matrix, target, p, lo, hi, reserves_n_m, feasibility_tol_n_m)
    a = sol.activation
    force = a * fa + fp
    reserve = np.zeros((n, k)) if reserves_n_m is None else sol.reserve * float(reserves_n_m)
    achieved = np.einsum("nkm,nm->nk", r, force) + reserve
    residual = achieved - moment
    deficit = np.where(sol.feasible[:, None], 0.0, -residual)
    return StaticOptimizationResult(
        activation=a,
        muscle_force_n=force,
        reserve_n_m=reserve,
        feasible=sol.feasible,
        max_residual_n_m=np.abs(residual).max(axis=1),
        moment_deficit_n_m=deficit,
        at_upper_bound=a >= hi - _UPPER_ATOL,
        muscle_names=muscle_names,
        coordinate_names=coordinate_names,
        converged=sol.converged,
    )


def select_frames(result: StaticOptimizationResult, rows: slice) -> StaticOptimizationResult:
    """The frames ``rows`` of ``result``: every array field is sliced on the time axis.

    Used to split a solve of stacked load cases back into one result per case.
    """
    changes = {
        f.name: getattr(result, f.name)[rows]
        for f in fields(result)
        if isinstance(getattr(result, f.name), np.ndarray)
    }
    return replace(result, **changes)
