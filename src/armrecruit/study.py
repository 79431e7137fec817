"""The study's end-to-end reproduction (``armrecruit reproduce``).

::

    motion, model ──analyze(all loads, passive on)──┐
                  ──analyze(all loads, passive off)─┼─> recruitment per muscle and case
                  ──analyze(fine sweep, passive on)─┘     ├─> load sweep: first recruited /
                                                          │   saturated load, load limit
                                                          ├─> Table 2 side by side
                                                          ├─> the study's findings, by code
                                                          └─> re-solved with the study's
                                                              shoulder target M1 + M2 (a
                                                              hypothesis, not our model)
    everything ──> DIR/{passive,no_passive}/load_{L}kg/, CSV tables, figures/, report.html/.md

Each experiment is one batched :func:`armrecruit.analyze` call with all its loads, so the
numerical part stays well under a second; drawing the figures dominates the run time.
The output folder is written through :func:`armrecruit.io.results.atomic_output_dir`: it
appears complete or not at all.
"""

from __future__ import annotations

import math
import platform
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from types import MappingProxyType
from typing import TYPE_CHECKING, Any, Literal

import numpy as np

from armrecruit.analysis.comparison import compare_table2
from armrecruit.analysis.findings import Finding, check_findings
from armrecruit.analysis.hypotheses import ShoulderSumHypothesis, shoulder_sum_hypothesis
from armrecruit.analysis.recruitment import (
    CaseRecruitment,
    RecruitmentCriteria,
    recruitment_table,
)
from armrecruit.analysis.summary import SUMMARY_COLUMNS, summarize_cases
from armrecruit.analysis.sweep import LoadSweep, load_sweep
from armrecruit.errors import InputError

if TYPE_CHECKING:  # pragma: no cover
    import pandas as pd

    from armrecruit.io.storage import StorageTable
    from armrecruit.io.trajectory import Trajectory
    from armrecruit.model.model import ArmModel
    from armrecruit.pipeline import AnalysisResult, CaseResult

__all__ = [
    "DEFAULT_FINE_SWEEP_KG",
    "REPRODUCE_SUMMARY_COLUMNS",
    "SOLVER_COLUMNS",
    "SUMMARY_RECRUITMENT_COLUMNS",
    "ReproductionResult",
    "reference_moment_labels",
    "reproduce",
]

#: The fine load sweep of ``reproduce``: 0 to 10 kg in 0.25 kg steps.
DEFAULT_FINE_SWEEP_KG: np.ndarray = np.arange(0.0, 10.25, 0.25)
DEFAULT_FINE_SWEEP_KG.setflags(write=False)

#: Recruitment columns that ``DIR/summary.csv`` adds to
#: :data:`armrecruit.analysis.summary.SUMMARY_COLUMNS` (from
#: :data:`armrecruit.analysis.recruitment.RECRUITMENT_COLUMNS`).
SUMMARY_RECRUITMENT_COLUMNS = ("recruited", "contributes", "saturated", "onset_s", "offset_s")

_INSERT_AT = SUMMARY_COLUMNS.index("infeasible_frames")

#: Columns of ``DIR/summary.csv``: one row per muscle, load and passive setting. The force
#: and activation summary of :data:`armrecruit.analysis.summary.SUMMARY_COLUMNS` with
#: :data:`SUMMARY_RECRUITMENT_COLUMNS` inserted before ``infeasible_frames``.
REPRODUCE_SUMMARY_COLUMNS: tuple[str, ...] = (
    SUMMARY_COLUMNS[:_INSERT_AT] + SUMMARY_RECRUITMENT_COLUMNS + SUMMARY_COLUMNS[_INSERT_AT:]
)

Progress = Callable[[str], None]

#: Columns of ``DIR/solver_status.csv``: one row per case.
SOLVER_COLUMNS = (
    "experiment",
    "load_kg",
    "passive",
    "frames",
    "infeasible_frames",
    "first_infeasible_s",
    "max_reserve_n_m",
    "max_residual_n_m",
    "max_moment_deficit_n_m",
)


