"""Compiled per-frame kernels of the static-optimization solver (numba, ``cache=True``).

This module imports numba, so :mod:`armrecruit.optimization.solver` imports it only on the
first solve (importing the package stays free of work). Every routine here works on one
frame ``t`` of the batched arrays and is called from :func:`solve_frames`, a plain loop
over the frames, or from :func:`solve_frames2`, its p = 2 fast path without reserves
alone (numba compiles a kernel with everything it calls, so the first p = 2 run compiles
only that path; the general kernel is compiled when a frame needs it). Frames are
independent and the arithmetic is plain IEEE (no ``fastmath``), so results are bitwise
reproducible and do not depend on how frames are stacked.

Compile time is part of a user's first run, so the kernels are kept cheap to compile:
no ``parallel=True`` (it took ~4 s more to compile; large batches are split over threads
by the caller instead, :func:`solve_frames` releasing the GIL), one signature each, and no
Python wrappers for the internal helpers (``no_cpython_wrapper``): only
:func:`solve_frames` is called from Python. Every extra compiled helper costs ~0.15 s of
that first run, so helpers exist only where a routine would pass 60 lines. The routines
both kernels share and that depend on the exponent (the line search, the face solve) are
written once and compiled twice from a factory (:func:`_line_search_on`,
:func:`_face_solver_on`): on the general cost functions for :func:`solve_frames`, on their
p = 2 forms for :func:`solve_frames2`, whose first run so compiles none of the general
exponent's code (16.4e9 instead of 19.0e9 instructions, ``benchmarks/bench_compile_count.py``).

Notation (one frame): ``A`` (2, m) maps activations to joint moments, ``b`` (2,) is the
moment target, ``f(a) = a**p`` the cost, ``[lo, hi]`` the activation box, ``T`` the reserve
gain. The Lagrangian ``L = sum f(a_i) + sum |u_j|^p - nu . (A a + T u - b)`` gives the
primal point of a multiplier ``nu``::

    c = A^T nu,  a_i(nu) = clip(phi(c_i), lo, hi),  phi(c) = (max(c, 0) / p)^(1 / (p - 1))
    u_j(nu) = sign(T nu_j) phi(|T nu_j|)

and the concave dual ``D(nu) = L(a(nu), u(nu), nu)`` with gradient ``b - A a - T u`` and
generalized Hessian ``-(sum_{i free} w_i A_i A_i^T + T^2 w_u I)``, ``w = dphi/dc``
(``w = 1/2`` for p = 2, ``w = a / ((p - 1) c)`` in general).
"""

from __future__ import annotations

import math

import numpy as np

from armrecruit._numba_cache import njit  # cache=True falls back to no cache (C6)
from armrecruit.optimization.status import KERNEL_CHECK, KERNEL_PENDING, KERNEL_STRIP, SolveStatus

# A generator g_l counts as parallel to an edge direction when |n . g_l| <= _PARALLEL_RTOL |g_l|:
# the normal moment it could then add is below 1e-11 of its own size, far under the 1e-9
# relative KKT target, while true angles between arm muscles' moment-arm vectors are >> 1e-11.
_PARALLEL_RTOL = 1e-11
# Strong-Wolfe constant of the dual line search and the evaluations allowed per Newton step.
_CURVATURE = 1e-6
_MAX_LINE_STEPS = 80
# Relative Tikhonov shift of the 2x2 Newton system (rank-deficient free set, zero rows).
_REG_RTOL = 1e-12
_REG_ABS = 1e-14
# Residual (in units of the Newton tolerance) still accepted when the iteration stalls.
_STALL_FACTOR = 100.0
# Activation (relative to hi) below which dphi/dc is capped for p > 2 (see _w_cap).
_A_REF = 1e-3
# Frames without reserves try Newton first, for at most _FIRST_ITER steps (p = 2 takes 1-6,
# p != 2 up to ~10): a converged frame whose answer proves b at least _INSIDE_RTOL scale
# inside the zonotope (:func:`_inside`) skips the exact O(m^2) test, whose rounding is
# ~1e-13 scale, so that test could not have found it outside: the answer is the one the
# test-first order gives, bit for bit.
_FIRST_ITER = 10
_INSIDE_RTOL = 1e-9
# Relative rounding allowed for the det of the 2x2 Gram matrix of _inside (a few eps needed).
_DET_RTOL = 1e-12

# the status codes as plain ints (numba freezes module globals as compile-time constants)
STATUS_NEWTON = int(SolveStatus.NEWTON)  # interior or boundary target, dual Newton converged
STATUS_FACE = int(SolveStatus.FACE)  # target projected on the zonotope boundary, face solution
STATUS_FALLBACK = int(SolveStatus.FALLBACK)  # Newton did not converge; face on nearest edge
# Newton stalled within _STALL_FACTOR tol: likely right, but only the moment equations were
# checked, so the caller verifies every KKT condition (and solves the frame again if needed).
STATUS_CHECK = KERNEL_CHECK
# With a reserve at one coordinate only, the other coordinate's moment is out of reach: the
# caller fixes the muscles at that extreme and solves the rest.
STATUS_STRIP = KERNEL_STRIP
# p = 2 fast path (solve_frames2) only: a frame for the general kernel, solve_frames
STATUS_PENDING = KERNEL_PENDING


@njit(cache=True, no_cpython_wrapper=True, no_cfunc_wrapper=True)
def _phi2(c, p, inv_pm1):
    """:func:`_phi` at p = 2 (``p`` and ``inv_pm1`` unused)."""
    return 0.0 if c <= 0.0 else 0.5 * c


@njit(cache=True, no_cpython_wrapper=True, no_cfunc_wrapper=True)
def _dphi2(a, c, p, w_cap):
    """:func:`_dphi` at p = 2 (the arguments unused)."""
    return 0.5


@njit(cache=True, no_cpython_wrapper=True, no_cfunc_wrapper=True)
def _dcost2(x, p):
    """:func:`_dcost` at p = 2 (``p`` unused)."""
    return 2.0 * x


