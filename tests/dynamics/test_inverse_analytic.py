"""Inverse dynamics against hand computations: static gravity moments and a planar arm."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from armrecruit.dynamics.inverse import (
    JointMoments,
    generalized_forces,
    inverse_dynamics,
    mass_matrix,
    planar_inverse_dynamics,
    planar_model,
)
from armrecruit.errors import InputError
from armrecruit.model.model import ArmModel, load_model, model_from_mapping

G_M_S2 = 9.8066
NAMES = ("r_shoulder_elev", "r_elbow_flex")


@pytest.fixture(scope="module")
def arm26() -> ArmModel:
    return load_model("arm26")


def kinematics(q, qd=None, qdd=None, names=NAMES) -> SimpleNamespace:
    q = np.atleast_2d(np.asarray(q, dtype=float))
    zeros = np.zeros_like(q)
    return SimpleNamespace(
        time_s=np.arange(q.shape[0]) * 0.01,
        q_rad=q,
        qd_rad_s=zeros if qd is None else np.atleast_2d(qd),
        qdd_rad_s2=zeros if qdd is None else np.atleast_2d(qdd),
        names=names,
    )


def gravity_moments_by_hand(model: ArmModel, q: np.ndarray, load_kg: float) -> np.ndarray:
    """Moment of gravity about each joint axis, from positions only (scipy rotations)."""
    a1, a2 = np.array(model.joints[0].axis), np.array(model.joints[1].axis)
    r1 = Rotation.from_rotvec(a1 * q[0])
    r2 = r1 * Rotation.from_rotvec(a2 * q[1])
    g = model.gravity_m_s2
    # copies: scipy's Rotation does not accept the model's read-only arrays
    elbow = r1.apply(np.array(model.joints[1].parent_offset_m))
    p1 = r1.apply(np.array(model.segments[0].com_m))
    p2 = elbow + r2.apply(np.array(model.segments[1].com_m))
    hand = elbow + r2.apply(np.array(model.hand_point_m))
    m1, m2 = model.segments[0].mass_kg, model.segments[1].mass_kg
    # the actuator balances gravity: tau = -axis . sum r x (m g)
    tau1 = -a1 @ (np.cross(p1, m1 * g) + np.cross(p2, m2 * g) + np.cross(hand, load_kg * g))
    axis2 = r1.apply(a2)
    tau2 = -axis2 @ (np.cross(p2 - elbow, m2 * g) + np.cross(hand - elbow, load_kg * g))
    return np.array([tau1, tau2])


@pytest.mark.parametrize("load_kg", [0.0, 2.0, 8.0])
@pytest.mark.parametrize(
    "q_deg", [(0.0, 0.0), (0.0, 90.0), (30.0, 45.0), (-60.0, 120.0), (150.0, 10.0)]
)
def test_static_pose_is_gravity_moment(arm26: ArmModel, q_deg, load_kg: float) -> None:
    q = np.radians(q_deg)
    moments = inverse_dynamics(arm26, kinematics(q), load_kg=load_kg)
    expected = gravity_moments_by_hand(arm26, q, load_kg)
    np.testing.assert_allclose(moments.moment_n_m[0], expected, rtol=1e-12, atol=1e-12)


def test_elbow_at_right_angle_is_m_g_d(arm26: ArmModel) -> None:
    # forearm horizontal: elbow moment ~ m2 g d2 (+ m_L g l_hand); the 3.5 deg axis tilt
    # changes it by < 1 %, and by ~1 % more with the load, whose point lies 9.4 cm off the
    # plane (lever 0.0943 m x sin 3.5 deg ~ 6 mm)
    still = kinematics(np.radians([0.0, 90.0]))
    m2_g_d2 = 1.534315 * G_M_S2 * 0.181479  # 2.7306 N m
    load_g_l = 5.0 * G_M_S2 * 0.23559  # 11.552 N m
    assert inverse_dynamics(arm26, still).moment_n_m[0, 1] == pytest.approx(m2_g_d2, rel=0.01)
    loaded = inverse_dynamics(arm26, still, load_kg=5.0).moment_n_m[0, 1]
    assert loaded == pytest.approx(m2_g_d2 + load_g_l, rel=0.02)


PLANAR = {
    "m1": 2.0,
    "d1": 0.14,
    "i1": 0.012,
    "l1": 0.3,
    "m2": 1.5,
    "d2": 0.13,
    "i2": 0.009,
    "lh": 0.27,
}


def planar_arm() -> ArmModel:
    p = PLANAR
    return model_from_mapping(
        {
            "name": "planar",
            "gravity_m_s2": [0.0, -G_M_S2, 0.0],
            "segments": [
                {
                    "name": "upper",
                    "mass_kg": p["m1"],
                    "com_m": [0.0, -p["d1"], 0.0],
                    "inertia_kg_m2": [p["i1"], 0.003, p["i1"], 0.0, 0.0, 0.0],
                },
                {
                    "name": "fore",
                    "mass_kg": p["m2"],
                    "com_m": [0.0, -p["d2"], 0.0],
                    "inertia_kg_m2": [p["i2"], 0.002, p["i2"], 0.0, 0.0, 0.0],
                },
            ],
            "joints": [
                {
                    "coordinate": "q1",
                    "parent_offset_m": [0.0, 0.0, 0.0],
                    "axis": [0, 0, 1],
                    "range_deg": [-90.0, 180.0],
                },
                {
                    "coordinate": "q2",
                    "parent_offset_m": [0.0, -p["l1"], 0.0],
                    "axis": [0, 0, 1],
                    "range_deg": [0.0, 130.0],
                },
            ],
            "hand": {"point_m": [0.0, -p["lh"], 0.0]},
        }
    )


def test_planar_closed_form() -> None:
    """Textbook two-link arm (Siciliano et al. 2009, eq. 7.82), angles from hanging down."""
    p = PLANAR
    rng = np.random.default_rng(1)
    q, qd, qdd = (rng.uniform(-2, 2, (50, 2)) for _ in range(3))
    load = 3.0
    c2, s2 = np.cos(q[:, 1]), np.sin(q[:, 1])
    a = (
        p["i1"]
        + p["m1"] * p["d1"] ** 2
        + p["i2"]
        + p["m2"] * (p["l1"] ** 2 + p["d2"] ** 2)
        + load * (p["l1"] ** 2 + p["lh"] ** 2)
    )
    beta = p["m2"] * p["l1"] * p["d2"] + load * p["l1"] * p["lh"]
    m22 = p["i2"] + p["m2"] * p["d2"] ** 2 + load * p["lh"] ** 2
    m11, m12 = a + 2 * beta * c2, m22 + beta * c2
    h = beta * s2
    g1 = G_M_S2 * (
        (p["m1"] * p["d1"] + (p["m2"] + load) * p["l1"]) * np.sin(q[:, 0])
        + (p["m2"] * p["d2"] + load * p["lh"]) * np.sin(q[:, 0] + q[:, 1])
    )
    g2 = G_M_S2 * (p["m2"] * p["d2"] + load * p["lh"]) * np.sin(q[:, 0] + q[:, 1])
    tau1 = m11 * qdd[:, 0] + m12 * qdd[:, 1] - h * (2 * qd[:, 0] * qd[:, 1] + qd[:, 1] ** 2) + g1
    tau2 = m12 * qdd[:, 0] + m22 * qdd[:, 1] + h * qd[:, 0] ** 2 + g2
    model = planar_arm()
    np.testing.assert_allclose(
        generalized_forces(model, q, qd, qdd, load_kg=load),
        np.column_stack([tau1, tau2]),
        rtol=1e-12,
        atol=1e-12,
    )
    big_m = mass_matrix(model, q, load_kg=load)
    np.testing.assert_allclose(big_m[:, 0, 0], m11, rtol=1e-13)
    np.testing.assert_allclose(big_m[:, 0, 1], m12, rtol=1e-13)
    np.testing.assert_allclose(big_m[:, 1, 0], m12, rtol=1e-13)
    np.testing.assert_allclose(big_m[:, 1, 1], m22, rtol=1e-13)


def test_mass_matrix_is_positive_definite(arm26: ArmModel) -> None:
    q = np.column_stack([np.zeros(181), np.linspace(-np.pi, np.pi, 181)])
    assert np.all(np.linalg.eigvalsh(mass_matrix(arm26, q, load_kg=8.0)) > 0.0)


def test_planar_model_projects_on_the_plane(arm26: ArmModel) -> None:
    flat = planar_model(arm26)
    for joint in flat.joints:
        np.testing.assert_array_equal(joint.axis, [0.0, 0.0, 1.0])
    assert flat.hand_point_m[2] == 0.0 and flat.joints[1].parent_offset_m[2] == 0.0
    np.testing.assert_array_equal(flat.joints[1].parent_offset_m[:2], [0.0061, -0.2904])
    q = np.radians([[20.0, 80.0]])
    planar = planar_inverse_dynamics(arm26, kinematics(q), load_kg=2.0).moment_n_m
    full = inverse_dynamics(arm26, kinematics(q), load_kg=2.0).moment_n_m
    # close (tilts of 3.4-3.5 deg) but not equal
    assert 1e-4 < np.max(np.abs(planar - full) / np.abs(full)) < 0.05


def test_joint_moments_contract(arm26: ArmModel) -> None:
    q = np.radians([[10.0, 20.0], [15.0, 30.0]])
    result = inverse_dynamics(arm26, kinematics(q), load_kg=1.0)
    assert isinstance(result, JointMoments)
    assert result.names == NAMES and result.load_kg == 1.0
    assert result.column_names == ("r_shoulder_elev_moment", "r_elbow_flex_moment")
    assert result.moment_n_m.shape == (2, 2) and result.time_s.shape == (2,)


def test_columns_are_matched_by_name(arm26: ArmModel) -> None:
    q = np.radians([[10.0, 20.0, 5.0]])
    qd, qdd = np.array([[0.3, -1.0, 9.0]]), np.array([[2.0, 5.0, 7.0]])
    swapped = kinematics(
        q[:, [2, 1, 0]],
        qd[:, [2, 1, 0]],
        qdd[:, [2, 1, 0]],
        names=("extra", "r_elbow_flex", "r_shoulder_elev"),
    )
    ordered = kinematics(q[:, :2], qd[:, :2], qdd[:, :2])
    np.testing.assert_array_equal(
        inverse_dynamics(arm26, swapped).moment_n_m, inverse_dynamics(arm26, ordered).moment_n_m
    )


def test_missing_coordinate_is_input_error(arm26: ArmModel) -> None:
    with pytest.raises(InputError, match="expected kinematics with the model's coordinates"):
        inverse_dynamics(arm26, kinematics([[0.0, 0.0]], names=("a", "r_elbow_flex")))


@pytest.mark.parametrize("load_kg", [-0.1, float("nan"), float("inf")])
def test_bad_load_is_input_error(arm26: ArmModel, load_kg: float) -> None:
    with pytest.raises(InputError, match="hand load >= 0 kg") as info:
        inverse_dynamics(arm26, kinematics([[0.0, 0.0]]), load_kg=load_kg)
    assert "\n" not in str(info.value)


def test_bad_arrays_are_input_errors(arm26: ArmModel) -> None:
    with pytest.raises(InputError, match="shape"):
        generalized_forces(arm26, np.zeros((3, 2)), np.zeros((2, 2)), np.zeros((3, 2)))
    with pytest.raises(InputError, match="finite"):
        generalized_forces(arm26, np.full((3, 2), np.nan), np.zeros((3, 2)), np.zeros((3, 2)))


def test_blocks_and_threads_give_the_same_answer(arm26: ArmModel) -> None:
    rng = np.random.default_rng(3)
    n = 70_001  # several blocks, a partial last block, the threaded path
    q, qd, qdd = (rng.normal(size=(n, 2)) for _ in range(3))
    many = generalized_forces(arm26, q, qd, qdd, load_kg=2.0)
    few = np.concatenate(
        [
            generalized_forces(
                arm26, q[i : i + 1000], qd[i : i + 1000], qdd[i : i + 1000], load_kg=2.0
            )
            for i in range(0, n, 1000)
        ]
    )
    np.testing.assert_array_equal(many, few)
