"""Batched solver of the static-optimization problem of a two-coordinate arm.

For every frame ``t`` (time on axis 0) it solves, with ``f(x) = |x|^p`` and
``1.2 <= p <= 4`` (the verified range, see :mod:`armrecruit.optimization.checks`)::

    minimize    sum_i f(a_i) + sum_j f(u_j)                (the u terms only with reserves)
    subject to  sum_i A_ji a_i + T_j u_j = b_j   (j = 1, 2; T_j = 0: no reserve at j)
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
   Without reserves Newton runs before the test of step 1: a frame whose answer proves
   ``b`` well inside ``Z`` (a 2x2 Gram bound on the slack of the free muscles, see
   ``_kernels._inside``) skips that O(m^2) test, the answer being the one the test-first
   order gives, bit for bit. At p = 2 this path has its own kernel (``solve_frames2``),
   cheap to compile; the frames it cannot settle (inside but near the boundary, a few per
   thousand) go to the general kernel.
4. The rare frames where Newton stalls (p != 2: a muscle at the kink ``c = 0+`` of
   ``a(c)``, or a target within ~1e-5 N m inside the boundary; a few per million random
   frames) are verified and, where needed, solved again one
   by one on the primal problem (``_fallback.py``: active-set Newton, then scipy SLSQP
   warm-started and polished) and accepted only when their KKT residual is below 1e-9.
   A frame no method solves keeps its best point and is flagged (``converged`` false,
   :attr:`SolveStatus.UNCONVERGED`); nothing is raised.

The KKT conditions met at the solution (``c = A^T nu``)::

    f'(a_i) - c_i - mu_lo_i + mu_hi_i = 0,   mu_lo, mu_hi >= 0,
    mu_lo_i (a_i - lo) = 0,   mu_hi_i (hi - a_i) = 0,   f'(u_j) = T nu_j,   A a + T u = b

are measured by :func:`armrecruit.optimization.kkt.kkt_residuals`.

With a reserve at one coordinate only (a torque actuator of ``static.py``), the achievable
set is the strip ``Z + R e_j``; a frame whose other moment is out of reach is settled here
(:func:`_settle_strip`): its muscles crossing that coordinate at the extreme bound, the rest
solved again. Batches of at least ``_PARALLEL_MIN_FRAMES`` frames are split into blocks
solved on threads (the kernel releases the GIL; frames are independent, so the answer is
bitwise the same as one pass).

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

from armrecruit._blocks import PARALLEL_MIN_FRAMES, run_in_frame_blocks
from armrecruit.optimization.checks import check_arrays, check_options, reserve_gains
from armrecruit.optimization.kkt import kkt_residuals
from armrecruit.optimization.status import KERNEL_CHECK, KERNEL_PENDING, KERNEL_STRIP, SolveStatus

# solve_checked is the package-internal entry of static.py (inputs already checked): public
# within the package, not exported by it.
__all__ = ["ActivationSolution", "solve_activations"]

# Newton stops when |b - A a - T u|_inf <= _RTOL * scale, scale = max(|b|_inf, sum_i |A_ji| hi):
# 1e-12 sits three decades above the rounding floor of a 7-term sum (~1e-15) and three below
# the 1e-9 relative KKT target.
_RTOL = 1e-12
_MAX_ITER = 100
# Batches of at least this many frames are split over threads (one block per core, each of
# at least this size): below it, starting threads (~0.1 ms) costs more than it saves.
_PARALLEL_MIN_FRAMES = PARALLEL_MIN_FRAMES
# Blocks per thread (each of at least _PARALLEL_MIN_FRAMES frames), taken from a shared queue.
_BLOCKS_PER_WORKER = 8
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
        A :class:`armrecruit.optimization.status.SolveStatus` value per frame.
    iterations : ndarray of int32, shape (n,)
        Newton iterations taken per frame.
    converged : ndarray of bool, shape (n,)
        False only where no method met the KKT tolerance (``SolveStatus.UNCONVERGED``); such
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


def solve_activations(
    a_matrix: np.ndarray,
    b: np.ndarray,
    *,
    exponent: float = 2.0,
    min_activation: float = 0.0,
    max_activation: float = 1.0,
    reserve_gain: float | np.ndarray | None = None,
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
        Cost exponent ``p``, ``1.2 <= p <= 4`` (see :mod:`armrecruit.optimization.checks`).
    min_activation, max_activation : float, optional
        Activation box ``0 <= lo <= hi``.
    reserve_gain : float, array_like of shape (k,), or None, optional
        Reserve torque per unit reserve activation ``T_j`` (N m): one value for a reserve
        at every coordinate, or one per coordinate (0 = no reserve there); ``None`` for no
        reserves.
    feasibility_tol : float, optional
        Largest ``|b - b*|`` (N m) still called feasible.

    Returns
    -------
    ActivationSolution
        Activations, reserves, multipliers, achieved target, feasibility per frame.

    Raises
    ------
    InputError
        Bad shapes, non-finite values, ``p`` outside [1.2, 4], an empty or negative box,
        ``T <= 0``. A frame that does not converge raises nothing: see ``converged``.

    Notes
    -----
    See the module docstring for the method; runtime follows the number of Newton steps
    each frame needs (typically 1-5 for p = 2), not the worst frame. The fallback costs
    about a millisecond per frame but runs on a few frames per million.
    """
    lo = float(min_activation)
    hi = float(max_activation)
    p = float(exponent)
    check_options(p, lo, hi, feasibility_tol)
    a_matrix, b = check_arrays(a_matrix, b)
    gains = reserve_gains(reserve_gain, a_matrix.shape[1])
    return solve_checked(a_matrix, b, p, lo, hi, gains, feasibility_tol)