@njit(cache=True, no_cpython_wrapper=True, no_cfunc_wrapper=True)
def _phi(c, p, inv_pm1):
    """Unclipped primal activation of a multiplier projection ``c`` (``f'^{-1}(c)``)."""
    if p == 2.0:
        return _phi2(c, p, inv_pm1)
    if c <= 0.0:
        return 0.0
    # the two other usual exponents without a pow() call (several times faster)
    if p == 3.0:
        return math.sqrt(c / 3.0)
    if p == 1.5:
        r = c / 1.5
        return r * r
    return (c / p) ** inv_pm1


@njit(cache=True, no_cpython_wrapper=True, no_cfunc_wrapper=True)
def _w_cap(p, hi):
    """``dphi/dc`` at ``a = _A_REF hi``: the cap of the Newton weights for p > 2.

    For p > 2, ``dphi/dc = a / ((p - 1) c)`` grows without bound as ``c -> 0+``; a muscle
    just leaving zero would then freeze its direction of the Newton step. Capping the weight
    at its value at ``a = 1e-3 hi`` lets the step move it (the line search keeps the ascent).
    """
    a_ref = _A_REF * max(hi, 1e-300)
    return a_ref / ((p - 1.0) * p * a_ref ** (p - 1.0))


@njit(cache=True, no_cpython_wrapper=True, no_cfunc_wrapper=True)
def _dphi(a, c, p, w_cap):
    """``dphi/dc`` at a free point, capped at ``w_cap`` where it blows up (p > 2)."""
    if p == 2.0:
        return _dphi2(a, c, p, w_cap)
    if c <= 0.0:
        return 0.0 if p < 2.0 else w_cap
    w = a / ((p - 1.0) * c)
    return w if w < w_cap or p < 2.0 else w_cap


@njit(cache=True, no_cpython_wrapper=True, no_cfunc_wrapper=True)
def _dcost(x, p):
    """``f'(x)`` for ``x >= 0``."""
    if p == 2.0:
        return _dcost2(x, p)
    if x <= 0.0:
        return 0.0
    if p == 3.0:
        return 3.0 * (x * x)
    if p == 1.5:
        return 1.5 * math.sqrt(x)
    return p * x ** (p - 1.0)


@njit(cache=True, no_cpython_wrapper=True, no_cfunc_wrapper=True)
def _evaluate2(A, t, b0, b1, nu0, nu1, p, inv_pm1, lo, hi, gain0, gain1, w_nominal):
    """:func:`_evaluate`'s muscle terms at p = 2 (``p``, ``inv_pm1``, the gains and
    ``w_nominal`` are unused: the signature is :func:`_evaluate`'s, so that one line search
    serves both, see :func:`_line_search_on`)."""
    m = A.shape[2]
    g0 = b0
    g1 = b1
    h00 = 0.0
    h01 = 0.0
    h11 = 0.0
    # phi(c) = c / 2 and w = 1/2 on the free set; lo >= 0, so clipping c / 2 itself gives
    # clip(phi(c)). Selects, not branches: which muscles are free is data-dependent, and
    # mispredicted branches cost a good part of this loop.
    for i in range(m):
        a0 = A[t, 0, i]
        a1 = A[t, 1, i]
        x = 0.5 * (a0 * nu0 + a1 * nu1)
        a = lo if x < lo else (hi if x > hi else x)
        w = 0.5 if (x > lo) & (x < hi) else 0.0
        g0 -= a0 * a
        g1 -= a1 * a
        h00 += w * a0 * a0
        h01 += w * a0 * a1
        h11 += w * a1 * a1
    return g0, g1, h00, h01, h11


@njit(cache=True, no_cpython_wrapper=True, no_cfunc_wrapper=True)
def _evaluate(A, t, b0, b1, nu0, nu1, p, inv_pm1, lo, hi, gain0, gain1, w_nominal):
    """Dual gradient and negated generalized Hessian at ``nu`` for frame ``t``."""
    if p == 2.0:
        g0, g1, h00, h01, h11 = _evaluate2(
            A, t, b0, b1, nu0, nu1, p, inv_pm1, lo, hi, gain0, gain1, w_nominal
        )
    else:
        g0, g1, h00, h01, h11 = b0, b1, 0.0, 0.0, 0.0
        for i in range(A.shape[2]):
            a0 = A[t, 0, i]
            a1 = A[t, 1, i]
            c = a0 * nu0 + a1 * nu1
            x = _phi(c, p, inv_pm1)
            a = lo if x < lo else (hi if x > hi else x)
            g0 -= a0 * a
            g1 -= a1 * a
            if lo < x < hi:
                w = _dphi(a, c, p, w_nominal)
                h00 += w * a0 * a0
                h01 += w * a0 * a1
                h11 += w * a1 * a1
    if gain0 > 0.0:
        u, w = _reserve(gain0 * nu0, p, inv_pm1, w_nominal)
        g0 -= gain0 * u
        h00 += gain0 * gain0 * w
    if gain1 > 0.0:
        u, w = _reserve(gain1 * nu1, p, inv_pm1, w_nominal)
        g1 -= gain1 * u
        h11 += gain1 * gain1 * w
    return g0, g1, h00, h01, h11


@njit(cache=True, no_cpython_wrapper=True, no_cfunc_wrapper=True)
def _reserve(s, p, inv_pm1, w_nominal):
    """Reserve activation ``u = sign(s) phi(|s|)`` of ``s = T nu_j`` and its ``dphi/dc``."""
    x = _phi(abs(s), p, inv_pm1)
    u = x if s >= 0.0 else -x
    w = _dphi(x, abs(s), p, w_nominal) if s != 0.0 else (0.5 if p == 2.0 else w_nominal)
    return u, w


