"""Rigid-tendon force capacity: equations, degenerate lengths, options, and OpenSim."""

from __future__ import annotations

import math

import numpy as np
import pytest

from armrecruit.errors import InputError
from armrecruit.muscles.force import ForceCapacity, minimum_fiber_length_m, muscle_capacity
from armrecruit.muscles.geometry import GeometryState
from armrecruit.muscles.parameters import arm26_parameters

PARAMETERS = arm26_parameters()
NAMES = tuple(p.name for p in PARAMETERS)


def _state(length_m: np.ndarray, speed_m_s: np.ndarray) -> GeometryState:
    n = length_m.shape[0]
    return GeometryState(
        length_m,
        speed_m_s,
        np.zeros((n, 2, len(NAMES))),
        NAMES,
        ("r_shoulder_elev", "r_elbow_flex"),
    )


def _optimal_lengths_m() -> np.ndarray:
    # L_mt at which each fiber sits at l_opt: l_ts + l_opt cos(alpha0)
    return np.array(
        [
            p.tendon_slack_length_m
            + p.optimal_fiber_length_m * math.cos(p.pennation_at_optimal_rad)
            for p in PARAMETERS
        ]
    )


def test_isometric_at_optimal_length_gives_f0_cos_alpha0() -> None:
    length = _optimal_lengths_m()[None, :]
    capacity = muscle_capacity(PARAMETERS, _state(length, np.zeros_like(length)))
    assert isinstance(capacity, ForceCapacity)
    f0 = np.array([p.max_isometric_force_n for p in PARAMETERS])
    alpha0 = np.array([p.pennation_at_optimal_rad for p in PARAMETERS])
    np.testing.assert_allclose(
        capacity.fiber_length_m[0], [p.optimal_fiber_length_m for p in PARAMETERS], rtol=1e-12
    )
    np.testing.assert_allclose(capacity.pennation_rad[0], alpha0, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(capacity.active_force_n[0], f0 * np.cos(alpha0), rtol=1e-12)
    np.testing.assert_allclose(capacity.passive_force_n[0], 0.0, atol=1e-9)


def test_fiber_velocity_and_force_velocity() -> None:
    length = np.repeat(_optimal_lengths_m()[None, :], 3, axis=0)
    vmax = np.array([p.max_contraction_velocity_m_s for p in PARAMETERS])
    cos_alpha0 = np.cos([p.pennation_at_optimal_rad for p in PARAMETERS])
    # shortening at vmax along the fiber -> no force; lengthening -> more than isometric
    speed = np.vstack([-vmax / cos_alpha0, np.zeros_like(vmax), 0.1 * vmax])
    capacity = muscle_capacity(PARAMETERS, _state(length, speed))
    np.testing.assert_allclose(capacity.fiber_velocity_m_s[0], -vmax, rtol=1e-12)
    np.testing.assert_allclose(capacity.active_force_n[0], 0.0, atol=1e-9)
    assert np.all(capacity.active_force_n[2] > capacity.active_force_n[1])


def test_passive_switch_and_ideal() -> None:
    length = (
        _optimal_lengths_m() + 0.3 * np.array([p.optimal_fiber_length_m for p in PARAMETERS])
    )[None, :]
    state = _state(length, np.full_like(length, -0.2))
    with_passive = muscle_capacity(PARAMETERS, state)
    without = muscle_capacity(PARAMETERS, state, passive=False)
    ideal = muscle_capacity(PARAMETERS, state, ideal=True)
    assert np.all(with_passive.passive_force_n > 0)
    np.testing.assert_array_equal(without.passive_force_n, 0.0)
    np.testing.assert_array_equal(without.active_force_n, with_passive.active_force_n)
    np.testing.assert_array_equal(
        ideal.active_force_n[0], [p.max_isometric_force_n for p in PARAMETERS]
    )
    np.testing.assert_array_equal(ideal.passive_force_n, 0.0)
    np.testing.assert_allclose(
        with_passive.force_n(np.full((1, 6), 0.5)),
        0.5 * with_passive.active_force_n + with_passive.passive_force_n,
    )


def test_degenerate_lengths_floor_the_fiber_and_give_no_active_force() -> None:
    slack = np.array([p.tendon_slack_length_m for p in PARAMETERS])
    length = np.vstack([slack - 0.01, slack, slack + 1e-6])
    capacity = muscle_capacity(PARAMETERS, _state(length, np.full_like(length, -0.5)))
    floor = np.array([minimum_fiber_length_m(p) for p in PARAMETERS])
    np.testing.assert_allclose(capacity.fiber_length_m, np.broadcast_to(floor, (3, 6)))
    np.testing.assert_array_equal(capacity.active_force_n, 0.0)
    np.testing.assert_array_equal(capacity.fiber_velocity_m_s, 0.0)
    np.testing.assert_array_equal(capacity.passive_force_n, 0.0)
    assert np.all(np.isfinite(capacity.pennation_rad))
    assert np.all(capacity.pennation_rad <= math.acos(0.1) + 1e-12)


def test_name_mismatch_is_an_input_error() -> None:
    length = _optimal_lengths_m()[None, :]
    with pytest.raises(InputError, match="muscle order"):
        muscle_capacity(PARAMETERS[::-1], _state(length, np.zeros_like(length)))


@pytest.mark.opensim
def test_active_capacity_matches_opensim_static_optimization_force(arm26) -> None:
    """Ours from OpenSim's own L_mt and speed vs calcInextensibleTendonActiveFiberForce(s, 1)."""
    shoulder = np.radians([-30.0, 0.0, 45.0, 90.0])
    elbow = np.radians(np.arange(0.0, 131.0, 10.0))
    grid = np.array([(s, e) for s in shoulder for e in elbow])
    rng = np.random.default_rng(7)
    speeds = rng.uniform(-6.0, 6.0, size=grid.shape)
    speeds[::5] = 0.0
    q = np.vstack([grid, grid])
    qd = np.vstack([np.zeros_like(grid), speeds])
    osim_force = np.empty((len(q), len(arm26.muscle_names)))
    length, speed, _ = arm26.path_state(q, qd)
    for i in range(len(q)):
        arm26.set_pose(tuple(q[i]), tuple(qd[i]))
        for j, name in enumerate(arm26.muscle_names):
            osim_force[i, j] = arm26.muscle(name).calcInextensibleTendonActiveFiberForce(
                arm26.state, 1.0
            )
    by_name = {p.name: p for p in PARAMETERS}
    parameters = [by_name[n] for n in arm26.muscle_names]
    state = GeometryState(
        length,
        speed,
        np.zeros((len(q), 2, 6)),
        arm26.muscle_names,
        ("r_shoulder_elev", "r_elbow_flex"),
    )
    ours = muscle_capacity(parameters, state).active_force_n
    assert np.all(osim_force > 0)
    np.testing.assert_allclose(ours, osim_force, rtol=1e-6)
