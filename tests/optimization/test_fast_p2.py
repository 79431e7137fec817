"""The p = 2 fast path (``_kernels.solve_frames2``, issue 8 item 12) against scipy and the
general kernel.

The fast kernel solves the frames whose answer proves the target inside the achievable
zonotope and those outside it (face solution), and leaves the rest to ``solve_frames``.
Checked here: activations against scipy's SLSQP on random, saturated, lower-bound,
rank-deficient (arm moment arms with exact zeros) and zero-target frames; the least-violation
target of infeasible frames against scipy's BVLS (``lsq_linear``); and that the solver's
answer (fast kernel plus hand-off) is bit for bit the general kernel's on every frame.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import lsq_linear

from armrecruit.optimization import _kernels, solver
from armrecruit.optimization.kkt import kkt_residuals
from armrecruit.optimization.solver import solve_activations
from armrecruit.optimization.status import KERNEL_PENDING, SolveStatus

from ._instances import arm_problem, feasible_problem, near_boundary_problem, random_problem
from .test_reference import _check_against, _slsqp

KKT_RTOL = 1e-9


def _arm(seed: int, n: int) -> tuple[np.ndarray, np.ndarray]:
    moment_arm, active, passive, moment = arm_problem(seed, n)
    a_matrix = moment_arm * active[:, None, :]
    return a_matrix, moment - np.einsum("nkm,nm->nk", moment_arm, passive)


def _general(a_matrix, b, lo, hi):
    """The general kernel alone over every frame: (activation, multiplier, target, status)."""
    out = solver._batch(a_matrix, b, 2.0, lo, hi, np.zeros(2))
    _kernels.solve_frames(
        out.a2, out.b2, 2.0, lo, hi, 0.0, 0.0, solver._RTOL, solver._MAX_ITER,
        out.activation, out.reserve, out.multiplier, out.target, out.distance, out.status,
        out.iterations,
    )  # fmt: skip
    return out


def _cases():
    a_arm, b_arm = _arm(3, 300)
    a_rand, b_rand = random_problem(7, 300)
    a_feas, b_feas = feasible_problem(8, 300, lo=0.05, hi=0.7)
    a_near, b_near = near_boundary_problem(9, 300)
    return {
        "arm": (a_arm, b_arm, 0.0, 1.0),
        "random (about half infeasible)": (a_rand, b_rand, 0.0, 1.0),
        "saturated and at the lower bound": (a_feas, b_feas, 0.05, 0.7),
        "just inside a vertex": (a_near, b_near, 0.0, 1.0),
        "zero target": (a_arm[:50], np.zeros((50, 2)), 0.0, 1.0),
        "zero target, lo > 0": (a_arm[:50], np.zeros((50, 2)), 0.02, 1.0),
        # every moment arm positive: with lo > 0 no activation makes a zero moment
        "zero target out of reach": (np.abs(a_arm[:50]), np.zeros((50, 2)), 0.02, 1.0),
    }


@pytest.mark.parametrize("case", list(_cases()))
def test_the_solver_gives_the_general_kernels_answer_bit_for_bit(case):
    a_matrix, b, lo, hi = _cases()[case]
    sol = solve_activations(a_matrix, b, min_activation=lo, max_activation=hi)
    ref = _general(a_matrix, b, lo, hi)
    kept = ref.status < SolveStatus.FALLBACK  # the rest are settled after the kernel
    np.testing.assert_array_equal(sol.activation[kept], ref.activation[kept])
    np.testing.assert_array_equal(sol.multiplier[kept], ref.multiplier[kept])
    np.testing.assert_array_equal(sol.target[kept], ref.target[kept])
    np.testing.assert_array_equal(sol.status[kept], ref.status[kept])
    assert sol.converged.all()
    worst = kkt_residuals(
        a_matrix, sol.target, sol.activation, sol.multiplier,
        min_activation=lo, max_activation=hi,
    ).worst  # fmt: skip
    assert worst.max() <= KKT_RTOL


def test_the_fast_kernel_hands_off_only_frames_it_did_not_solve():
    a_matrix, b = near_boundary_problem(9, 2000)
    out = solver._batch(a_matrix, b, 2.0, 0.0, 1.0, np.zeros(2))
    _kernels.solve_frames2(
        out.a2, out.b2, 0.0, 1.0, solver._RTOL, solver._MAX_ITER, out.activation, out.reserve,
        out.multiplier, out.target, out.distance, out.status, out.iterations,
    )  # fmt: skip
    pending = out.status == KERNEL_PENDING
    # just inside a vertex: the interior proof fails for some frames (the test is not vacuous)
    assert 0 < pending.sum() < len(b)
    ref = _general(a_matrix, b, 0.0, 1.0)
    done = ~pending
    np.testing.assert_array_equal(out.activation[done], ref.activation[done])
    np.testing.assert_array_equal(out.status[done], ref.status[done])
    np.testing.assert_array_equal(out.target[done], ref.target[done])


@pytest.mark.parametrize("case", list(_cases()))
def test_p2_activations_agree_with_slsqp(case):
    a_matrix, b, lo, hi = _cases()[case]
    sol = solve_activations(a_matrix, b, min_activation=lo, max_activation=hi)
    stopped_short = 0
    frames = range(0, len(b), 3)  # 100 frames per case (SLSQP: ~3 ms each)
    for t in frames:
        # infeasible frames: the cheapest activations reaching the projected target
        x, ok = _slsqp(a_matrix[t], sol.target[t], 2.0, lo=lo, hi=hi)
        stopped_short += _check_against(
            x, ok, sol.activation[t], a_matrix[t], sol.target[t], 2.0, None
        )
    assert stopped_short <= len(frames) // 10


@pytest.mark.parametrize("case", ["random (about half infeasible)", "zero target out of reach"])
def test_p2_least_violation_targets_agree_with_bvls(case):
    a_matrix, b, lo, hi = _cases()[case]
    sol = solve_activations(a_matrix, b, min_activation=lo, max_activation=hi)
    outside = np.flatnonzero(sol.status == SolveStatus.FACE)
    assert outside.size >= 10
    for t in outside:
        ls = lsq_linear(a_matrix[t], b[t], bounds=(lo, hi), method="bvls", tol=1e-14)
        np.testing.assert_allclose(sol.target[t], a_matrix[t] @ ls.x, rtol=0, atol=1e-8)
        assert abs(sol.distance[t] - np.linalg.norm(b[t] - a_matrix[t] @ ls.x)) <= 1e-8


def _axis_violation(a_matrix, b, lo, hi):
    """Largest ``|r_k| - h_k`` over the two axes (numpy), and ``r = b - c0`` (n, 2).

    ``c0`` is the centre of the zonotope ``{A a : lo <= a <= hi}``, ``h_k`` its half-width
    along axis ``k``; positive: ``b`` is outside."""
    r = b - 0.5 * (lo + hi) * a_matrix.sum(axis=2)
    return (np.abs(r) - 0.5 * (hi - lo) * np.abs(a_matrix).sum(axis=2)).max(axis=1), r


def _support_violation(a_matrix, b, lo, hi):
    """Largest ``|n . (b - c0)| - h(n)`` over the axes and every generator's normal (numpy).

    An independent test of the zonotope ``{A a : lo <= a <= hi}``: ``c0`` its centre, ``h``
    its support function about ``c0``; negative iff ``b`` is inside (strictly)."""
    half = 0.5 * (hi - lo)
    worst, r = _axis_violation(a_matrix, b, lo, hi)
    norm = np.hypot(a_matrix[:, 0], a_matrix[:, 1])  # (n, m)
    safe = np.where(norm > 0.0, norm, 1.0)
    normal = np.stack([-a_matrix[:, 1] / safe, a_matrix[:, 0] / safe], axis=1)  # (n, 2, m)
    across = np.abs(np.einsum("nkl,nkj->nlj", normal, a_matrix)).sum(axis=2)  # (n, m)
    along = np.abs(np.einsum("nkl,nk->nl", normal, r)) - half * across
    return np.maximum(worst, np.where(norm > 0.0, along, -np.inf).max(axis=1))


@pytest.mark.parametrize("case", list(_cases()))
def test_frames_the_fast_kernel_solves_are_inside_and_axis_outside_ones_are_faces(case):
    a_matrix, b, lo, hi = _cases()[case]
    a_matrix, b = np.ascontiguousarray(a_matrix), np.ascontiguousarray(b)
    out = solver._batch(a_matrix, b, 2.0, lo, hi, np.zeros(2))
    _kernels.solve_frames2(
        out.a2, out.b2, lo, hi, solver._RTOL, solver._MAX_ITER, out.activation, out.reserve,
        out.multiplier, out.target, out.distance, out.status, out.iterations,
    )  # fmt: skip
    solved = out.status == SolveStatus.NEWTON
    assert (_support_violation(a_matrix[solved], b[solved], lo, hi) < 0.0).all()
    # out of reach along an axis (an exact test in numpy): the face solution, no Newton
    axis_out = _axis_violation(a_matrix, b, lo, hi)[0] > 1e-9
    assert (out.status[axis_out] == SolveStatus.FACE).all()
    assert (out.iterations[axis_out] == 0).all()
    if case.startswith("random"):  # not vacuous: both kinds of frame occur
        assert solved.sum() >= 50 and axis_out.sum() >= 50