@dataclass(frozen=True)
class ReproductionResult:
    """Everything ``reproduce`` computed and wrote.

    Attributes
    ----------
    passive, no_passive : AnalysisResult
        The study's loads with and without passive fiber force.
    sweep_analysis : AnalysisResult or None
        The fine load sweep (with passive force); None when no sweep was run.
    sweep : LoadSweep or None
        Its summary: first recruited / saturated load per muscle, load limit.
    recruitment : tuple of CaseRecruitment
        One per case of ``passive`` then ``no_passive``.
    table2 : tuple of dict
        The study's Table 2 next to ours
        (:data:`armrecruit.analysis.comparison.TABLE2_COLUMNS`).
    findings : tuple of Finding
        The study's findings checked against ours.
    criteria : RecruitmentCriteria
        The thresholds used.
    max_isometric_force_n : Mapping of str to float
        F0 of each muscle, N.
    timings_s : Mapping of str to float
        Wall time of each step, s (``numerical`` = analyses + sweep + tables +
        hypothesis).
    versions : Mapping of str to str
        Software versions of the run.
    out : Path or None
        The output folder (None: nothing written).
    files : tuple of Path
        Every file written, relative to ``out``.
    reference_moments, reference_forces : StorageTable or None
        OpenSim's results that were overlaid, as read.
    shoulder_sum : ShoulderSumHypothesis or None
        The study's cases and sweep re-solved with the shoulder target ``M1 + M2`` that
        the study's text suggests (:mod:`armrecruit.analysis.hypotheses`); a hypothesis
        about the study, not our model.
    """

    passive: AnalysisResult
    no_passive: AnalysisResult
    sweep_analysis: AnalysisResult | None
    sweep: LoadSweep | None
    recruitment: tuple[CaseRecruitment, ...]
    table2: tuple[Mapping[str, Any], ...]
    findings: tuple[Finding, ...]
    criteria: RecruitmentCriteria
    max_isometric_force_n: Mapping[str, float]
    timings_s: Mapping[str, float] = field(default_factory=lambda: MappingProxyType({}))
    versions: Mapping[str, str] = field(default_factory=lambda: MappingProxyType({}))
    out: Path | None = None
    files: tuple[Path, ...] = ()
    reference_moments: StorageTable | None = None
    reference_forces: StorageTable | None = None
    shoulder_sum: ShoulderSumHypothesis | None = None

    @property
    def model(self) -> ArmModel:
        return self.passive.model

    @property
    def loads_kg(self) -> tuple[float, ...]:
        return self.passive.loads_kg

    @property
    def cases(self) -> tuple[CaseResult, ...]:
        """The cases with passive force, then those without."""
        return self.passive.cases + self.no_passive.cases

    @property
    def all_feasible(self) -> bool:
        """Whether every frame of the study's cases (both passive settings) is feasible.

        The fine sweep is left out: it deliberately goes beyond what the muscles can hold.
        """
        return all(case.all_feasible for case in self.cases)

    def case(self, load_kg: float, *, passive: bool = True) -> CaseResult:
        """The case for ``load_kg`` with or without passive force."""
        return (self.passive if passive else self.no_passive).case(load_kg)

    def recruitment_of(self, load_kg: float, *, passive: bool = True) -> CaseRecruitment:
        """The recruitment of the case for ``load_kg`` with or without passive force."""
        for entry in self.recruitment:
            if math.isclose(entry.load_kg, load_kg, abs_tol=1e-12) and entry.passive == passive:
                return entry
        raise KeyError(f"no case with load {load_kg:g} kg (passive={passive})")

    def finding(self, key: str) -> Finding:
        """The finding named ``key`` (see :data:`armrecruit.analysis.paper.PAPER_FINDINGS`)."""
        for item in self.findings:
            if item.key == key:
                return item
        raise KeyError(f"no finding {key!r}; findings: {[f.key for f in self.findings]}")

    def summary_rows(self) -> list[dict[str, Any]]:
        """One row per muscle, load and passive setting (:data:`REPRODUCE_SUMMARY_COLUMNS`).

        Raises
        ------
        RuntimeError
            If the force summary and the recruitment do not list the same cases and muscles
            in the same order (a defect: both go case by case, muscle by muscle).
        """
        base = summarize_cases(self.cases)
        extra = [row for entry in self.recruitment for row in entry.rows()]
        if len(base) != len(extra):
            raise RuntimeError(
                f"expected one recruitment row per summary row; found {len(extra)} recruitment "
                f"rows for {len(base)} summary rows; fix: build recruitment from result.cases"
            )
        rows = []
        for row, more in zip(base, extra, strict=True):
            key = (row["muscle"], row["load_kg"], row["passive"])
            found = (more["muscle"], more["load_kg"], more["passive"])
            if key != found:
                raise RuntimeError(
                    f"expected the recruitment row of {key} (muscle, load_kg, passive); found "
                    f"{found}; fix: build recruitment from result.cases, in the same order"
                )
            rows.append({**row, **{k: more[k] for k in SUMMARY_RECRUITMENT_COLUMNS}})
        return rows

    def to_dataframe(self) -> pd.DataFrame:
        """The summary (``summary.csv``) as a pandas DataFrame."""
        import pandas as pd

        return pd.DataFrame(self.summary_rows(), columns=list(REPRODUCE_SUMMARY_COLUMNS))

    def recruitment_rows(self) -> list[dict[str, Any]]:
        """One row per muscle and case (``recruitment.csv``)."""
        return [row for entry in self.recruitment for row in entry.rows()]

    def findings_rows(self) -> list[dict[str, Any]]:
        """One row per finding (``findings.csv``)."""
        return [item.row() for item in self.findings]

    def solver_rows(self) -> list[dict[str, Any]]:
        """Per case: infeasible frames, largest reserve, residual and moment deficit."""
        rows = []
        analyses = [("study", self.passive), ("study", self.no_passive)]
        if self.sweep_analysis is not None:
            analyses.append(("sweep", self.sweep_analysis))
        for experiment, analysis in analyses:
            for case in analysis.cases:
                result = case.optimization
                infeasible = case.infeasible_frames
                rows.append(
                    {
                        "experiment": experiment,
                        "load_kg": case.load_kg,
                        "passive": case.passive,
                        "frames": int(result.feasible.size),
                        "infeasible_frames": int(infeasible.size),
                        "first_infeasible_s": (
                            float(case.time_s[infeasible[0]]) if infeasible.size else None
                        ),
                        "max_reserve_n_m": float(np.abs(result.reserve_n_m).max(initial=0.0)),
                        "max_residual_n_m": float(np.max(result.max_residual_n_m, initial=0.0)),
                        "max_moment_deficit_n_m": float(
                            np.abs(result.moment_deficit_n_m).max(initial=0.0)
                        ),
                    }
                )
        return rows