def _line_search_on(evaluate):
    """The dual line search on ``evaluate`` (:func:`_evaluate` or :func:`_evaluate2`).

    One source, compiled once per evaluation: the p = 2 fast path searches on
    :func:`_evaluate2` and so compiles without the general exponent's code (the first run's
    compile counts 17.1e9 instead of 19.0e9 instructions, ``bench_compile_count.py``). The
    evaluation is a closure variable, not an argument: numba cannot cache a kernel that
    passes a compiled function as an argument (its address becomes a dynamic global).
    """

    @njit(cache=True, no_cpython_wrapper=True, no_cfunc_wrapper=True)
    def line_search(
        A, t, b0, b1, nu0, nu1, d0, d1, slope, p, inv_pm1, lo, hi, gain0, gain1, w_nominal, tol
    ):
        """Step along ``d`` from ``nu``: ``(state, nu0', nu1', g0, g1, h00, h01, h11)``.

        On ``phi(s) = D(nu + s d)``, ``phi' = d . grad D`` is exact (no cancellation, unlike
        differences of D) and nonincreasing (D concave). Accept ``s`` once ``|phi'(s)| <=
        _CURVATURE phi'(0)`` (strong Wolfe); the Newton step ``s = 1`` passes near the solution.
        Otherwise bracket the root of ``phi'`` by doubling and close in by Illinois regula
        falsi: a rank-deficient free set gives huge steps along the null direction, which
        regula falsi brings back in a few evaluations. ``state``: 0 accepted, 1 the bracket
        collapsed at a kink of ``phi'`` (its left end, returned, still raised D), 2 no ascent
        (stop).
        """
        s_lo = 0.0
        f_lo = slope
        s_hi = np.inf
        f_hi = 0.0
        side = 0
        step = 1.0
        for _ in range(_MAX_LINE_STEPS):
            t0 = nu0 + step * d0
            t1 = nu1 + step * d1
            g0, g1, h00, h01, h11 = evaluate(
                A, t, b0, b1, t0, t1, p, inv_pm1, lo, hi, gain0, gain1, w_nominal
            )
            fp = d0 * g0 + d1 * g1
            if abs(fp) <= _CURVATURE * slope or (abs(g0) <= tol and abs(g1) <= tol):
                return 0, t0, t1, g0, g1, h00, h01, h11
            if fp > 0.0:
                s_lo, f_lo = step, fp
                if side == 1:
                    f_hi *= 0.5
                side = 1
            else:
                s_hi, f_hi = step, fp
                if side == -1:
                    f_lo *= 0.5
                side = -1
            if s_hi == np.inf:
                step = 2.0 * step
            else:
                step = s_lo + (s_hi - s_lo) * (f_lo / (f_lo - f_hi))
                if not (s_lo < step < s_hi):
                    step = 0.5 * (s_lo + s_hi)
            if s_hi - s_lo <= 1e-14 * s_hi:
                break
        if s_lo <= 0.0:
            return 2, nu0, nu1, 0.0, 0.0, 0.0, 0.0, 0.0
        t0 = nu0 + s_lo * d0
        t1 = nu1 + s_lo * d1
        g0, g1, h00, h01, h11 = evaluate(
            A, t, b0, b1, t0, t1, p, inv_pm1, lo, hi, gain0, gain1, w_nominal
        )
        return 1, t0, t1, g0, g1, h00, h01, h11

    return line_search


_line_search = _line_search_on(_evaluate)
_line_search2 = _line_search_on(_evaluate2)


@njit(cache=True, no_cpython_wrapper=True, no_cfunc_wrapper=True)
def _newton(A, t, b0, b1, p, lo, hi, gain0, gain1, tol, max_iter, nu_out):
    """Dual semi-smooth Newton for frame ``t``; returns (outcome, iterations).

    ``outcome`` is 0 when the gradient met ``tol``, 1 when the iteration stalled within
    ``_STALL_FACTOR tol`` (accepted, to be verified), -1 otherwise.

    Each step solves ``(H + delta I) d = grad D`` (H the negated generalized Hessian) and
    searches along ``d`` (:func:`_line_search`, strong Wolfe condition).
    For p = 2 the dual is piecewise quadratic and the iteration ends once the free set is
    right (finite termination); for p != 2 it converges superlinearly.
    """
    m = A.shape[2]
    inv_pm1 = 1.0 / (p - 1.0)
    w_nominal = 0.5 if p == 2.0 else _w_cap(p, hi)
    # Full Gram matrix A A^T: scales the regularization and gives the start point.
    f00 = 0.0
    f01 = 0.0
    f11 = 0.0
    for i in range(m):
        f00 += A[t, 0, i] * A[t, 0, i]
        f01 += A[t, 0, i] * A[t, 1, i]
        f11 += A[t, 1, i] * A[t, 1, i]
    reg_abs = _REG_ABS * w_nominal * (f00 + f11 + gain0 * gain0 + gain1 * gain1) + 1e-300
    # Start from the p = 2 solution without bounds: a = A^T nu / 2, (A A^T + T^2 I) nu = 2 b.
    k00 = f00 + gain0 * gain0
    k11 = f11 + gain1 * gain1
    shift = 1e-12 * (k00 + k11) + 1e-300
    k00 += shift
    k11 += shift
    det = k00 * k11 - f01 * f01
    nu0 = 2.0 * (k11 * b0 - f01 * b1) / det
    nu1 = 2.0 * (k00 * b1 - f01 * b0) / det
    g0, g1, h00, h01, h11 = _evaluate(
        A, t, b0, b1, nu0, nu1, p, inv_pm1, lo, hi, gain0, gain1, w_nominal
    )
    converged = False
    it = 0
    while it < max_iter:
        if abs(g0) <= tol and abs(g1) <= tol:
            converged = True
            break
        it += 1
        delta = _REG_RTOL * (h00 + h11) + reg_abs
        m00 = h00 + delta
        m11 = h11 + delta
        det = m00 * m11 - h01 * h01
        d0 = (m11 * g0 - h01 * g1) / det
        d1 = (m00 * g1 - h01 * g0) / det
        state, t0, t1, g0_t, g1_t, h00_t, h01_t, h11_t = _line_search(
            A, t, b0, b1, nu0, nu1, d0, d1, g0 * d0 + g1 * d1, p, inv_pm1, lo, hi, gain0, gain1,
            w_nominal, tol,
        )  # fmt: skip
        if state == 2:
            break
        nu0, nu1 = t0, t1
        g0, g1, h00, h01, h11 = g0_t, g1_t, h00_t, h01_t, h11_t
    outcome = 0 if converged else -1
    if not converged and abs(g0) <= _STALL_FACTOR * tol and abs(g1) <= _STALL_FACTOR * tol:
        # p != 2 only: a muscle at the kink c = 0+ of a(c) = (c/p)^(1/(p-1)) (infinite slope
        # for p > 2) can stall the last digits; 100 tol = 1e-10 relative still meets KKT 1e-9.
        outcome = 1
    nu_out[t, 0] = nu0
    nu_out[t, 1] = nu1
    return outcome, it


