"""Batched solver of the static-optimization problem of a two-coordinate arm.

For every frame ``t`` (time on axis 0) it solves, with ``f(x) = |x|^p`` and ``p > 1``::

    minimize    sum_i f(a_i) + sum_j f(u_j)                (the u terms only with reserves)
    subject to  sum_i A_ji a_i + T u_j = b_j   (j = 1, 2)
                lo <= a_i <= hi                            (0 <= lo <= hi)

Method (per frame, compiled by numba, see ``_kernels.py``):

1. Without reserves, the achievable moments form the zonotope ``Z = {A a : lo <= a <= hi}``
   in R^2. ``b`` lies in ``Z`` iff ``n . b <= h(n)`` for every generator normal ``n`` (both
   signs), ``h(n) = n . A (lo + hi)/2 + (hi - lo)/2 sum_i |n . A_i|`` being the support
   function (generator directions and the axes are added so that a segment or a point,
   i.e. parallel or vanishing generators, a zero row of ``A``, is tested exactly too).
2. A frame outside ``Z`` is replaced by its least-violation problem: the target becomes
   ``b* = argmin_{x in Z} |b - x|`` (projection on the nearest edge) and the activations
   are the cheapest ones achieving ``b*``: muscles not parallel to that edge sit at the
   bound pushing outwards, the parallel ones solve a one-constraint problem. The frame is
   feasible iff ``|b - b*| <= feasibility_tol``; the deficit is ``b - b*``.
3. Every other frame is solved by a dual semi-smooth Newton method on the multipliers
   ``nu`` of the two moment equations: ``a(nu) = clip(((A^T nu)/p)^(1/(p-1)), lo, hi)``
   minimizes the Lagrangian, the dual ``D(nu)`` is concave with gradient ``b - A a - T u``
   and generalized Hessian ``-(sum_{free} w_i A_i A_i^T + T^2 w_u I)``, ``w = dphi/dc``.
   Newton steps on that 2x2 system, slightly shifted when the free set is rank deficient,
   with a strong-Wolfe line search on ``D``, end when ``|b - A a - T u|_inf <= rtol scale``.
   For p = 2 the dual is piecewise quadratic and the method terminates finitely.
4. The rare frames where Newton stalls (p != 2: a muscle at the kink ``c = 0+`` of
   ``a(c)``, or a target within ~1e-5 N m inside the boundary; a few per million random
   frames) are verified and, where needed, solved again one
   by one on the primal problem (``_fallback.py``: active-set Newton, then scipy SLSQP
   warm-started and polished) and accepted only when their KKT residual is below 1e-9.
   A frame no method solves keeps its best point and is flagged (``converged`` false,
   :data:`STATUS_UNCONVERGED`); nothing is raised.

The KKT conditions met at the solution (``c = A^T nu``)::

    f'(a_i) - c_i - mu_lo_i + mu_hi_i = 0,   mu_lo, mu_hi >= 0,
    mu_lo_i (a_i - lo) = 0,   mu_hi_i (hi - a_i) = 0,   f'(u_j) = T nu_j,   A a + T u = b

are measured by :func:`kkt_residuals`.

References
----------
Crowninshield, R. D. and Brand, R. A. (1981). A physiologically based criterion of muscle
force prediction in locomotion. J. Biomech. 14(11), 793-801.
Qi, L. and Sun, J. (1993). A nonsmooth version of Newton's method. Math. Program. 58, 353-367.
Boyd, S. and Vandenberghe, L. (2004). Convex Optimization, sections 5.2 (dual) and 5.5 (KKT).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from armrecruit.errors import InputError

__all__ = [
    "STATUS_FACE",
    "STATUS_FALLBACK",
    "STATUS_NEWTON",
    "STATUS_PRIMAL",
    "STATUS_UNCONVERGED",
    "ActivationSolution",
    "KKTResiduals",
    "kkt_residuals",
    "solve_activations",
]

STATUS_NEWTON = 0
"""Frame solved by dual Newton (its target is the requested moment)."""
STATUS_FACE = 1
"""Frame outside the achievable set: target projected on the boundary, face solution."""
STATUS_FALLBACK = 2
"""Dual Newton stopped short on the boundary; face solution on the nearest edge (checked)."""
STATUS_PRIMAL = 3
"""Dual Newton stalled; solved by the primal fallback, KKT residual checked <= 1e-9."""
STATUS_UNCONVERGED = 4
"""No method met the KKT tolerance: the best point found, flagged (``converged`` false)."""

# Newton stops when |b - A a - T u|_inf <= _RTOL * scale, scale = max(|b|_inf, sum_i |A_ji| hi):
# 1e-12 sits three decades above the rounding floor of a 7-term sum (~1e-15) and three below
# the 1e-9 relative KKT target.
_RTOL = 1e-12
_MAX_ITER = 100
# KKT residual (relative, see KKTResiduals) a fallback frame must meet to count as solved:
# the accuracy the Newton frames reach with three decades to spare.
_FALLBACK_KKT_RTOL = 1e-9


@dataclass(frozen=True)
class ActivationSolution:
    """Solution of the batched problem (``n`` frames, ``k`` coordinates, ``m`` muscles).

    Attributes
    ----------
    activation : ndarray, shape (n, m)
        Optimal activations ``a``.
    reserve : ndarray, shape (n, k)
        Reserve activations ``u`` (torque ``T u``); zeros without reserves.
    multiplier : ndarray, shape (n, k)
        Multipliers ``nu`` of the moment equations (1 / (N m) for p = 2 with unit ``a``).
    target : ndarray, shape (n, k)
        Moment the activations achieve exactly: ``b`` where feasible, its projection
        ``b*`` on the achievable zonotope otherwise (N m).
    distance : ndarray, shape (n,)
        ``|b - b*|_2`` (N m); zero for frames inside the achievable set.
    feasible : ndarray of bool, shape (n,)
        ``distance <= feasibility_tol`` (always true with reserves).
    status : ndarray of int8, shape (n,)
        :data:`STATUS_NEWTON`, :data:`STATUS_FACE`, :data:`STATUS_FALLBACK`,
        :data:`STATUS_PRIMAL` or :data:`STATUS_UNCONVERGED`.
    iterations : ndarray of int32, shape (n,)
        Newton iterations taken per frame.
    converged : ndarray of bool, shape (n,)
        False only where no method met the KKT tolerance (:data:`STATUS_UNCONVERGED`); such
        a frame holds the best point found, ``target`` being the moment it achieves.
    """

    activation: np.ndarray
    reserve: np.ndarray
    multiplier: np.ndarray
    target: np.ndarray
    distance: np.ndarray
    feasible: np.ndarray
    status: np.ndarray
    iterations: np.ndarray
    converged: np.ndarray


@dataclass(frozen=True)
class KKTResiduals:
    """Relative KKT residuals per frame (all dimensionless, shape (n,)).

    Attributes
    ----------
    primal : ndarray
        ``max_j |b_j - (A a)_j - T u_j| / s`` with ``s = max(|b|_inf, max_j (sum_i |A_ji a_i|
        + |T u_j|), max_j sum_i |A_ji| hi)``: the size of the terms summed or the moment
        capacity, whichever is larger (a target of 1e-15 N m is zero to rounding).
    stationarity : ndarray
        ``max_i v_i / s_c`` with ``r_i = f'(a_i) - c_i`` and ``v_i = |r_i|`` for a free
        muscle, ``max(-r_i, 0)`` at ``lo`` (``mu_lo = r_i`` must be >= 0), ``max(r_i, 0)`` at
        ``hi`` (``mu_hi = -r_i`` must be >= 0), ``s_c = max(max_i |c_i|, f'(hi))``; measured
        on slopes, not activations, because ``a(c)`` has infinite slope at ``c = 0+`` for
        p > 2. For reserves also ``|f'(u_j) - T nu_j| / max(|f'(u_j)|, |T nu_j|)``.
    complementarity : ndarray
        ``max_i (mu_lo_i (a_i - lo) + mu_hi_i (hi - a_i)) / (s_c (hi - lo))`` with the bound
        multipliers ``mu_lo = max(r, 0)``, ``mu_hi = max(-r, 0)``, ``r = f'(a) - c`` and
        ``s_c = max(max_i |c_i|, f'(hi))``.
    bounds : ndarray
        ``max_i max(lo - a_i, a_i - hi, 0) / (hi - lo)``.
    """

    primal: np.ndarray
    stationarity: np.ndarray
    complementarity: np.ndarray
    bounds: np.ndarray

    @property
    def worst(self) -> np.ndarray:
        """Largest of the four residuals per frame, shape (n,)."""
        return np.maximum.reduce(
            [self.primal, self.stationarity, self.complementarity, self.bounds]
        )


def _check_options(
    exponent: float, lo: float, hi: float, gain: float | None, feasibility_tol: float
) -> None:
    """Raise :class:`InputError` for an impossible exponent, box, reserve gain or tolerance."""
    if not (np.isfinite(exponent) and exponent > 1.0):
        raise InputError(f"expected exponent p > 1, found {exponent}; fix: use p = 2")
    if not (np.isfinite(lo) and np.isfinite(hi) and 0.0 <= lo <= hi):
        raise InputError(
            f"expected 0 <= min_activation <= max_activation, found [{lo}, {hi}]; fix: use [0, 1]"
        )
    if gain is not None and not (np.isfinite(gain) and gain > 0.0):
        raise InputError(
            f"expected a positive finite reserve gain, found {gain}; "
            "fix: pass a gain > 0, or no reserves"
        )
    if not (np.isfinite(feasibility_tol) and feasibility_tol >= 0.0):
        raise InputError(
            f"expected feasibility_tol >= 0, found {feasibility_tol}; fix: use 1e-6 N m"
        )


def _check_arrays(a_matrix: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``A`` (n, k, m) and ``b`` (n, k) as float64 (no copy when they already are)."""
    a_matrix = np.asarray(a_matrix, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    if a_matrix.ndim != 3:
        raise InputError(
            f"expected a matrix of shape (n, k, m), found shape {a_matrix.shape}; "
            "fix: stack frames on axis 0"
        )
    n, k, _ = a_matrix.shape
    if k not in (1, 2):
        raise InputError(f"expected k = 1 or 2 coordinates, found k = {k}; fix: pass one arm")
    if b.shape != (n, k):
        raise InputError(
            f"expected moments of shape {(n, k)}, found {b.shape}; fix: one row per frame"
        )
    if not (np.isfinite(a_matrix).all() and np.isfinite(b).all()):
        raise InputError("expected finite inputs, found NaN or inf; fix: clean the input")
    return a_matrix, b


def solve_activations(
    a_matrix: np.ndarray,
    b: np.ndarray,
    *,
    exponent: float = 2.0,
    min_activation: float = 0.0,
    max_activation: float = 1.0,
    reserve_gain: float | None = None,
    feasibility_tol: float = 1e-6,
) -> ActivationSolution:
    """Minimize ``sum a_i^p (+ sum |u_j|^p)`` subject to ``A a + T u = b`` per frame.

    Parameters
    ----------
    a_matrix : array_like, shape (n, k, m)
        Moment of each muscle at full activation, ``A_ji = r_ji F_active_i`` (N m),
        ``k`` = 1 or 2.
    b : array_like, shape (n, k)
        Moment the muscles (and reserves) must produce (N m).
    exponent : float, optional
        Cost exponent ``p > 1``.
    min_activation, max_activation : float, optional
        Activation box ``0 <= lo <= hi``.
    reserve_gain : float or None, optional
        Reserve torque per unit reserve activation ``T`` (N m), one reserve per
        coordinate; ``None`` for no reserves.
    feasibility_tol : float, optional
        Largest ``|b - b*|`` (N m) still called feasible.

    Returns
    -------
    ActivationSolution
        Activations, reserves, multipliers, achieved target, feasibility per frame.

    Raises
    ------
    InputError
        Bad shapes, non-finite values, ``p <= 1``, an empty or negative box, ``T <= 0``.
        A frame that does not converge raises nothing: see ``converged``.

    Notes
    -----
    See the module docstring for the method; runtime follows the number of Newton steps
    each frame needs (typically 1-5 for p = 2), not the worst frame. The fallback costs
    about a millisecond per frame but runs on a few frames per million.
    """
    lo = float(min_activation)
    hi = float(max_activation)
    p = float(exponent)
    _check_options(p, lo, hi, reserve_gain, feasibility_tol)
    a_matrix, b = _check_arrays(a_matrix, b)
    return _solve(a_matrix, b, p, lo, hi, reserve_gain, feasibility_tol)


def _solve(
    a_matrix: np.ndarray,
    b: np.ndarray,
    p: float,
    lo: float,
    hi: float,
    reserve_gain: float | None,
    feasibility_tol: float,
) -> ActivationSolution:
    """:func:`solve_activations` on inputs already checked (float64, finite, shapes)."""
    n, k_in, m = a_matrix.shape
    if k_in == 1:  # a zero second row: its moment is 0, so it never constrains anything
        a2 = np.concatenate([a_matrix, np.zeros((n, 1, m))], axis=1)
        b2 = np.concatenate([b, np.zeros((n, 1))], axis=1)
    else:
        a2 = np.ascontiguousarray(a_matrix)
        b2 = np.ascontiguousarray(b)
    gain = 0.0 if reserve_gain is None else float(reserve_gain)

    from armrecruit.optimization import _kernels  # numba: imported on first solve only

    activation = np.empty((n, m))
    reserve = np.empty((n, 2))
    multiplier = np.empty((n, 2))
    target = np.empty((n, 2))
    distance = np.empty(n)
    status = np.empty(n, dtype=np.int8)
    iterations = np.empty(n, dtype=np.int32)
    _kernels.solve_frames(
        a2, b2, p, lo, hi, gain, _RTOL, _MAX_ITER,
        activation, reserve, multiplier, target, distance, status, iterations,
    )  # fmt: skip
    # STATUS_FALLBACK, or STATUS_CHECK (> FALLBACK): a frame the kernel may not have solved
    doubtful = status >= STATUS_FALLBACK
    if doubtful.any():
        _settle_doubtful(
            a2, b2, np.flatnonzero(doubtful), p, lo, hi, gain, feasibility_tol,
            activation, reserve, multiplier, target, distance, status,
        )  # fmt: skip
    converged = status != STATUS_UNCONVERGED
    feasible = np.ones(n, dtype=bool) if gain > 0.0 else distance <= feasibility_tol
    if k_in == 1:
        reserve, multiplier, target = reserve[:, :1], multiplier[:, :1], target[:, :1]
    return ActivationSolution(
        activation=activation,
        reserve=reserve,
        multiplier=multiplier,
        target=target,
        distance=distance,
        feasible=feasible,
        status=status,
        iterations=iterations,
        converged=converged,
    )


def _settle_doubtful(
    a2: np.ndarray,
    b2: np.ndarray,
    frames: np.ndarray,
    p: float,
    lo: float,
    hi: float,
    gain: float,
    feasibility_tol: float,
    activation: np.ndarray,
    reserve: np.ndarray,
    multiplier: np.ndarray,
    target: np.ndarray,
    distance: np.ndarray,
    status: np.ndarray,
) -> None:
    """Verify, and where needed solve again, the kernel's doubtful ``frames`` (in place).

    A frame the kernel accepted on a stalled iteration (``STATUS_CHECK``) keeps its answer
    if every KKT condition holds to :data:`_FALLBACK_KKT_RTOL` (status back to Newton). A
    :data:`STATUS_FALLBACK` frame without reserves is right if its face solution sits on the
    boundary, within tolerance of the target. Every other one goes to the robust fallback.
    """
    from armrecruit.optimization import _kernels

    checked = frames[status[frames] == _kernels.STATUS_CHECK]
    stalled = [frames[status[frames] == STATUS_FALLBACK]]
    if gain <= 0.0:
        # a face solution is right only if it really sits on the boundary (target within
        # tolerance); a frame farther inside needs the robust method
        stalled[0] = stalled[0][distance[stalled[0]] > max(feasibility_tol, 1e-9)]
    if checked.size:
        worst = kkt_residuals(
            a2[checked], target[checked], activation[checked], multiplier[checked],
            reserve[checked], exponent=p, min_activation=lo, max_activation=hi,
            reserve_gain=gain if gain > 0.0 else None,
        ).worst  # fmt: skip
        status[checked] = STATUS_NEWTON
        stalled.append(checked[~(worst <= _FALLBACK_KKT_RTOL)])
    _refine_stalled(
        a2, b2, np.concatenate(stalled), p, lo, hi, gain,
        activation, reserve, multiplier, target, distance, status,
    )  # fmt: skip


def _refine_stalled(
    a2: np.ndarray,
    b2: np.ndarray,
    frames: np.ndarray,
    p: float,
    lo: float,
    hi: float,
    gain: float,
    activation: np.ndarray,
    reserve: np.ndarray,
    multiplier: np.ndarray,
    target: np.ndarray,
    distance: np.ndarray,
    status: np.ndarray,
) -> None:
    """Solve the stalled ``frames`` again with the robust fallback, writing in place.

    The moment ``b`` of a stalled frame is achievable (reserves, or inside the zonotope by
    the kernel's exact test), so the fallback aims at ``b`` itself. A frame it solves gets
    :data:`STATUS_PRIMAL` and distance 0; one it does not keeps the best point, with
    ``target`` the moment that point achieves, and :data:`STATUS_UNCONVERGED`.
    """
    from armrecruit.optimization._fallback import solve_frame  # scipy: only when needed

    for t in frames:  # a few frames per million: the per-frame loop is off the hot path
        best, ok = solve_frame(
            a2[t], b2[t], activation[t], reserve[t],
            exponent=p, lo=lo, hi=hi, gain=gain, rtol=_FALLBACK_KKT_RTOL,
        )  # fmt: skip
        activation[t] = best.activation
        reserve[t] = best.reserve
        multiplier[t] = best.multiplier
        if ok:
            target[t] = b2[t]
            status[t] = STATUS_PRIMAL
        else:
            target[t] = a2[t] @ best.activation + gain * best.reserve
            status[t] = STATUS_UNCONVERGED
        distance[t] = float(np.hypot(*(b2[t] - target[t])))


def kkt_residuals(
    a_matrix: np.ndarray,
    target: np.ndarray,
    activation: np.ndarray,
    multiplier: np.ndarray,
    reserve: np.ndarray | None = None,
    *,
    exponent: float = 2.0,
    min_activation: float = 0.0,
    max_activation: float = 1.0,
    reserve_gain: float | None = None,
) -> KKTResiduals:
    """Relative residuals of the KKT conditions of the problem with moment ``target``.

    The conditions (``c = A^T nu``, ``f(x) = |x|^p``)::

        A a + T u = b                                     (primal feasibility)
        f'(a_i) - c_i - mu_lo_i + mu_hi_i = 0,  f'(u_j) = T nu_j     (stationarity)
        mu_lo, mu_hi >= 0                                  (dual feasibility)
        mu_lo_i (a_i - lo) = 0,  mu_hi_i (hi - a_i) = 0     (complementarity)
        lo <= a_i <= hi                                    (bounds)

    Parameters
    ----------
    a_matrix : ndarray, shape (n, k, m)
        ``A`` (N m).
    target : ndarray, shape (n, k)
        Moment ``b`` the solution claims to achieve (use ``ActivationSolution.target``).
    activation : ndarray, shape (n, m)
    multiplier : ndarray, shape (n, k)
    reserve : ndarray, shape (n, k), optional
        Reserve activations (ignored without ``reserve_gain``).
    exponent, min_activation, max_activation, reserve_gain
        As in :func:`solve_activations`.

    Returns
    -------
    KKTResiduals
        See the class for each definition; ``.worst`` is the per-frame maximum.
    """
    a_matrix = np.asarray(a_matrix, dtype=np.float64)
    p = float(exponent)
    lo = float(min_activation)
    hi = float(max_activation)
    tiny = np.finfo(float).tiny
    produced = a_matrix * activation[:, None, :]
    achieved = produced.sum(axis=2)
    size = np.abs(produced).sum(axis=2)
    res_reserve = np.zeros(len(target))
    if reserve_gain is not None and reserve is not None:
        torque = reserve_gain * reserve
        achieved = achieved + torque
        size = size + np.abs(torque)
        fu = p * np.abs(reserve) ** (p - 1.0) * np.sign(reserve)
        tn = reserve_gain * multiplier
        res_reserve = (np.abs(fu - tn) / np.maximum(np.maximum(np.abs(fu), np.abs(tn)), tiny)).max(
            axis=1
        )
    capacity = np.abs(a_matrix).sum(axis=2).max(axis=1) * max(abs(hi), tiny)
    scale = np.maximum.reduce([np.abs(target).max(axis=1), size.max(axis=1), capacity])
    primal = np.abs(target - achieved).max(axis=1) / np.maximum(scale, tiny)
    c = np.einsum("nkm,nk->nm", a_matrix, multiplier)
    slope = p * np.maximum(activation, 0.0) ** (p - 1.0)  # f'(a)
    s_c = np.maximum(np.abs(c).max(axis=1), p * hi ** (p - 1.0))
    r = slope - c
    at_lo = activation <= lo
    at_hi = activation >= hi
    # interior: r = 0; at lo: mu_lo = r >= 0; at hi: mu_hi = -r >= 0
    viol = np.where(at_lo, np.maximum(-r, 0.0), np.where(at_hi, np.maximum(r, 0.0), np.abs(r)))
    stationarity = np.maximum(viol.max(axis=1) / np.maximum(s_c, tiny), res_reserve)
    mu_lo = np.maximum(r, 0.0)
    mu_hi = np.maximum(-r, 0.0)
    comp = mu_lo * np.maximum(activation - lo, 0.0) + mu_hi * np.maximum(hi - activation, 0.0)
    width = max(hi - lo, tiny)
    complementarity = comp.max(axis=1) / (np.maximum(s_c, tiny) * width)
    bounds = np.maximum(np.maximum(lo - activation, activation - hi), 0.0).max(axis=1) / width
    return KKTResiduals(
        primal=primal, stationarity=stationarity, complementarity=complementarity, bounds=bounds
    )
