"""Cross-checks against independent library solvers (scipy SLSQP, HiGHS linprog, BVLS).

Tolerances: activations agree to 1e-6 (SLSQP run with ftol 1e-14 reaches ~1e-8 on these
7-variable problems); the distance to the achievable set is bracketed by HiGHS's L1
distance, to HiGHS's 1e-7 primal tolerance, and feasibility flags agree where that
tolerance cannot decide them.
"""

from __future__ import annotations

import numpy as np
from scipy import sparse
from scipy.optimize import linprog, lsq_linear, minimize

from armrecruit.optimization.solver import solve_activations

from ._instances import feasible_problem, near_boundary_problem, random_problem

ACT_TOL = 1e-6


def _slsqp(a_matrix, b, p, lo=0.0, hi=1.0, gain=None):
    """min sum a^p (+ sum |u|^p) s.t. A a + T u = b, box, from the box midpoint."""
    k, m = a_matrix.shape
    nr = 0 if gain is None else k

    def full(x):
        return a_matrix @ x[:m] + (gain * x[m:] if nr else 0.0)

    jac_eq = np.hstack([a_matrix, gain * np.eye(k)]) if nr else a_matrix
    res = minimize(
        lambda x: np.sum(np.abs(x) ** p),
        np.r_[np.full(m, 0.5 * (lo + hi)), np.zeros(nr)],
        jac=lambda x: p * np.abs(x) ** (p - 1) * np.sign(x),
        constraints=[{"type": "eq", "fun": lambda x: full(x) - b, "jac": lambda x: jac_eq}],
        bounds=[(lo, hi)] * m + [(None, None)] * nr,
        method="SLSQP",
        options={"ftol": 1e-13, "maxiter": 300},
    )
    return res.x, bool(res.success)


def _check_against(x, ok, ours, a_matrix, b, p, gain):
    """Compare with SLSQP; where SLSQP stopped short, ours must be no costlier than its point.

    SLSQP often ends with "positive directional derivative in line search" (its precision
    limit) a few 1e-6 from the optimum; the problem is strictly convex, so any feasible point
    costs at least the optimum: ours must cost no more, and lie within 1e-4 of it.
    """
    if ok:
        # reserves are not bounded by 1: compare them relatively as well
        np.testing.assert_allclose(ours, x, rtol=ACT_TOL, atol=ACT_TOL)
        return 0
    m = a_matrix.shape[1]
    produced = a_matrix @ x[:m] + (gain * x[m:] if gain is not None else 0.0)
    if np.abs(produced - b).max() <= 1e-8:
        cost = np.sum(np.abs(x) ** p)
        assert np.sum(np.abs(ours) ** p) <= cost * (1.0 + 1e-9) + 1e-12  # slack: 1e-8 N m
        np.testing.assert_allclose(ours, x, rtol=1e-4, atol=1e-4)
    return 1


def _compare(a_matrix, b, p, sol, gain=None, count=None, stall_fraction=0.05):
    gave_up = 0
    n = len(b) if count is None else count
    for t in range(n):
        x, ok = _slsqp(a_matrix[t], b[t], p, gain=gain)
        ours = sol.activation[t] if gain is None else np.r_[sol.activation[t], sol.reserve[t]]
        gave_up += _check_against(x, ok, ours, a_matrix[t], b[t], p, gain)
    assert gave_up <= stall_fraction * n  # SLSQP's own stalls stay a minority


def test_feasible_optimum_matches_slsqp_p2():
    a_matrix, b = feasible_problem(101, 1500)
    sol = solve_activations(a_matrix, b)
    _compare(a_matrix, b, 2.0, sol)


def test_feasible_optimum_matches_slsqp_p3_p15():
    for p, seed in ((3.0, 102), (1.5, 103)):
        a_matrix, b = feasible_problem(seed, 300)
        sol = solve_activations(a_matrix, b, exponent=p)
        _compare(a_matrix, b, p, sol)


def test_reserves_match_slsqp_with_reserve_variables():
    a_matrix, b = random_problem(104, 400, moment_scale=150.0)
    for p in (2.0, 3.0):
        sol = solve_activations(a_matrix, b, exponent=p, reserve_gain=20.0)
        assert sol.feasible.all()
        # reserve costs reach 1e2-1e3 and SLSQP stalls on most of them: cost check there
        _compare(a_matrix, b, p, sol, gain=20.0, count=200, stall_fraction=0.8)


