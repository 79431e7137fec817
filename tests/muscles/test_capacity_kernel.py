"""The compiled force capacity against the numpy formulas, and downstream of the solver."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from armrecruit import _blocks
from armrecruit.arm import resolve_arm
from armrecruit.muscles.curves import extrapolation_constants
from armrecruit.muscles.force import ForceCapacity, MuscleColumns, columns_capacity
from armrecruit.muscles.geometry import GeometryState
from armrecruit.optimization.static import solve_static_optimization

COORDINATES = ("r_shoulder_elev", "r_elbow_flex")
FIELDS = ("active_force_n", "passive_force_n", "fiber_length_m", "fiber_velocity_m_s")
FIELDS += ("pennation_rad",)


def numpy_capacity(columns: MuscleColumns, state: GeometryState, *, passive: bool) -> tuple:
    """The numpy formulas of armrecruit.muscles.force (as written before the kernel)."""
    along = np.maximum(state.length_m - columns.slack_length_m, 0.0)
    unclamped = np.hypot(along, columns.height_m)
    at_floor = unclamped <= columns.min_length_m
    fiber = np.maximum(unclamped, columns.min_length_m)
    pennation = np.arcsin(np.minimum(columns.height_m / fiber, 1.0))
    cos_pennation = np.cos(pennation)
    velocity = np.where(at_floor, 0.0, state.lengthening_speed_m_s * cos_pennation)
    length = fiber / columns.optimal_length_m
    v = velocity / columns.vmax_m_s
    f_l = np.exp(-((length - 1.0) ** 2) / columns.kshape_active)
    af, flen = columns.af, columns.flen
    fv_threshold, v_threshold, slope = extrapolation_constants(
        af, flen, columns.fv_linear_extrap_threshold
    )
    shortening = np.clip(v, -1.0, 0.0)
    c = (2.0 + 2.0 / af) * v
    f_v = np.where(
        v <= 0.0,
        af * (1.0 + shortening) / (af - shortening),
        np.where(
            v <= v_threshold,
            (flen - 1.0 + c * flen) / (flen - 1.0 + c),
            fv_threshold + (v - v_threshold) / slope,
        ),
    )
    f0 = columns.max_force_n
    active = np.where(at_floor, 0.0, f0 * f_l * f_v * cos_pennation)
    stretch = np.maximum(length - 1.0, 0.0)
    f_p = np.expm1(columns.kshape_passive * stretch / columns.fmax_muscle_strain)
    f_p = f_p / np.expm1(columns.kshape_passive)
    passive_force = f0 * f_p * cos_pennation if passive else np.zeros_like(fiber)
    return active, passive_force, fiber, velocity, pennation


def _state(columns: MuscleColumns, n: int, seed: int = 0) -> GeometryState:
    """Lengths from below the slack length (floored fibers) to ~1.9 l_opt, speeds +-15 l_opt/s."""
    rng = np.random.default_rng(seed)
    m = len(columns.names)
    rest = columns.slack_length_m + columns.optimal_length_m
    length = columns.slack_length_m + columns.optimal_length_m * rng.uniform(-0.3, 1.9, (n, m))
    length[::97] = rest  # exactly optimal: stretch 0
    length[1::101] = columns.slack_length_m  # exactly at the slack length: at the floor
    speed = columns.vmax_m_s * rng.uniform(-1.5, 1.5, (n, m))
    return GeometryState(length, speed, np.zeros((n, 2, m)), columns.names, COORDINATES)


def _assert_close(ours: ForceCapacity, reference: tuple, columns: MuscleColumns) -> None:
    """1e-12 relative; the forces also 1e-12 of F0 absolute.

    The absolute part: near v = -v_max (f_V -> 0), f_V = A_f (1 + v)/(A_f - v) amplifies
    the last-bit difference of the fiber velocity by 1/(1 + v), so a force of a few 1e-5 F0
    can differ by more than 1e-12 of itself; never by more than 1e-12 F0.
    """
    f0 = np.asarray(columns.max_force_n)
    for name, expected in zip(FIELDS, reference, strict=True):
        atol = 1e-12 * f0 if name.endswith("force_n") else 0.0
        assert np.all(np.abs(getattr(ours, name) - expected) <= 1e-12 * np.abs(expected) + atol), (
            name
        )


@pytest.mark.parametrize("name", ["paper", "arm26"])
@pytest.mark.parametrize("passive", [True, False])
def test_kernel_equals_the_numpy_formulas(name: str, passive: bool) -> None:
    columns = resolve_arm(name).require_muscles()._columns
    state = _state(columns, 50_000)  # two blocks on threads where there are two cores
    ours = columns_capacity(columns, state, passive=passive)
    reference = numpy_capacity(columns, state, passive=passive)
    assert np.any(reference[2] == columns.min_length_m)  # the floor is exercised
    assert np.any(reference[1] > 0) == passive
    _assert_close(ours, reference, columns)


def test_per_muscle_and_per_frame_constants() -> None:
    nominal = resolve_arm("arm26").require_muscles()._columns
    m = len(nominal.names)
    mixed = replace(
        nominal,
        kshape_active=np.linspace(0.4, 0.6, m),
        af=np.linspace(0.2, 0.4, m),
        flen=np.linspace(1.4, 1.9, m),
        fv_extrapolation=extrapolation_constants(
            np.linspace(0.2, 0.4, m), np.linspace(1.4, 1.9, m), nominal.fv_linear_extrap_threshold
        ),
    )
    state = _state(mixed, 3000, seed=1)
    _assert_close(columns_capacity(mixed, state), numpy_capacity(mixed, state, passive=True), mixed)
    # (n, m) constants, as the uncertainty engine passes one sample per frame
    scale = np.random.default_rng(2).uniform(0.8, 1.2, (3000, m))
    per_frame = replace(mixed, max_force_n=mixed.max_force_n * scale)
    per_frame = replace(per_frame, optimal_length_m=mixed.optimal_length_m * scale)
    ours = columns_capacity(per_frame, state)
    _assert_close(ours, numpy_capacity(per_frame, state, passive=True), per_frame)


def test_nan_lengths_give_nan() -> None:
    columns = resolve_arm("arm26").require_muscles()._columns
    state = _state(columns, 10)
    length = np.array(state.length_m)
    length[3, 2] = np.nan
    state = replace(state, length_m=length)
    ours = columns_capacity(columns, state)
    for name in FIELDS:
        values = getattr(ours, name)
        assert np.isnan(values[3, 2]), name
        assert np.isfinite(np.delete(values.ravel(), 3 * values.shape[1] + 2)).all(), name


def test_blocks_on_threads_equal_one_pass(monkeypatch: pytest.MonkeyPatch) -> None:
    columns = resolve_arm("paper").require_muscles()._columns
    state = _state(columns, 9_001)
    one = columns_capacity(columns, state)
    monkeypatch.setattr(_blocks, "PARALLEL_MIN_FRAMES", 1000)
    monkeypatch.setattr(_blocks.os, "sched_getaffinity", lambda pid: set(range(4)), raising=False)
    blocks = columns_capacity(columns, state)
    for name in FIELDS:
        assert getattr(one, name).tobytes() == getattr(blocks, name).tobytes(), name


@pytest.mark.parametrize("name", ["paper", "arm26"])
def test_activations_and_forces_agree_downstream(name: str) -> None:
    """The solver's answer from the kernel's capacity and from numpy's: 1e-9 apart."""
    arm = resolve_arm(name)
    muscles = arm.require_muscles()
    rng = np.random.default_rng(3)
    n = 2000
    q = np.column_stack([rng.uniform(-0.3, 0.3, n), rng.uniform(0.1, 2.0, n)])
    qd = rng.uniform(-2.0, 2.0, (n, 2))
    state = muscles.geometry.evaluate(q, qd)
    ours = columns_capacity(muscles._columns, state)
    active, passive, *_ = numpy_capacity(muscles._columns, state, passive=True)
    moments = rng.uniform(-5.0, 15.0, (n, 2))
    results = [
        solve_static_optimization(
            state.moment_arm_m,
            a,
            p,
            moments,
            min_activation=0.01,
            muscle_names=muscles.names,
            coordinate_names=COORDINATES,
        )
        for a, p in ((ours.active_force_n, ours.passive_force_n), (active, passive))
    ]
    first, second = results
    assert first.feasible.sum() > n // 2
    np.testing.assert_array_equal(first.feasible, second.feasible)
    np.testing.assert_allclose(first.activation, second.activation, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(first.muscle_force_n, second.muscle_force_n, rtol=1e-9, atol=1e-9)
