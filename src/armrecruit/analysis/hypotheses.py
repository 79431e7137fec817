"""Hypotheses for why our forces differ from the study's, each tested by re-solving our cases.

The shoulder-sum hypothesis
---------------------------
The study writes (Results, discussing its Fig. 4): "Here, the shoulder joint is considered
as fixed to the ground. The moment generated at this joint is M1 + M2." Our model (the
faithful one) asks the muscles for the inverse-dynamics moments::

    sum_i r_shoulder,i F_i = M1        sum_i r_elbow,i F_i = M2

The hypothesis is that the study's optimization asked for ``M1 + M2`` at the shoulder
instead::

    sum_i r_shoulder,i F_i = M1 + M2   sum_i r_elbow,i F_i = M2

::

    ground ///o shoulder (r_shoulder_elev, q1)        M1: moment the shoulder must supply
              |\\                                          (from inverse dynamics; it already
    upper arm |  \\ biceps (shoulder and elbow)            carries the forearm and the load)
              |    \\
              o------------------o hand + load        M2: moment at the elbow (q2)
            elbow (r_elbow_flex)    forearm

``M1 + M2`` is the shoulder moment only if ``M1`` is the generalized force of the upper
arm's *absolute* angle ``phi1 = q1`` with the forearm's absolute angle ``phi2 = q1 + q2``
(virtual work: ``tau1 = Q1 + Q2``, ``tau2 = Q2``). OpenSim's and our ``M1`` is already the
joint moment ``tau1``, and the study reports its ``M1`` as close to OpenSim's, so under
the hypothesis the elbow moment is counted twice at the shoulder. This is therefore NOT
our model; it is a candidate explanation that the study's text and its Table 2 suggest,
and this module measures how far it goes.

Only the target changes: each case's moment arms, force capacity (active and passive),
settings and frames are reused from the faithful solve, and all cases are re-solved in one
batched :func:`armrecruit.optimization.static.solve_static_optimization` call, as
:func:`armrecruit.pipeline.analyze` does. Frames whose ``M1 + M2`` the muscles cannot
produce get the solver's least-violation answer (the nearest achievable moment, at least
cost) and are counted as infeasible. That is the closest principled stand-in for what the
study's ``fmincon`` returns when no feasible point exists (a point of least constraint
violation, exit flag -2); reserve actuators are not added, since they would change the
answer at the feasible frames too.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any

import numpy as np

from armrecruit.analysis.comparison import compare_table2, table2_agreement
from armrecruit.analysis.findings import Finding, check_findings
from armrecruit.analysis.recruitment import (
    CaseRecruitment,
    RecruitmentCriteria,
    recruitment_table,
)
from armrecruit.analysis.sweep import LoadSweep, load_sweep
from armrecruit.errors import InputError

if TYPE_CHECKING:  # pragma: no cover
    from armrecruit.optimization.static import StaticOptimizationResult
    from armrecruit.pipeline import CaseResult

__all__ = [
    "ELBOW_COORDINATE",
    "SHOULDER_COORDINATE",
    "SHOULDER_SUM_AGREEMENT_COLUMNS",
    "SHOULDER_SUM_CASE_COLUMNS",
    "SHOULDER_SUM_TABLE2_COLUMNS",
    "ShoulderSumCase",
    "ShoulderSumHypothesis",
    "agreement_by_load",
    "shoulder_sum_hypothesis",
    "shoulder_sum_moments",
    "solve_shoulder_sum",
]

#: The shoulder and elbow coordinates of the study's arm (OpenSim arm26 names).
SHOULDER_COORDINATE = "r_shoulder_elev"
ELBOW_COORDINATE = "r_elbow_flex"

#: Columns of ``hypothesis_shoulder_sum.csv``: Table 2, faithful model, shoulder-sum target.
SHOULDER_SUM_TABLE2_COLUMNS = (
    "muscle",
    "load_kg",
    "paper_avg_force_n",
    "faithful_avg_force_n",
    "faithful_avg_diff_n",
    "faithful_avg_diff_pct",
    "shoulder_sum_avg_force_n",
    "shoulder_sum_avg_diff_n",
    "shoulder_sum_avg_diff_pct",
    "paper_max_force_n",
    "faithful_max_force_n",
    "faithful_max_diff_n",
    "faithful_max_diff_pct",
    "shoulder_sum_max_force_n",
    "shoulder_sum_max_diff_n",
    "shoulder_sum_max_diff_pct",
    "shoulder_sum_infeasible_frames",
)

#: Columns of ``hypothesis_shoulder_sum_agreement.csv``: one row per Table 2 load.
SHOULDER_SUM_AGREEMENT_COLUMNS = (
    "load_kg",
    "faithful_median_abs_avg_diff_pct",
    "faithful_median_abs_max_diff_pct",
    "shoulder_sum_median_abs_avg_diff_pct",
    "shoulder_sum_median_abs_max_diff_pct",
    "frames",
    "faithful_infeasible_frames",
    "shoulder_sum_infeasible_frames",
    "shoulder_sum_max_deficit_n_m",
)

#: Columns of :meth:`ShoulderSumHypothesis.case_rows`: one row per re-solved study case.
SHOULDER_SUM_CASE_COLUMNS = (
    "load_kg",
    "passive",
    "frames",
    "infeasible_frames",
    "first_infeasible_s",
    "max_deficit_n_m",
)


def _column(names: Sequence[str], name: str) -> int:
    if name not in names:
        raise InputError(
            f"expected a coordinate {name!r} for the shoulder-sum hypothesis; found "
            f"{list(names)}; fix: pass shoulder= and elbow= with the model's coordinate names"
        )
    return list(names).index(name)


def shoulder_sum_moments(
    moment_n_m: np.ndarray,
    coordinate_names: Sequence[str],
    *,
    shoulder: str = SHOULDER_COORDINATE,
    elbow: str = ELBOW_COORDINATE,
) -> np.ndarray:
    """The joint moments with the shoulder's replaced by shoulder + elbow (``M1 + M2``).

    Parameters
    ----------
    moment_n_m : array_like, shape (n, k)
        Inverse-dynamics moments, N m, one column per coordinate.
    coordinate_names : sequence of str
        The k coordinate names, in column order.
    shoulder, elbow : str, optional
        The shoulder and elbow coordinates.

    Returns
    -------
    ndarray, shape (n, k)
        A new array: the shoulder column is ``M1 + M2``, every other column unchanged.

    Raises
    ------
    InputError
        When ``shoulder`` or ``elbow`` is not in ``coordinate_names`` or the shapes disagree.
    """
    moment = np.array(moment_n_m, dtype=float)  # a copy: the input stays untouched
    if moment.ndim != 2 or moment.shape[1] != len(coordinate_names):
        raise InputError(
            f"expected moments of shape (n, {len(coordinate_names)}) for coordinates "
            f"{list(coordinate_names)}; found shape {moment.shape}; fix: time on axis 0"
        )
    i, j = _column(coordinate_names, shoulder), _column(coordinate_names, elbow)
    moment[:, i] += moment[:, j]
    return moment


@dataclass(frozen=True)
class ShoulderSumCase:
    """One case re-solved with the shoulder target ``M1 + M2``.

    Attributes
    ----------
    load_kg : float
        Hand load, kg.
    passive : bool
        Whether passive fiber force was included.
    optimization : StaticOptimizationResult
        The re-solve (``n`` frames); ``moment_deficit_n_m`` is measured against
        ``target_moment_n_m``.
    target_moment_n_m : ndarray, shape (n, k)
        The moments asked of the muscles (:func:`shoulder_sum_moments`), N m.
    infeasible_frames : int
        Frames the muscles cannot hold under the hypothesis (no reserves).
    max_deficit_n_m : float
        Largest ``|moment deficit|`` over frames and coordinates, N m (0 when feasible).
    case : CaseResult
        The faithful case with ``optimization`` swapped in, for the recruitment and
        findings code; its ``moments`` are still the physical inverse-dynamics moments.
    faithful : CaseResult
        The faithful case it was re-solved from.
    """

    load_kg: float
    passive: bool
    optimization: StaticOptimizationResult
    target_moment_n_m: np.ndarray
    infeasible_frames: int
    max_deficit_n_m: float
    case: CaseResult
    faithful: CaseResult

    @property
    def frames(self) -> int:
        """Number of frames."""
        return int(self.optimization.feasible.size)

    @property
    def first_infeasible_s(self) -> float | None:
        """Time of the first infeasible frame, s (None when all are feasible)."""
        bad = np.flatnonzero(~self.optimization.feasible)
        return float(self.case.time_s[bad[0]]) if bad.size else None


def solve_shoulder_sum(
    cases: Sequence[CaseResult],
    *,
    exponent: float = 2.0,
    min_activation: float = 0.0,
    shoulder: str = SHOULDER_COORDINATE,
    elbow: str = ELBOW_COORDINATE,
) -> tuple[ShoulderSumCase, ...]:
    """Re-solve ``cases`` with the shoulder target ``M1 + M2``, in one batched solver call.

    Each case's moment arms, force capacity and inverse-dynamics moments are reused; the
    frames of all cases are stacked on the time axis (as
    :func:`armrecruit.pipeline.analyze` stacks its loads) and split again afterwards.

    Parameters
    ----------
    cases : sequence of CaseResult
        Faithful cases (any loads and passive settings, same muscles and coordinates).
    exponent : float, optional
        Cost exponent ``p`` (the faithful solve's; default 2).
    min_activation : float, optional
        Lower activation bound (the faithful solve's; default 0).
    shoulder, elbow : str, optional
        The shoulder and elbow coordinates.

    Returns
    -------
    tuple of ShoulderSumCase
        One per case, in order (empty for no cases).

    Raises
    ------
    InputError
        When the cases disagree on muscles or coordinates, or lack the coordinates.
    """
    from armrecruit.optimization.static import select_frames, solve_static_optimization

    if not cases:
        return ()
    muscles = tuple(cases[0].optimization.muscle_names)
    coordinates = tuple(cases[0].optimization.coordinate_names)
    odd = [
        case.load_kg
        for case in cases
        if tuple(case.optimization.muscle_names) != muscles
        or tuple(case.optimization.coordinate_names) != coordinates
    ]
    if odd:
        raise InputError(
            f"expected cases with the same muscles {list(muscles)} and coordinates "
            f"{list(coordinates)}; found others at load {odd[0]:g} kg; fix: re-solve each "
            "model separately"
        )
    targets = [
        shoulder_sum_moments(c.moments.moment_n_m, coordinates, shoulder=shoulder, elbow=elbow)
        for c in cases
    ]
    stacked = solve_static_optimization(
        np.concatenate([c.geometry.moment_arm_m for c in cases], axis=0),
        np.concatenate([c.capacity.active_force_n for c in cases], axis=0),
        np.concatenate([c.capacity.passive_force_n for c in cases], axis=0),
        np.concatenate(targets, axis=0),
        exponent=exponent,
        min_activation=min_activation,
        muscle_names=muscles,
        coordinate_names=coordinates,
    )
    stops = np.cumsum([target.shape[0] for target in targets])
    results = []
    for case, target, stop in zip(cases, targets, stops, strict=True):
        rows = slice(int(stop) - target.shape[0], int(stop))
        optimization = select_frames(stacked, rows)
        results.append(
            ShoulderSumCase(
                load_kg=float(case.load_kg),
                passive=bool(case.passive),
                optimization=optimization,
                target_moment_n_m=target,
                infeasible_frames=int(np.count_nonzero(~optimization.feasible)),
                max_deficit_n_m=float(np.abs(optimization.moment_deficit_n_m).max(initial=0.0)),
                case=replace(case, optimization=optimization),
                faithful=case,
            )
        )
    return tuple(results)


def agreement_by_load(rows: Sequence[Mapping[str, Any]]) -> dict[float, dict[str, float]]:
    """:func:`armrecruit.analysis.comparison.table2_agreement` of each load's rows.

    Parameters
    ----------
    rows : sequence of mapping
        A :func:`armrecruit.analysis.comparison.compare_table2` table.

    Returns
    -------
    dict of float to dict
        Per load (kg, in the table's order): the median |%difference| of the average and of
        the maximum force and their RMS differences (N).
    """
    loads = list(dict.fromkeys(float(row["load_kg"]) for row in rows))
    return {
        load: table2_agreement([row for row in rows if float(row["load_kg"]) == load])
        for load in loads
    }


@dataclass(frozen=True)
class ShoulderSumHypothesis:
    """The study's cases re-solved under the shoulder-sum hypothesis, next to the faithful.

    Attributes
    ----------
    cases : tuple of ShoulderSumCase
        The study's cases (with passive force, then without), re-solved.
    sweep_cases : tuple of ShoulderSumCase
        The fine load sweep, re-solved (empty when none was run).
    recruitment : tuple of CaseRecruitment
        Recruitment of ``cases`` under the hypothesis.
    sweep : LoadSweep or None
        The sweep summary under the hypothesis.
    table2 : tuple of dict
        :func:`armrecruit.analysis.comparison.compare_table2` under the hypothesis.
    faithful_table2 : tuple of dict
        The same for the faithful model.
    findings : tuple of Finding
        The study's findings checked under the hypothesis.
    """

    cases: tuple[ShoulderSumCase, ...]
    sweep_cases: tuple[ShoulderSumCase, ...]
    recruitment: tuple[CaseRecruitment, ...]
    sweep: LoadSweep | None
    table2: tuple[Mapping[str, Any], ...]
    faithful_table2: tuple[Mapping[str, Any], ...]
    findings: tuple[Finding, ...]

    def case(self, load_kg: float, *, passive: bool = True) -> ShoulderSumCase:
        """The re-solved study case for ``load_kg`` and passive setting."""
        for entry in self.cases:
            if math.isclose(entry.load_kg, load_kg, abs_tol=1e-12) and entry.passive == passive:
                return entry
        raise KeyError(f"no case with load {load_kg:g} kg (passive={passive})")

    @property
    def agreement(self) -> Mapping[str, float]:
        """Median |%difference| and RMS difference over the whole of Table 2 (hypothesis)."""
        return table2_agreement(self.table2)

    @property
    def faithful_agreement(self) -> Mapping[str, float]:
        """The same for the faithful model."""
        return table2_agreement(self.faithful_table2)

    def agreement_rows(self) -> list[dict[str, Any]]:
        """Per Table 2 load: median |%diff| faithful vs hypothesis, infeasible frames.

        Keys :data:`SHOULDER_SUM_AGREEMENT_COLUMNS`; frame counts are those of the cases
        with passive force (the setting of Table 2); NaN / None where a load was not run.
        """
        faithful = agreement_by_load(self.faithful_table2)
        hypothesis = agreement_by_load(self.table2)
        rows = []
        for load, ours in hypothesis.items():
            try:
                entry = self.case(load, passive=True)
            except KeyError:
                entry = None
            rows.append(
                {
                    "load_kg": load,
                    "faithful_median_abs_avg_diff_pct": faithful[load]["median_abs_avg_diff_pct"],
                    "faithful_median_abs_max_diff_pct": faithful[load]["median_abs_max_diff_pct"],
                    "shoulder_sum_median_abs_avg_diff_pct": ours["median_abs_avg_diff_pct"],
                    "shoulder_sum_median_abs_max_diff_pct": ours["median_abs_max_diff_pct"],
                    "frames": None if entry is None else entry.frames,
                    "faithful_infeasible_frames": (
                        None
                        if entry is None
                        else int(np.count_nonzero(~entry.faithful.optimization.feasible))
                    ),
                    "shoulder_sum_infeasible_frames": (
                        None if entry is None else entry.infeasible_frames
                    ),
                    "shoulder_sum_max_deficit_n_m": (
                        math.nan if entry is None else entry.max_deficit_n_m
                    ),
                }
            )
        return rows

    def table2_rows(self) -> list[dict[str, Any]]:
        """Table 2, the faithful model and the hypothesis side by side.

        Keys :data:`SHOULDER_SUM_TABLE2_COLUMNS` (``hypothesis_shoulder_sum.csv``);
        differences are ours minus the study's.
        """
        infeasible = {
            entry.load_kg: entry.infeasible_frames for entry in self.cases if entry.passive
        }
        rows = []
        for faithful, ours in zip(self.faithful_table2, self.table2, strict=True):
            assert (faithful["muscle"], faithful["load_kg"]) == (ours["muscle"], ours["load_kg"])
            row: dict[str, Any] = {"muscle": ours["muscle"], "load_kg": ours["load_kg"]}
            for stat in ("avg", "max"):
                row[f"paper_{stat}_force_n"] = ours[f"paper_{stat}_force_n"]
                for prefix, source in (("faithful", faithful), ("shoulder_sum", ours)):
                    row[f"{prefix}_{stat}_force_n"] = source[f"ours_{stat}_force_n"]
                    row[f"{prefix}_{stat}_diff_n"] = source[f"{stat}_diff_n"]
                    row[f"{prefix}_{stat}_diff_pct"] = source[f"{stat}_diff_pct"]
            row["shoulder_sum_infeasible_frames"] = infeasible.get(float(ours["load_kg"]))
            rows.append(row)
        return rows

    def case_rows(self) -> list[dict[str, Any]]:
        """Per re-solved study case: frames, infeasible frames, first one, largest deficit."""
        return [
            {
                "load_kg": entry.load_kg,
                "passive": entry.passive,
                "frames": entry.frames,
                "infeasible_frames": entry.infeasible_frames,
                "first_infeasible_s": entry.first_infeasible_s,
                "max_deficit_n_m": entry.max_deficit_n_m,
            }
            for entry in self.cases
        ]

    def changed_findings(self, faithful: Sequence[Finding]) -> list[dict[str, Any]]:
        """The findings side by side: faithful verdict, verdict under the hypothesis.

        Parameters
        ----------
        faithful : sequence of Finding
            The faithful model's findings (same order as ``findings``).

        Returns
        -------
        list of dict
            Keys ``finding``, ``faithful``, ``shoulder_sum`` (``yes``/``no``/``n/a``),
            ``changed`` (bool) and ``shoulder_sum_evidence``.
        """
        rows = []
        for ours, theirs in zip(self.findings, faithful, strict=True):
            assert ours.key == theirs.key
            rows.append(
                {
                    "finding": ours.statement,
                    "faithful": theirs.row()["reproduced"],
                    "shoulder_sum": ours.row()["reproduced"],
                    "changed": ours.reproduced != theirs.reproduced,
                    "shoulder_sum_evidence": ours.evidence,
                }
            )
        return rows


def shoulder_sum_hypothesis(
    cases: Sequence[CaseResult],
    *,
    faithful_recruitment: Sequence[CaseRecruitment],
    max_isometric_force_n: Mapping[str, float],
    sweep_cases: Sequence[CaseResult] = (),
    exponent: float = 2.0,
    min_activation: float = 0.0,
    criteria: RecruitmentCriteria | None = None,
    builtin_motion: bool = False,
) -> ShoulderSumHypothesis:
    """Test the shoulder-sum hypothesis (module docstring) on the study's cases.

    The study's cases and the sweep are re-solved together in one
    :func:`solve_shoulder_sum` call; recruitment, the load sweep, Table 2 and the findings
    then reuse the faithful model's analysis code unchanged.

    Parameters
    ----------
    cases : sequence of CaseResult
        The study's faithful cases (with passive force, then without).
    faithful_recruitment : sequence of CaseRecruitment
        Their recruitment (for the faithful Table 2 next to the hypothesis').
    max_isometric_force_n : mapping of str to float
        F0 of each muscle, N.
    sweep_cases : sequence of CaseResult, optional
        The faithful fine load sweep (with passive force); empty: no sweep.
    exponent, min_activation : float, optional
        The faithful solve's cost exponent and lower activation bound.
    criteria : RecruitmentCriteria, optional
        The recruitment thresholds of the faithful analysis.
    builtin_motion : bool, optional
        Whether the built-in motion stood in for the study's (for the findings' notes).

    Returns
    -------
    ShoulderSumHypothesis
    """
    criteria = criteria or RecruitmentCriteria()
    solved = solve_shoulder_sum(
        tuple(cases) + tuple(sweep_cases), exponent=exponent, min_activation=min_activation
    )
    study, sweep_solved = solved[: len(cases)], solved[len(cases) :]
    options: dict[str, Any] = {
        "max_isometric_force_n": max_isometric_force_n,
        "min_activation": min_activation,
        "criteria": criteria,
    }
    recruitment = recruitment_table([entry.case for entry in study], **options)
    sweep = None
    if sweep_solved:
        sweep_entries = [entry.case for entry in sweep_solved]
        sweep = load_sweep(sweep_entries, recruitment_table(sweep_entries, **options))
    findings = check_findings(
        recruitment=recruitment,
        cases=[entry.case for entry in study],
        sweep=sweep,
        builtin_motion=builtin_motion,
    )
    return ShoulderSumHypothesis(
        cases=study,
        sweep_cases=sweep_solved,
        recruitment=recruitment,
        sweep=sweep,
        table2=tuple(compare_table2(recruitment)),
        faithful_table2=tuple(compare_table2(faithful_recruitment)),
        findings=findings,
    )
