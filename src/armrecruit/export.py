"""The export layer: every file armrecruit writes, written here.

The command-line interface and the Python API call these functions; nothing else writes
result files. Each ``write_*`` that takes a destination folder writes through
:func:`armrecruit.io.results.atomic_output_dir`, so the folder appears complete or not at
all, and returns what it wrote.

==========================  ==============================================================
``write_moments_result``    ``armrecruit moments``: per load ``kinematics.sto`` and
                            ``joint_moments.sto``
``write_analysis``          ``armrecruit analyze``: per load the ``.sto`` results and
                            ``frame_status.csv``, plus ``summary.csv`` (and a report)
``write_reproduction``      ``armrecruit reproduce``: both passive settings, the tables,
                            the figures and the report
==========================  ==============================================================
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import replace
from pathlib import Path
from types import MappingProxyType
from typing import Any

from armrecruit.io.results import (
    atomic_output_dir,
    check_output_destination,
    load_folder_name,
    provenance_metadata,
    write_csv,
    write_frame_status,
    write_kinematics,
    write_moments,
    write_muscle_results,
)
from armrecruit.results import SUMMARY_COLUMNS, AnalysisResult, MomentsResult, summarize_cases
from armrecruit.study_result import REPRODUCE_SUMMARY_COLUMNS, SOLVER_COLUMNS, ReproductionResult

__all__ = [
    "check_output_destination",
    "write_analysis",
    "write_analysis_files",
    "write_analysis_report",
    "write_assist_result",
    "write_cohort",
    "write_cohort_result",
    "write_moments_result",
    "write_reproduction",
    "write_uncertainty_result",
]

Inputs = Iterable[str | Path | None]


def _provenance(model: str, load_kg: float, settings: object, source: str) -> dict[str, str]:
    return provenance_metadata(model=model, load_kg=load_kg, settings=settings, source=source)


def write_moments_result(
    result: MomentsResult, out: str | Path, *, inputs: Inputs = (), format: str = "sto"
) -> int:
    """Write ``armrecruit moments``' files into ``out`` (replaced atomically).

    Per load ``L``: ``load_{L}kg/kinematics.sto`` and ``load_{L}kg/joint_moments.sto`` (or
    ``.parquet``), each header recording the model, load, settings and armrecruit version.

    Returns
    -------
    int
        The number of files written.
    """
    written = 0
    kinematics: Path | None = None  # the first case's, whose rows the others copy (text)
    with atomic_output_dir(out, inputs=inputs) as staging:
        for moments in result.cases:
            folder = staging / load_folder_name(moments.load_kg)
            folder.mkdir()
            meta = _provenance(result.model.name, moments.load_kg, result.settings, result.source)
            path = write_kinematics(
                folder, result.kinematics, metadata=meta, format=format, rows_of=kinematics
            )
            kinematics = kinematics or path
            write_moments(folder, moments, metadata=meta, format=format)
            written += 2
    return written


def write_analysis_files(
    result: AnalysisResult, folder: Path, *, subfolder: str = "", format: str = "sto"
) -> list[Path]:
    """The per-load files of ``result`` (and ``summary.csv``) in an existing ``folder``.

    Per load ``L``: ``{subfolder}/load_{L}kg/`` with ``kinematics.sto``,
    ``joint_moments.sto``, ``muscle_forces.sto``, ``activations.sto``,
    ``passive_forces.sto`` and ``frame_status.csv`` (``format="parquet"``: the same tables
    as ``.parquet``); ``summary.csv`` in ``folder`` only when ``subfolder`` is empty
    (``reproduce`` writes one summary for both passive settings). Every ``.sto`` header
    records the model, load, settings, motion and armrecruit version. The kinematics are
    the same for every case: their rows are formatted once and copied.
    """
    written: list[Path] = []
    kinematics: Path | None = None  # the first case's, whose rows the others copy (text)
    for case in result.cases:
        case_folder = Path(folder) / subfolder / load_folder_name(case.load_kg)
        case_folder.mkdir(parents=True)
        meta = _provenance(result.model.name, case.load_kg, case.settings, result.source)
        options: dict[str, Any] = {"metadata": meta, "format": format}
        written.append(
            write_kinematics(case_folder, result.kinematics, rows_of=kinematics, **options)
        )
        kinematics = kinematics or written[-1]
        written.append(write_moments(case_folder, case.moments, **options))
        written += write_muscle_results(
            case_folder, case.time_s, case.optimization, case.capacity.passive_force_n, **options
        )
        written.append(write_frame_status(case_folder, case.time_s, case.optimization, **options))
    if not subfolder:
        written.append(
            write_csv(Path(folder) / "summary.csv", SUMMARY_COLUMNS, summarize_cases(result.cases))
        )
    return written


def write_analysis_report(
    result: AnalysisResult, folder: Path, *, figure_format: str = "png"
) -> list[Path]:
    """``figures/`` (forces, activations, moments, recruitment map, forces against the
    elbow angle) and a self-contained ``report.html`` in an existing ``folder``."""
    from armrecruit.report.analysis import (
        ANALYSIS_FIGURE_CAPTIONS,
        analysis_sections,
        analysis_title,
        draw_analysis_figures,
    )
    from armrecruit.report.html import render_html_document

    figures = draw_analysis_figures(result, Path(folder) / "figures", fmt=figure_format)  # type: ignore[arg-type]
    page = render_html_document(
        analysis_title(result), analysis_sections(result), figures, ANALYSIS_FIGURE_CAPTIONS
    )
    report = Path(folder) / "report.html"
    report.write_text(page, encoding="utf-8")
    return [*figures.values(), report]


def write_analysis(
    result: AnalysisResult,
    out: str | Path,
    *,
    inputs: Inputs = (),
    report: bool = True,
    figure_format: str = "png",
    format: str = "sto",
) -> list[Path]:
    """Write ``armrecruit analyze``' files into ``out`` (replaced atomically).

    Parameters
    ----------
    result : AnalysisResult
    out : path
        The output folder.
    inputs : iterable of path
        Input files, which must not lie inside ``out``.
    report : bool
        Also draw the figures and write ``report.html`` (:func:`write_analysis_report`).
    figure_format : {"png", "svg", "pdf"}
    format : {"sto", "parquet"}
        The per-frame tables as text (``.sto``, ``frame_status.csv``) or Parquet.

    Returns
    -------
    list of Path
        The files written, relative to ``out``.
    """
    with atomic_output_dir(out, inputs=inputs) as staging:
        written = write_analysis_files(result, staging, format=format)
        if report:
            written += write_analysis_report(result, staging, figure_format=figure_format)
        return [path.relative_to(staging) for path in written]


def _reproduction_tables(
    result: ReproductionResult,
) -> list[tuple[str, Sequence[str], Sequence[Mapping[str, Any]]]]:
    """Every CSV table of the reproduction: (file name, columns, rows)."""
    from armrecruit.analysis.comparison import TABLE2_COLUMNS
    from armrecruit.analysis.findings import FINDING_COLUMNS
    from armrecruit.analysis.recruitment import RECRUITMENT_COLUMNS
    from armrecruit.analysis.sweep import LOAD_LIMIT_COLUMNS, SWEEP_COLUMNS, SWEEP_MUSCLE_COLUMNS

    tables: list[tuple[str, Sequence[str], Sequence[Mapping[str, Any]]]] = [
        ("summary.csv", REPRODUCE_SUMMARY_COLUMNS, result.summary_rows()),
        ("recruitment.csv", RECRUITMENT_COLUMNS, result.recruitment_rows()),
        ("table2_comparison.csv", TABLE2_COLUMNS, result.table2),
        ("findings.csv", FINDING_COLUMNS, result.findings_rows()),
        ("solver_status.csv", SOLVER_COLUMNS, result.solver_rows()),
    ]
    from armrecruit.analysis.comparison import (
        CAPACITY_COLUMNS,
        PASSIVE_COLUMNS,
        passive_over_table2,
        table2_at_capacity,
    )

    cases = result.passive.cases
    tables.append(("table2_capacity.csv", CAPACITY_COLUMNS, table2_at_capacity(cases)))
    tables.append(("table2_passive.csv", PASSIVE_COLUMNS, passive_over_table2(cases)))
    if result.variants:
        from armrecruit.study_result import VARIANT_COLUMNS

        tables.append(("variants.csv", VARIANT_COLUMNS, result.variants))
    if result.sweep is not None:
        tables += [
            ("sweep.csv", SWEEP_COLUMNS, result.sweep.rows()),
            ("sweep_muscles.csv", SWEEP_MUSCLE_COLUMNS, result.sweep.muscle_rows()),
            ("load_limits.csv", LOAD_LIMIT_COLUMNS, result.sweep.limit_rows()),
        ]
    return tables


def _write_report(
    result: ReproductionResult, staging: Path, figure_files: Mapping[str, Path]
) -> list[Path]:
    from armrecruit.report.html import write_html_report
    from armrecruit.report.markdown import write_markdown_report

    return [
        write_markdown_report(result, staging / "report.md", figure_files),
        write_html_report(result, staging / "report.html", figure_files),
    ]


def write_reproduction(
    result: ReproductionResult,
    out: Path,
    timings: dict[str, float],
    *,
    start: float,
    say: Callable[[str], None],
    figures: bool = True,
    inputs: Inputs = (),
) -> ReproductionResult:
    """Write everything ``reproduce`` computed into ``out`` (replaced atomically).

    ``DIR/{passive,no_passive}/load_{L}kg/`` per case, the CSV tables, ``figures/``,
    ``report.md``, ``report.html`` and ``timings.csv``.

    Returns
    -------
    ReproductionResult
        ``result`` with ``files`` (relative to ``out``) and the final ``timings_s``.
    """
    written: list[Path] = []
    with atomic_output_dir(out, inputs=inputs) as staging:
        tick = time.perf_counter()
        written += write_analysis_files(result.passive, staging, subfolder="passive")
        written += write_analysis_files(result.no_passive, staging, subfolder="no_passive")
        for name, columns, rows in _reproduction_tables(result):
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
        timings["total_before_report"] = time.perf_counter() - start  # the report shows it
        written += _write_report(
            replace(result, timings_s=MappingProxyType(dict(timings))), staging, figure_files
        )
        timings["report"] = time.perf_counter() - tick
        written.append(
            write_csv(
                staging / "timings.csv",
                ("step", "seconds"),
                [{"step": k, "seconds": v} for k, v in timings.items()],
            )
        )
        files = tuple(path.relative_to(staging) for path in written)
    timings["total"] = time.perf_counter() - start
    say(f"wrote {len(files)} files to {out} in {timings['total']:.1f} s")
    return replace(result, timings_s=MappingProxyType(dict(timings)), files=files)


def write_assist_result(result: Any, out: str | Path, *, inputs: Inputs = ()) -> list[Path]:
    """Write ``armrecruit assist``' files into ``out`` (replaced atomically).

    Per (cap, load): ``max_activation_{A:g}/load_{L:g}kg/`` with the muscle results,
    ``assist_torques.sto`` and ``frame_status.csv``; ``assist_summary.csv``,
    ``assist_effect.csv``, ``figures/`` and ``report.html`` (:mod:`armrecruit.assist`).
    """
    from armrecruit.assist.outputs import write_assist

    with atomic_output_dir(out, inputs=inputs) as staging:
        written = write_assist(result, staging)
        return [Path(path).relative_to(staging) for path in written or ()]


def write_uncertainty_result(result: Any, out: str | Path, *, inputs: Inputs = ()) -> None:
    """Write ``armrecruit uncertainty``' files into ``out`` (replaced atomically):
    ``bands.csv``, ``recruitment_probability.csv``, ``holdable_load.csv``,
    ``findings_probability.csv``, ``sobol.csv`` (with ``--sobol``), figures and
    ``report.html`` (:mod:`armrecruit.uncertainty.outputs`)."""
    from armrecruit.uncertainty.outputs import write_uncertainty

    with atomic_output_dir(out, inputs=inputs) as staging:
        write_uncertainty(result, staging)


def write_cohort_result(cohort: Any, out: str | Path, *, inputs: Inputs = ()) -> None:
    """Write ``armrecruit batch``' files into ``out`` (replaced atomically): one folder per
    trial (as ``analyze``), ``cohort.csv``, ``cohort.parquet`` and ``group_summary.csv``."""
    with atomic_output_dir(out, inputs=inputs) as staging:
        write_cohort(cohort, staging)


def write_cohort(cohort: Any, folder: str | Path) -> list[Path]:
    """Every trial's folder, ``cohort.csv``, ``cohort.parquet`` and ``group_summary.csv`` in
    an existing ``folder`` (:mod:`armrecruit.uncertainty.batch`)."""
    import pandas as pd

    from armrecruit.uncertainty.batch import GROUP_COLUMNS, group_rows

    folder = Path(folder)
    written: list[Path] = []
    frames = []
    for trial, result in zip(cohort.trials, cohort.results, strict=True):
        (folder / trial.name).mkdir()
        written += write_analysis_files(result, folder / trial.name)
        table = result.to_dataframe()
        table.insert(0, "trial", trial.name)
        frames.append(table)
    combined = pd.concat(frames, ignore_index=True)
    combined.to_csv(folder / "cohort.csv", index=False)
    try:
        combined.to_parquet(folder / "cohort.parquet", index=False)
    except ImportError:
        from armrecruit.errors import OptionalDependencyError

        raise OptionalDependencyError(
            "expected pyarrow for cohort.parquet; found it not installed; fix: pip install pyarrow"
        ) from None
    written += [folder / "cohort.csv", folder / "cohort.parquet"]
    written.append(write_csv(folder / "group_summary.csv", GROUP_COLUMNS, group_rows(cohort)))
    return written