@njit(cache=True, no_cpython_wrapper=True, no_cfunc_wrapper=True)
def _primal(A, t, p, lo, hi, gain0, gain1, nu_out, a_out, u_out):
    """Write ``a(nu)`` and ``u(nu)`` of frame ``t``."""
    m = A.shape[2]
    inv_pm1 = 1.0 / (p - 1.0)
    nu0 = nu_out[t, 0]
    nu1 = nu_out[t, 1]
    for i in range(m):
        x = _phi(A[t, 0, i] * nu0 + A[t, 1, i] * nu1, p, inv_pm1)
        a_out[t, i] = lo if x < lo else (hi if x > hi else x)
    for j in range(2):
        gain = gain0 if j == 0 else gain1
        if gain > 0.0:
            s = gain * nu_out[t, j]
            x = _phi(abs(s), p, inv_pm1)
            u_out[t, j] = x if s >= 0.0 else -x
        else:
            u_out[t, j] = 0.0


@njit(cache=True, no_cpython_wrapper=True, no_cfunc_wrapper=True)
def _newton_first(A, t, b0, b1, p, lo, hi, tol, scale, max_iter, nu_out, a_out, u_out):
    """``(outside, outcome, iterations)`` of frame ``t`` without reserves, Newton first.

    Same answer as testing ``b`` against the zonotope first (:func:`_violation`) and then
    running :func:`_newton` (and :func:`_primal`) on the frames inside, but cheaper: a
    frame that converges within ``_FIRST_ITER`` steps and is proven well inside
    (:func:`_inside`) needs no exact test; the others get it, and Newton runs again with
    the full ``max_iter`` only where the first try did not converge (the iteration is
    deterministic, so a converged try is what the full run gives). ``outside`` frames are
    left to the face solve, which overwrites ``a`` and ``nu``.
    """
    outcome, iters = _newton(
        A, t, b0, b1, p, lo, hi, 0.0, 0.0, tol, min(max_iter, _FIRST_ITER), nu_out
    )
    if outcome == 0:
        _primal(A, t, p, lo, hi, 0.0, 0.0, nu_out, a_out, u_out)
        if _inside(A, t, lo, hi, _INSIDE_RTOL * scale + 2.0 * tol, a_out):
            return False, 0, iters
    if _violation(A, t, b0, b1, lo, hi) > 0.0:
        return True, 0, 0
    if outcome != 0:
        outcome, iters = _newton(A, t, b0, b1, p, lo, hi, 0.0, 0.0, tol, max_iter, nu_out)
        _primal(A, t, p, lo, hi, 0.0, 0.0, nu_out, a_out, u_out)
    return False, outcome, iters


