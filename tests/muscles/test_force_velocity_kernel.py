"""The compiled force-velocity curve equals ``curves.force_velocity`` bit for bit."""

from __future__ import annotations

import numpy as np
import pytest

from armrecruit.model.model import load_model
from armrecruit.muscles import curves, force
from armrecruit.muscles.force import _force_velocity, _MuscleColumns
from armrecruit.muscles.parameters import parameters_from_table


def _velocities() -> np.ndarray:
    rng = np.random.default_rng(0)
    v = rng.standard_normal(20_011) * 10.0 ** rng.integers(-6, 2, 20_011)
    edges = [0.0, -0.0, -1.0, np.nextafter(-1.0, -2.0), 1e-300, -1e-300, np.nan, np.inf, -np.inf]
    return np.concatenate([v, edges]).reshape(-1, 7)


@pytest.mark.parametrize(
    ("af", "flen", "threshold"),
    [(0.3, 1.8, 0.95), (0.25, 1.4, 0.95), (0.1, 1.2, 0.9), (1.0, 3.0, 0.5)],
)
def test_kernel_equals_the_numpy_curve(af: float, flen: float, threshold: float) -> None:
    from armrecruit.muscles._kernels import force_velocity_scalar

    velocity = _velocities()
    reference = curves.force_velocity(
        velocity, af=af, flen=flen, fv_linear_extrap_threshold=threshold
    )
    out = np.empty_like(velocity)
    force_velocity_scalar(
        velocity, af, flen, *force._scalar_extrapolation(af, flen, threshold), out
    )
    assert out.tobytes() == reference.tobytes()


@pytest.mark.parametrize("name", ["arm26", "paper"])
def test_preset_columns_take_the_kernel_and_agree(name: str) -> None:
    columns = _MuscleColumns.from_parameters(parameters_from_table(load_model(name).muscle_table))
    assert isinstance(columns.af, float)  # the presets share their curve constants
    velocity = np.asfortranarray(_velocities()[:, : len(columns.names)])  # any layout
    reference = curves.force_velocity(
        velocity,
        af=columns.af,
        flen=columns.flen,
        fv_linear_extrap_threshold=columns.fv_linear_extrap_threshold,
    )
    assert _force_velocity(velocity, columns).tobytes() == np.ascontiguousarray(reference).tobytes()


def test_per_muscle_constants_use_the_numpy_curve() -> None:
    table = [dict(row) for row in load_model("arm26").muscle_table]
    table[0]["af"] = 0.2  # one muscle differs: the constants become (m,) rows
    columns = _MuscleColumns.from_parameters(parameters_from_table(table))
    assert not isinstance(columns.af, float)
    velocity = _velocities()[:, : len(columns.names)]
    reference = curves.force_velocity(
        velocity,
        af=columns.af,
        flen=columns.flen,
        fv_linear_extrap_threshold=columns.fv_linear_extrap_threshold,
    )
    assert _force_velocity(velocity, columns).tobytes() == reference.tobytes()