def _software_versions() -> dict[str, str]:
    import importlib.metadata

    import scipy

    from armrecruit import __version__

    versions = {
        "python": platform.python_version(),
        "numpy": np.__version__,
        "scipy": scipy.__version__,
    }
    try:
        versions["matplotlib"] = importlib.metadata.version("matplotlib")
    except importlib.metadata.PackageNotFoundError:  # pragma: no cover - a core dependency
        versions["matplotlib"] = "not installed"
    versions["armrecruit"] = __version__
    versions["platform"] = platform.platform()
    return versions


def _max_isometric_forces(model: ArmModel) -> dict[str, float]:
    from armrecruit.muscles.muscle_set import muscle_set_from_model

    return {p.name: float(p.max_isometric_force_n) for p in muscle_set_from_model(model).parameters}


_REFERENCE_FIX = {
    "moments": "pass OpenSim's inverse-dynamics .sto (e.g. arm26_InverseDynamics.sto)",
    "forces": "pass OpenSim's static-optimization *_force.sto "
    "(e.g. arm26_StaticOptimization_force.sto)",
}


def reference_moment_labels(coordinates: Sequence[str]) -> tuple[str, ...]:
    """Column labels of OpenSim's inverse-dynamics ``.sto`` for ``coordinates``.

    Parameters
    ----------
    coordinates : sequence of str
        The model's coordinate names.

    Returns
    -------
    tuple of str
        ``<coordinate>_moment`` for each coordinate (OpenSim's labels for rotational
        coordinates), in order.
    """
    return tuple(f"{name}_moment" for name in coordinates)


