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
``analyze_to_files``        ``armrecruit analyze --no-report``: the same files, a long
                            motion streamed block of frames by block
                            (``AnalysisFileStream``)
``write_reproduction``      ``armrecruit reproduce``: both passive settings, the tables,
                            the figures and the report
==========================  ==============================================================
"""

from __future__ import annotations

import contextlib
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import replace
from pathlib import Path
from types import MappingProxyType
from typing import TYPE_CHECKING, Any

import numpy as np

from armrecruit.analysis.averages import add_rows
from armrecruit.io.results import (
    KINEMATICS_TABLE,
    MOMENTS_TABLE,
    MUSCLE_TABLES,
    FrameStatusStream,
    atomic_output_dir,
    check_output_destination,
    kinematics_labels,
    load_folder_name,
    moment_labels,
    provenance_metadata,
    write_csv,
    write_frame_status,
    write_kinematics,
    write_moments,
    write_muscle_results,
)
from armrecruit.io.storage_stream import TableStream
from armrecruit.results import (
    SUMMARY_COLUMNS,
    AnalysisResult,
    AnalysisTotals,
    CaseResult,
    CaseTotals,
    FrameSpan,
    MomentsResult,
    summarize_cases,
)
from armrecruit.study_result import REPRODUCE_SUMMARY_COLUMNS, SOLVER_COLUMNS, ReproductionResult

__all__ = [
    "STREAM_BLOCK_FRAMES",
    "WRITER_THREADS",
    "AnalysisFileStream",
    "analyze_to_files",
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

#: Frames per block of a streamed run (:func:`analyze_to_files`; 2**15: the block's muscle
#: arrays, solve and Arrow buffers stay near 100 MB beside the whole motion's kinematics and
#: moments, and the solve of a block of every load case still spans both cores).
STREAM_BLOCK_FRAMES = 1 << 15
#: Writer threads of a streamed text run, one load case each at a time (two: the format
#: kernel of one case's block and of another's run on both cores while the next block is
#: solved; 10^6 frames x 2 loads 11.2 -> 8.7 s wall, benchmarks/bench_big_files.py).
WRITER_THREADS = 2

if TYPE_CHECKING:  # pragma: no cover
    from armrecruit.dynamics.inverse import JointMoments
    from armrecruit.kinematics.derivatives import Kinematics
    from armrecruit.settings import AnalysisSettings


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


class AnalysisFileStream:
    """The files of :func:`write_analysis_files` (no subfolder), written block by block.

    Opening writes each case's ``kinematics`` and ``joint_moments`` tables (known for the
    whole motion) and opens its muscle tables and frame status; :meth:`append_case` writes
    the next block of frames of a case and adds it to the case's totals; :meth:`close`
    finishes every file, writes ``summary.csv`` and returns the totals. The ``.sto`` and
    CSV files have the bytes :func:`write_analysis_files` writes; a ``.parquet`` muscle
    table has one row group per block (the same columns, metadata and values).

    Parameters
    ----------
    folder : Path
        An existing, empty staging folder (:func:`atomic_output_dir`).
    model_name, source : str
        Recorded in every header, as :func:`write_analysis_files`.
    kinematics : Kinematics
    moments : sequence of JointMoments
        One per load case, in order.
    settings : AnalysisSettings
    muscle_names : sequence of str
    format : {"sto", "parquet"}
    """

    def __init__(
        self,
        folder: Path,
        *,
        model_name: str,
        kinematics: Kinematics,
        moments: Sequence[JointMoments],
        settings: AnalysisSettings,
        muscle_names: Sequence[str],
        source: str = "",
        format: str = "sto",
    ) -> None:
        self.folder, self.model_name, self.source = Path(folder), model_name, source
        self.time_s, self.settings = kinematics.time_s, settings
        self._moments = tuple(moments)
        self._kinematics = kinematics
        self._streams: list[tuple[list[TableStream], FrameStatusStream]] = []
        self._totals: list[dict[str, Any]] = []
        self._text = format == "sto"
        kinematics_file: Path | None = None
        for case in self._moments:
            case_folder = self.folder / load_folder_name(case.load_kg)
            case_folder.mkdir()
            meta = _provenance(model_name, case.load_kg, settings, source)
            tables = [
                TableStream(
                    case_folder / f"{stem}.{format}",
                    title,
                    self.time_s,
                    muscle_names,
                    metadata=meta,
                    format=format,
                )
                for stem, title in MUSCLE_TABLES
            ]
            if self._text:  # whole, formatted once (the later cases copy the rows)
                path = write_kinematics(
                    case_folder, kinematics, metadata=meta, rows_of=kinematics_file
                )
                kinematics_file = kinematics_file or path
                write_moments(case_folder, case, metadata=meta)
            else:  # in row groups too: no full-length Arrow copy of the tables
                names = (kinematics_labels(kinematics.names), moment_labels(case.names))
                tables += [
                    TableStream(
                        case_folder / f"{stem}.parquet",
                        title,
                        self.time_s,
                        labels,
                        metadata=meta,
                        format=format,
                    )
                    for (stem, title), labels in zip(
                        (KINEMATICS_TABLE, MOMENTS_TABLE), names, strict=True
                    )
                ]
            status = FrameStatusStream(case_folder, self.time_s, metadata=meta, format=format)
            self._streams.append((tables, status))
            self._totals.append({"infeasible": FrameSpan(), "unconverged": FrameSpan()})

    @property
    def n_cases(self) -> int:
        return len(self._streams)

    @property
    def writer_threads(self) -> int:
        """Threads worth appending cases at once: text formatting is CPU-bound, so up to
        :data:`WRITER_THREADS`; Parquet's encoding is cheap and each case in flight holds
        its Arrow buffers, so one."""
        return max(1, min(WRITER_THREADS, self.n_cases)) if self._text else 1

    def append_case(self, index: int, rows: slice, case: CaseResult) -> None:
        """Write frames ``rows`` of case ``index`` (``case``, its solve of those frames).

        A case's files and totals are its own, so different cases may be appended from
        different threads at once; the blocks of one case must come in order.
        """
        (tables, status), totals = self._streams[index], self._totals[index]
        result = case.optimization
        values = [result.muscle_force_n, result.activation, case.capacity.passive_force_n]
        if not self._text:
            kin = self._kinematics
            motion = (kin.q_rad[rows], kin.qd_rad_s[rows], kin.qdd_rad_s2[rows])
            values += [np.hstack(motion), case.moments.moment_n_m]
        for table, data in zip(tables, values, strict=True):
            table.append(rows, data)
        status.append(rows, result)
        _add_block(totals, case)

    def close(self) -> AnalysisTotals:
        """Finish every file and write ``summary.csv``; returns the run's totals."""
        for tables, status in self._streams:
            for table in tables:
                table.close()
            status.close()
        n = self.time_s.size
        cases = tuple(
            CaseTotals(
                load_kg=moments.load_kg,
                passive=self.settings.passive,
                muscle_names=totals["muscle_names"],
                n_frames=n,
                avg_force_n=totals["sum_force"] / n,
                max_force_n=totals["max_force"],
                avg_activation=totals["sum_activation"] / n,
                max_activation=totals["max_activation"],
                infeasible=totals["infeasible"],
                unconverged=totals["unconverged"],
            )
            for moments, totals in zip(self._moments, self._totals, strict=True)
        )
        result = AnalysisTotals(model_name=self.model_name, cases=cases, source=self.source)
        write_csv(self.folder / "summary.csv", SUMMARY_COLUMNS, result.summary_rows())
        return result

    def abort(self) -> None:
        """Close every file unfinished (the staging folder is discarded)."""
        for tables, status in self._streams:
            for table in tables:
                table.abort()
            status.abort()


