"""Independent derivation: Kane's method (sympy.physics.mechanics) of the same 3-D chain."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp
from sympy.physics import mechanics as me

from armrecruit.dynamics.inverse import generalized_forces
from armrecruit.model.model import ArmModel, load_model

LOADS_KG = (0.0, 5.0)


# Zero components and inertia entries are left out of the sympy expressions (they add
# nothing but terms for sympy to simplify away: about a third of the derivation's time).
def _vector(frame: me.ReferenceFrame, values: np.ndarray) -> me.Vector:
    axes = (frame.x, frame.y, frame.z)
    return sum(
        (float(v) * axis for v, axis in zip(values, axes, strict=True) if v != 0.0),
        me.Vector(0),
    )


def _inertia(frame: me.ReferenceFrame, tensor: np.ndarray) -> me.Dyadic:
    axes = (frame.x, frame.y, frame.z)
    return sum(
        (
            float(tensor[i, j]) * (axes[i] | axes[j])
            for i in range(3)
            for j in range(3)
            if tensor[i, j] != 0.0
        ),
        me.Dyadic(0),
    )


def kane_inverse_dynamics(model: ArmModel):
    """tau(q, u, udot, m_L) from Kane's equations, lambdified (frames built by sympy)."""
    # no assumption on m_L: sympy's assumption queries on it cost a quarter of the time
    load_kg = sp.Symbol("m_L")
    q1, q2 = me.dynamicsymbols("q1 q2")
    u1, u2 = me.dynamicsymbols("u1 u2")
    ground = me.ReferenceFrame("N")
    upper, fore = me.ReferenceFrame("A"), me.ReferenceFrame("B")
    upper.orient_axis(ground, _vector(ground, model.joints[0].axis), q1)
    fore.orient_axis(upper, _vector(upper, model.joints[1].axis), q2)
    upper.set_ang_vel(ground, u1 * _vector(ground, model.joints[0].axis))
    fore.set_ang_vel(upper, u2 * _vector(upper, model.joints[1].axis))
    origin = me.Point("O")
    origin.set_vel(ground, 0)
    elbow = origin.locatenew("E", _vector(upper, model.joints[1].parent_offset_m))
    com1 = origin.locatenew("C1", _vector(upper, model.segments[0].com_m))
    com2 = elbow.locatenew("C2", _vector(fore, model.segments[1].com_m))
    hand = elbow.locatenew("H", _vector(fore, model.hand_point_m))
    for point in (elbow, com1):
        point.v2pt_theory(origin, ground, upper)
    for point in (com2, hand):
        point.v2pt_theory(elbow, ground, fore)
    seg1, seg2 = model.segments
    bodies = [
        me.RigidBody(
            "upper", com1, upper, seg1.mass_kg, (_inertia(upper, seg1.inertia_kg_m2), com1)
        ),
        me.RigidBody("fore", com2, fore, seg2.mass_kg, (_inertia(fore, seg2.inertia_kg_m2), com2)),
    ]
    g = _vector(ground, model.gravity_m_s2)
    bodies.append(me.Particle("load", hand, load_kg))
    loads = [(com1, seg1.mass_kg * g), (com2, seg2.mass_kg * g), (hand, load_kg * g)]
    kane = me.KanesMethod(
        ground, q_ind=[q1, q2], u_ind=[u1, u2], kd_eqs=[q1.diff() - u1, q2.diff() - u2]
    )
    fr, frstar = kane.kanes_equations(bodies, loads)
    # Fr + Fr* + tau = 0  ->  tau = -(Fr + Fr*); the accelerations u' are arguments as they
    # are (lambdify replaces them by dummies), and common subexpressions are printed once
    residual = -(fr + frstar)
    arguments = [q1, q2, u1, u2, u1.diff(), u2.diff(), load_kg]
    return sp.lambdify(arguments, list(residual), "numpy", cse=True)


@pytest.fixture(scope="module")
def kane_functions():
    model = load_model("arm26")
    return model, kane_inverse_dynamics(model)


@pytest.mark.parametrize("load_kg", LOADS_KG)
def test_matches_kanes_method_at_random_states(kane_functions, load_kg: float) -> None:
    model, function = kane_functions
    rng = np.random.default_rng(11)
    n = 200
    q = rng.uniform([-np.pi / 2, 0.0], [np.pi, 2.3], (n, 2))
    qd, qdd = rng.uniform(-8, 8, (n, 2)), rng.uniform(-60, 60, (n, 2))
    expected = np.column_stack(
        [
            np.broadcast_to(np.asarray(column, dtype=float), (n,))
            for column in function(
                q[:, 0], q[:, 1], qd[:, 0], qd[:, 1], qdd[:, 0], qdd[:, 1], load_kg
            )
        ]
    )
    actual = generalized_forces(model, q, qd, qdd, load_kg=load_kg)
    scale = np.max(np.abs(expected), axis=0)
    assert np.max(np.abs(actual - expected) / scale) < 1e-9
    # the check is not vacuous: velocity and acceleration terms matter
    assert (
        np.max(np.abs(actual - generalized_forces(model, q, 0 * qd, qdd, load_kg=load_kg)) / scale)
        > 1e-2
    )
