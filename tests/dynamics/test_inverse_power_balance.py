"""Property: the joint moments' power equals the rate of change of the arm's energy.

sum_j tau_j qd_j = d(KE + PE)/dt along any smooth motion (no dissipation). The energy is
computed here from body positions and velocities (Rodrigues rotations written out again),
not from the inverse-dynamics equations.
"""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from armrecruit.dynamics.inverse import generalized_forces
from armrecruit.model.model import ArmModel, load_model

ARM26 = load_model("arm26")
STEP_S = 1e-4  # central-difference step: truncation ~(2 pi f h)^4 / 30 < 1e-11 relative


def rotation(axis: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """(n, 3, 3) rotation matrices about a fixed unit axis (Rodrigues)."""
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    c, s = np.cos(angle)[:, None, None], np.sin(angle)[:, None, None]
    return np.eye(3) + s * k + (1 - c) * (k @ k)


def energy_j(model: ArmModel, q: np.ndarray, qd: np.ndarray, load_kg: float) -> np.ndarray:
    a1, a2 = model.joints[0].axis, model.joints[1].axis
    r1 = rotation(a1, q[:, 0])
    r2 = r1 @ rotation(a2, q[:, 1])
    w1 = qd[:, :1] * a1
    w2 = w1 + qd[:, 1:] * (r1 @ a2)
    elbow = r1 @ model.joints[1].parent_offset_m
    arm1 = r1 @ model.segments[0].com_m
    arm2, arm_h = r2 @ model.segments[1].com_m, r2 @ model.hand_point_m
    v_elbow = np.cross(w1, elbow)
    v1, v2 = np.cross(w1, arm1), v_elbow + np.cross(w2, arm2)
    v_hand = v_elbow + np.cross(w2, arm_h)
    g = model.gravity_m_s2
    total = np.zeros(q.shape[0])
    for seg, r, w, v, p in (
        (model.segments[0], r1, w1, v1, arm1),
        (model.segments[1], r2, w2, v2, elbow + arm2),
    ):
        inertia_ground = r @ seg.inertia_kg_m2 @ np.swapaxes(r, 1, 2)
        total += 0.5 * seg.mass_kg * np.sum(v * v, axis=1)
        total += 0.5 * np.einsum("ni,nij,nj->n", w, inertia_ground, w)
        total -= seg.mass_kg * (p @ g)
    total += 0.5 * load_kg * np.sum(v_hand * v_hand, axis=1) - load_kg * ((elbow + arm_h) @ g)
    return total


@settings(max_examples=40, deadline=None)
@given(
    amplitude=st.lists(st.floats(0.05, 1.5), min_size=2, max_size=2),
    frequency_hz=st.lists(st.floats(0.2, 3.0), min_size=2, max_size=2),
    phase=st.lists(st.floats(0.0, 6.3), min_size=2, max_size=2),
    load_kg=st.floats(0.0, 10.0),
)
def test_power_equals_energy_rate(amplitude, frequency_hz, phase, load_kg) -> None:
    amp, omega, ph = np.array(amplitude), 2 * np.pi * np.array(frequency_hz), np.array(phase)
    offset = np.array([0.3, 1.0])
    t = np.linspace(0.0, 2.0, 201)

    def state(time_s: np.ndarray):
        arg = omega * time_s[:, None] + ph
        q = offset + amp * np.sin(arg)
        return q, amp * omega * np.cos(arg), -amp * omega**2 * np.sin(arg)

    q, qd, qdd = state(t)
    power_w = np.sum(generalized_forces(ARM26, q, qd, qdd, load_kg=load_kg) * qd, axis=1)
    h = STEP_S
    e = [energy_j(ARM26, *state(t + k * h)[:2], load_kg) for k in (-2, -1, 1, 2)]
    rate_w = (e[0] - 8 * e[1] + 8 * e[2] - e[3]) / (12 * h)
    assert np.max(np.abs(power_w - rate_w)) <= 1e-7 * max(np.max(np.abs(power_w)), 1.0)