def _append_all(stream: AnalysisFileStream, blocks: Iterable[tuple[slice, Any]]) -> None:
    """``stream.append_case`` every case of every block: a block's rows are formatted and
    written by writer threads, one case each at a time (``stream.writer_threads``), while
    the next block is solved (the format kernel and file writes release the GIL), one block
    in flight at most. An error in any is raised here, after the writers have stopped."""
    from concurrent.futures import Future, ThreadPoolExecutor

    workers = stream.writer_threads
    with ThreadPoolExecutor(max_workers=workers, thread_name_prefix="armrecruit-writer") as pool:
        pending: list[Future] = []
        try:
            for rows, cases in blocks:
                for future in pending:
                    future.result()
                if len(cases) != stream.n_cases:
                    raise ValueError(f"expected {stream.n_cases} cases, found {len(cases)}")
                pending = [
                    pool.submit(stream.append_case, index, rows, case)
                    for index, case in enumerate(cases)
                ]
            for future in pending:
                future.result()
        except BaseException:
            for future in pending:
                if not future.cancel():
                    with contextlib.suppress(BaseException):
                        future.result()
            raise


def _add_block(totals: dict[str, Any], case: CaseResult) -> None:
    """Add a block of a case's frames to its running ``totals``: sums
    row after row (:func:`~armrecruit.analysis.averages.add_rows`), maxima, flagged frames."""
    result = case.optimization
    time_s = case.time_s
    block = {"force": result.muscle_force_n, "activation": result.activation}
    for key, values in block.items():
        if f"sum_{key}" not in totals:
            totals[f"sum_{key}"] = np.zeros(values.shape[1])
            totals[f"max_{key}"] = values.max(axis=0)
        totals[f"sum_{key}"] = add_rows(totals[f"sum_{key}"], values)
        totals[f"max_{key}"] = np.maximum(totals[f"max_{key}"], values.max(axis=0))
    totals["muscle_names"] = result.muscle_names
    for key, frames in (
        ("infeasible", case.infeasible_frames),
        ("unconverged", case.unconverged_frames),
    ):
        totals[key] = totals[key].then(FrameSpan.of(time_s, frames))