# long: the hot loop of p = 2 in one compiled function (a helper costs ~0.15 s of compile)
@njit(cache=True, no_cpython_wrapper=True, no_cfunc_wrapper=True)
def _solve2(A, t, b0, b1, lo, hi, rtol, max_iter, nu_out, a_out):
    """p = 2 without reserves, the fast path: ``(solved, iterations)``.

    A plain semi-smooth Newton iteration on the dual: it is piecewise quadratic, so a full
    step from ``nu`` lands on the maximum of the quadratic of ``nu``'s free set, and once
    the free set repeats the gradient vanishes (finite termination). A full step that
    :func:`_line_search2` would not accept at once is replaced by that search's, so the
    iterates are :func:`_newton`'s (same answer, bit for bit); at most
    ``min(max_iter, _FIRST_ITER)`` steps. ``solved`` only when the gradient met the
    tolerance of :func:`solve_frames` and the answer proves ``b`` inside the zonotope
    (:func:`_inside`'s test, on a lower bound of its Gram matrix that the last evaluation
    gives: see the code), so that the exact test and the face solve are not needed. A frame
    whose ``b`` lies outside along a coordinate axis (the first directions of
    :func:`_violation`, in its arithmetic: most frames out of reach) returns at once:
    Newton cannot prove it inside (its ~10 steps and line searches cost ~2 us a frame).
    Every other frame (outside or near the boundary, rank-deficient, slow) takes the
    general path from the start. Writes ``a`` and ``nu`` (overwritten by the general path
    where not solved). Start point and 2x2 shift as in :func:`_newton`.
    """
    m = A.shape[2]
    mid = 0.5 * (lo + hi)
    half = 0.5 * (hi - lo)
    f00 = 0.0
    f01 = 0.0
    f11 = 0.0
    s0 = 0.0
    s1 = 0.0
    r0 = b0  # b - c0 and the half-widths along the axes, in _violation's arithmetic
    r1 = b1
    w0 = 0.0
    w1 = 0.0
    for i in range(m):
        a0 = A[t, 0, i]
        a1 = A[t, 1, i]
        f00 += a0 * a0
        f01 += a0 * a1
        f11 += a1 * a1
        s0 += abs(a0)
        s1 += abs(a1)
        r0 -= a0 * mid
        r1 -= a1 * mid
        w0 += abs(a0) * half
        w1 += abs(a1) * half
    if s0 == 0.0 or s1 == 0.0 or hi == lo:  # a segment or a point: never proven inside
        return False, 0
    if max(abs(r0) - w0, abs(r1) - w1) > 0.0:  # outside along an axis: never proven inside
        return False, 0
    scale = max(abs(b0), abs(b1), s0 * hi, s1 * hi)
    tol = rtol * scale
    reg_abs = _REG_ABS * 0.5 * (f00 + f11) + 1e-300
    shift = 1e-12 * (f00 + f11) + 1e-300
    k00 = f00 + shift
    k11 = f11 + shift
    det = k00 * k11 - f01 * f01
    nu0 = 2.0 * (k11 * b0 - f01 * b1) / det
    nu1 = 2.0 * (k00 * b1 - f01 * b0) / det
    prev0 = nu0
    prev1 = nu1
    d0 = 0.0
    d1 = 0.0
    slope = 0.0  # d . grad D at the previous point; 0 = no step to check
    it = 0
    limit = min(max_iter, _FIRST_ITER)
    while True:
        g0 = b0
        g1 = b1
        h00 = 0.0
        h01 = 0.0
        h11 = 0.0
        slack = hi - lo  # the least slack of a free muscle to its bounds
        for i in range(m):  # as _evaluate2, plus the least slack and a_out
            a0 = A[t, 0, i]
            a1 = A[t, 1, i]
            x = 0.5 * (a0 * nu0 + a1 * nu1)
            a = lo if x < lo else (hi if x > hi else x)
            free = (x > lo) & (x < hi)
            w = 0.5 if free else 0.0
            slack = min(slack, a - lo, hi - a) if free else slack
            a_out[t, i] = a
            g0 -= a0 * a
            g1 -= a1 * a
            h00 += w * a0 * a0
            h01 += w * a0 * a1
            h11 += w * a1 * a1
        if abs(g0) <= tol and abs(g1) <= tol:
            nu_out[t, 0] = nu0
            nu_out[t, 1] = nu1
            # _inside's proof without its pass over the muscles: its Gram matrix
            # G = sum s_i^2 A_i A_i^T has s_i = 0 for a muscle at a bound and s_i >= slack
            # for a free one, so G >= slack^2 sum_free A_i A_i^T = 2 slack^2 H (H of this
            # evaluation), and _inside's test on that lower bound proves b inside (its last
            # three lines, repeated: a shared inline helper compiled ~0.3 s slower, 7 cold runs)
            c = 2.0 * slack * slack
            margin = _INSIDE_RTOL * scale + 2.0 * tol
            g00 = c * h00
            g11 = c * h11
            g01 = c * h01
            tr = g00 + g11
            det = g00 * g11 - g01 * g01 - _DET_RTOL * (g00 * g11)
            return det > (margin * margin + 1e-14 * tr) * tr, it
        if slope > 0.0 and abs(d0 * g0 + d1 * g1) > _CURVATURE * slope:
            # the full step is not _line_search's first (strong Wolfe) choice: a free set
            # far from the last, or rank deficient. That search from the previous point,
            # then evaluate where it ends: the iterates stay _newton's.
            state, nu0, nu1, g0, g1, h00, h01, h11 = _line_search2(
                A, t, b0, b1, prev0, prev1, d0, d1, slope, 2.0, 1.0, lo, hi, 0.0, 0.0, 0.5, tol
            )
            if state == 2:
                return False, it
            slope = 0.0
            continue
        if it >= limit:
            return False, it
        it += 1
        delta = _REG_RTOL * (h00 + h11) + reg_abs
        m00 = h00 + delta
        m11 = h11 + delta
        det = m00 * m11 - h01 * h01
        d0 = (m11 * g0 - h01 * g1) / det
        d1 = (m00 * g1 - h01 * g0) / det
        slope = g0 * d0 + g1 * d1
        prev0 = nu0
        prev1 = nu1
        nu0 += d0
        nu1 += d1


@njit(cache=True, no_cpython_wrapper=True, no_cfunc_wrapper=True, inline="always")
def _inside(A, t, lo, hi, margin, a_out):
    """True if ``A a`` (``a = a_out[t]`` in the box) is provably ``margin`` inside the zonotope.

    For a unit ``n``, ``h(n) - n . A a = sum_i |n . A_i| s_i(n)`` with ``s_i(n)`` the slack
    of ``a_i`` to the bound on ``n``'s side, so with ``s_i = min(a_i - lo, hi - a_i)``::

        h(n) - n . A a >= sqrt(sum_i (n . A_i)^2 s_i^2) = sqrt(n^T G n) >= sqrt(lambda_min(G))

    ``G = sum_i s_i^2 A_i A_i^T``, and ``lambda_min >= det G / tr G``. The test asks
    ``det G > (margin^2 + 1e-14 tr G) tr G`` with ``det G`` lowered by ``_DET_RTOL g00 g11``,
    a bound that survives the rounding of ``G`` (entries to ~1e-15 tr G) and of ``det``.
    ``margin`` covers the moment residual of ``a`` plus the exact test's rounding.
    """
    m = A.shape[2]
    g00 = 0.0
    g01 = 0.0
    g11 = 0.0
    for i in range(m):
        a = a_out[t, i]
        s = min(a - lo, hi - a)
        x0 = s * A[t, 0, i]
        x1 = s * A[t, 1, i]
        g00 += x0 * x0
        g01 += x0 * x1
        g11 += x1 * x1
    tr = g00 + g11
    det = g00 * g11 - g01 * g01 - _DET_RTOL * (g00 * g11)
    return det > (margin * margin + 1e-14 * tr) * tr


@njit(cache=True, no_cpython_wrapper=True, no_cfunc_wrapper=True)
def _direction(A, t, i):
    """Length and unit direction ``(norm, ex, ey)`` of generator ``i`` (zeros if it vanishes)."""
    gx = A[t, 0, i]
    gy = A[t, 1, i]
    norm = math.sqrt(gx * gx + gy * gy)
    if norm == 0.0:
        return norm, 0.0, 0.0
    return norm, gx / norm, gy / norm


