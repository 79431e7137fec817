"""The spline factorization cache: long grids kept within a byte budget, same values."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.interpolate import BSpline

from armrecruit.io.trajectory import Trajectory
from armrecruit.kinematics import spline
from armrecruit.kinematics.derivatives import compute_kinematics
from armrecruit.kinematics.spline import SplineFactors


def test_grids_past_ten_thousand_frames_are_kept_within_the_byte_budget() -> None:
    long_grid = np.arange(20_001) / 1000.0  # past the former 10,000-frame limit
    cache = SplineFactors()
    first = cache.get(long_grid)
    assert cache.get(long_grid.copy()) is first
    grid_bytes = first.nbytes  # the factorization; its times are the key's bytes
    assert grid_bytes > 2_000_000  # the LU band dominates: 16 rows of n + 4 doubles
    # a budget of one grid keeps only the latest grid; a smaller one keeps none
    one = SplineFactors(max_bytes=grid_bytes)
    kept = one.get(long_grid)
    assert one.get(long_grid) is kept
    one.get(long_grid + 1.0)
    assert one.get(long_grid) is not kept
    none = SplineFactors(max_bytes=grid_bytes - 1)
    assert none.get(long_grid) is not none.get(long_grid)
    # a grid longer than max_frames is factored without being kept (nor hashed)
    short = SplineFactors(max_frames=long_grid.size - 1)
    assert short.get(long_grid) is not short.get(long_grid)
    # clear forgets the entries and their bytes: the budget holds a grid again
    one.clear()
    again = one.get(long_grid)
    assert one.get(long_grid) is again


def test_a_cached_long_factorization_gives_the_bits_of_a_fresh_one(monkeypatch) -> None:
    n = 12_001
    time_s = np.arange(n) / 1000.0
    angles = np.column_stack([0.3 * np.sin(1.3 * time_s), 0.8 + 0.7 * np.sin(3.1 * time_s)])
    trajectory = Trajectory(time_s, angles, ("r_shoulder_elev", "r_elbow_flex"))
    for source in ("angles", "speeds"):
        monkeypatch.setattr(spline, "SPLINE_FACTORS", SplineFactors(max_frames=0))
        fresh = compute_kinematics(trajectory, accelerations_from=source)  # nothing kept
        monkeypatch.setattr(spline, "SPLINE_FACTORS", SplineFactors())
        compute_kinematics(trajectory, accelerations_from=source)  # fills the cache
        cached = compute_kinematics(trajectory, accelerations_from=source)
        assert len(spline.SPLINE_FACTORS._entries) == 1  # one grid, both splines of "speeds"
        for name in ("q_rad", "qd_rad_s", "qdd_rad_s2"):
            assert getattr(cached, name).tobytes() == getattr(fresh, name).tobytes(), name


@pytest.mark.parametrize("shape", [(40,), (40, 3)])
def test_evaluate_is_bsplines_call_bit_for_bit(shape: tuple[int, ...]) -> None:
    # _evaluate calls scipy's C evaluation directly: the same bits as BSpline.__call__, at
    # the knots, between them and at the ends, for 1-D and 2-D coefficients, degrees 5..3
    rng = np.random.default_rng(11)
    time_s = np.cumsum(rng.uniform(0.005, 0.02, shape[0]))
    values = rng.standard_normal(shape)
    spline_ = spline.natural_quintic_spline(time_s, values)
    at_s = np.concatenate([time_s, rng.uniform(time_s[0], time_s[-1], 57)])
    knots, coefficients, degree = spline_.t, spline_.c, 5
    for _ in range(3):
        ours = spline._evaluate(knots, coefficients, degree, at_s)
        theirs = BSpline(knots, coefficients, degree)(at_s)
        assert ours.shape == theirs.shape and ours.tobytes() == theirs.tobytes()
        knots, coefficients, degree = spline._derivative(knots, coefficients, degree)
