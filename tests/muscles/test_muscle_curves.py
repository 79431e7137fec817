"""Thelen (2003) curves: published points, shape, inverse, and OpenSim 4.6 itself."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from armrecruit.errors import InputError
from armrecruit.muscles.curves import (
    ThelenCurves,
    active_force_length,
    fiber_velocity_from_force_velocity,
    force_velocity,
    passive_force_length,
)

CURVES = ThelenCurves()  # arm26 constants


def test_active_force_length_known_points() -> None:
    assert CURVES.active_force_length(1.0) == 1.0
    # exp(-(0.5)^2/0.5) = exp(-0.5): half an optimal length away
    np.testing.assert_allclose(CURVES.active_force_length([0.5, 1.5]), math.exp(-0.5), rtol=1e-15)
    np.testing.assert_allclose(
        active_force_length(1.3, kshape_active=0.45), math.exp(-0.09 / 0.45), rtol=1e-15
    )


def test_passive_force_length_known_points() -> None:
    assert CURVES.passive_force_length(1.0) == 0.0
    np.testing.assert_allclose(CURVES.passive_force_length(1.6), 1.0, rtol=1e-14)
    np.testing.assert_array_equal(CURVES.passive_force_length([0.2, 0.7, 0.999]), 0.0)
    # grows exponentially past 1 + e0 (no linear extension in OpenSim 4.6)
    expected = math.expm1(4.0 / 0.6) / math.expm1(4.0)
    np.testing.assert_allclose(CURVES.passive_force_length(2.0), expected, rtol=1e-14)
    np.testing.assert_allclose(
        passive_force_length(1.5, kshape_passive=5.0, fmax_muscle_strain=0.5), 1.0, rtol=1e-14
    )


def test_force_velocity_known_points() -> None:
    assert CURVES.force_velocity(0.0) == 1.0
    assert CURVES.force_velocity(-1.0) == 0.0
    np.testing.assert_array_equal(CURVES.force_velocity([-1.5, -3.0]), 0.0)
    # concentric Hill form Af (1 + v)/(Af - v)
    np.testing.assert_allclose(CURVES.force_velocity(-0.5), 0.3 * 0.5 / 0.8, rtol=1e-15)
    # eccentric branch below the threshold
    c = 0.1 * (2 + 2 / 0.3)
    np.testing.assert_allclose(CURVES.force_velocity(0.1), (0.8 + 1.8 * c) / (0.8 + c), rtol=1e-15)


def test_force_velocity_lengthening_trend() -> None:
    v = np.array([0.05, 0.2, 0.5, 1.0, 2.0, 10.0])
    fv = CURVES.force_velocity(v)
    assert np.all(np.diff(fv) > 0)
    # approaches Flen = 1.8 until the threshold 0.95 * 1.8, then continues linearly past it
    assert fv[2] < 0.95 * 1.8 < fv[3]
    slopes = np.diff(fv[3:]) / np.diff(v[3:])
    np.testing.assert_allclose(slopes, slopes[0], rtol=1e-12)
    assert 0.0 < slopes[0] < 0.5


def test_force_velocity_value_and_slope_continuous_at_threshold() -> None:
    threshold = 0.95 * 1.8
    v0 = float(CURVES.fiber_velocity_from_force_velocity(threshold))
    h = 1e-7
    below, at, above = CURVES.force_velocity([v0 - h, v0, v0 + h])
    np.testing.assert_allclose(at, threshold, rtol=1e-14)
    np.testing.assert_allclose(above - at, at - below, rtol=1e-5)
    # and continuous (with a kink only in slope) at v = 0 and v = -1
    np.testing.assert_allclose(CURVES.force_velocity([-1e-12, 1e-12]), 1.0, atol=1e-10)
    np.testing.assert_allclose(CURVES.force_velocity(-1 + 1e-12), 0.0, atol=1e-10)


@given(st.floats(min_value=-0.999, max_value=20.0))
def test_force_velocity_inverse_roundtrip(v: float) -> None:
    fv = CURVES.force_velocity(v)
    np.testing.assert_allclose(CURVES.fiber_velocity_from_force_velocity(fv), v, atol=1e-9)


@given(st.floats(min_value=0.0, max_value=3.0), st.floats(min_value=0.0, max_value=3.0))
def test_curves_monotone(a: float, b: float) -> None:
    low, high = min(a, b), max(a, b)
    assert CURVES.passive_force_length(low) <= CURVES.passive_force_length(high)
    assert CURVES.force_velocity(low - 1.5) <= CURVES.force_velocity(high - 1.5)
    if high <= 1.0:
        assert CURVES.active_force_length(low) <= CURVES.active_force_length(high)
    if low >= 1.0:
        assert CURVES.active_force_length(low) >= CURVES.active_force_length(high)


def test_curves_are_vectorized_and_keep_shape() -> None:
    x = np.linspace(0.5, 1.5, 12).reshape(3, 4)
    assert CURVES.active_force_length(x).shape == (3, 4)
    assert CURVES.passive_force_length(x).shape == (3, 4)
    assert force_velocity(x - 1.0).shape == (3, 4)


def test_invalid_constants_and_inverse_domain() -> None:
    with pytest.raises(InputError, match="flen > 1"):
        ThelenCurves(flen=1.0)
    with pytest.raises(InputError, match="kshape_active > 0"):
        ThelenCurves(kshape_active=0.0)
    with pytest.raises(InputError, match="fv_linear_extrap_threshold"):
        ThelenCurves(fv_linear_extrap_threshold=0.5)
    with pytest.raises(InputError, match="> 0"):
        fiber_velocity_from_force_velocity(0.0)
    paper = ThelenCurves.thelen2003()
    assert (paper.kshape_active, paper.af, paper.flen) == (0.45, 0.25, 1.4)


@pytest.mark.opensim
@pytest.mark.parametrize("name", ["BRA", "TRIlong", "BIClong"])
def test_length_curves_match_opensim(arm26, name: str) -> None:
    muscle = arm26.muscle(name)
    lopt = muscle.getOptimalFiberLength()
    arm26.set_pose((0.0, 1.0))
    lengths = np.linspace(0.4, 1.9, 31)
    fal, fpe = [], []
    for normalized in lengths:
        muscle.setFiberLength(arm26.state, float(normalized * lopt))
        arm26.model.realizePosition(arm26.state)
        fal.append(muscle.getActiveForceLengthMultiplier(arm26.state))
        fpe.append(muscle.getPassiveForceMultiplier(arm26.state))
    curves = ThelenCurves(
        kshape_active=muscle.get_KshapeActive(),
        kshape_passive=muscle.get_KshapePassive(),
        fmax_muscle_strain=muscle.get_FmaxMuscleStrain(),
    )
    np.testing.assert_allclose(curves.active_force_length(lengths), fal, rtol=1e-12)
    np.testing.assert_allclose(curves.passive_force_length(lengths), fpe, rtol=1e-12, atol=1e-15)


@pytest.mark.opensim
@pytest.mark.parametrize("name", ["BRA", "TRIlong"])
def test_force_velocity_matches_opensim(arm26, name: str) -> None:
    # calcActiveFiberForceAlongTendon(a=1, l, v) = F0 fL fV cos(alpha) with OpenSim's
    # Newton-inverted fV; divide out F0 fL cos(alpha) (exact closed forms).
    muscle = arm26.muscle(name)
    lopt = muscle.getOptimalFiberLength()
    vmax = muscle.getMaxContractionVelocity() * lopt
    height = lopt * math.sin(muscle.getPennationAngleAtOptimalFiberLength())
    velocities = np.concatenate([np.linspace(-1.4, 2.5, 40), [-1.0, -0.999, 0.0, 5.0, 10.0]])
    curves = ThelenCurves(af=muscle.get_Af(), flen=muscle.get_Flen())
    for normalized_length in (0.8, 1.0, 1.15):
        fiber = normalized_length * lopt
        cos_alpha = math.sqrt(1.0 - (height / fiber) ** 2)
        scale = muscle.getMaxIsometricForce() * curves.active_force_length(normalized_length)
        osim_fv = [
            muscle.calcActiveFiberForceAlongTendon(1.0, fiber, float(v * vmax))
            / (scale * cos_alpha)
            for v in velocities
        ]
        # OpenSim's Newton tolerance is 1e-6 on velocity; its iterates land within ~1e-11
        np.testing.assert_allclose(curves.force_velocity(velocities), osim_fv, rtol=1e-9, atol=1e-9)
