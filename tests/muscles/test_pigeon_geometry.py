"""Pigeon (1996) geometry: published values, calculus identities, and arm26 comparison."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from armrecruit.errors import InputError, ModelError, RangeWarning
from armrecruit.muscles.geometry import GeometryState, MuscleGeometry
from armrecruit.muscles.pigeon import (
    PAPER_MUSCLES,
    REFERENCE_LENGTH_M,
    PigeonGeometry,
    pigeon_elbow_moment_arm_m,
)

GEOMETRY = PigeonGeometry()


def _grid(elbow_deg: np.ndarray, shoulder_deg: float = 0.0) -> np.ndarray:
    return np.column_stack(
        [np.full(elbow_deg.shape, math.radians(shoulder_deg)), np.radians(elbow_deg)]
    )


def test_is_a_muscle_geometry_with_paper_muscles() -> None:
    assert isinstance(GEOMETRY, MuscleGeometry)
    assert GEOMETRY.muscle_names == PAPER_MUSCLES
    assert GEOMETRY.coordinate_names == ("r_shoulder_elev", "r_elbow_flex")


def test_sanity_values_at_90_deg() -> None:
    # parameters.md: biceps ~48 mm, brachioradialis ~69 mm at 90 deg
    np.testing.assert_allclose(pigeon_elbow_moment_arm_m("biceps", math.pi / 2), 0.0483, atol=5e-4)
    np.testing.assert_allclose(
        pigeon_elbow_moment_arm_m("brachioradialis", math.pi / 2), 0.0687, atol=5e-4
    )
    np.testing.assert_allclose(pigeon_elbow_moment_arm_m("biceps", 0.0), 0.01466, rtol=1e-12)
    np.testing.assert_allclose(pigeon_elbow_moment_arm_m("triceps", 0.0), -0.023287, rtol=1e-12)


def test_shapes_signs_and_reference_lengths() -> None:
    q = _grid(np.linspace(0, 130, 27))
    state = GEOMETRY.evaluate(q, np.zeros_like(q))
    assert isinstance(state, GeometryState)
    assert state.moment_arm_m.shape == (27, 2, 7)
    elbow = state.moment_arm_m[:, 1, :]
    flexors = [PAPER_MUSCLES.index(n) for n in ("BIClong", "BICshort", "BRA", "BRD")]
    extensors = [PAPER_MUSCLES.index(n) for n in ("TRIlong", "TRIlat", "TRImed")]
    assert np.all(elbow[:, flexors] > 0) and np.all(elbow[:, extensors] < 0)
    shoulder = state.moment_arm_m[0, 0, :]
    np.testing.assert_allclose(shoulder, [0.02921, 0.02921, 0, 0, -0.0254, 0, 0])
    np.testing.assert_array_equal(state.lengthening_speed_m_s, 0.0)
    ref = GEOMETRY.evaluate(np.array([[0.0, math.pi / 2]]), np.zeros((1, 2)))
    np.testing.assert_allclose(
        ref.length_m[0], [REFERENCE_LENGTH_M[n] for n in PAPER_MUSCLES], rtol=1e-15
    )


def test_moment_arm_is_minus_length_derivative() -> None:
    q = _grid(np.linspace(2, 128, 20), shoulder_deg=15.0)
    h = 1e-6
    for k in range(2):
        step = np.zeros(2)
        step[k] = h
        plus = GEOMETRY.evaluate(q + step, np.zeros_like(q)).length_m
        minus = GEOMETRY.evaluate(q - step, np.zeros_like(q)).length_m
        arm = GEOMETRY.evaluate(q, np.zeros_like(q)).moment_arm_m[:, k, :]
        np.testing.assert_allclose(-(plus - minus) / (2 * h), arm, atol=1e-9)


def test_lengthening_speed_is_length_rate() -> None:
    t = np.linspace(0, 1, 2001)
    q = np.column_stack([0.3 * np.sin(2 * t), 0.2 + 1.8 * t**2])
    qd = np.column_stack([0.6 * np.cos(2 * t), 3.6 * t])
    state = GEOMETRY.evaluate(q, qd)
    rate = np.gradient(state.length_m, t, axis=0, edge_order=2)
    np.testing.assert_allclose(state.lengthening_speed_m_s[5:-5], rate[5:-5], atol=5e-7)


def test_range_warning_outside_fitted_range() -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        GEOMETRY.evaluate(_grid(np.array([-0.5, 130.5])), np.zeros((2, 2)))  # within 1 deg
    with pytest.warns(RangeWarning, match="0..130 deg"):
        GEOMETRY.evaluate(_grid(np.array([10.0, 140.0])), np.zeros((2, 2)))


def test_invalid_inputs() -> None:
    with pytest.raises(InputError, match="q_rad of shape"):
        GEOMETRY.evaluate(np.zeros((3, 3)), np.zeros((3, 3)))
    with pytest.raises(InputError, match="finite"):
        GEOMETRY.evaluate(np.full((1, 2), np.nan), np.zeros((1, 2)))
    with pytest.raises(ModelError, match="study's seven muscles"):
        PigeonGeometry(muscle_names=("DELT1",))
    with pytest.raises(ModelError, match="positive reference lengths"):
        PigeonGeometry(reference_length_m={"BRA": -1.0})
    with pytest.raises(ModelError, match="keys among"):
        PigeonGeometry.from_table({"kind": "pigeon1996", "reference_elbow_deg": 90}, ["BRA"])


def test_from_table_reference_pose_moves_lengths() -> None:
    geometry = PigeonGeometry.from_table(
        {
            "kind": "pigeon1996",
            "reference_elbow_flex_deg": 60.0,
            "reference_length_m": {"BRA": 0.13},
        },
        ["BRA", "BRD"],
    )
    state = geometry.evaluate(np.array([[0.0, math.radians(60.0)]]), np.zeros((1, 2)))
    np.testing.assert_allclose(state.length_m[0], [0.13, REFERENCE_LENGTH_M["BRD"]])


@pytest.mark.opensim
def test_reference_lengths_are_arm26_lengths_at_reference_pose(arm26) -> None:
    length, _, _ = arm26.path_state(np.array([[0.0, math.pi / 2]]), np.zeros((1, 2)))
    for j, name in enumerate(arm26.muscle_names):
        np.testing.assert_allclose(REFERENCE_LENGTH_M[name], length[0, j], atol=1e-6)


@pytest.mark.opensim
def test_moment_arms_against_arm26(arm26) -> None:
    """Same sign everywhere; magnitudes within the differences reported in docs/muscles.md."""
    elbow_deg = np.arange(0.0, 131.0, 5.0)
    q = _grid(elbow_deg)
    osim_length, _, osim_arm = arm26.path_state(q, np.zeros_like(q))
    names = list(arm26.muscle_names)
    geometry = PigeonGeometry(muscle_names=tuple(names))
    state = geometry.evaluate(q, np.zeros_like(q))
    ours = state.moment_arm_m
    # integrated lengths stay within 7 mm of arm26's paths over 0..130 deg (measured 6.4, BRA)
    assert np.abs(state.length_m - osim_length).max() < 7e-3
    assert np.all(np.sign(ours[:, 1, :]) == np.sign(osim_arm[:, 1, :]))
    elbow_difference_mm = np.abs(ours[:, 1, :] - osim_arm[:, 1, :]) * 1e3
    # measured maxima (mm): TRI* 3.7 (130 deg), BIC 5.3 (0 deg), BRA 9.7 (0 deg); the
    # bounds leave ~0.5 mm so that a changed coefficient or unit slip fails
    bounds_mm = {
        "TRIlong": 4.2,
        "TRIlat": 4.2,
        "TRImed": 4.2,
        "BIClong": 5.8,
        "BICshort": 5.8,
        "BRA": 10.2,
    }
    for j, name in enumerate(names):
        assert elbow_difference_mm[:, j].max() < bounds_mm[name], name
    shoulder_mm = {n: (ours[0, 0, j] * 1e3, osim_arm[0, 0, j] * 1e3) for j, n in enumerate(names)}
    assert shoulder_mm["BIClong"][0] > 0 and shoulder_mm["BIClong"][1] > 0
    assert shoulder_mm["TRIlong"][0] < 0 and shoulder_mm["TRIlong"][1] < 0


def test_paper_arm26_takes_every_arm26_path_and_keeps_pigeons_brachioradialis() -> None:
    """The ablation preset paper-arm26: the six arm26 muscles' lengths and both moment arms
    are arm26's; the brachioradialis keeps Pigeon's elbow polynomial."""
    from armrecruit.arm import build_arm
    from armrecruit.muscles.arm26_surrogate import Arm26SurrogateGeometry
    from armrecruit.muscles.pigeon import pigeon_elbow_moment_arm_m

    rng = np.random.default_rng(3)
    q = np.column_stack([rng.uniform(-0.3, 1.2, 50), rng.uniform(0.05, 2.2, 50)])
    qd = rng.normal(0.0, 1.0, (50, 2))
    ours = build_arm("paper-arm26").require_muscles().geometry.evaluate(q, qd)
    arm26 = Arm26SurrogateGeometry.from_package_data().evaluate(q, qd)
    for name in arm26.muscle_names:
        i, j = ours.muscle_names.index(name), arm26.muscle_names.index(name)
        np.testing.assert_array_equal(ours.moment_arm_m[:, :, i], arm26.moment_arm_m[:, :, j])
        np.testing.assert_array_equal(ours.length_m[:, i], arm26.length_m[:, j])
    brd = ours.muscle_names.index("BRD")
    np.testing.assert_allclose(
        ours.moment_arm_m[:, 1, brd], pigeon_elbow_moment_arm_m("brachioradialis", q[:, 1])
    )
    assert not ours.moment_arm_m[:, 0, brd].any()


def test_arm26_elbow_arms_need_arm26_lengths() -> None:
    from armrecruit.errors import ModelError
    from armrecruit.muscles.pigeon import PigeonGeometry

    with pytest.raises(ModelError, match="elbow_moment_arms"):
        PigeonGeometry(elbow_moment_arms="arm26")
    with pytest.raises(ModelError, match="elbow_moment_arms"):
        PigeonGeometry(elbow_moment_arms="magic")  # type: ignore[arg-type]


@pytest.mark.parametrize("n_rows", [1, 2, 4096, 4097, 4098, 8193, 12_289, 100_000])
def test_row_blocks_matmul_is_the_one_matrix_product(n_rows: int) -> None:
    # every row of the blocked product has the bits of numpy's one product (also when the
    # last block would be a single row, which joins the block before)
    from armrecruit.muscles.pigeon import _row_blocks_matmul

    rng = np.random.default_rng(n_rows)
    powers = np.degrees(rng.uniform(-0.1, 2.4, n_rows))[:, None] ** np.arange(7)
    coefficients = rng.standard_normal((6, 7))
    for a in (powers[:, :-1], powers[:, 1:], 1e-3 * powers[:, :-1]):
        np.testing.assert_array_equal(_row_blocks_matmul(a, coefficients), a @ coefficients)


def test_arm26_columns_are_copied_as_runs_of_slices() -> None:
    from armrecruit.arm import resolve_arm

    geometry = resolve_arm("paper").require_muscles().geometry
    ours, theirs = geometry._arm26_columns
    runs = geometry._arm26_runs
    np.testing.assert_array_equal(np.concatenate([np.arange(7)[o] for o, _ in runs]), ours)
    np.testing.assert_array_equal(np.concatenate([np.arange(6)[t] for _, t in runs]), theirs)


@pytest.mark.parametrize("shoulder", ["pigeon", "arm26"])
def test_arm26_lengths_keep_the_integrated_brachioradialis_bit_for_bit(shoulder: str) -> None:
    # with lengths = "arm26" only BRD (which arm26 lacks) is integrated: its length and
    # speed are those of the all-integrated geometry, the others arm26's, every column set
    from armrecruit.muscles.arm26_surrogate import Arm26SurrogateGeometry

    arm26 = Arm26SurrogateGeometry.from_package_data()
    rng = np.random.default_rng(5)
    q = np.column_stack([rng.uniform(-0.3, 1.2, 300), rng.uniform(0.05, 2.2, 300)])
    qd = rng.normal(0.0, 1.0, (300, 2))
    mixed = PigeonGeometry(shoulder_moment_arms=shoulder, lengths="arm26", arm26=arm26)
    ours = mixed.evaluate(q, qd)
    integrated = PigeonGeometry().evaluate(q, qd)
    theirs = arm26.evaluate(q, qd)
    brd = ours.muscle_names.index("BRD")
    assert ours.length_m[:, brd].tobytes() == integrated.length_m[:, brd].tobytes()
    if shoulder == "pigeon":  # BRD's speed: the same shoulder arm (Pigeon's: 0) as integrated
        speed = integrated.lengthening_speed_m_s[:, brd]
        assert ours.lengthening_speed_m_s[:, brd].tobytes() == speed.tobytes()
    else:  # arm26's shoulder arms: BRD does not cross the shoulder
        speed = -(0.0 * qd[:, 0] + ours.moment_arm_m[:, 1, brd] * qd[:, 1])
        np.testing.assert_array_equal(ours.lengthening_speed_m_s[:, brd], speed)
    for name in theirs.muscle_names:
        i, j = ours.muscle_names.index(name), theirs.muscle_names.index(name)
        np.testing.assert_array_equal(ours.length_m[:, i], theirs.length_m[:, j])
        np.testing.assert_array_equal(
            ours.lengthening_speed_m_s[:, i], theirs.lengthening_speed_m_s[:, j]
        )