def _read_reference(
    path: str | Path | None,
    kind: Literal["moments", "forces"],
    *,
    coordinates: Sequence[str],
    muscles: Sequence[str],
) -> StorageTable | None:
    """Read an OpenSim reference file and check it holds what it will be overlaid as.

    Parameters
    ----------
    path : path or None
        The file; ``None`` reads nothing.
    kind : {"moments", "forces"}
        ``"moments"``: an inverse-dynamics ``.sto`` with a ``<coordinate>_moment`` column
        for every coordinate; ``"forces"``: a static-optimization ``*_force.sto`` with a
        column named after at least one of ``muscles``.
    coordinates, muscles : sequence of str
        The model's coordinate and muscle names.

    Returns
    -------
    StorageTable or None

    Raises
    ------
    InputError
        No such file, an unreadable file, or the wrong columns (for example a motion file of
        joint angles passed as moments).
    """
    if path is None:
        return None
    from armrecruit.io.storage import read_storage

    path = Path(path)
    option = f"--reference-{kind}"
    if not path.is_file():
        raise InputError(
            f"expected an OpenSim {kind} .sto file for {option}; found no file {path}; "
            f"fix: {_REFERENCE_FIX[kind]}"
        )
    table = read_storage(path)
    if kind == "moments":
        expected = reference_moment_labels(coordinates)
        ok = all(label in table.labels for label in expected)
        wanted = f"columns {', '.join(expected)}"
    else:
        expected = tuple(muscles)
        ok = any(label in table.labels for label in expected)
        wanted = f"a column named after a muscle of the model ({', '.join(expected)})"
    if not ok:
        raise InputError(
            f"expected {wanted} in the {option} file {path.name}; found columns "
            f"{list(table.labels)}; fix: {_REFERENCE_FIX[kind]}"
        )
    return table


def _sweep_loads(fine_sweep_kg: Iterable[float] | None) -> tuple[float, ...]:
    if fine_sweep_kg is None:
        return ()
    loads = np.asarray(list(fine_sweep_kg), dtype=float)
    if loads.size == 0:
        return ()
    if not np.all(np.isfinite(loads)) or np.any(loads < 0.0) or np.any(np.diff(loads) <= 0.0):
        raise InputError(
            f"expected a strictly increasing fine sweep of loads >= 0 kg; found "
            f"{loads.tolist()[:6]}...; fix: pass e.g. numpy.arange(0, 10.25, 0.25)"
        )
    return tuple(loads.tolist())


