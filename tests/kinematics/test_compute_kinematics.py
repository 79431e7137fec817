"""compute_kinematics: the Trajectory -> Kinematics stage contract."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from armrecruit.errors import InputError
from armrecruit.io.trajectory import Trajectory, read_trajectory
from armrecruit.kinematics.derivatives import Kinematics, compute_kinematics

METHODS = ("spline", "finite-difference")
SOURCES = ("angles", "speeds")


def quadratic_trajectory(n: int = 61, fs_hz: float = 120.0) -> Trajectory:
    t = np.arange(n) / fs_hz
    q = np.column_stack([0.1 + 0.2 * t - 0.3 * t**2, 1.5 * t**2])
    return Trajectory(t, q, ("r_shoulder_elev", "r_elbow_flex"), source="quadratic")


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("source", SOURCES)
def test_quadratic_motion_is_differentiated_exactly(method: str, source: str) -> None:
    trajectory = quadratic_trajectory()
    t = trajectory.time_s
    kin = compute_kinematics(trajectory, derivatives=method, accelerations_from=source)
    assert isinstance(kin, Kinematics)
    assert kin.names == trajectory.names
    np.testing.assert_array_equal(kin.time_s, t)
    np.testing.assert_array_equal(kin.q_rad, trajectory.angles_rad)
    np.testing.assert_allclose(kin.qd_rad_s, np.column_stack([0.2 - 0.6 * t, 3.0 * t]), atol=1e-8)
    np.testing.assert_allclose(kin.qdd_rad_s2, np.broadcast_to([-0.6, 3.0], (t.size, 2)), atol=1e-6)


@pytest.mark.parametrize("method", METHODS)
def test_lowpass_keeps_original_frames_and_slow_motion(method: str) -> None:
    # 0.5 Hz motion through a 6 Hz cutoff: double-pass gain 1 - 2e-9, so the filtered
    # derivatives stay at the analytic ones up to the differentiation error
    t = np.arange(121) / 120.0
    omega = 2 * np.pi * 0.5
    trajectory = Trajectory(t, np.sin(omega * t)[:, np.newaxis], ("q",))
    kin = compute_kinematics(trajectory, lowpass_hz=6.0, derivatives=method)
    assert kin.time_s.shape == (121,) and kin.q_rad.shape == (121, 1)
    np.testing.assert_array_equal(kin.time_s, t)
    np.testing.assert_allclose(kin.q_rad[:, 0], np.sin(omega * t), atol=1e-4)
    np.testing.assert_allclose(kin.qd_rad_s[:, 0], omega * np.cos(omega * t), atol=2e-3)
    np.testing.assert_allclose(kin.qdd_rad_s2[:, 0], -(omega**2) * np.sin(omega * t), atol=5e-2)


def test_lowpass_removes_noise() -> None:
    t = np.arange(241) / 120.0
    clean = 0.5 * (1 - np.cos(np.pi * t))
    noisy = clean + 1e-3 * np.random.default_rng(5).standard_normal(t.size)
    trajectory = Trajectory(t, noisy[:, np.newaxis], ("q",))
    raw = compute_kinematics(trajectory)
    filtered = compute_kinematics(trajectory, lowpass_hz=6.0)
    truth = 0.5 * np.pi**2 * np.cos(np.pi * t)
    assert (
        np.abs(filtered.qdd_rad_s2[:, 0] - truth).max()
        < 0.05 * np.abs(raw.qdd_rad_s2[:, 0] - truth).max()
    )


@pytest.mark.parametrize(
    ("n", "kwargs", "fragment"),
    [
        (5, {}, "at least 6 frames for a quintic spline"),
        (2, {"derivatives": "finite-difference"}, "at least 3 frames"),
        (5, {"derivatives": "finite-difference", "lowpass_hz": 6.0}, "at least 6 frames"),
        (30, {"lowpass_hz": 60.0}, "Nyquist frequency 60 Hz"),
        (30, {"derivatives": "splines"}, "expected derivatives 'spline'"),
        (30, {"accelerations_from": "velocity"}, "expected accelerations_from"),
    ],
)
def test_refuses_bad_requests(n: int, kwargs: dict, fragment: str) -> None:
    with pytest.raises(InputError, match=fragment):
        compute_kinematics(quadratic_trajectory(n), **kwargs)


def test_lowpass_needs_uniform_sampling_and_names_the_gap() -> None:
    t = np.delete(np.arange(60) / 120.0, 30)
    trajectory = Trajectory(t, np.zeros((t.size, 1)), ("q",))
    compute_kinematics(trajectory)  # the spline alone accepts uneven time
    with pytest.raises(InputError, match=r"from t = 0\.241667 s to 0\.258333 s"):
        compute_kinematics(trajectory, lowpass_hz=6.0)


def test_kinematics_is_validated_and_read_only() -> None:
    t = np.arange(3.0)
    kin = Kinematics(t, np.zeros((3, 1)), np.zeros((3, 1)), np.zeros((3, 1)), ("q",))
    with pytest.raises(ValueError, match="read-only"):
        kin.qdd_rad_s2[0, 0] = 1.0
    with pytest.raises(InputError, match=r"qd_rad_s of shape \(3, 1\)"):
        Kinematics(t, np.zeros((3, 1)), np.zeros((3, 2)), np.zeros((3, 1)), ("q",))
    with pytest.raises(InputError, match="finite qdd_rad_s2"):
        Kinematics(t, np.zeros((3, 1)), np.zeros((3, 1)), np.full((3, 1), np.nan), ("q",))


@pytest.mark.opensim
def test_filtered_kinematics_match_opensim_processing(
    arm26_motion: Path, opensim_quiet, opensim_storage
) -> None:
    """Ours vs InverseDynamicsTool's processing: pad, lowpassIIR(6), GCVSplineSet, radians.

    Measured (OpenSim 4.6) over all 121 frames: 7.3e-6 rad, 4.7e-4 rad/s, 1.9e-2 rad/s^2
    (0.2 % of the 8.5 rad/s^2 peak), largest at the last frames: the filter's start-up
    difference (test_lowpass_filter) differentiated twice at h = 1/120 s. For frames 20 or
    more from either end: 4.4e-7 rad, 2.4e-5 rad/s, 8.3e-4 rad/s^2. Bounds: measured with
    ~50 % margin.
    """
    opensim = opensim_quiet
    trajectory = read_trajectory(arm26_motion)
    t = trajectory.time_s
    gcv = opensim.GCVSplineSet(5, opensim_storage(cutoff_hz=6.0, radians=True), 0.0)

    def theirs(order: int) -> np.ndarray:
        return np.array([[gcv.evaluate(j, order, float(ti)) for j in range(2)] for ti in t])

    ours = compute_kinematics(trajectory, lowpass_hz=6.0)
    for field, order, bound, inner_bound in (
        ("q_rad", 0, 1.1e-5, 7e-7),
        ("qd_rad_s", 1, 7e-4, 4e-5),
        ("qdd_rad_s2", 2, 3e-2, 1.3e-3),
    ):
        error = np.max(np.abs(getattr(ours, field) - theirs(order)), axis=1)
        assert error.max() < bound, (field, error.max())
        assert error[20:-20].max() < inner_bound, (field, error[20:-20].max())
    # unfiltered they agree to round-off, so the gap above is the filter's start-up alone
    unfiltered = compute_kinematics(trajectory)
    gcv = opensim.GCVSplineSet(5, opensim_storage(radians=True), 0.0)
    np.testing.assert_allclose(unfiltered.qdd_rad_s2, theirs(2), rtol=0, atol=1e-8)