@njit(cache=True, no_cpython_wrapper=True, no_cfunc_wrapper=True)
def _violation(A, t, b0, b1, lo, hi):
    """A violation ``v``, > 0 iff ``b`` is outside the zonotope (only its sign is used).

    ``v = max_n (n . b - h(n))`` over unit test directions, or the first positive term of
    that maximum: the test stops at the first direction that proves ``b`` outside. The
    zonotope is ``c0 + sum_l g_l [-1, 1]`` with ``c0 = A (lo + hi) / 2`` and
    ``g_l = A_l (hi - lo) / 2``; its support function is ``h(n) = n . c0 + sum_l |n . g_l|``.
    The directions are the coordinate axes (O(m), tried first), the normals of every
    generator (the facet normals of the polygon) and the generator directions, which make
    the test exact for a degenerate zonotope (a segment when all generators are parallel, a
    point when all vanish). Both signs of a direction are covered by ``|n . (b - c0)|``.
    """
    m = A.shape[2]
    mid = 0.5 * (lo + hi)
    half = 0.5 * (hi - lo)
    r0 = b0
    r1 = b1
    for i in range(m):
        r0 -= A[t, 0, i] * mid
        r1 -= A[t, 1, i] * mid
    # coordinate axes (the p = 2 fast path repeats this arithmetic, see _solve2)
    s0 = 0.0
    s1 = 0.0
    for i in range(m):
        s0 += abs(A[t, 0, i]) * half
        s1 += abs(A[t, 1, i]) * half
    worst = max(abs(r0) - s0, abs(r1) - s1)
    for i in range(m):
        if worst > 0.0:
            return worst
        norm, ex, ey = _direction(A, t, i)
        if norm == 0.0:
            continue
        # normal (-ey, ex) and direction (ex, ey)
        sn = 0.0
        se = 0.0
        for j in range(m):
            sn += abs(-ey * A[t, 0, j] + ex * A[t, 1, j])
            se += abs(ex * A[t, 0, j] + ey * A[t, 1, j])
        vn = abs(-ey * r0 + ex * r1) - sn * half
        ve = abs(ex * r0 + ey * r1) - se * half
        worst = max(worst, vn, ve)
    return worst


@njit(cache=True, no_cpython_wrapper=True, no_cfunc_wrapper=True)
def _nearest_edge(A, t, b0, b1, lo, hi):
    """Nearest boundary point of the zonotope to ``b``: (x0, x1, edge, sign) or edge = -1.

    The edge of outward normal ``n`` (a signed generator normal) is centred at
    ``c0 + sum_{l not parallel} sign(n . g_l) g_l`` and spans ``sum_{l parallel} |g_l|``
    either way along the generator direction: no sorting of generators is needed.
    """
    m = A.shape[2]
    mid = 0.5 * (lo + hi)
    half = 0.5 * (hi - lo)
    c0 = 0.0
    c1 = 0.0
    for i in range(m):
        c0 += A[t, 0, i] * mid
        c1 += A[t, 1, i] * mid
    best = np.inf
    x0 = c0
    x1 = c1
    best_edge = -1
    best_sign = 1.0
    for i in range(m):
        norm, ex, ey = _direction(A, t, i)
        if norm == 0.0:
            continue
        for sgn in (1.0, -1.0):
            nx = -ey * sgn
            ny = ex * sgn
            p0 = c0
            p1 = c1
            length = 0.0
            for j in range(m):
                ax = A[t, 0, j]
                ay = A[t, 1, j]
                dn = nx * ax + ny * ay
                if abs(dn) <= _PARALLEL_RTOL * math.sqrt(ax * ax + ay * ay):
                    length += abs(ex * ax + ey * ay) * half
                elif dn > 0.0:
                    p0 += ax * half
                    p1 += ay * half
                else:
                    p0 -= ax * half
                    p1 -= ay * half
            tau = ex * (b0 - p0) + ey * (b1 - p1)
            tau = -length if tau < -length else (length if tau > length else tau)
            q0 = p0 + tau * ex
            q1 = p1 + tau * ey
            d = (b0 - q0) ** 2 + (b1 - q1) ** 2
            if d < best:
                best = d
                x0 = q0
                x1 = q1
                best_edge = i
                best_sign = sgn
    return x0, x1, best_edge, best_sign


