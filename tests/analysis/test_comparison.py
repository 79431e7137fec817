"""Table 2 side by side: differences in N and %, NaN for what we did not run."""

from __future__ import annotations

import math

import numpy as np
import pytest

from armrecruit.analysis.comparison import TABLE2_COLUMNS, compare_table2, table2_agreement
from armrecruit.analysis.paper import Table2Entry
from armrecruit.analysis.recruitment import recruitment_table


def test_differences_are_ours_minus_the_study(case_factory, f0_n):
    a = np.zeros((121, 7))
    a[:, 0] = 0.2  # BIClong: 0.2 * 624.3 = 124.86 N everywhere
    cases = [case_factory(0.0, a), case_factory(0.0, a * 2, passive=False)]
    rec = recruitment_table(cases, max_isometric_force_n=f0_n)
    table = [Table2Entry("BIClong", 0.0, 100.0, 130.0), Table2Entry("BIClong", 2.0, 1.0, 2.0)]
    rows = compare_table2(rec, table=table)
    assert set(rows[0]) == set(TABLE2_COLUMNS)
    first = rows[0]
    assert first["ours_avg_force_n"] == pytest.approx(124.86)  # the passive case only
    assert first["avg_diff_n"] == pytest.approx(24.86)
    assert first["avg_diff_pct"] == pytest.approx(24.86)
    assert first["max_diff_n"] == pytest.approx(124.86 - 130.0)
    assert all(math.isnan(rows[1][k]) for k in ("ours_avg_force_n", "avg_diff_pct"))
    agreement = table2_agreement(rows)
    assert agreement["median_abs_avg_diff_pct"] == pytest.approx(24.86)
    assert agreement["rms_max_diff_n"] == pytest.approx(130.0 - 124.86)


def test_agreement_of_nothing_is_nan():
    rows = [
        {
            "avg_diff_n": math.nan,
            "max_diff_n": math.nan,
            "avg_diff_pct": math.nan,
            "max_diff_pct": math.nan,
        }
    ]
    assert all(math.isnan(v) for v in table2_agreement(rows).values())