def reproduce(
    *,
    motion: str | Path | Trajectory | None = None,
    model: str | Path | ArmModel = "paper",
    loads_kg: float | Iterable[float] = (0.0, 2.0, 3.0, 5.0, 8.0),
    lowpass_hz: float | None = None,
    angle_unit: Literal["deg", "rad"] | None = None,
    reference_moments: str | Path | None = None,
    reference_forces: str | Path | None = None,
    out: str | Path | None = "results",
    progress: Progress | None = None,
    fine_sweep_kg: Iterable[float] | None = DEFAULT_FINE_SWEEP_KG,
    criteria: RecruitmentCriteria | None = None,
    column_map: Mapping[str, str] | None = None,
    figures: bool = True,
) -> ReproductionResult:
    """Reproduce the study: its load cases with and without passive force, a fine load
    sweep, recruitment, Table 2 and findings side by side, figures and a report.

    The study's cases and sweep are also re-solved once more with the shoulder target
    ``M1 + M2`` that the study's text suggests
    (:func:`armrecruit.analysis.hypotheses.shoulder_sum_hypothesis`): a hypothesis for why
    its forces differ from ours, reported next to, never instead of, our model.

    Parameters
    ----------
    motion : path, Trajectory or None
        The motion; ``None`` is the built-in elbow flexion (the study used OpenSim's
        ``arm26_InverseKinematics.mot``).
    model : {"paper", "arm26"}, path or ArmModel
        The model (with muscles).
    loads_kg : float or iterable of float
        The study's hand loads, kg (default 0, 2, 3, 5, 8).
    lowpass_hz : float, optional
        OpenSim-style low-pass of the angles, Hz.
    angle_unit : {"deg", "rad"}, optional
        Unit of a motion file that does not state it.
    reference_moments : path, optional
        OpenSim inverse-dynamics ``.sto`` (no load) to overlay on the joint moments; it must
        have a ``<coordinate>_moment`` column for every coordinate of the model
        (``r_shoulder_elev_moment``, ``r_elbow_flex_moment``).
    reference_forces : path, optional
        OpenSim static-optimization ``*_force.sto`` (no load, no passive force) to overlay on
        the forces without load; at least one column must be named after a muscle of the
        model.
    out : path or None
        Output folder, replaced atomically; ``None`` writes nothing.
    progress : callable, optional
        Called with a one-line message before each step that may take a second or more.
    fine_sweep_kg : iterable of float or None
        Loads of the fine sweep, kg, strictly increasing (default 0-10 kg in 0.25 kg
        steps); ``None`` or empty skips it.
    criteria : RecruitmentCriteria, optional
        Recruitment thresholds (defaults documented in
        :mod:`armrecruit.analysis.recruitment`).
    column_map : mapping, optional
        Renames motion columns to model coordinates.
    figures : bool
        Draw the figures (and embed them in the report).

    Returns
    -------
    ReproductionResult

    Raises
    ------
    InputError
        For a bad motion, model, load, sweep or reference file (including a reference
        without the columns above, such as a motion file of joint angles); nothing is
        written.
    """
    from armrecruit.io.builtin import BUILTIN_MOTION_NAME
    from armrecruit.model.model import ArmModel, load_model
    from armrecruit.muscles.muscle_set import muscle_set_from_model
    from armrecruit.pipeline import analyze, load_motion

    say = progress or (lambda message: None)
    criteria = criteria or RecruitmentCriteria()
    timings: dict[str, float] = {}
    start = time.perf_counter()
    inputs = [p for p in (motion, reference_moments, reference_forces) if isinstance(p, str | Path)]
    if out is not None:  # a bad --out fails before any work (checked again when writing)
        from armrecruit.io.results import check_output_destination

        check_output_destination(out, inputs=inputs)
    sweep_loads = _sweep_loads(fine_sweep_kg)
    # The model and motion are read once; the three analyses share them. The references
    # are checked against the model's coordinates and muscles before anything is solved.
    arm = model if isinstance(model, ArmModel) else load_model(model)
    names = {
        "coordinates": arm.coordinates,
        "muscles": [p.name for p in muscle_set_from_model(arm).parameters],
    }
    refs_moments = _read_reference(reference_moments, "moments", **names)
    refs_forces = _read_reference(reference_forces, "forces", **names)
    timings["read_references"] = time.perf_counter() - start

    tick = time.perf_counter()
    trajectory = load_motion(motion, angle_unit=angle_unit, column_map=column_map)
    common: dict[str, Any] = {"motion": trajectory, "model": arm, "lowpass_hz": lowpass_hz}
    passive = analyze(loads_kg=loads_kg, passive=True, **common)
    no_passive = analyze(loads_kg=loads_kg, passive=False, **common)
    timings["analyses"] = time.perf_counter() - tick

    tick = time.perf_counter()
    sweep_analysis = analyze(loads_kg=sweep_loads, passive=True, **common) if sweep_loads else None
    timings["sweep"] = time.perf_counter() - tick

    tick = time.perf_counter()
    f0_n = _max_isometric_forces(passive.model)
    recruitment = recruitment_table(
        passive.cases + no_passive.cases,
        max_isometric_force_n=f0_n,
        min_activation=passive.settings.min_activation,
        criteria=criteria,
    )
    sweep = None
    if sweep_analysis is not None:
        sweep_recruitment = recruitment_table(
            sweep_analysis.cases,
            max_isometric_force_n=f0_n,
            min_activation=sweep_analysis.settings.min_activation,
            criteria=criteria,
        )
        sweep = load_sweep(sweep_analysis.cases, sweep_recruitment)
    table2 = tuple(compare_table2(recruitment))
    findings = check_findings(
        recruitment=recruitment,
        cases=passive.cases + no_passive.cases,
        sweep=sweep,
        builtin_motion=trajectory.source == BUILTIN_MOTION_NAME,
    )
    timings["tables"] = time.perf_counter() - tick

    tick = time.perf_counter()
    shoulder_sum = shoulder_sum_hypothesis(
        passive.cases + no_passive.cases,
        faithful_recruitment=recruitment,
        max_isometric_force_n=f0_n,
        sweep_cases=() if sweep_analysis is None else sweep_analysis.cases,
        exponent=passive.settings.exponent,
        min_activation=passive.settings.min_activation,
        criteria=criteria,
        builtin_motion=trajectory.source == BUILTIN_MOTION_NAME,
    )
    timings["hypothesis"] = time.perf_counter() - tick
    timings["numerical"] = (
        timings["analyses"] + timings["sweep"] + timings["tables"] + timings["hypothesis"]
    )
    n_cases = len(passive.cases) + len(no_passive.cases) + len(sweep_loads)
    say(
        f"solved {n_cases} load cases ({len(passive.cases)} loads x 2 passive settings"
        f"{f' + {len(sweep_loads)}-load sweep' if sweep_loads else ''}) in "
        f"{timings['numerical']:.2f} s"
    )

    result = ReproductionResult(
        passive=passive,
        no_passive=no_passive,
        sweep_analysis=sweep_analysis,
        sweep=sweep,
        recruitment=recruitment,
        table2=table2,
        findings=findings,
        criteria=criteria,
        max_isometric_force_n=MappingProxyType(f0_n),
        versions=MappingProxyType(_software_versions()),
        out=None if out is None else Path(out),
        reference_moments=refs_moments,
        reference_forces=refs_forces,
        shoulder_sum=shoulder_sum,
    )
    if out is None:
        timings["total"] = time.perf_counter() - start
        return replace(result, timings_s=MappingProxyType(dict(timings)))
    files = _write(result, Path(out), timings, start=start, say=say, figures=figures, inputs=inputs)
    timings["total"] = time.perf_counter() - start
    say(f"wrote {len(files)} files to {out} in {timings['total']:.1f} s")
    return replace(result, timings_s=MappingProxyType(dict(timings)), files=tuple(files))


