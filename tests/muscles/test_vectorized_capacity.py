"""All muscles in one pass: the per-muscle curves (1e-12); the muscle set is built, not cached."""

from __future__ import annotations

from dataclasses import replace
from types import MappingProxyType, SimpleNamespace

import numpy as np
import pytest

from armrecruit.model.model import load_model
from armrecruit.muscles.arm26_surrogate import Arm26SurrogateGeometry
from armrecruit.muscles.force import minimum_fiber_length_m, muscle_capacity
from armrecruit.muscles.geometry import GeometryState
from armrecruit.muscles.muscle_set import build_muscle_set
from armrecruit.muscles.parameters import arm26_parameters, brachioradialis_parameters

COORDINATES = ("r_shoulder_elev", "r_elbow_flex")


def _per_muscle_capacity(parameters, state, *, passive, ideal):
    """The capacity as first written: one column at a time with each muscle's curves."""
    lopt = np.array([p.optimal_fiber_length_m for p in parameters])
    f0 = np.array([p.max_isometric_force_n for p in parameters])
    height = lopt * np.sin(np.array([p.pennation_at_optimal_rad for p in parameters]))
    floor = np.array([minimum_fiber_length_m(p) for p in parameters])
    vmax = np.array([p.max_contraction_velocity_lopt_s for p in parameters]) * lopt
    slack = np.array([p.tendon_slack_length_m for p in parameters])
    unclamped = np.hypot(np.maximum(state.length_m - slack, 0.0), height)
    at_floor = unclamped <= floor
    fiber = np.maximum(unclamped, floor)
    pennation = np.arcsin(np.minimum(height / fiber, 1.0))
    cos_pennation = np.cos(pennation)
    velocity = np.where(at_floor, 0.0, state.lengthening_speed_m_s * cos_pennation)
    f_l, f_v, f_p = (np.empty_like(fiber) for _ in range(3))
    for i, p in enumerate(parameters):
        curves = p.curves
        f_l[:, i] = curves.active_force_length(fiber[:, i] / lopt[i])
        f_v[:, i] = curves.force_velocity(velocity[:, i] / vmax[i])
        f_p[:, i] = curves.passive_force_length(fiber[:, i] / lopt[i])
    if ideal:
        return np.broadcast_to(f0, fiber.shape), np.zeros_like(fiber), fiber, velocity, pennation
    active = np.where(at_floor, 0.0, f0 * f_l * f_v * cos_pennation)
    passive_force = f0 * f_p * cos_pennation if passive else np.zeros_like(fiber)
    return active, passive_force, fiber, velocity, pennation


def _mixed_parameters():
    # different curve constants per muscle, so that they broadcast as (m,) rows
    base = (*arm26_parameters(), brachioradialis_parameters())
    return tuple(
        replace(
            p,
            kshape_active=0.4 + 0.05 * i,
            af=0.2 + 0.02 * i,
            flen=1.4 + 0.05 * i,
            kshape_passive=3.0 + i,
            fmax_muscle_strain=0.5 + 0.02 * i,
        )
        if i % 2
        else p
        for i, p in enumerate(base)
    )


@pytest.mark.parametrize("parameters", [arm26_parameters(), _mixed_parameters()])
@pytest.mark.parametrize(("passive", "ideal"), [(True, False), (False, False), (True, True)])
def test_one_pass_equals_the_per_muscle_curves(parameters, passive, ideal) -> None:
    rng = np.random.default_rng(0)
    m = len(parameters)
    rest = np.array([p.tendon_slack_length_m + p.optimal_fiber_length_m for p in parameters])
    # lengths from below the slack length (floored fibers) to 1.8 l_opt; speeds up to +-12
    length = rest * rng.uniform(0.5, 1.3, (400, m))
    speed = rng.uniform(-1.5, 1.5, (400, m))
    state = GeometryState(
        length, speed, np.zeros((400, 2, m)), tuple(p.name for p in parameters), COORDINATES
    )
    ours = muscle_capacity(parameters, state, passive=passive, ideal=ideal)
    reference = _per_muscle_capacity(parameters, state, passive=passive, ideal=ideal)
    fields = (
        "active_force_n",
        "passive_force_n",
        "fiber_length_m",
        "fiber_velocity_m_s",
        "pennation_rad",
    )
    # the compiled kernel takes cos(alpha) = (L_mt - l_ts) / l_m, where the numpy formula
    # does cos(arcsin(h / l_m)) (that round trip loses up to ~tan^2(alpha) ulps): 1e-12
    rtol = 1e-14 if ideal else 1e-12
    for name, expected in zip(fields, reference, strict=True):
        np.testing.assert_allclose(getattr(ours, name), expected, rtol=rtol, atol=0.0, err_msg=name)


def test_build_muscle_set_is_pure() -> None:
    model = load_model("arm26")
    first = build_muscle_set(model)
    second = build_muscle_set(model)
    assert second is not first  # no process-wide cache: the caller holds the set
    assert second == first
    # the shipped geometry fit is the one object read once per process
    assert second.geometry is first.geometry is Arm26SurrogateGeometry.from_package_data()


def test_objects_without_weak_references_build_too(paper_tables: dict) -> None:
    model = SimpleNamespace(
        name="paper",
        muscle_table=tuple(MappingProxyType(row) for row in paper_tables["muscles"]),
        geometry_table=MappingProxyType(paper_tables["geometry"]),
    )
    assert build_muscle_set(model) == build_muscle_set(model)


def test_surrogate_column_sums_equal_reduceat() -> None:
    # the independent reference: np.add.reduceat over each output key's columns
    geometry = Arm26SurrogateGeometry.from_package_data()
    q = np.column_stack([np.linspace(-1.5, 3.0, 300), np.linspace(0.0, 2.2, 300)])
    products = geometry._u(q[:, 0]) * geometry._v(q[:, 1])
    m = len(geometry.muscle_names)
    expected = np.zeros((q.shape[0], 3 * m))
    expected[:, geometry._keys] = np.add.reduceat(products, geometry._starts, axis=1)
    np.testing.assert_allclose(geometry._sum_columns(products), expected, rtol=1e-15, atol=1e-18)
