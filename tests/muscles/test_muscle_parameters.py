"""Muscle parameters: published values, validation, and model-file tables."""

from __future__ import annotations

import math

import pytest

from armrecruit.errors import ModelError
from armrecruit.muscles.parameters import (
    ThelenParameters,
    arm26_parameters,
    brachioradialis_parameters,
    parameters_from_table,
)


def test_arm26_values_and_order() -> None:
    muscles = arm26_parameters()
    assert [m.name for m in muscles] == [
        "TRIlong",
        "TRIlat",
        "TRImed",
        "BIClong",
        "BICshort",
        "BRA",
    ]
    bra = muscles[-1]
    assert (
        bra.max_isometric_force_n,
        bra.optimal_fiber_length_m,
        bra.tendon_slack_length_m,
        bra.pennation_at_optimal_rad,
    ) == (987.26, 0.0858, 0.0535, 0.0)
    assert muscles[0].pennation_at_optimal_rad == 0.20944
    for m in muscles:
        assert (m.kshape_active, m.kshape_passive, m.af, m.flen) == (0.5, 4.0, 0.3, 1.8)
        assert m.max_contraction_velocity_m_s == pytest.approx(10 * m.optimal_fiber_length_m)


def test_brachioradialis_holzbaur() -> None:
    brd = brachioradialis_parameters()
    assert (
        brd.name,
        brd.max_isometric_force_n,
        brd.optimal_fiber_length_m,
        brd.tendon_slack_length_m,
        brd.pennation_at_optimal_rad,
    ) == ("BRD", 261.33, 0.173, 0.133, 0.0)


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"max_isometric_force_n": 0.0}, "max_isometric_force_n > 0"),
        ({"optimal_fiber_length_m": -0.1}, "optimal_fiber_length_m > 0"),
        ({"tendon_slack_length_m": -0.1}, "tendon_slack_length_m >= 0"),
        ({"pennation_at_optimal_rad": math.pi / 2}, r"\[0, pi/2\)"),
        ({"flen": 0.9}, "flen > 1"),
        ({"af": float("nan")}, "finite"),
        ({"kshape_active": "0.5"}, "a number"),
        ({"name": ""}, "non-empty"),
    ],
)
def test_validation(change: dict, message: str) -> None:
    values = {
        "name": "X",
        "max_isometric_force_n": 100.0,
        "optimal_fiber_length_m": 0.1,
        "tendon_slack_length_m": 0.2,
        "pennation_at_optimal_rad": 0.1,
    } | change
    with pytest.raises(ModelError, match=message):
        ThelenParameters(**values)


def test_from_table_roundtrip_and_optional_keys() -> None:
    rows = [
        {
            "name": "A",
            "max_isometric_force_n": 100,
            "optimal_fiber_length_m": 0.1,
            "tendon_slack_length_m": 0.2,
            "pennation_at_optimal_rad": 0.0,
            "af": 0.25,
        }
    ]
    (a,) = parameters_from_table(rows)
    assert a.af == 0.25 and a.flen == 1.8
    assert isinstance(a.max_isometric_force_n, float)


@pytest.mark.parametrize(
    ("rows", "message"),
    [
        ([{"name": "A", "max_isometric_force_n": 1.0}], "optimal_fiber_length_m"),
        (
            [
                {
                    "name": "A",
                    "max_isometric_force_n": 1.0,
                    "optimal_fiber_length_m": 0.1,
                    "tendon_slack_length_m": 0.2,
                    "pennation_at_optimal_rad": 0.0,
                    "f0": 3,
                }
            ],
            "f0",
        ),
        ([], "at least one"),
        (["A"], "to be a table"),
    ],
)
def test_from_table_errors(rows: list, message: str) -> None:
    with pytest.raises(ModelError, match=message):
        parameters_from_table(rows)


def test_from_table_duplicate_names(paper_tables: dict) -> None:
    rows = list(paper_tables["muscles"])
    with pytest.raises(ModelError, match="twice"):
        parameters_from_table([*rows, rows[0]])
