"""The shoulder-sum hypothesis: the re-solve is exactly a static optimization with the
shoulder target M1 + M2, nothing else changes, and its agreement with Table 2 follows from
the data."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from armrecruit.analysis.comparison import compare_table2, table2_agreement
from armrecruit.analysis.hypotheses import (
    SHOULDER_SUM_AGREEMENT_COLUMNS,
    SHOULDER_SUM_TABLE2_COLUMNS,
    agreement_by_load,
    shoulder_sum_hypothesis,
    shoulder_sum_moments,
    solve_shoulder_sum,
)
from armrecruit.analysis.paper import paper_table2_lookup
from armrecruit.analysis.recruitment import recruitment_table
from armrecruit.errors import InputError
from armrecruit.optimization.static import solve_static_optimization

COORDINATES = ("r_shoulder_elev", "r_elbow_flex")


@pytest.fixture(scope="module")
def analysis():
    """Real cases: built-in motion, paper model, 0 and 3 kg with passive force."""
    from armrecruit.pipeline import analyze

    return analyze(model="paper", loads_kg=(0.0, 3.0), passive=True)


def _direct(case, moment_n_m):
    return solve_static_optimization(
        case.geometry.moment_arm_m,
        case.capacity.active_force_n,
        case.capacity.passive_force_n,
        moment_n_m,
        muscle_names=case.muscle_names,
        coordinate_names=case.optimization.coordinate_names,
    )


def _assert_same(result, expected, rows=slice(None)):
    for name in ("activation", "muscle_force_n", "moment_deficit_n_m", "max_residual_n_m"):
        np.testing.assert_allclose(
            getattr(result, name)[rows], getattr(expected, name)[rows], rtol=0, atol=1e-12
        )
    np.testing.assert_array_equal(result.feasible[rows], expected.feasible[rows])


def test_shoulder_sum_moments_adds_the_elbow_column_by_name():
    moment = np.array([[1.0, 10.0], [2.0, -3.0]])
    out = shoulder_sum_moments(moment, COORDINATES)
    np.testing.assert_array_equal(out, [[11.0, 10.0], [-1.0, -3.0]])
    np.testing.assert_array_equal(moment, [[1.0, 10.0], [2.0, -3.0]])  # input untouched
    swapped = shoulder_sum_moments(moment[:, ::-1], COORDINATES[::-1])
    np.testing.assert_array_equal(swapped, [[10.0, 11.0], [-3.0, -1.0]])
    with pytest.raises(InputError, match="r_shoulder_elev"):
        shoulder_sum_moments(moment, ("hip", "knee"))
    with pytest.raises(InputError, match="shape"):
        shoulder_sum_moments(moment[:, :1], COORDINATES)


def test_batched_re_solve_equals_a_direct_solve_with_modified_moments(analysis):
    solved = solve_shoulder_sum(analysis.cases)
    assert [entry.load_kg for entry in solved] == [0.0, 3.0]
    for case, entry in zip(analysis.cases, solved, strict=True):
        modified = case.moments.moment_n_m.copy()
        modified[:, 0] = case.moments.moment_n_m[:, 0] + case.moments.moment_n_m[:, 1]
        expected = _direct(case, modified)
        _assert_same(entry.optimization, expected)
        np.testing.assert_array_equal(entry.target_moment_n_m, modified)
        assert entry.infeasible_frames == int(np.count_nonzero(~expected.feasible))
        assert entry.max_deficit_n_m == pytest.approx(
            np.abs(expected.moment_deficit_n_m).max(), abs=1e-12
        )
        assert entry.case.optimization is entry.optimization and entry.faithful is case
        # the faithful case and its physical moments are left as they were
        np.testing.assert_array_equal(entry.case.moments.moment_n_m, case.moments.moment_n_m)


def test_frames_without_elbow_moment_equal_the_faithful_solve(analysis):
    case = analysis.case(3.0)
    moment = case.moments.moment_n_m.copy()
    half = moment.shape[0] // 2
    moment[:half, 1] = 0.0  # M2 = 0 on the first half: M1 + M2 = M1 there
    edited = replace(case, moments=replace(case.moments, moment_n_m=moment))
    (entry,) = solve_shoulder_sum([edited])
    faithful = _direct(edited, moment)
    _assert_same(entry.optimization, faithful, slice(0, half))
    # on the other half the target differs, and so does the answer
    assert (
        np.abs(entry.optimization.muscle_force_n[half:] - faithful.muscle_force_n[half:]).max()
        > 1.0
    )


def test_only_the_shoulder_target_changes(analysis):
    """At feasible frames the muscles make M1 + M2 at the shoulder and M2 at the elbow."""
    for entry in solve_shoulder_sum(analysis.cases):
        case = entry.faithful
        achieved = np.einsum(
            "nkm,nm->nk", case.geometry.moment_arm_m, entry.optimization.muscle_force_n
        )
        ok = entry.optimization.feasible
        assert ok.any()
        m1, m2 = case.moments.moment_n_m[:, 0], case.moments.moment_n_m[:, 1]
        np.testing.assert_allclose(achieved[ok, 0], (m1 + m2)[ok], atol=1e-5)
        np.testing.assert_allclose(achieved[ok, 1], m2[ok], atol=1e-5)


def test_cases_of_different_models_are_refused(analysis):
    case = analysis.case(0.0)
    other = replace(
        case, optimization=replace(case.optimization, muscle_names=case.muscle_names[::-1])
    )
    with pytest.raises(InputError, match="same muscles"):
        solve_shoulder_sum([case, other])
    assert solve_shoulder_sum([]) == ()


def test_agreement_per_load_is_computed_from_the_table(analysis):
    from armrecruit.study import _max_isometric_forces

    f0 = _max_isometric_forces(analysis.model)
    faithful = recruitment_table(analysis.cases, max_isometric_force_n=f0)
    result = shoulder_sum_hypothesis(
        analysis.cases, faithful_recruitment=faithful, max_isometric_force_n=f0
    )
    paper = paper_table2_lookup()
    rows = {row["load_kg"]: row for row in result.agreement_rows()}
    assert set(rows[0.0]) == set(SHOULDER_SUM_AGREEMENT_COLUMNS)
    for load, source, prefix in (
        (3.0, result.recruitment, "shoulder_sum"),
        (3.0, faithful, "faithful"),
        (0.0, result.recruitment, "shoulder_sum"),
    ):
        (entry,) = [r for r in source if r.load_kg == load]
        for stat, ours in (("avg", entry.avg_force_n), ("max", entry.peak_force_n)):
            published = np.array(
                [getattr(paper[(m, load)], f"{stat}_force_n") for m in entry.muscle_names]
            )
            expected = np.median(np.abs(100 * (ours - published) / published))
            assert rows[load][f"{prefix}_median_abs_{stat}_diff_pct"] == pytest.approx(
                expected, rel=1e-12
            )
    assert rows[3.0]["shoulder_sum_infeasible_frames"] == result.case(3.0).infeasible_frames
    assert rows[3.0]["faithful_infeasible_frames"] == analysis.case(3.0).infeasible_frames.size
    # loads we did not run have no agreement
    assert math.isnan(rows[5.0]["shoulder_sum_median_abs_avg_diff_pct"])
    assert rows[5.0]["frames"] is None
    # the per-load helper is table2_agreement on each load's rows
    by_load = agreement_by_load(result.table2)
    assert by_load[3.0] == table2_agreement([r for r in result.table2 if r["load_kg"] == 3.0])
    # the side-by-side table is the two comparisons, unchanged
    side = result.table2_rows()
    assert set(side[0]) == set(SHOULDER_SUM_TABLE2_COLUMNS)
    for row, ours, theirs in zip(side, result.table2, compare_table2(faithful), strict=True):
        assert row["shoulder_sum_max_force_n"] == ours["ours_max_force_n"] or (
            math.isnan(row["shoulder_sum_max_force_n"]) and math.isnan(ours["ours_max_force_n"])
        )
        assert row["faithful_avg_diff_pct"] == theirs["avg_diff_pct"] or math.isnan(
            theirs["avg_diff_pct"]
        )
    # the findings are checked (no sweep and no passive-free cases here: some are n/a)
    changed = result.changed_findings(result.findings)
    assert [row["changed"] for row in changed] == [False] * len(changed)


def test_golden_trilat_at_3kg_on_the_study_motion(arm26_motion):
    """Regression value recorded once from our own run (2026-12; the study's arm26 motion,
    paper model, passive force, default solver), not from the study (which reports 615.29 N
    for TRIlat's maximum at 3 kg). It legitimately changes when the paper preset, the
    Pigeon geometry, the Thelen curves, the spline derivatives or the solver's optimum
    change; update it then, saying why in the commit. The same run's faithful TRIlat
    maximum is ~235 N."""
    from armrecruit.errors import RangeWarning
    from armrecruit.pipeline import analyze

    # the motion's first frame is 0.05 deg below the paper model's elbow range (known)
    with pytest.warns(RangeWarning, match="r_elbow_flex"):
        result = analyze(arm26_motion, model="paper", loads_kg=(3.0,), passive=True)
    (entry,) = solve_shoulder_sum(result.cases)
    i = entry.optimization.muscle_names.index("TRIlat")
    assert entry.optimization.muscle_force_n[:, i].max() == pytest.approx(
        620.7525873132478, rel=1e-6
    )
    assert entry.infeasible_frames == 2