@dataclass(slots=True)
class _Batch:
    """A checked two-row problem and the arrays its solution is written to (in place)."""

    a2: np.ndarray
    b2: np.ndarray
    p: float
    lo: float
    hi: float
    gains: np.ndarray  # (2,), 0 = no reserve at that coordinate
    activation: np.ndarray
    reserve: np.ndarray
    multiplier: np.ndarray
    target: np.ndarray
    distance: np.ndarray
    status: np.ndarray
    iterations: np.ndarray


def _batch(a2: np.ndarray, b2: np.ndarray, p: float, lo: float, hi: float, gains) -> _Batch:
    n, _, m = a2.shape
    # reserve and distance zeroed: the p = 2 kernel leaves them at 0 on the frames it solves
    return _Batch(
        a2, b2, p, lo, hi, gains, np.empty((n, m)), np.zeros((n, 2)), np.empty((n, 2)),
        np.empty((n, 2)), np.zeros(n), np.empty(n, dtype=np.int8), np.empty(n, dtype=np.int32),
    )  # fmt: skip


def solve_checked(
    a_matrix: np.ndarray,
    b: np.ndarray,
    p: float,
    lo: float,
    hi: float,
    gains: np.ndarray,
    feasibility_tol: float,
) -> ActivationSolution:
    """:func:`solve_activations` on inputs already checked (``checks.py``: float64, finite,
    shapes; ``gains`` of shape (k,), 0 = no reserve at that coordinate)."""
    n, k_in, m = a_matrix.shape
    if k_in == 1:  # a zero second row: its moment is 0, so it never constrains anything
        a2 = np.concatenate([a_matrix, np.zeros((n, 1, m))], axis=1)
        b2 = np.concatenate([b, np.zeros((n, 1))], axis=1)
        gains2 = np.array([gains[0], 0.0])
    else:
        a2 = np.ascontiguousarray(a_matrix)
        b2 = np.ascontiguousarray(b)
        gains2 = np.asarray(gains, dtype=np.float64)
    out = _batch(a2, b2, p, lo, hi, gains2)
    # one coordinate: a segment, never proven inside in 2-D, so no fast path
    _run_kernel(out, fast=k_in == 2)
    # FALLBACK, or a kernel-only code (> FALLBACK): a frame the kernel may not have solved
    doubtful = out.status >= SolveStatus.FALLBACK
    if doubtful.any():
        _settle_doubtful(out, np.flatnonzero(doubtful), feasibility_tol)
    status = out.status
    converged = status != SolveStatus.UNCONVERGED
    feasible = np.ones(n, dtype=bool) if gains2.all() else out.distance <= feasibility_tol
    reserve, multiplier, target = out.reserve, out.multiplier, out.target
    if k_in == 1:
        reserve, multiplier, target = reserve[:, :1], multiplier[:, :1], target[:, :1]
    return ActivationSolution(
        activation=out.activation,
        reserve=reserve,
        multiplier=multiplier,
        target=target,
        distance=out.distance,
        feasible=feasible,
        status=status,
        iterations=out.iterations,
        converged=converged,
    )


