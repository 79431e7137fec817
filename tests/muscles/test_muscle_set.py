"""MuscleSet and the muscle tables of the shipped presets."""

from __future__ import annotations

import math
import sys
import types
from dataclasses import dataclass
from types import MappingProxyType, SimpleNamespace

import numpy as np
import pytest

from armrecruit.errors import ModelError
from armrecruit.muscles.geometry import COORDINATE_NAMES, GeometryState, geometry_from_spec
from armrecruit.muscles.muscle_set import MuscleSet, muscle_set_from_model, muscle_set_from_tables
from armrecruit.muscles.parameters import arm26_parameters, brachioradialis_parameters
from armrecruit.muscles.pigeon import PAPER_MUSCLES, PigeonGeometry


def test_paper_tables_hold_published_parameters(paper_tables: dict) -> None:
    muscle_set = muscle_set_from_tables(paper_tables["muscles"], paper_tables["geometry"])
    assert muscle_set.names == PAPER_MUSCLES
    published = {p.name: p for p in (*arm26_parameters(), brachioradialis_parameters())}
    assert muscle_set.parameters == tuple(published[n] for n in PAPER_MUSCLES)
    assert isinstance(muscle_set.geometry, PigeonGeometry)
    assert muscle_set.geometry == PigeonGeometry()  # the table restates the defaults


def test_arm26_tables_hold_arm26_parameters(arm26_tables: dict) -> None:
    from armrecruit.muscles.parameters import parameters_from_table

    assert parameters_from_table(arm26_tables["muscles"]) == arm26_parameters()
    assert arm26_tables["geometry"] == {"kind": "arm26_surrogate"}


def test_evaluate_over_the_study_motion_range(paper_tables: dict) -> None:
    model = SimpleNamespace(
        name="paper",
        muscle_table=tuple(MappingProxyType(row) for row in paper_tables["muscles"]),
        geometry_table=MappingProxyType(paper_tables["geometry"]),
    )
    muscle_set = muscle_set_from_model(model)
    q = np.column_stack([np.zeros(50), np.linspace(0, math.pi / 2, 50)])
    qd = np.column_stack([np.zeros(50), np.full(50, 2.0)])
    state, capacity = muscle_set.evaluate(q, qd, passive=True)
    assert state.moment_arm_m.shape == (50, 2, 7)
    assert capacity.active_force_n.shape == (50, 7)
    assert np.all(capacity.active_force_n > 0)
    # flexing: flexors shorten (less force), extensors lengthen
    assert np.all(state.lengthening_speed_m_s[:, :4] < 0)
    assert np.all(state.lengthening_speed_m_s[:, 4:] > 0)
    # fibers stay physiological over the study's motion
    lopt = np.array([p.optimal_fiber_length_m for p in muscle_set.parameters])
    assert np.all((capacity.fiber_length_m / lopt > 0.5) & (capacity.fiber_length_m / lopt < 1.5))
    _, ideal = muscle_set.evaluate(q, qd, ideal=True)
    np.testing.assert_array_equal(ideal.passive_force_n, 0.0)


def test_model_without_muscles_or_geometry(paper_tables: dict) -> None:
    with pytest.raises(ModelError, match=r"\[\[muscles\]\]"):
        muscle_set_from_model(SimpleNamespace(name="x", muscle_table=(), geometry_table=None))
    with pytest.raises(ModelError, match=r"\[geometry\] table"):
        muscle_set_from_tables(paper_tables["muscles"], None)


def test_geometry_from_spec_kinds_and_errors(monkeypatch: pytest.MonkeyPatch) -> None:
    with pytest.raises(ModelError, match="kind"):
        geometry_from_spec({"kind": "spline"}, ["BRA"])
    with pytest.raises(ModelError, match="kind"):
        geometry_from_spec({}, ["BRA"])

    @dataclass(frozen=True)
    class FakeSurrogate:
        muscle_names: tuple[str, ...] = ("TRIlong", "BRA")
        coordinate_names: tuple[str, ...] = COORDINATE_NAMES

        @classmethod
        def from_package_data(cls) -> FakeSurrogate:
            return cls()

        def evaluate(self, q_rad: np.ndarray, qd_rad_s: np.ndarray) -> GeometryState:
            raise NotImplementedError

    module = types.ModuleType("armrecruit.muscles.arm26_surrogate")
    module.Arm26SurrogateGeometry = FakeSurrogate  # type: ignore[attr-defined]
    monkeypatch.setitem(sys.modules, "armrecruit.muscles.arm26_surrogate", module)
    assert isinstance(
        geometry_from_spec({"kind": "arm26_surrogate"}, ["TRIlong", "BRA"]), FakeSurrogate
    )
    with pytest.raises(ModelError, match="provide muscles"):
        geometry_from_spec({"kind": "arm26_surrogate"}, ["BRA", "TRIlong"])


def test_muscle_set_rejects_mismatched_parameters() -> None:
    with pytest.raises(ModelError, match="geometry's order"):
        MuscleSet(parameters=arm26_parameters(), geometry=PigeonGeometry())