def test_infeasible_least_violation_matches_bvls_and_slsqp():
    a_matrix, b = random_problem(105, 1500)
    sol = solve_activations(a_matrix, b)
    infeasible = np.flatnonzero(~sol.feasible)
    assert len(infeasible) > 500
    nearest = {}
    for t in infeasible:
        ls = lsq_linear(a_matrix[t], b[t], bounds=(0.0, 1.0), method="bvls", tol=1e-14)
        nearest[t] = a_matrix[t] @ ls.x  # unique: projection on a convex set
        np.testing.assert_allclose(sol.target[t], nearest[t], rtol=0, atol=1e-8)
        np.testing.assert_allclose(
            sol.distance[t], np.linalg.norm(b[t] - nearest[t]), rtol=1e-9, atol=1e-9
        )
    # least cost among the activations reaching that moment: SLSQP on the reference target
    gave_up = 0
    for t in infeasible[:300]:
        x, ok = _slsqp(a_matrix[t], nearest[t], 2.0)
        gave_up += _check_against(x, ok, sol.activation[t], a_matrix[t], nearest[t], 2.0, None)
    assert gave_up <= 30


def _least_l1_violation(a_matrix, b):
    """``min_{0 <= a <= 1} |b_t - A_t a|_1`` of every frame, from one HiGHS LP.

    The frames' problems ``min 1 . (s+ + s-)  s.t.  A_t a_t + s+ - s- = b_t, 0 <= a <= 1,
    s >= 0`` share no variable, so their sum, one block-diagonal LP, is minimized exactly
    when each is: one call instead of one per frame (0.26 s against 9.3 s for 3,000 frames).
    """
    n, k, m = a_matrix.shape
    nv = m + 2 * k  # a, s+, s- of one frame
    row = np.arange(n * k)
    frame, coord = row // k, row % k
    a_cols = (frame[:, None] * nv + np.arange(m)).ravel()
    matrix = sparse.csr_array(
        (
            np.r_[a_matrix.reshape(n * k, m).ravel(), np.ones(n * k), -np.ones(n * k)],
            (np.r_[np.repeat(row, m), row, row], np.r_[a_cols, frame * nv + m + coord,
                                                       frame * nv + m + k + coord]),
        ),
        shape=(n * k, n * nv),
    )  # fmt: skip
    upper = np.tile(np.r_[np.ones(m), np.full(2 * k, np.inf)], n)
    res = linprog(
        np.tile(np.r_[np.zeros(m), np.ones(2 * k)], n), A_eq=matrix, b_eq=b.ravel(),
        bounds=np.c_[np.zeros(n * nv), upper], method="highs",
    )  # fmt: skip
    assert res.status == 0, res.message
    return res.x.reshape(n, nv)[:, m:].sum(axis=1)


def test_distances_and_feasibility_flags_match_linprog():
    # about half out of reach, and targets 1e-7-1e-3 N m inside a vertex
    a_out, b_out = random_problem(106, 3000)
    a_near, b_near = near_boundary_problem(108, 500)
    a_matrix, b = np.concatenate([a_out, a_near]), np.concatenate([b_out, b_near])
    sol = solve_activations(a_matrix, b)
    l1 = _least_l1_violation(a_matrix, b)
    # |v|_2 <= |v|_1 <= sqrt(2) |v|_2 in the plane, at each norm's nearest point, so the L1
    # distance brackets ours, to HiGHS's tolerance: 1e-7 on each bound and row, i.e. up to
    # 1e-7 (sum |A| + 2) N m on the moments (<= 6e-5 N m here)
    slack = 1e-7 * (np.abs(a_matrix).sum(axis=(1, 2)) + 2.0)
    assert (l1 >= sol.distance - slack).all()
    assert (l1 <= np.sqrt(2.0) * sol.distance + slack).all()
    # so the flags agree outside HiGHS's tolerance: every frame we place inside (distance
    # 0) is LP-feasible, every one we place >= 1e-3 N m out is LP-infeasible
    assert (sol.distance == 0.0).sum() > 1500
    assert (sol.distance >= 1e-3).sum() > 1000
    assert sol.feasible[3000:].all()


def test_boundary_feasibility_is_exact_on_vertices():
    # b at a vertex of the zonotope (every muscle at a bound) is feasible, and LP agrees
    a_matrix, _ = random_problem(107, 500)
    rng = np.random.default_rng(1)
    a0 = rng.integers(0, 2, size=(500, 7)).astype(float)
    b = np.einsum("nkm,nm->nk", a_matrix, a0)
    sol = solve_activations(a_matrix, b)
    assert sol.feasible.all()
    assert sol.distance.max() <= 1e-12