def _run_kernel(out: _Batch, *, fast: bool = True) -> None:
    """Run the compiled kernels over all frames, in blocks on threads for large batches.

    At p = 2 without reserves the fast kernel (``solve_frames2``, cheap to compile) runs
    first; the frames it leaves (outside or near the boundary of the achievable set, a few
    percent) go to the general kernel, ``solve_frames``, which is compiled (or loaded from
    the cache) only when such a frame exists, and which gives them exactly its own answer.
    """
    # numba: imported on first solve only
    from armrecruit.optimization import _kernels

    if fast and out.p == 2.0 and not out.gains.any():
        _in_blocks(_kernels.solve_frames2, out, (out.lo, out.hi, _RTOL, _MAX_ITER))
        pending = np.flatnonzero(out.status == KERNEL_PENDING)
        if pending.size:
            rest = _batch(out.a2[pending], out.b2[pending], out.p, out.lo, out.hi, out.gains)
            _run_general(_kernels.solve_frames, rest)
            for name in _OUTPUTS:
                getattr(out, name)[pending] = getattr(rest, name)
        return
    _run_general(_kernels.solve_frames, out)


# the _Batch arrays the kernels write, in their argument order
_OUTPUTS = (
    "activation", "reserve", "multiplier", "target", "distance", "status", "iterations"
)  # fmt: skip


def _run_general(kernel, out: _Batch) -> None:
    """``solve_frames`` (any exponent, reserves) over the frames of ``out``."""
    _in_blocks(
        kernel,
        out,
        (out.p, out.lo, out.hi, float(out.gains[0]), float(out.gains[1]), _RTOL, _MAX_ITER),
    )


def _in_blocks(kernel, out: _Batch, options: tuple) -> None:
    """``kernel(A, b, *options, *outputs)`` over all frames, in blocks on threads.

    The kernels release the GIL (``nogil``) and frames are independent, so blocks of
    frames solved side by side give bitwise the same answer as one pass; threads cost no
    extra compile time, unlike numba's ``parallel=True``. Large batches are cut into up
    to :data:`_BLOCKS_PER_WORKER` blocks per thread, taken from a queue
    (:func:`armrecruit._blocks.run_in_frame_blocks`).
    """
    n = len(out.b2)

    def run(rows: slice) -> None:
        arrays = [out.a2, out.b2, *(getattr(out, name) for name in _OUTPUTS)]
        if rows.stop - rows.start != n:  # one call over all frames: no views
            arrays = [arr[rows] for arr in arrays]
        a2, b2, *outputs = arrays
        kernel(a2, b2, *options, *outputs)

    run_in_frame_blocks(
        run, n, min_frames=_PARALLEL_MIN_FRAMES, blocks_per_worker=_BLOCKS_PER_WORKER
    )


def _settle_doubtful(out: _Batch, frames: np.ndarray, feasibility_tol: float) -> None:
    """Verify, and where needed solve again, the kernel's doubtful ``frames`` (in place).

    A frame the kernel accepted on a stalled iteration (``KERNEL_CHECK``) keeps its answer
    if every KKT condition holds to :data:`_FALLBACK_KKT_RTOL` (status back to Newton). A
    ``FALLBACK`` frame without reserves is right if its face solution sits on the
    boundary, within tolerance of the target. ``KERNEL_STRIP`` frames are settled by
    :func:`_settle_strip`. Every other one goes to the robust fallback.
    """
    status = out.status
    strip = frames[status[frames] == KERNEL_STRIP]
    if strip.size:
        _settle_strip(out, strip, feasibility_tol)
    checked = frames[status[frames] == KERNEL_CHECK]
    stalled = [frames[status[frames] == SolveStatus.FALLBACK]]
    if not out.gains.any():
        # a face solution is right only if it really sits on the boundary (target within
        # tolerance); a frame farther inside needs the robust method
        stalled[0] = stalled[0][out.distance[stalled[0]] > max(feasibility_tol, 1e-9)]
    if checked.size:
        worst = kkt_residuals(
            out.a2[checked], out.target[checked], out.activation[checked],
            out.multiplier[checked], out.reserve[checked], exponent=out.p,
            min_activation=out.lo, max_activation=out.hi, reserve_gain=out.gains,
        ).worst  # fmt: skip
        status[checked] = SolveStatus.NEWTON
        stalled.append(checked[~(worst <= _FALLBACK_KKT_RTOL)])
    _refine_stalled(out, np.concatenate(stalled))


