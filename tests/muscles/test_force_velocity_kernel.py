"""The compiled force-velocity ufunc (the one implementation) against a numpy reference.

The reference is the curve's closed form written with numpy expressions (Thelen 2003 eqs.
6-7 solved for the force, OpenSim's linear extrapolations), as it was in ``src`` before the
ufunc replaced it; it lives only here.
"""

from __future__ import annotations

import numpy as np
import pytest

from armrecruit.model.model import load_model
from armrecruit.muscles import curves
from armrecruit.muscles._kernels import force_velocity_ufunc
from armrecruit.muscles.force import MuscleColumns
from armrecruit.muscles.parameters import parameters_from_table

# NaN inputs raise the IEEE invalid flag in the comparisons, which numba's ufunc reports
pytestmark = pytest.mark.filterwarnings("ignore:invalid value encountered:RuntimeWarning")


def reference_force_velocity(velocity, *, af, flen, fv_linear_extrap_threshold):
    """The numpy closed form (eqs. 6-7 with OpenSim's extrapolations)."""
    velocity = np.asarray(velocity, dtype=float)
    af, flen, theta = (np.asarray(x, dtype=float) for x in (af, flen, fv_linear_extrap_threshold))
    fv_threshold = theta * flen
    gain = 2.0 + 2.0 / af
    velocity_threshold = (fv_threshold - 1.0) * (flen - 1.0) / (gain * (flen - fv_threshold))
    slope_threshold = (flen - 1.0) ** 2 / (gain * (flen - fv_threshold) ** 2)
    shortening = np.clip(velocity, -1.0, 0.0)
    concentric = af * (1.0 + shortening) / (af - shortening)
    c = gain * np.clip(velocity, 0.0, velocity_threshold)
    eccentric = (flen - 1.0 + c * flen) / (flen - 1.0 + c)
    extrapolated = fv_threshold + (velocity - velocity_threshold) / slope_threshold
    return np.where(
        velocity <= 0.0,
        concentric,
        np.where(velocity <= velocity_threshold, eccentric, extrapolated),
    )


def _velocities() -> np.ndarray:
    rng = np.random.default_rng(0)
    v = rng.standard_normal(20_011) * 10.0 ** rng.integers(-6, 2, 20_011)
    edges = [0.0, -0.0, -1.0, np.nextafter(-1.0, -2.0), 1e-300, -1e-300, np.nan, np.inf, -np.inf]
    return np.concatenate([v, edges]).reshape(-1, 7)


def _assert_same(ours: np.ndarray, reference: np.ndarray) -> None:
    # same values to the last bits; NaN where the reference is NaN (NaN and +-inf inputs)
    np.testing.assert_array_equal(np.isnan(ours), np.isnan(reference))
    np.testing.assert_allclose(ours, reference, rtol=4e-16, atol=0.0)


@pytest.mark.parametrize(
    ("af", "flen", "threshold"),
    [(0.3, 1.8, 0.95), (0.25, 1.4, 0.95), (0.1, 1.2, 0.9), (1.0, 3.0, 0.5)],
)
def test_curve_equals_the_numpy_closed_form(af: float, flen: float, threshold: float) -> None:
    velocity = _velocities()
    ours = curves.force_velocity(velocity, af=af, flen=flen, fv_linear_extrap_threshold=threshold)
    reference = reference_force_velocity(
        velocity, af=af, flen=flen, fv_linear_extrap_threshold=threshold
    )
    assert ours.shape == velocity.shape
    _assert_same(ours, reference)


def test_per_muscle_constants_broadcast_as_rows() -> None:
    velocity = _velocities()
    af = np.linspace(0.1, 1.0, 7)
    flen = np.linspace(1.2, 3.0, 7)
    threshold = np.linspace(0.6, 0.95, 7)
    ours = curves.force_velocity(velocity, af=af, flen=flen, fv_linear_extrap_threshold=threshold)
    for i in range(7):  # each column equals the scalar call with its own constants
        column = curves.force_velocity(
            velocity[:, i], af=af[i], flen=flen[i], fv_linear_extrap_threshold=threshold[i]
        )
        assert ours[:, i].tobytes() == column.tobytes()
    reference = reference_force_velocity(
        velocity, af=af, flen=flen, fv_linear_extrap_threshold=threshold
    )
    _assert_same(ours, reference)


@pytest.mark.parametrize("name", ["arm26", "paper"])
def test_preset_columns_give_the_curve(name: str) -> None:
    columns = MuscleColumns.from_parameters(parameters_from_table(load_model(name).muscle_table))
    assert isinstance(columns.af, float)  # the presets share their curve constants
    velocity = np.asfortranarray(_velocities()[:, : len(columns.names)])  # any layout
    expected = curves.force_velocity(
        velocity,
        af=columns.af,
        flen=columns.flen,
        fv_linear_extrap_threshold=columns.fv_linear_extrap_threshold,
    )
    # the columns' precomputed extrapolation constants (fv_extrapolation) give the curve
    ours = force_velocity_ufunc(velocity, columns.af, columns.flen, *columns.fv_extrapolation)
    assert ours.tobytes() == np.ascontiguousarray(expected).tobytes()


def test_per_muscle_columns_give_the_curve() -> None:
    table = [dict(row) for row in load_model("arm26").muscle_table]
    table[0]["af"] = 0.2  # one muscle differs: the constants become (m,) rows
    columns = MuscleColumns.from_parameters(parameters_from_table(table))
    assert not isinstance(columns.af, float)
    velocity = _velocities()[:, : len(columns.names)]
    expected = curves.force_velocity(
        velocity,
        af=columns.af,
        flen=columns.flen,
        fv_linear_extrap_threshold=columns.fv_linear_extrap_threshold,
    )
    ours = force_velocity_ufunc(velocity, columns.af, columns.flen, *columns.fv_extrapolation)
    assert ours.tobytes() == expected.tobytes()
