"""Tests of the batched solver: analytic cases, KKT conditions, degenerate zonotopes."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from armrecruit import _blocks
from armrecruit.errors import InputError
from armrecruit.optimization import _kernels, solver
from armrecruit.optimization.kkt import kkt_residuals
from armrecruit.optimization.solver import solve_activations
from armrecruit.optimization.status import SolveStatus

from ._instances import feasible_problem, random_problem

KKT_RTOL = 1e-9


def _kkt_worst(a_matrix, sol, **kw):
    res = kkt_residuals(a_matrix, sol.target, sol.activation, sol.multiplier, sol.reserve, **kw)
    return res.worst


def test_status_codes_are_one_enum_shared_with_the_kernel():
    assert [int(s) for s in SolveStatus] == [0, 1, 2, 3, 4]
    assert (_kernels.STATUS_NEWTON, _kernels.STATUS_FACE, _kernels.STATUS_FALLBACK) == (
        SolveStatus.NEWTON,
        SolveStatus.FACE,
        SolveStatus.FALLBACK,
    )
    # the kernel's internal codes are never a public status, and they sort after FALLBACK
    # (the solver selects doubtful frames by status >= FALLBACK)
    for code in (_kernels.STATUS_CHECK, _kernels.STATUS_STRIP):
        assert code not in set(SolveStatus)
        assert code > SolveStatus.FALLBACK


def test_two_identical_muscles_split_equally():
    a_matrix = np.array([[[20.0, 20.0]]])  # one joint, N m at a = 1
    sol = solve_activations(a_matrix, np.array([[10.0]]))
    np.testing.assert_allclose(sol.activation, [[0.25, 0.25]], rtol=1e-11)
    assert sol.feasible.all()


def test_single_muscle_is_exact_and_p_independent():
    a_matrix = np.array([[[25.0]]])
    for p in (1.5, 2.0, 3.0):
        sol = solve_activations(a_matrix, np.array([[10.0]]), exponent=p)
        np.testing.assert_allclose(sol.activation, [[0.4]], rtol=1e-11)


def test_upper_bound_binds_for_the_strong_muscle():
    # p = 2: unconstrained a_i = nu A_i / 2 would give the 100 N m muscle a > 1
    a_matrix = np.array([[[100.0, 10.0]]])
    b = 105.0
    sol = solve_activations(a_matrix, np.array([[b]]))
    np.testing.assert_allclose(sol.activation, [[1.0, 0.5]], atol=1e-11)
    # analytic: free muscle a = 5 / 10; multiplier nu = 2 a / A = 0.1; slope 2 <= nu A = 10
    np.testing.assert_allclose(sol.multiplier, [[0.1]], rtol=1e-11)


def test_general_p_analytic_split():
    # minimize a1^p + a2^p, A1 a1 + A2 a2 = b: a_i ~ A_i^(1/(p-1))
    a_matrix = np.array([[[10.0, 20.0]]])
    for p in (1.5, 3.0):
        sol = solve_activations(a_matrix, np.array([[6.0]]), exponent=p)
        w = np.array([10.0, 20.0]) ** (1.0 / (p - 1.0))
        expected = 6.0 * w / (w @ np.array([10.0, 20.0]))
        np.testing.assert_allclose(sol.activation[0], expected, rtol=1e-10)


@settings(max_examples=25, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    p=st.sampled_from([1.5, 2.0, 3.0]),
    box=st.sampled_from([(0.0, 1.0), (0.02, 1.0), (0.0, 0.6)]),
    m=st.integers(1, 8),
)
def test_kkt_holds_on_feasible_batches(seed, p, box, m):
    """400 feasible frames per example (10,000 in all): KKT to 1e-9 relative."""
    lo, hi = box
    a_matrix, b = feasible_problem(seed, 400, m, lo=lo, hi=hi)
    sol = solve_activations(a_matrix, b, exponent=p, min_activation=lo, max_activation=hi)
    assert sol.feasible.all()
    np.testing.assert_allclose(sol.target, b, rtol=0, atol=1e-6)
    worst = _kkt_worst(a_matrix, sol, exponent=p, min_activation=lo, max_activation=hi)
    assert worst.max() <= KKT_RTOL


@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), p=st.sampled_from([1.5, 2.0, 3.0]))
def test_kkt_holds_on_projected_targets_of_infeasible_batches(seed, p):
    """Mixed batches: every frame (inside or projected) meets KKT for its own target."""
    a_matrix, b = random_problem(seed, 400)
    sol = solve_activations(a_matrix, b, exponent=p)
    assert (~sol.feasible).any() and sol.feasible.any()
    assert (_kkt_worst(a_matrix, sol, exponent=p) <= KKT_RTOL).all()
    # a frame is infeasible exactly when it was projected far enough
    assert np.array_equal(sol.feasible, sol.distance <= 1e-6)


@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), p=st.sampled_from([1.5, 2.0, 3.0]))
def test_kkt_holds_with_reserves(seed, p):
    a_matrix, b = random_problem(seed, 400, moment_scale=200.0)
    sol = solve_activations(a_matrix, b, exponent=p, reserve_gain=10.0)
    assert sol.feasible.all()
    assert np.array_equal(sol.target, b)
    worst = _kkt_worst(a_matrix, sol, exponent=p, reserve_gain=10.0)
    assert worst.max() <= KKT_RTOL


def test_kkt_residuals_detect_a_wrong_solution():
    a_matrix, b = feasible_problem(3, 50)
    sol = solve_activations(a_matrix, b)
    shifted = sol.activation.copy()
    shifted[:, 0] = np.clip(shifted[:, 0] + 0.01, 0.0, 1.0)
    res = kkt_residuals(a_matrix, sol.target, shifted, sol.multiplier)
    assert (res.worst > 1e-4).mean() > 0.5
    off = kkt_residuals(a_matrix, sol.target, sol.activation, sol.multiplier * 1.01)
    assert off.worst.max() > 1e-4


def test_zero_row_coordinate():
    # no muscle crosses the shoulder: feasible only with zero shoulder moment
    a_matrix = np.zeros((3, 2, 3))
    a_matrix[:, 1, :] = [30.0, 20.0, -25.0]
    b = np.array([[0.0, 20.0], [1e-9, 20.0], [1e-3, 20.0]])
    sol = solve_activations(a_matrix, b)
    one_joint = solve_activations(a_matrix[:1, 1:, :], b[:1, 1:])
    np.testing.assert_allclose(sol.activation[0], one_joint.activation[0], atol=1e-14)
    assert sol.feasible.tolist() == [True, True, False]
    np.testing.assert_allclose(sol.target[2], [0.0, 20.0], atol=1e-12)
    np.testing.assert_allclose(sol.activation[1:], sol.activation[[0, 0]], atol=1e-12)
    assert (_kkt_worst(a_matrix, sol) <= KKT_RTOL).all()


def test_parallel_generators_and_boundary_targets():
    # muscles 0 and 1 parallel (same direction, different size), muscle 2 elsewhere
    cols = np.array([[30.0, 60.0, 10.0], [10.0, 20.0, -40.0]])
    a_matrix = np.broadcast_to(cols, (6, 2, 3)).copy()
    b = np.array(
        [
            cols @ [1.0, 1.0, 1.0],  # vertex
            cols @ [1.0, 1.0, 0.0],  # vertex
            cols @ [0.5, 0.5, 1.0],  # on the edge spanned by the parallel pair
            cols @ [0.5, 0.5, 1.0] + 1e-12,  # a rounding outside the edge
            cols @ [0.5, 0.5, 1.0] + 5.0 * np.array([1.0, -3.0]) / np.sqrt(10.0),  # outward
            cols @ [0.2, 0.3, 0.4],  # interior
        ]
    )
    sol = solve_activations(a_matrix, b)
    assert sol.feasible.tolist() == [True, True, True, True, False, True]
    np.testing.assert_allclose(sol.activation[0], [1, 1, 1], atol=1e-12)
    np.testing.assert_allclose(sol.activation[1], [1, 1, 0], atol=1e-12)
    # edge: least cost split of 0.5 * 30 + 0.5 * 60 = 45 along the pair: a ~ A_i -> (0.3, 0.6)
    np.testing.assert_allclose(sol.activation[2], [0.3, 0.6, 1.0], atol=1e-9)
    np.testing.assert_allclose(sol.activation[3], [0.3, 0.6, 1.0], atol=1e-9)
    np.testing.assert_allclose(sol.activation[4], [0.3, 0.6, 1.0], atol=1e-9)
    np.testing.assert_allclose(sol.distance[4], 5.0, rtol=1e-12)
    assert (_kkt_worst(a_matrix, sol) <= KKT_RTOL).all()


def test_point_zonotope_and_zero_muscles():
    a_matrix = np.zeros((2, 2, 2))
    a_matrix[:, 0, 0] = 10.0
    sol = solve_activations(
        a_matrix, np.array([[5.0, 0.0], [6.0, 0.0]]), min_activation=0.5, max_activation=0.5
    )
    assert sol.feasible.tolist() == [True, False]
    np.testing.assert_array_equal(sol.activation, 0.5)
    free = solve_activations(a_matrix, np.array([[5.0, 0.0], [0.0, 0.0]]))
    # the muscle with no moment arm costs and gives nothing: it stays at the lower bound
    np.testing.assert_allclose(free.activation, [[0.5, 0.0], [0.0, 0.0]], atol=1e-14)


def test_deterministic_and_stacking_invariant():
    a_matrix, b = random_problem(11, 3000)
    first = solve_activations(a_matrix, b)
    again = solve_activations(a_matrix.copy(), b.copy())
    for name in ("activation", "multiplier", "target", "distance"):
        np.testing.assert_array_equal(getattr(first, name), getattr(again, name))
    # each frame alone, and a reordered stack, give bitwise the same answer
    order = np.random.default_rng(0).permutation(3000)
    shuffled = solve_activations(a_matrix[order], b[order])
    np.testing.assert_array_equal(shuffled.activation, first.activation[order])
    for t in (0, 17, 2999):
        alone = solve_activations(a_matrix[t : t + 1], b[t : t + 1])
        np.testing.assert_array_equal(alone.activation[0], first.activation[t])


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"exponent": 1.0}, "exponent"),
        ({"min_activation": 0.8, "max_activation": 0.2}, "min_activation"),
        ({"min_activation": -0.1}, "min_activation"),
        ({"reserve_gain": -1.0}, "reserve gain"),
        ({"reserve_gain": 0.0}, "reserve gain"),
        ({"feasibility_tol": -1.0}, "feasibility_tol"),
    ],
)
def test_bad_options_raise_input_error(kwargs, match):
    a_matrix, b = random_problem(0, 2)
    with pytest.raises(InputError, match=match):
        solve_activations(a_matrix, b, **kwargs)


def test_bad_arrays_raise_input_error():
    a_matrix, b = random_problem(0, 2)
    with pytest.raises(InputError, match="shape"):
        solve_activations(a_matrix, b[:1])
    with pytest.raises(InputError, match="k = 1 or 2"):
        solve_activations(np.zeros((2, 3, 4)), np.zeros((2, 3)))
    bad = b.copy()
    bad[0, 0] = np.nan
    with pytest.raises(InputError, match="NaN"):
        solve_activations(a_matrix, bad)


def test_threaded_blocks_give_bitwise_the_same_answer(monkeypatch):
    a_matrix, b = random_problem(12, 5000)
    one = solve_activations(a_matrix, b, exponent=3.0)
    monkeypatch.setattr(solver, "_PARALLEL_MIN_FRAMES", 1000)
    monkeypatch.setattr(_blocks.os, "sched_getaffinity", lambda _: {0, 1, 2}, raising=False)
    assert _blocks.frame_workers(5000, solver._PARALLEL_MIN_FRAMES) == 3
    threaded = solve_activations(a_matrix, b, exponent=3.0)
    for name in ("activation", "multiplier", "target", "distance", "status", "iterations"):
        np.testing.assert_array_equal(getattr(threaded, name), getattr(one, name))