def _face_solver_on(phi, dphi, dcost):
    """The face solve on the cost's ``phi``, ``dphi`` and ``dcost`` (:func:`_phi`,
    :func:`_dphi`, :func:`_dcost`, or their p = 2 forms).

    One source, compiled once per set, as :func:`_line_search_on`: the p = 2 fast path
    solves its faces without the general exponent's code (the first run's compile counts
    16.4e9 instead of 17.1e9 instructions), with the same arithmetic at p = 2.
    """

    @njit(cache=True, no_cpython_wrapper=True, no_cfunc_wrapper=True)
    def face_eta(A, t, ex, ey, nx, ny, beta, p, lo, hi, tol, lam_min):
        """Multiplier ``eta`` of the parallel group: ``sum lambda_l a_l(eta lambda_l) = beta``.

        A Newton iteration kept inside a shrinking bracket ``[eta_lo, eta_hi]`` (bisection when
        a step leaves it), started at 0; the bracket is wide enough that every muscle saturates.
        """
        m = A.shape[2]
        inv_pm1 = 1.0 / (p - 1.0)
        eta_hi = dcost(hi, p) / lam_min * (1.0 + 1e-12) + 1e-300
        eta_lo = -eta_hi
        eta = 0.0
        for _ in range(200):
            h = 0.0
            dh = 0.0
            for j in range(m):
                if not _is_parallel(A, t, j, nx, ny):
                    continue
                lam = ex * A[t, 0, j] + ey * A[t, 1, j]
                c = eta * lam
                x = phi(c, p, inv_pm1)
                a = lo if x < lo else (hi if x > hi else x)
                h += lam * a
                if lo < x < hi:
                    dh += lam * lam * dphi(a, c, p, np.inf)  # bracketed: exact slope
            r = beta - h
            if abs(r) <= tol:
                break
            if r > 0.0:
                eta_lo = eta
            else:
                eta_hi = eta
            if eta_hi - eta_lo <= 1e-15 * max(abs(eta_lo), abs(eta_hi)):
                break
            nxt = eta + r / dh if dh > 0.0 else 0.5 * (eta_lo + eta_hi)
            if not (eta_lo < nxt < eta_hi):
                nxt = 0.5 * (eta_lo + eta_hi)
            eta = nxt
        return eta

    @njit(cache=True, no_cpython_wrapper=True, no_cfunc_wrapper=True)
    def face_solve(A, t, x0, x1, edge, sgn, p, lo, hi, rtol, a_out, nu_out):
        """Minimum-cost activations achieving the boundary point ``x`` of the edge ``edge``.

        Muscles not parallel to the edge sit at the bound that pushes the moment outwards
        (``hi`` if ``n . A_l > 0``, else ``lo``); the parallel group solves the one-constraint
        problem ``min sum f(a_l)  s.t.  sum lambda_l a_l = beta`` (``lambda_l = e . A_l``) by a
        bracketed Newton iteration on its multiplier ``eta`` (``face_eta`` above). The returned
        multipliers are ``nu = t_n n + eta e`` with ``t_n`` just large enough that every
        non-parallel muscle's bound is optimal, so the KKT conditions of the problem with
        target ``x`` hold.
        """
        m = A.shape[2]
        inv_pm1 = 1.0 / (p - 1.0)
        if edge < 0:  # every generator vanishes: a single point, nothing to move
            for i in range(m):
                a_out[t, i] = lo
            nu_out[t, 0] = 0.0
            nu_out[t, 1] = 0.0
            return
        _, ex, ey = _direction(A, t, edge)
        nx = -ey * sgn
        ny = ex * sgn
        beta = ex * x0 + ey * x1
        hmin = 0.0
        hmax = 0.0
        lam_min = np.inf
        scale = abs(beta)
        for j in range(m):
            ax = A[t, 0, j]
            ay = A[t, 1, j]
            dn = nx * ax + ny * ay
            lam = ex * ax + ey * ay
            if abs(dn) <= _PARALLEL_RTOL * math.sqrt(ax * ax + ay * ay):
                if lam > 0.0:
                    hmin += lam * lo
                    hmax += lam * hi
                else:
                    hmin += lam * hi
                    hmax += lam * lo
                if lam != 0.0:
                    lam_min = min(lam_min, abs(lam))
            else:
                a = hi if dn > 0.0 else lo
                a_out[t, j] = a
                beta -= lam * a
            scale = max(scale, abs(lam) * hi)
        beta = hmin if beta < hmin else (hmax if beta > hmax else beta)
        eta = 0.0
        if lam_min < np.inf:
            eta = face_eta(
                A, t, ex, ey, nx, ny, beta, p, lo, hi, rtol * max(scale, 1e-300), lam_min
            )
        # write the parallel group and the multiplier along n
        tn = 0.0
        need_scale = 0.0
        for j in range(m):
            ax = A[t, 0, j]
            ay = A[t, 1, j]
            lam = ex * ax + ey * ay
            if _is_parallel(A, t, j, nx, ny):
                x = phi(eta * lam, p, inv_pm1)
                a_out[t, j] = lo if x < lo else (hi if x > hi else x)
            else:
                dn = nx * ax + ny * ay
                bound_slope = dcost(a_out[t, j], p)
                need = (bound_slope - eta * lam) / dn
                tn = max(tn, need)
                need_scale = max(need_scale, (bound_slope + abs(eta * lam)) / abs(dn))
        # margin well above rounding, so that every c_l lies strictly past its bound's slope
        tn = tn + 1e-8 * need_scale
        nu_out[t, 0] = tn * nx + eta * ex
        nu_out[t, 1] = tn * ny + eta * ey

    return face_solve


_face_solve = _face_solver_on(_phi, _dphi, _dcost)
_face_solve2 = _face_solver_on(_phi2, _dphi2, _dcost2)


@njit(cache=True, no_cpython_wrapper=True, no_cfunc_wrapper=True)
def _is_parallel(A, t, j, nx, ny):
    ax = A[t, 0, j]
    ay = A[t, 1, j]
    return abs(nx * ax + ny * ay) <= _PARALLEL_RTOL * math.sqrt(ax * ax + ay * ay)


@njit(cache=True, no_cpython_wrapper=True, no_cfunc_wrapper=True)
def _strip_violation(A, t, row, b, lo, hi):
    """``|b - c0| - h`` along one axis: > 0 iff ``b`` is outside the zonotope's range there.

    With a reserve on the other coordinate only, the achievable set is the strip
    ``Z + R e_other``: a frame is outside iff its unassisted moment is.
    """
    m = A.shape[2]
    mid = 0.5 * (lo + hi)
    half = 0.5 * (hi - lo)
    r = b
    s = 0.0
    for i in range(m):
        r -= A[t, row, i] * mid
        s += abs(A[t, row, i]) * half
    return abs(r) - s