def _write(
    result: ReproductionResult,
    out: Path,
    timings: dict[str, float],
    *,
    start: float,
    say: Progress,
    figures: bool,
    inputs: Sequence[str | Path | None],
) -> list[Path]:
    from armrecruit.analysis.comparison import TABLE2_COLUMNS
    from armrecruit.analysis.findings import FINDING_COLUMNS
    from armrecruit.analysis.hypotheses import (
        SHOULDER_SUM_AGREEMENT_COLUMNS,
        SHOULDER_SUM_TABLE2_COLUMNS,
    )
    from armrecruit.analysis.recruitment import RECRUITMENT_COLUMNS
    from armrecruit.analysis.sweep import LOAD_LIMIT_COLUMNS, SWEEP_COLUMNS, SWEEP_MUSCLE_COLUMNS
    from armrecruit.io.results import atomic_output_dir, write_csv
    from armrecruit.pipeline import write_analysis

    written: list[Path] = []
    with atomic_output_dir(out, inputs=inputs) as staging:
        tick = time.perf_counter()
        written += write_analysis(result.passive, staging, subfolder="passive")
        written += write_analysis(result.no_passive, staging, subfolder="no_passive")
        tables: list[tuple[str, Sequence[str], Sequence[Mapping[str, Any]]]] = [
            ("summary.csv", REPRODUCE_SUMMARY_COLUMNS, result.summary_rows()),
            ("recruitment.csv", RECRUITMENT_COLUMNS, result.recruitment_rows()),
            ("table2_comparison.csv", TABLE2_COLUMNS, result.table2),
            ("findings.csv", FINDING_COLUMNS, result.findings_rows()),
            ("solver_status.csv", SOLVER_COLUMNS, result.solver_rows()),
        ]
        if result.sweep is not None:
            tables += [
                ("sweep.csv", SWEEP_COLUMNS, result.sweep.rows()),
                ("sweep_muscles.csv", SWEEP_MUSCLE_COLUMNS, result.sweep.muscle_rows()),
                ("load_limits.csv", LOAD_LIMIT_COLUMNS, result.sweep.limit_rows()),
            ]
        if result.shoulder_sum is not None:
            tables += [
                (
                    "hypothesis_shoulder_sum.csv",
                    SHOULDER_SUM_TABLE2_COLUMNS,
                    result.shoulder_sum.table2_rows(),
                ),
                (
                    "hypothesis_shoulder_sum_agreement.csv",
                    SHOULDER_SUM_AGREEMENT_COLUMNS,
                    result.shoulder_sum.agreement_rows(),
                ),
            ]
        for name, columns, rows in tables:
            written.append(write_csv(staging / name, columns, rows))
        timings["write_tables"] = time.perf_counter() - tick

        figure_files: dict[str, Path] = {}
        if figures:
            say("drawing figures")
            tick = time.perf_counter()
            from armrecruit.report.figures import draw_all

            figure_files = draw_all(result, staging / "figures")
            written += list(figure_files.values())
            timings["figures"] = time.perf_counter() - tick

        tick = time.perf_counter()
        say("writing the report")
        from armrecruit.report.html import write_html_report
        from armrecruit.report.markdown import write_markdown_report

        # The report shows the run time up to the report itself.
        timings["total_before_report"] = time.perf_counter() - start
        report_result = replace(result, timings_s=MappingProxyType(dict(timings)))
        written.append(write_markdown_report(report_result, staging / "report.md", figure_files))
        written.append(write_html_report(report_result, staging / "report.html", figure_files))
        timings["report"] = time.perf_counter() - tick
        written.append(
            write_csv(
                staging / "timings.csv",
                ("step", "seconds"),
                [{"step": k, "seconds": v} for k, v in timings.items()],
            )
        )
        relative = [path.relative_to(staging) for path in written]
    return relative