def _settle_strip(out: _Batch, frames: np.ndarray, feasibility_tol: float) -> None:
    """Frames whose unassisted moment (reserve at the other coordinate only) is out of reach.

    The nearest achievable moment keeps the assisted coordinate ``j`` and moves the other,
    ``k``, to the extreme of the zonotope's range along it (side ``sigma``): every muscle
    with ``A_ki != 0`` must then sit at the bound pushing towards it, and the rest (``A_ki =
    0``) with the reserve solve the assisted row, a smaller problem of the same kind. The
    multiplier ``nu_k = sigma t`` is the least that makes those bounds optimal (KKT).
    """
    j = int(np.flatnonzero(out.gains > 0.0)[0])
    k = 1 - j
    a2, b2, lo, hi = out.a2[frames], out.b2[frames], out.lo, out.hi
    row_k = a2[:, k, :]
    sigma = np.where(b2[:, k] >= 0.5 * (lo + hi) * row_k.sum(axis=1), 1.0, -1.0)
    fixed = row_k != 0.0
    bound = np.where(sigma[:, None] * row_k > 0.0, hi, lo)
    a_fixed = np.where(fixed, bound, 0.0)
    reduced = np.where(fixed[:, None, :], 0.0, a2)
    rest = b2.copy()
    rest[:, j] -= np.einsum("nm,nm->n", a2[:, j, :], a_fixed)
    rest[:, k] = 0.0
    sub = solve_checked(reduced, rest, out.p, lo, hi, out.gains, feasibility_tol)
    activation = np.where(fixed, bound, sub.activation)
    nu_j = sub.multiplier[:, j]
    slope = out.p * activation ** (out.p - 1.0)
    denom = np.where(fixed, sigma[:, None] * row_k, 1.0)
    need = np.where(fixed, (slope - a2[:, j, :] * nu_j[:, None]) / denom, 0.0)
    scale = np.where(fixed, (slope + np.abs(a2[:, j, :] * nu_j[:, None])) / np.abs(denom), 0.0)
    # margin well above rounding, so that every fixed muscle lies strictly past its bound
    t = np.maximum(need.max(axis=1), 0.0) + 1e-8 * scale.max(axis=1)
    out.activation[frames] = activation
    out.reserve[frames] = sub.reserve
    out.multiplier[frames, j] = nu_j
    out.multiplier[frames, k] = sigma * t
    out.target[frames, j] = b2[:, j]
    out.target[frames, k] = np.einsum("nm,nm->n", row_k, activation)
    out.distance[frames] = np.abs(b2[:, k] - out.target[frames, k])
    out.status[frames] = np.where(sub.converged, SolveStatus.FACE, SolveStatus.UNCONVERGED)


def _refine_stalled(out: _Batch, frames: np.ndarray) -> None:
    """Solve the stalled ``frames`` again with the robust fallback, writing in place.

    The moment ``b`` of a stalled frame is achievable (reserves, or inside the zonotope by
    the kernel's exact test), so the fallback aims at ``b`` itself. A frame it solves gets
    ``SolveStatus.PRIMAL`` and distance 0; one it does not keeps the best point, with
    ``target`` the moment that point achieves, and ``SolveStatus.UNCONVERGED``.
    """
    from armrecruit.optimization._fallback import solve_frame  # scipy: only when needed

    for t in frames:  # a few frames per million: the per-frame loop is off the hot path
        best, ok = solve_frame(
            out.a2[t], out.b2[t], out.activation[t], out.reserve[t],
            exponent=out.p, lo=out.lo, hi=out.hi, gains=out.gains, rtol=_FALLBACK_KKT_RTOL,
        )  # fmt: skip
        out.activation[t] = best.activation
        out.reserve[t] = best.reserve
        out.multiplier[t] = best.multiplier
        if ok:
            out.target[t] = out.b2[t]
            out.status[t] = SolveStatus.PRIMAL
        else:
            out.target[t] = out.a2[t] @ best.activation + out.gains * best.reserve
            out.status[t] = SolveStatus.UNCONVERGED
        out.distance[t] = float(np.hypot(*(out.b2[t] - out.target[t])))