# long: one pass over the frames dispatching every path (fast, strip, face, Newton)
@njit(cache=True, nogil=True)
def solve_frames(
    A, b, p, lo, hi, gain0, gain1, rtol, max_iter, a_out, u_out, nu_out, target_out, dist_out,
    status_out, iter_out,
):  # fmt: skip
    """Solve every frame; see :func:`armrecruit.optimization.solver.solve_activations`.

    Releases the GIL (``nogil``), so the caller may solve disjoint blocks of frames on
    threads: frames are independent, so the answer does not depend on the blocks.
    """
    n = A.shape[0]
    m = A.shape[2]
    no_reserve = gain0 <= 0.0 and gain1 <= 0.0
    fast = no_reserve and p == 2.0
    for t in range(n):
        b0 = b[t, 0]
        b1 = b[t, 1]
        if fast:
            solved, iters = _solve2(A, t, b0, b1, lo, hi, rtol, max_iter, nu_out, a_out)
            if solved:
                _write_solved(t, b0, b1, iters, u_out, target_out, dist_out, status_out, iter_out)
                continue
        s0 = 0.0
        s1 = 0.0
        for i in range(m):
            s0 += abs(A[t, 0, i])
            s1 += abs(A[t, 1, i])
        scale = max(abs(b0), abs(b1), s0 * hi, s1 * hi)
        if scale == 0.0:
            scale = 1.0
        tol = rtol * scale
        outside = False
        strip = False
        outcome = 0
        iters = 0
        if no_reserve and s0 > 0.0 and s1 > 0.0 and hi > lo:
            outside, outcome, iters = _newton_first(
                A, t, b0, b1, p, lo, hi, tol, scale, max_iter, nu_out, a_out, u_out
            )
        elif no_reserve:  # a segment or a point (a zero row, k = 1): test first
            outside = _violation(A, t, b0, b1, lo, hi) > 0.0
            if not outside:
                outcome, iters = _newton(A, t, b0, b1, p, lo, hi, 0.0, 0.0, tol, max_iter, nu_out)
                _primal(A, t, p, lo, hi, 0.0, 0.0, nu_out, a_out, u_out)
        elif gain0 <= 0.0:
            strip = _strip_violation(A, t, 0, b0, lo, hi) > 0.0
        elif gain1 <= 0.0:
            strip = _strip_violation(A, t, 1, b1, lo, hi) > 0.0
        status = STATUS_NEWTON
        x0 = b0
        x1 = b1
        if strip:  # settled by the caller (rare: the unassisted moment is out of reach)
            for i in range(m):
                a_out[t, i] = lo
            nu_out[t, 0] = 0.0
            nu_out[t, 1] = 0.0
            status = STATUS_STRIP
        elif outside:
            x0, x1, edge, sgn = _nearest_edge(A, t, b0, b1, lo, hi)
            _face_solve(A, t, x0, x1, edge, sgn, p, lo, hi, rtol, a_out, nu_out)
            status = STATUS_FACE
        else:
            if not no_reserve:  # (without reserves _newton_first has solved the frame)
                outcome, iters = _newton(
                    A, t, b0, b1, p, lo, hi, gain0, gain1, tol, max_iter, nu_out
                )
                # the best iterate: the answer, or the start of the caller's robust fallback
                _primal(A, t, p, lo, hi, gain0, gain1, nu_out, a_out, u_out)
            if outcome == 1:
                status = STATUS_CHECK
            elif outcome < 0:
                status = STATUS_FALLBACK
            if status == STATUS_FALLBACK and no_reserve:
                x0, x1, edge, sgn = _nearest_edge(A, t, b0, b1, lo, hi)
                _face_solve(A, t, x0, x1, edge, sgn, p, lo, hi, rtol, a_out, nu_out)
        if no_reserve or strip:  # the face solutions do not write u
            u_out[t, 0] = 0.0
            u_out[t, 1] = 0.0
        target_out[t, 0] = x0
        target_out[t, 1] = x1
        dist_out[t] = math.sqrt((b0 - x0) ** 2 + (b1 - x1) ** 2)
        status_out[t] = status
        iter_out[t] = iters


@njit(cache=True, no_cpython_wrapper=True, no_cfunc_wrapper=True, inline="always")
def _write_solved(t, b0, b1, iters, u_out, target_out, dist_out, status_out, iter_out):
    """The outputs other than ``a`` and ``nu`` of a frame solved at its target ``b``."""
    u_out[t, 0] = 0.0
    u_out[t, 1] = 0.0
    target_out[t, 0] = b0
    target_out[t, 1] = b1
    dist_out[t] = 0.0
    status_out[t] = STATUS_NEWTON
    iter_out[t] = iters


@njit(cache=True, nogil=True)
def solve_frames2(
    A, b, lo, hi, rtol, max_iter, a_out, u_out, nu_out, target_out, dist_out, status_out,
    iter_out,
):  # fmt: skip
    """:func:`solve_frames` at p = 2 without reserves, less its general Newton path.

    The frames :func:`_solve2` solves, and those outside the zonotope (face solution),
    get exactly :func:`solve_frames`'s answer; the rest (inside but near the boundary,
    rank-deficient, slow: a few per thousand) get ``STATUS_PENDING`` for
    :func:`solve_frames` to solve. Without the general path this kernel compiles in less
    than half the time, so a first run at p = 2 compiles only what it needs. ``u_out`` and
    ``dist_out`` must come in zeroed: a solved frame leaves them (``np.zeros`` pages that
    are never written cost no page faults, ~5 % of the run).
    """
    for t in range(A.shape[0]):
        b0 = b[t, 0]
        b1 = b[t, 1]
        solved, iters = _solve2(A, t, b0, b1, lo, hi, rtol, max_iter, nu_out, a_out)
        if solved:  # u and the distance stay 0 (see above)
            target_out[t, 0] = b0
            target_out[t, 1] = b1
            status_out[t] = STATUS_NEWTON
            iter_out[t] = iters
        elif _violation(A, t, b0, b1, lo, hi) > 0.0:  # as solve_frames does
            x0, x1, edge, sgn = _nearest_edge(A, t, b0, b1, lo, hi)
            _face_solve2(A, t, x0, x1, edge, sgn, 2.0, lo, hi, rtol, a_out, nu_out)
            u_out[t, 0] = 0.0
            u_out[t, 1] = 0.0
            target_out[t, 0] = x0
            target_out[t, 1] = x1
            dist_out[t] = math.sqrt((b0 - x0) ** 2 + (b1 - x1) ** 2)
            status_out[t] = STATUS_FACE
            iter_out[t] = 0
        else:
            status_out[t] = STATUS_PENDING