def analyze_to_files(
    motion: Any,
    out: str | Path,
    *,
    inputs: Inputs = (),
    format: str = "sto",
    stream_above_frames: int | None = None,
    block_frames: int | None = None,
    **options: Any,
) -> AnalysisTotals:
    """:func:`armrecruit.pipeline.analyze` and its files without a report, in ``out``
    (replaced atomically): what ``armrecruit analyze --no-report`` writes.

    A motion of more than ``stream_above_frames`` frames (default
    :data:`armrecruit.solve.STACKED_MAX_FRAMES`, 2**18) is streamed: kinematics and joint
    moments are computed on the whole motion (the zero-lag filters need it), then for each
    block of ``block_frames`` frames (default :data:`STREAM_BLOCK_FRAMES`) the
    muscle geometry and capacity are evaluated and every load case solved
    (:func:`armrecruit.pipeline.solve_blocks`), its rows appended to the files open in the
    staging folder (:class:`AnalysisFileStream`) and its totals added; the per-frame
    results of the whole motion are never held. The text files are byte for byte those of
    :func:`write_analysis`; a Parquet muscle table has one row group per block.

    The whole motion is solved at once instead (:func:`write_analysis`) when it is shorter,
    sampled non-uniformly or the model has one muscle (block sums would not give the time
    averages bitwise), or when a block raises a range warning (the warning then names the
    whole motion's frames, as :func:`armrecruit.pipeline.analyze` gives it).

    Parameters
    ----------
    motion :
        As :func:`armrecruit.pipeline.analyze`.
    out : path
        The output folder.
    inputs : iterable of path
        Input files, which must not lie inside ``out``.
    format : {"sto", "parquet"}
    stream_above_frames, block_frames : int, optional
    **options
        ``model``, ``loads_kg``, ``settings``, ``angle_unit``, ``column_map``,
        ``fixed_rad`` of :func:`armrecruit.pipeline.prepare_analysis`.

    Returns
    -------
    AnalysisTotals
        What ``summary.csv``, the terminal summary and the status line report.
    """
    from armrecruit.analysis.averages import uniform_sampling
    from armrecruit.pipeline import prepare_analysis, solve_prepared
    from armrecruit.solve import STACKED_MAX_FRAMES

    inputs = list(inputs)
    prepared = prepare_analysis(motion, **options)
    time_s = prepared.kinematics.time_s
    above = STACKED_MAX_FRAMES if stream_above_frames is None else stream_above_frames
    if (
        time_s.size > above
        and len(prepared.arm.require_muscles().names) >= 2
        and uniform_sampling(time_s)
    ):
        totals = _stream_analysis(
            prepared, out, inputs, format, block_frames or STREAM_BLOCK_FRAMES
        )
        if totals is not None:
            return totals
    result = solve_prepared(prepared)
    write_analysis(result, out, inputs=inputs, report=False, format=format)
    return AnalysisTotals.of(result)


def _stream_analysis(
    prepared: Any, out: str | Path, inputs: list, format: str, block_frames: int
) -> AnalysisTotals | None:
    """Stream ``prepared`` into ``out`` (:func:`analyze_to_files`); None, and nothing
    written, when a block raised a range warning."""
    from armrecruit.pipeline import RangeWarningInBlock, solve_blocks

    try:
        with atomic_output_dir(out, inputs=inputs) as staging:
            stream = AnalysisFileStream(
                staging,
                model_name=prepared.arm.model.name,
                kinematics=prepared.kinematics,
                moments=prepared.moments,
                settings=prepared.settings,
                muscle_names=prepared.arm.require_muscles().names,
                source=prepared.source,
                format=format,
            )
            try:
                _append_all(stream, solve_blocks(prepared, block_frames))
                return stream.close()
            except BaseException:
                stream.abort()
                raise
    except RangeWarningInBlock:
        return None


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
