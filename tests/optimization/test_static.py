"""Tests of solve_static_optimization: force composition, flags, deficits, validation."""

from __future__ import annotations

import numpy as np
import pytest

from armrecruit.errors import InputError
from armrecruit.optimization.static import (
    StaticOptimizationResult,
    solve_static_optimization,
)

MUSCLES = ("flexor", "extensor", "biarticular")
COORDS = ("shoulder", "elbow")


def _arm(n: int, seed: int = 0):
    rng = np.random.default_rng(seed)
    r = np.broadcast_to(np.array([[0.0, 0.0, 0.03], [0.04, -0.02, 0.03]]), (n, 2, 3)) * rng.uniform(
        0.8, 1.2, (n, 2, 3)
    )
    active = rng.uniform(300.0, 1000.0, (n, 3))
    passive = rng.uniform(0.0, 20.0, (n, 3))
    return r, active, passive


def _solve(r, fa, fp, m, **kw):
    return solve_static_optimization(
        r, fa, fp, m, muscle_names=MUSCLES, coordinate_names=COORDS, **kw
    )


def test_result_fields_and_moment_balance():
    r, fa, fp = _arm(200)
    a0 = np.random.default_rng(1).uniform(0.0, 1.0, (200, 3))
    moment = np.einsum("nkm,nm->nk", r, a0 * fa + fp)
    res = _solve(r, fa, fp, moment)
    assert isinstance(res, StaticOptimizationResult)
    assert res.feasible.all()
    np.testing.assert_allclose(res.muscle_force_n, res.activation * fa + fp, rtol=1e-15)
    achieved = np.einsum("nkm,nm->nk", r, res.muscle_force_n)
    np.testing.assert_allclose(achieved, moment, atol=1e-9)
    assert res.max_residual_n_m.max() <= 1e-9
    np.testing.assert_array_equal(res.moment_deficit_n_m, 0.0)
    np.testing.assert_array_equal(res.reserve_n_m, 0.0)
    assert res.muscle_names == MUSCLES and res.coordinate_names == COORDS
    assert res.converged.shape == (200,) and res.converged.dtype == bool
    assert res.converged.all()


def test_passive_force_enters_as_a_fixed_term():
    # the passive moment alone meets the target: no activation needed
    r, fa, fp = _arm(5)
    moment = np.einsum("nkm,nm->nk", r, fp)
    res = _solve(r, fa, fp, moment)
    np.testing.assert_allclose(res.activation, 0.0, atol=1e-12)


def test_infeasible_frames_report_deficit_and_saturation():
    r, fa, fp = _arm(3)
    strongest = np.einsum("nkm,nm->nk", r, np.array([1.0, 0.0, 1.0]) * fa + fp)
    moment = strongest + np.array([[0.0, 5.0], [0.0, 0.0], [0.0, 50.0]])
    res = _solve(r, fa, fp, moment)
    assert res.feasible.tolist() == [False, True, False]
    achieved = np.einsum("nkm,nm->nk", r, res.muscle_force_n)
    np.testing.assert_allclose(res.moment_deficit_n_m[[0, 2]], (moment - achieved)[[0, 2]])
    assert np.all(np.linalg.norm(res.moment_deficit_n_m[[0, 2]], axis=1) > 1.0)
    np.testing.assert_array_equal(res.moment_deficit_n_m[1], 0.0)
    assert res.at_upper_bound[1].tolist() == [True, False, True]
    np.testing.assert_allclose(res.max_residual_n_m, np.abs(achieved - moment).max(axis=1))


def test_reserves_make_every_frame_feasible():
    r, fa, fp = _arm(50)
    moment = np.random.default_rng(2).normal(0.0, 200.0, (50, 2))
    res = _solve(r, fa, fp, moment, reserves_n_m=10.0)
    assert res.feasible.all()
    achieved = np.einsum("nkm,nm->nk", r, res.muscle_force_n) + res.reserve_n_m
    np.testing.assert_allclose(achieved, moment, atol=1e-8)
    assert np.abs(res.reserve_n_m).max() > 1.0


def test_stacked_load_cases_equal_separate_solves():
    r, fa, fp = _arm(100)
    m1 = np.einsum("nkm,nm->nk", r, 0.3 * fa)
    m2 = m1 * 3.0
    both = _solve(
        np.concatenate([r, r]), np.concatenate([fa, fa]), np.concatenate([fp, fp]),
        np.concatenate([m1, m2]),
    )  # fmt: skip
    np.testing.assert_array_equal(both.activation[:100], _solve(r, fa, fp, m1).activation)
    np.testing.assert_array_equal(both.activation[100:], _solve(r, fa, fp, m2).activation)


@pytest.mark.parametrize(
    ("change", "match"),
    [
        ({"exponent": 0.5}, "exponent"),
        ({"min_activation": 0.9, "max_activation": 0.1}, "min_activation"),
        ({"reserves_n_m": -1.0}, "reserve"),
    ],
)
def test_bad_options(change, match):
    r, fa, fp = _arm(2)
    with pytest.raises(InputError, match=match):
        _solve(r, fa, fp, np.zeros((2, 2)), **change)


def test_bad_arrays():
    r, fa, fp = _arm(2)
    with pytest.raises(InputError, match="active_force_n"):
        _solve(r, fa[:1], fp, np.zeros((2, 2)))
    with pytest.raises(InputError, match="joint_moment_n_m"):
        _solve(r, fa, fp, np.zeros((2, 3)))
    with pytest.raises(InputError, match="axes"):
        _solve(r[0], fa, fp, np.zeros((2, 2)))
    with pytest.raises(InputError, match="1 or 2 coordinates"):
        _solve(np.concatenate([r, r[:, :1]], axis=1), fa, fp, np.zeros((2, 3)))
    with pytest.raises(InputError, match="NaN"):
        _solve(r, fa, fp, np.full((2, 2), np.nan))
    with pytest.raises(InputError, match="names"):
        solve_static_optimization(
            r, fa, fp, np.zeros((2, 2)), muscle_names=("a",), coordinate_names=COORDS
        )
