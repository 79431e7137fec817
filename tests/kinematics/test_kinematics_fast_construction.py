"""compute_kinematics' cached grid and copy-free Kinematics give what the plain path gives."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from armrecruit.errors import InputError
from armrecruit.io.trajectory import Trajectory
from armrecruit.kinematics import derivatives
from armrecruit.kinematics.derivatives import Kinematics, compute_kinematics
from armrecruit.kinematics.filter import pad_odd_reflection, uniform_sample_rate_hz


def _motion(n: int = 121, seed: int = 0) -> Trajectory:
    rng = np.random.default_rng(seed)
    t = np.arange(n) / 120.0
    q = np.column_stack([0.3 * np.sin(2.0 * t), 0.8 + 0.7 * np.sin(3.0 * t)])
    return Trajectory(t, q + 1e-3 * rng.standard_normal(q.shape), ("a", "b"))


def test_lowpass_grid_equals_the_public_functions() -> None:
    time_s = _motion(n=57).time_s
    for _ in range(2):  # built, then looked up
        rate, padded = derivatives._lowpass_grid(time_s)
        assert rate == uniform_sample_rate_hz(time_s)
        assert padded.tobytes() == pad_odd_reflection(time_s, time_s.size // 2).tobytes()
        assert not padded.flags.writeable


def test_a_grid_that_fails_is_refused_every_time() -> None:
    time_s = np.r_[np.arange(20) / 120.0, 1.0]  # a gap: not uniform
    for _ in range(2):
        with pytest.raises(InputError, match="uniform sampling"):
            derivatives._lowpass_grid(time_s)


def test_large_grids_are_not_cached(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(derivatives, "_GRID_CACHE_MAX_FRAMES", 10)
    before = len(derivatives._GRIDS)
    derivatives._lowpass_grid(_motion(n=31).time_s)
    assert len(derivatives._GRIDS) == before


@pytest.mark.parametrize("lowpass_hz", [None, 6.0])
@pytest.mark.parametrize("method", ["spline", "finite-difference"])
@pytest.mark.parametrize("source", ["angles", "speeds"])
def test_kinematics_equal_the_validating_constructor(
    lowpass_hz: float | None, method: str, source: str
) -> None:
    trajectory = _motion()
    kin = compute_kinematics(
        trajectory, lowpass_hz=lowpass_hz, derivatives=method, accelerations_from=source
    )
    checked = Kinematics(kin.time_s, kin.q_rad, kin.qd_rad_s, kin.qdd_rad_s2, kin.names)
    for key in ("time_s", "q_rad", "qd_rad_s", "qdd_rad_s2"):
        ours, theirs = getattr(kin, key), getattr(checked, key)
        assert ours.tobytes() == theirs.tobytes() and ours.shape == theirs.shape
        assert ours.flags.c_contiguous and not ours.flags.writeable
    assert kin.names == checked.names == ("a", "b")


def test_a_writable_time_array_is_copied() -> None:
    trajectory = _motion()
    time_s = np.array(trajectory.time_s)  # writable, as a duck-typed trajectory may hold
    duck = SimpleNamespace(time_s=time_s, angles_rad=trajectory.angles_rad, names=("a", "b"))
    kin = compute_kinematics(duck)  # type: ignore[arg-type]
    assert kin.time_s is not time_s and not kin.time_s.flags.writeable
    time_s[0] = -1.0
    assert kin.time_s[0] == 0.0


def test_non_finite_derivatives_are_refused_with_the_usual_message() -> None:
    trajectory = _motion()
    huge = Trajectory(trajectory.time_s, trajectory.angles_rad * 1e306, ("a", "b"))
    with pytest.raises(InputError, match="expected finite"):
        compute_kinematics(huge)
