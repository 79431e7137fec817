"""Unit tests of the arm26 geometry surrogate (no OpenSim needed)."""

from __future__ import annotations

from importlib import resources

import numpy as np
import pytest

from armrecruit.errors import InputError, RangeWarning
from armrecruit.muscles.arm26_surrogate import ARM26_MUSCLE_NAMES, Arm26SurrogateGeometry
from armrecruit.muscles.geometry import COORDINATE_NAMES, GeometryState, MuscleGeometry

SHOULDER, ELBOW = 0, 1
TRIlong, TRIlat, TRImed, BIClong, BICshort, BRA = range(6)


@pytest.fixture(scope="module")
def geometry() -> Arm26SurrogateGeometry:
    return Arm26SurrogateGeometry.from_package_data()


def _poses(n: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    low, high = np.radians([-90.0, 0.0]), np.radians([180.0, 130.0])
    return low + (high - low) * rng.random((n, 2))


def test_package_data_is_cached_and_named(geometry: Arm26SurrogateGeometry) -> None:
    assert Arm26SurrogateGeometry.from_package_data() is geometry
    assert isinstance(geometry, MuscleGeometry)
    assert geometry.muscle_names == ARM26_MUSCLE_NAMES
    assert geometry.coordinate_names == COORDINATE_NAMES
    np.testing.assert_allclose(np.degrees(geometry.q_min_rad), [-90.0, 0.0], atol=1e-6)
    np.testing.assert_allclose(np.degrees(geometry.q_max_rad), [180.0, 130.0], atol=1e-6)


def test_shapes_and_finite(geometry: Arm26SurrogateGeometry) -> None:
    q = _poses(50)
    state = geometry.evaluate(q, np.ones_like(q))
    assert isinstance(state, GeometryState)
    assert state.length_m.shape == (50, 6)
    assert state.lengthening_speed_m_s.shape == (50, 6)
    assert state.moment_arm_m.shape == (50, 2, 6)
    assert np.all(np.isfinite(state.moment_arm_m))
    # arm26's muscle-tendon lengths are 0.1-0.5 m.
    assert np.all((state.length_m > 0.1) & (state.length_m < 0.5))


def test_moment_arm_signs_at_the_elbow(geometry: Arm26SurrogateGeometry) -> None:
    q = np.column_stack([np.zeros(27), np.radians(np.linspace(0.0, 130.0, 27))])
    arm = geometry.evaluate(q, np.zeros_like(q)).moment_arm_m[:, ELBOW]
    assert np.all(arm[:, [BIClong, BICshort, BRA]] > 0.0)
    assert np.all(arm[:, [TRIlong, TRIlat, TRImed]] < 0.0)


def test_single_joint_muscles_have_no_shoulder_moment_arm(
    geometry: Arm26SurrogateGeometry,
) -> None:
    q = _poses(200, seed=3)
    arm = geometry.evaluate(q, np.zeros_like(q)).moment_arm_m
    np.testing.assert_allclose(arm[:, SHOULDER, [TRIlat, TRImed, BRA]], 0.0, atol=1e-9)


def test_default_speed_is_minus_moment_arm_times_qd(geometry: Arm26SurrogateGeometry) -> None:
    q = _poses(100, seed=4)
    qd = np.random.default_rng(4).normal(0.0, 2.0, q.shape)
    state = geometry.evaluate(q, qd)
    expected = -np.einsum("nkm,nk->nm", state.moment_arm_m, qd)
    np.testing.assert_allclose(state.lengthening_speed_m_s, expected, rtol=1e-12, atol=1e-15)


def test_length_gradient_speed_is_the_derivative_of_length() -> None:
    # Central differences of the length fit, away from the wrap breaks (which lie in the
    # shoulder angle only: a step across one is not a derivative).
    source = resources.files("armrecruit.muscles").joinpath("data", "arm26_geometry.npz")
    with resources.as_file(source) as path:
        geometry = Arm26SurrogateGeometry.from_npz(path, speed_from="length_gradient")
    rng = np.random.default_rng(5)
    q = np.column_stack([rng.uniform(-0.5, 0.5, 100), rng.uniform(0.2, 2.0, 100)])
    qd = rng.normal(0.0, 2.0, q.shape)
    state = geometry.evaluate(q, qd)
    h = 1e-6
    plus = geometry.evaluate(q + h * qd, qd).length_m
    minus = geometry.evaluate(q - h * qd, qd).length_m
    np.testing.assert_allclose(state.lengthening_speed_m_s, (plus - minus) / (2 * h), atol=1e-7)


def test_non_wrapping_moment_arms_equal_minus_length_gradient(
    geometry: Arm26SurrogateGeometry,
) -> None:
    # For paths without wrapping OpenSim's computeMomentArm equals -dL/dq; the separate
    # fits must agree to well within the 0.3 mm RMS goal.
    q = _poses(500, seed=7)
    arm = geometry.evaluate(q, np.zeros_like(q)).moment_arm_m
    gradient = geometry.length_gradient(q)
    for muscle in (TRIlat, TRImed, BICshort, BRA):
        np.testing.assert_allclose(-gradient[:, :, muscle], arm[:, :, muscle], atol=2e-4)


def test_smooth_in_the_elbow_angle(geometry: Arm26SurrogateGeometry) -> None:
    q = np.column_stack([np.full(1301, 0.3), np.radians(np.linspace(0.0, 130.0, 1301))])
    arm = geometry.evaluate(q, np.zeros_like(q)).moment_arm_m[:, ELBOW]
    # Moment arms change by < 0.1 mm per 0.1 deg step (no jumps or ripples).
    assert np.max(np.abs(np.diff(arm, axis=0))) < 1e-4


def test_outside_range_is_clipped_with_a_warning(geometry: Arm26SurrogateGeometry) -> None:
    q = np.array([[0.0, 0.5], [0.0, -0.1], [3.5, 0.5]])
    with pytest.warns(RangeWarning, match=r"2 frames outside \(frames 1, 2\)"):
        state = geometry.evaluate(q, np.zeros_like(q))
    edge = np.array([[0.0, 0.0], [geometry.q_max_rad[0], 0.5]])
    inside = geometry.evaluate(edge, np.zeros((2, 2)))
    np.testing.assert_allclose(state.length_m[1:], inside.length_m)


def test_bad_shapes_raise(geometry: Arm26SurrogateGeometry) -> None:
    with pytest.raises(InputError):
        geometry.evaluate(np.zeros((4, 3)), np.zeros((4, 3)))
    with pytest.raises(InputError):
        geometry.evaluate(np.zeros((4, 2)), np.zeros((5, 2)))


def test_a_large_batch_equals_its_parts(geometry: Arm26SurrogateGeometry) -> None:
    # frames are independent: one vectorized call equals the same frames in pieces (speed is
    # measured by benchmarks/bench_analyze.py, never asserted here)
    q = _poses(100_000, seed=11)
    qd = np.ones_like(q)
    whole = geometry.evaluate(q, qd)
    assert whole.length_m.shape == (100_000, 6)
    parts = [geometry.evaluate(q[i : i + 7], qd[i : i + 7]) for i in (0, 50_000, 99_993)]
    for part, start in zip(parts, (0, 50_000, 99_993), strict=True):
        np.testing.assert_array_equal(part.length_m, whole.length_m[start : start + 7])
        np.testing.assert_array_equal(part.moment_arm_m, whole.moment_arm_m[start : start + 7])
