"""The load sweep: first recruited/saturated loads, load limit and limiting muscles."""

from __future__ import annotations

import math

import numpy as np
import pytest

from armrecruit.analysis.recruitment import recruitment_table
from armrecruit.analysis.sweep import LOAD_LIMIT_COLUMNS, SWEEP_COLUMNS, load_sweep
from armrecruit.errors import InputError

LOADS = (0.0, 1.0, 2.0, 3.0, 4.0)


def _sweep_cases(case_factory):
    """BIClong's activation grows with load and saturates at 2 kg; BRA joins at 2 kg;
    from 3 kg on frames 50.. are infeasible with BIClong and BRA at their bound."""
    cases = []
    for load in LOADS:
        a = np.zeros((121, 7))
        a[:, 0] = min(0.3 + 0.35 * load, 1.0)
        if load >= 2.0:
            a[:, 2] = 0.1 * load
        feasible = np.ones(121, dtype=bool)
        if load >= 3.0:
            feasible[50:] = False
            a[50:, 2] = 1.0
        cases.append(case_factory(load, a, feasible=feasible))
    return cases


def test_sweep_summary(case_factory, f0_n):
    cases = _sweep_cases(case_factory)
    sweep = load_sweep(cases, recruitment_table(cases, max_isometric_force_n=f0_n))
    big = sweep.index("BIClong")
    bra = sweep.index("BRA")
    assert sweep.first_recruited_load_kg[big] == 0.0
    assert sweep.first_saturated_load_kg[big] == 2.0
    assert sweep.first_recruited_load_kg[bra] == 2.0
    assert sweep.first_saturated_load_kg[bra] == 3.0
    assert math.isnan(sweep.first_recruited_load_kg[sweep.index("BRD")])
    assert sweep.max_feasible_load_kg == 2.0
    assert sweep.first_infeasible_load_kg == 3.0
    assert sweep.first_infeasible_time_s == pytest.approx(cases[3].time_s[50])
    assert sweep.limiting_muscles == ("BIClong", "BRA")
    assert sweep.feasible.tolist() == [True, True, True, False, False]
    assert sweep.infeasible_frames.tolist() == [0, 0, 0, 71, 71]
    assert sweep.step_kg == 1.0
    rows = sweep.rows()
    assert len(rows) == 5 * 7 and set(rows[0]) == set(SWEEP_COLUMNS)
    (limit,) = sweep.limit_rows()
    assert set(limit) == set(LOAD_LIMIT_COLUMNS) and limit["limiting_muscles"] == "BIClong;BRA"


def test_every_load_feasible_gives_the_largest_load_and_no_limiting_muscle(case_factory, f0_n):
    cases = _sweep_cases(case_factory)[:3]
    sweep = load_sweep(cases, recruitment_table(cases, max_isometric_force_n=f0_n))
    assert sweep.max_feasible_load_kg == 2.0
    assert sweep.first_infeasible_load_kg is None and sweep.limiting_muscles == ()


def test_first_load_infeasible_gives_nan_limit(case_factory, f0_n):
    cases = _sweep_cases(case_factory)[3:]
    sweep = load_sweep(cases, recruitment_table(cases, max_isometric_force_n=f0_n))
    assert math.isnan(sweep.max_feasible_load_kg) and sweep.first_infeasible_load_kg == 3.0


def test_unsorted_or_mixed_sweeps_are_rejected(case_factory, f0_n):
    cases = _sweep_cases(case_factory)
    rec = recruitment_table(cases, max_isometric_force_n=f0_n)
    with pytest.raises(InputError, match="increasing"):
        load_sweep(cases[::-1], rec[::-1])
    with pytest.raises(InputError):
        load_sweep(cases, rec[:2])
    mixed = [*cases[:2], case_factory(5.0, np.zeros((121, 7)), passive=False)]
    with pytest.raises(InputError, match="passive"):
        load_sweep(mixed, recruitment_table(mixed, max_isometric_force_n=f0_n))
