"""What the reproduction report says, independent of its format (HTML or Markdown).

:func:`report_sections` turns a :class:`armrecruit.study.ReproductionResult` into a list of
:class:`Section` objects holding paragraphs and tables of already formatted strings; the
HTML and Markdown writers only lay them out.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from armrecruit.analysis.comparison import TABLE2_COLUMNS, table2_agreement
from armrecruit.analysis.hypotheses import SHOULDER_SUM_CASE_COLUMNS
from armrecruit.analysis.paper import PAPER_CITATION, PAPER_TITLE
from armrecruit.study import SOLVER_COLUMNS

if TYPE_CHECKING:  # pragma: no cover
    from armrecruit.analysis.hypotheses import ShoulderSumHypothesis
    from armrecruit.study import ReproductionResult

__all__ = ["Section", "Table", "format_cell", "report_sections", "report_title"]


@dataclass(frozen=True)
class Table:
    """A table of formatted cells."""

    columns: tuple[str, ...]
    rows: tuple[tuple[str, ...], ...]
    caption: str = ""


@dataclass(frozen=True)
class Section:
    """A report section: a heading, paragraphs, tables, and figure ids (in that order)."""

    title: str
    paragraphs: tuple[str, ...] = ()
    tables: tuple[Table, ...] = ()
    figures: tuple[str, ...] = field(default_factory=tuple)


def format_cell(value: Any, digits: int = 4) -> str:
    """A value as report text: booleans yes/no, NaN and None as "-", floats to ``digits``."""
    if value is None:
        return "-"
    if isinstance(value, bool | np.bool_):
        return "yes" if value else "no"
    if isinstance(value, float | np.floating):
        if not math.isfinite(value):
            return "-"
        return f"{value:.{digits}g}" if abs(value) < 1e5 else f"{value:.3e}"
    return str(value)


def _table(
    rows: Sequence[Mapping[str, Any]],
    columns: Sequence[str],
    *,
    headers: Sequence[str] | None = None,
    caption: str = "",
    digits: int = 4,
) -> Table:
    if headers is not None and len(headers) != len(columns):
        raise ValueError(
            f"expected one header per column; found {len(headers)} headers for columns "
            f"{list(columns)}; fix: align the headers with the columns"
        )
    return Table(
        columns=tuple(headers or columns),
        rows=tuple(tuple(format_cell(row.get(c), digits) for c in columns) for row in rows),
        caption=caption,
    )


def report_title() -> str:
    return f"Reproduction: {PAPER_TITLE}"


def _overview(result: ReproductionResult) -> Section:
    verdicts = [f.reproduced for f in result.findings]
    yes = sum(v is True for v in verdicts)
    checked = sum(v is not None for v in verdicts)
    sweep = result.sweep
    limit = (
        f" The muscles hold up to {format_cell(sweep.max_feasible_load_kg)} kg through the "
        f"whole motion without reserves (sweep step {format_cell(sweep.step_kg)} kg)."
        if sweep is not None
        else ""
    )
    feasible = (
        "Every frame of the study's cases is feasible."
        if result.all_feasible
        else "Some frames of the study's cases are infeasible (see Solver status)."
    )
    return Section(
        "Overview",
        paragraphs=(
            f"Study: {PAPER_CITATION}.",
            f"Motion: {result.passive.source or 'in memory'}; model: {result.model.name}; "
            f"hand loads: {', '.join(f'{x:g}' for x in result.loads_kg)} kg, each with and "
            "without passive fiber force.",
            f"{yes} of {checked} checked findings reproduced ({len(verdicts)} findings). "
            f"{feasible}{limit}",
        ),
    )


_GEOMETRY_SOURCES = {
    "pigeon1996": (
        "elbow moment arms from the polynomials of Pigeon, Yahia & Feldman (1996), J Biomech "
        "29:1365 (the study's source); constant shoulder moment arms (biceps +29.21 mm, "
        "triceps long head -25.40 mm); muscle-tendon lengths integrated from the moment arms "
        "starting at the reference lengths at the reference pose"
    ),
    "arm26_surrogate": "a smooth fit of OpenSim arm26's muscle paths (lengths and moment arms)",
}


def _muscle_sources(model: Any, parameters: Sequence[Any]) -> list[str]:
    """Where each muscle's parameters come from, judged from the models themselves.

    A muscle whose parameters are those of the same-named muscle of the ``arm26`` preset
    (read through :func:`armrecruit.model.model.load_model`, i.e. OpenSim's arm26.osim) is
    labelled so, the brachioradialis of
    :func:`armrecruit.muscles.parameters.brachioradialis_parameters` by its citation; any
    other muscle by the model's ``[[muscles]]`` table it was read from. Nothing here repeats
    a parameter value.
    """
    from armrecruit.model.model import load_model
    from armrecruit.muscles.muscle_set import muscle_set_from_model
    from armrecruit.muscles.parameters import brachioradialis_parameters

    arm26 = load_model("arm26")
    published = {p.name: p for p in muscle_set_from_model(arm26).parameters}
    given = {str(row["name"]) for row in model.muscle_table}
    sources = []
    for p in parameters:
        if published.get(p.name) == p:
            sources.append("OpenSim arm26.osim (as the arm26 preset)")
        elif p == brachioradialis_parameters():
            sources.append("Holzbaur et al. (2005)")
        elif p.name in given:
            sources.append(f"[[muscles]] of model {model.name}")
        else:
            sources.append(f"muscle set of model {model.name}")
    return sources


_CURVE_CONSTANTS = (
    ("kshape_active", "KshapeActive"),
    ("kshape_passive", "KshapePassive"),
    ("fmax_muscle_strain", "FmaxMuscleStrain"),
    ("af", "Af"),
    ("flen", "Flen"),
    ("max_contraction_velocity_lopt_s", "v_max (l_opt/s)"),
)


def _curve_constants(parameters: Sequence[Any]) -> str:
    """The Thelen curve constants, once if every muscle shares them, else per muscle."""
    parts = []
    for attribute, label in _CURVE_CONSTANTS:
        values = {getattr(p, attribute) for p in parameters}
        if len(values) == 1:
            parts.append(f"{label} {values.pop():g}")
        else:
            parts.append(
                f"{label} " + "/".join(f"{p.name} {getattr(p, attribute):g}" for p in parameters)
            )
    return ", ".join(parts)


def _model_section(result: ReproductionResult) -> Section:
    from armrecruit.muscles.muscle_set import muscle_set_from_model

    model = result.model
    settings = result.passive.settings
    parameters = muscle_set_from_model(model).parameters
    segments = [
        {
            "segment": s.name,
            "mass_kg": s.mass_kg,
            "com_m": ", ".join(f"{x:.4g}" for x in s.com_m),
            "izz_kg_m2": float(s.inertia_kg_m2[2, 2]),
        }
        for s in model.segments
    ]
    joints = [
        {
            "coordinate": j.coordinate,
            "offset_m": ", ".join(f"{x:.4g}" for x in j.parent_offset_m),
            "axis": ", ".join(f"{x:.4g}" for x in j.axis),
            "range_deg": "{:.0f} to {:.0f}".format(*np.degrees(j.range_rad)),
        }
        for j in model.joints
    ]
    muscles = [
        {
            "muscle": p.name,
            "f0_n": p.max_isometric_force_n,
            "lopt_m": p.optimal_fiber_length_m,
            "lts_m": p.tendon_slack_length_m,
            "pennation_deg": math.degrees(p.pennation_at_optimal_rad),
            "source": source,
        }
        for p, source in zip(parameters, _muscle_sources(model, parameters), strict=True)
    ]
    geometry = dict(model.geometry_table or {})
    geometry_kind = str(geometry.get("kind", "default of the model"))
    settings_text = "; ".join(
        f"{key} = {dict(value) if isinstance(value, Mapping) else value}"
        for key, value in geometry.items()
        if key != "kind"
    )
    geometry_source = _GEOMETRY_SOURCES.get(geometry_kind, "")
    return Section(
        "Model and parameters",
        paragraphs=(
            f"{model.name}: {model.description}",
            f"Sources: {model.source}",
            f"Muscle geometry: {geometry_kind}: {geometry_source} ({settings_text or 'no settings'}"
            ").",
            "Muscle curves: Thelen (2003) as OpenSim's Thelen2003Muscle, rigid tendon; curve "
            f"constants: {_curve_constants(parameters)}.",
            "Static optimization: minimize sum a_i^p with p = "
            f"{settings.exponent:g}, activation bounds [{settings.min_activation:g}, 1], "
            f"no reserves; Thelen (2003) muscles, rigid tendon; derivatives: "
            f"{settings.derivatives}; low-pass: "
            f"{'none' if settings.lowpass_hz is None else f'{settings.lowpass_hz:g} Hz'}.",
            f"Recruitment criteria: {result.criteria.describe()}.",
        ),
        tables=(
            _table(
                segments,
                ("segment", "mass_kg", "com_m", "izz_kg_m2"),
                headers=("segment", "mass (kg)", "COM (m)", "Izz about COM (kg m^2)"),
            ),
            _table(
                joints,
                ("coordinate", "offset_m", "axis", "range_deg"),
                headers=("coordinate", "joint centre in parent (m)", "axis", "range (deg)"),
            ),
            _table(
                muscles,
                ("muscle", "f0_n", "lopt_m", "lts_m", "pennation_deg", "source"),
                headers=(
                    "muscle",
                    "F0 (N)",
                    "l_opt (m)",
                    "l_ts (m)",
                    "pennation (deg)",
                    "source",
                ),
                caption=f"Muscle parameters as used: the muscle set of model {model.name}",
            ),
        ),
    )


def _findings_section(result: ReproductionResult) -> Section:
    return Section(
        "The study's findings, checked",
        paragraphs=(
            "Each finding is checked by code from the results; the evidence quotes the numbers "
            "used. 'n/a': the cases needed were not run. Notes name candidate reasons where "
            "we differ; they are not measured.",
        ),
        tables=(
            _table(
                result.findings_rows(),
                ("finding", "reproduced", "evidence", "note"),
            ),
        ),
    )


def _table2_section(result: ReproductionResult) -> Section:
    rows = list(result.table2)
    agreement = table2_agreement(rows)
    columns = TABLE2_COLUMNS
    headers = (
        "muscle",
        "load (kg)",
        "study avg (N)",
        "ours avg (N)",
        "diff (N)",
        "diff (%)",
        "study max (N)",
        "ours max (N)",
        "diff (N)",
        "diff (%)",
    )
    return Section(
        "Table 2 side by side",
        paragraphs=(
            f"The study's Table 2 (with passive force) next to our cases with passive force; "
            f"differences are ours minus the study's. Median |difference|: average "
            f"{format_cell(agreement['median_abs_avg_diff_pct'], 3)} %, maximum "
            f"{format_cell(agreement['median_abs_max_diff_pct'], 3)} %; RMS: average "
            f"{format_cell(agreement['rms_avg_diff_n'], 3)} N, maximum "
            f"{format_cell(agreement['rms_max_diff_n'], 3)} N.",
            "Why the numbers can differ: the study does not publish its segment masses, "
            "lengths and inertias (arm26's are used), nor how muscle-tendon lengths were "
            "anchored to its Pigeon et al. (1996) moment arms, nor how passive force entered "
            "its optimization (its triceps long head force is the same at every load, i.e. "
            "purely passive); the built-in motion is a stand-in unless the study's arm26 "
            "motion is given. A hypothesis about the study's shoulder moment is tested in "
            "the next section.",
        ),
        tables=(_table(rows, columns, headers=headers, digits=4),),
    )


def _pct(value: float) -> str:
    return f"{format_cell(value, 3)} %"


def _never_recruited_text(hypothesis: ShoulderSumHypothesis) -> str:
    """Muscles unrecruited under the hypothesis whose force grows with load in Table 2."""
    from armrecruit.analysis.paper import PAPER_TABLE2

    loaded = [entry for entry in hypothesis.recruitment if entry.passive and entry.load_kg > 0]
    if not loaded:
        return "No loaded case with passive force was run."
    names = loaded[0].muscle_names
    idle = [n for i, n in enumerate(names) if not any(entry.recruited[i] for entry in loaded)]
    study: dict[str, list[tuple[float, float]]] = {}
    for entry in PAPER_TABLE2:
        study.setdefault(entry.muscle, []).append((entry.load_kg, entry.avg_force_n))
    growing = []
    for name in idle:
        values = sorted(study.get(name, []))
        if len(values) >= 2 and values[-1][1] > values[0][1]:
            growing.append(
                f"{name} ({values[0][1]:.4g} N at {values[0][0]:g} kg to {values[-1][1]:.4g} N "
                f"at {values[-1][0]:g} kg)"
            )
    if not idle:
        return "Under the hypothesis every muscle is recruited in some loaded case."
    text = f"Under the hypothesis {', '.join(idle)} stay unrecruited in every loaded case"
    if growing:
        return (
            f"{text}, while in the study's Table 2 the average force of "
            f"{', '.join(growing)} grows with load: the shoulder target alone does not explain "
            "every difference."
        )
    return f"{text}, as in the study's Table 2 (no average force there grows with load)."


def _shoulder_sum_section(result: ReproductionResult) -> Section:
    """The shoulder-sum hypothesis (:mod:`armrecruit.analysis.hypotheses`), from its data."""
    title = "Why our forces differ: the study's shoulder moment"
    hypothesis = result.shoulder_sum
    if hypothesis is None:
        return Section(title, paragraphs=("The shoulder-sum hypothesis was not evaluated.",))
    agreement = hypothesis.agreement_rows()
    per_load = "; ".join(
        f"{row['load_kg']:g} kg: avg {_pct(row['faithful_median_abs_avg_diff_pct'])} -> "
        f"{_pct(row['shoulder_sum_median_abs_avg_diff_pct'])}, max "
        f"{_pct(row['faithful_median_abs_max_diff_pct'])} -> "
        f"{_pct(row['shoulder_sum_median_abs_max_diff_pct'])}"
        for row in agreement
    )
    faithful_all, ours_all = hypothesis.faithful_agreement, hypothesis.agreement
    passive_cases = [entry for entry in hypothesis.cases if entry.passive]
    infeasible = [entry for entry in passive_cases if entry.infeasible_frames]
    if infeasible:
        infeasible_text = (
            "With passive force the muscles cannot produce M1 + M2 at "
            + ", ".join(
                f"{entry.infeasible_frames} of {entry.frames} frames at {entry.load_kg:g} kg "
                f"(from t = {format_cell(entry.first_infeasible_s, 3)} s, largest deficit "
                f"{format_cell(entry.max_deficit_n_m, 3)} N m)"
                for entry in infeasible
            )
            + ". There the solver returns its least-violation answer (the nearest achievable "
            "moment, at least cost), our stand-in for the compromise the study's fmincon "
            "returns when no feasible point exists; no reserve actuators are added, since they "
            "would change the feasible frames too. Maximum forces at those loads are bounded "
            "by the muscles' capacity, not by the target."
        )
    else:
        infeasible_text = "Every frame of the cases with passive force is feasible under M1 + M2."
    closer, further, mixed = [], [], []
    for row in agreement:
        faithful = [row[f"faithful_median_abs_{stat}_diff_pct"] for stat in ("avg", "max")]
        ours = [row[f"shoulder_sum_median_abs_{stat}_diff_pct"] for stat in ("avg", "max")]
        label = f"{row['load_kg']:g}"
        if all(o < f for o, f in zip(ours, faithful, strict=True)):
            closer.append(label)
        elif all(o > f for o, f in zip(ours, faithful, strict=True)):
            further.append(label)
        else:  # one median each way, or a load that was not run (NaN)
            mixed.append(label)
    direction_text = (
        "Both medians move closer to the study at "
        + (", ".join(closer) + " kg" if closer else "no load")
        + " and further from it at "
        + (", ".join(further) + " kg" if further else "no load")
        + (f"; mixed or not run at {', '.join(mixed)} kg." if mixed else ".")
    )
    never_text = _never_recruited_text(hypothesis)
    findings = hypothesis.changed_findings(result.findings)
    changed = [row["finding"] for row in findings if row["changed"]]
    yes = sum(row["shoulder_sum"] == "yes" for row in findings)
    yes_faithful = sum(row["faithful"] == "yes" for row in findings)
    findings_text = (
        f"Findings reproduced: {yes_faithful} of {len(findings)} by our model, {yes} of "
        f"{len(findings)} under the hypothesis; changed: "
        + ("; ".join(changed) if changed else "none")
        + "."
    )
    table2_columns = (
        "muscle",
        "load_kg",
        "paper_avg_force_n",
        "faithful_avg_force_n",
        "shoulder_sum_avg_force_n",
        "faithful_avg_diff_pct",
        "shoulder_sum_avg_diff_pct",
        "paper_max_force_n",
        "faithful_max_force_n",
        "shoulder_sum_max_force_n",
        "faithful_max_diff_pct",
        "shoulder_sum_max_diff_pct",
    )
    return Section(
        title,
        paragraphs=(
            'The study writes (Results): "Here, the shoulder joint is considered as fixed to '
            'the ground. The moment generated at this joint is M1 + M2." This section tests a '
            "hypothesis suggested by that sentence and by the numbers: that the study's "
            "optimization required the muscles' shoulder moment to equal M1 + M2 instead of "
            "M1. It is NOT our model. Our model uses the physically correct target M1, the "
            "inverse-dynamics moment at the shoulder, which already carries the forearm and "
            "the load; M1 + M2 would be the shoulder moment only if M1 were the generalized "
            "force of the upper arm's absolute angle, so under the hypothesis the elbow "
            "moment is counted twice at the shoulder.",
            "Method: our own cases re-solved in one batched static optimization with the "
            "shoulder target M1 + M2; moment arms, force capacity (active and passive), "
            "elbow target, cost and bounds are unchanged.",
            f"Agreement with the study's Table 2 (median |difference|, our model -> "
            f"hypothesis), whole table: average force "
            f"{_pct(faithful_all['median_abs_avg_diff_pct'])} -> "
            f"{_pct(ours_all['median_abs_avg_diff_pct'])}, maximum force "
            f"{_pct(faithful_all['median_abs_max_diff_pct'])} -> "
            f"{_pct(ours_all['median_abs_max_diff_pct'])}; per load: {per_load}.",
            direction_text,
            infeasible_text,
            never_text,
            findings_text,
        ),
        tables=(
            _table(
                agreement,
                (
                    "load_kg",
                    "faithful_median_abs_avg_diff_pct",
                    "shoulder_sum_median_abs_avg_diff_pct",
                    "faithful_median_abs_max_diff_pct",
                    "shoulder_sum_median_abs_max_diff_pct",
                    "frames",
                    "faithful_infeasible_frames",
                    "shoulder_sum_infeasible_frames",
                    "shoulder_sum_max_deficit_n_m",
                ),
                headers=(
                    "load (kg)",
                    "ours: median |avg diff| (%)",
                    "M1+M2: median |avg diff| (%)",
                    "ours: median |max diff| (%)",
                    "M1+M2: median |max diff| (%)",
                    "frames",
                    "ours: infeasible",
                    "M1+M2: infeasible",
                    "M1+M2: max deficit (N m)",
                ),
                caption="Agreement with Table 2 per load (cases with passive force)",
                digits=3,
            ),
            _table(
                hypothesis.case_rows(),
                SHOULDER_SUM_CASE_COLUMNS,
                headers=(
                    "load (kg)",
                    "passive",
                    "frames",
                    "infeasible under M1+M2",
                    "first infeasible (s)",
                    "max deficit (N m)",
                ),
                caption="Solver status under M1 + M2 (no reserves)",
                digits=3,
            ),
            _table(
                findings,
                ("finding", "faithful", "shoulder_sum", "shoulder_sum_evidence"),
                headers=("finding", "our model", "under M1+M2", "evidence under M1+M2"),
                caption="The study's findings under the hypothesis",
            ),
            _table(
                hypothesis.table2_rows(),
                table2_columns,
                headers=(
                    "muscle",
                    "load (kg)",
                    "study avg (N)",
                    "ours avg (N)",
                    "M1+M2 avg (N)",
                    "ours diff (%)",
                    "M1+M2 diff (%)",
                    "study max (N)",
                    "ours max (N)",
                    "M1+M2 max (N)",
                    "ours diff (%)",
                    "M1+M2 diff (%)",
                ),
                caption="Table 2: the study, our model, and our cases under M1 + M2 "
                "(hypothesis_shoulder_sum.csv)",
                digits=4,
            ),
        ),
    )


def _sweep_section(result: ReproductionResult) -> Section:
    sweep = result.sweep
    if sweep is None:
        return Section("Load sweep", paragraphs=("No fine load sweep was run.",))
    limiting = ", ".join(sweep.limiting_muscles) or "-"
    return Section(
        "Load sweep and load limit",
        paragraphs=(
            f"One batched analysis of {sweep.loads_kg.size} loads from "
            f"{sweep.loads_kg[0]:g} to {sweep.loads_kg[-1]:g} kg (passive force included).",
            f"Load limit: {format_cell(sweep.max_feasible_load_kg)} kg held through the whole "
            f"motion without reserves; the next load "
            f"({format_cell(sweep.first_infeasible_load_kg)} kg) first fails at t = "
            f"{format_cell(sweep.first_infeasible_time_s)} s with {limiting} at full "
            "activation."
            if sweep.first_infeasible_load_kg is not None
            else f"Every load up to {sweep.loads_kg[-1]:g} kg is held without reserves.",
        ),
        tables=(
            _table(
                sweep.muscle_rows(),
                ("muscle", "first_recruited_load_kg", "first_saturated_load_kg"),
                headers=("muscle", "first recruited at (kg)", "first saturated at (kg)"),
            ),
            _table(
                sweep.limit_rows(),
                (
                    "max_feasible_load_kg",
                    "first_infeasible_load_kg",
                    "first_infeasible_time_s",
                    "limiting_muscles",
                    "sweep_step_kg",
                ),
                headers=(
                    "load limit (kg)",
                    "first failing load (kg)",
                    "first failing frame (s)",
                    "muscles at upper bound",
                    "step (kg)",
                ),
            ),
        ),
        figures=("recruitment_map",),
    )


def _recruitment_section(result: ReproductionResult) -> Section:
    columns = (
        "muscle",
        "load_kg",
        "passive",
        "recruited",
        "onset_s",
        "offset_s",
        "recruited_duration_s",
        "contributes",
        "saturated",
        "first_full_activation_s",
        "peak_activation",
        "peak_force_n",
        "avg_force_n",
        "passive_share",
    )
    headers = (
        "muscle",
        "load (kg)",
        "passive",
        "recruited",
        "onset (s)",
        "offset (s)",
        "time recruited (s)",
        "contributes",
        "saturated",
        "first full a (s)",
        "peak a (-)",
        "peak F (N)",
        "avg F (N)",
        "passive share (-)",
    )
    return Section(
        "Recruitment per muscle and case",
        paragraphs=(f"Criteria: {result.criteria.describe()}.",),
        tables=(_table(result.recruitment_rows(), columns, headers=headers, digits=3),),
    )


def _figures_section(result: ReproductionResult) -> Section:
    return Section(
        "Figures",
        figures=(
            "fig3_joint_angles",
            "fig4_joint_moments",
            "fig5_forces_no_load",
            "fig6_passive",
            "fig7_8_loaded_forces",
            "fig9_activations",
            "passive_share",
        ),
    )


def _solver_section(result: ReproductionResult) -> Section:
    columns = SOLVER_COLUMNS
    rows = [
        row
        for row in result.solver_rows()
        if row["experiment"] == "study" or row["infeasible_frames"]
    ]
    return Section(
        "Solver status",
        paragraphs=(
            "Per case: frames the muscles cannot hold without reserves, the largest reserve "
            "torque, residual of the moment balance and moment deficit. Sweep loads appear "
            "only when infeasible.",
        ),
        tables=(
            _table(
                rows,
                columns,
                headers=(
                    "experiment",
                    "load (kg)",
                    "passive",
                    "frames",
                    "infeasible",
                    "first infeasible (s)",
                    "max reserve (N m)",
                    "max residual (N m)",
                    "max deficit (N m)",
                ),
                digits=3,
            ),
        ),
    )


def _run_section(result: ReproductionResult) -> Section:
    timings = [{"step": k, "seconds": v} for k, v in result.timings_s.items()]
    versions = [{"software": k, "version": v} for k, v in result.versions.items()]
    return Section(
        "Software and run time",
        paragraphs=(
            f"Numerical part (three batched analyses, recruitment, sweep, findings): "
            f"{format_cell(result.timings_s.get('numerical'), 3)} s; the whole run up to this "
            f"report: {format_cell(result.timings_s.get('total_before_report'), 3)} s.",
        ),
        tables=(
            _table(versions, ("software", "version")),
            _table(timings, ("step", "seconds"), headers=("step", "wall time (s)"), digits=3),
        ),
    )


def report_sections(result: ReproductionResult) -> list[Section]:
    """The report's sections, in order."""
    return [
        _overview(result),
        _findings_section(result),
        _table2_section(result),
        _shoulder_sum_section(result),
        _sweep_section(result),
        _figures_section(result),
        _recruitment_section(result),
        _solver_section(result),
        _model_section(result),
        _run_section(result),
    ]
