"""The answer of every ``armrecruit analyze``: which muscles, how hard.

For any motion and model: a compact table for the terminal (:func:`summary_text`), figures
(:func:`draw_analysis_figures`: forces, activations, joint moments, the recruitment map and
forces against the elbow angle) and the sections of a self-contained report
(:func:`analysis_sections`, laid out by :func:`armrecruit.report.html.render_html_document`).
Angles are shown in degrees (the report edge); everything else in SI units.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Literal

import numpy as np

from armrecruit.report.content import Section, Table, format_cell
from armrecruit.report.figures import muscle_color, new_figure

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.figure import Figure

    from armrecruit.results import AnalysisResult, AnalysisTotals, CaseResult

__all__ = [
    "ANALYSIS_FIGURE_CAPTIONS",
    "FigureFormat",
    "analysis_sections",
    "draw_analysis_figures",
    "summary_text",
]

FigureFormat = Literal["png", "svg", "pdf"]

ANALYSIS_FIGURE_CAPTIONS: dict[str, str] = {
    "forces": "Muscle forces (active + passive, along the tendon) over the motion, per load.",
    "activations": "Muscle activations over the motion, per load.",
    "moments": "Joint moments from inverse dynamics, per load.",
    "recruitment_map": "Peak activation of each muscle (rows) at each load (columns).",
    "forces_vs_elbow": "Muscle forces against the elbow angle (heaviest load).",
}

_MAX_PANELS = 6  # loads drawn in the per-load figures (the lightest, heaviest and between)


def _panel_cases(result: AnalysisResult) -> list[CaseResult]:
    cases = list(result.cases)
    if len(cases) <= _MAX_PANELS:
        return cases
    picks = np.unique(np.linspace(0, len(cases) - 1, _MAX_PANELS).round().astype(int))
    return [cases[i] for i in picks]


def _per_case_figure(result: AnalysisResult, *, activation: bool) -> Figure:
    cases = _panel_cases(result)
    fig = new_figure(7.5, 2.2 * len(cases) + 0.6)
    axes = fig.subplots(len(cases), 1, sharex=True, squeeze=False)[:, 0]
    for ax, case in zip(axes, cases, strict=True):
        values = case.activation if activation else case.muscle_force_n
        for i, name in enumerate(case.muscle_names):
            ax.plot(case.time_s, values[:, i], color=muscle_color(name, case.muscle_names))
        ax.set_ylabel("activation (-)" if activation else "force (N)")
        ax.set_title(f"{case.load_kg:g} kg in the hand", fontsize=9)
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("time (s)")
    fig.legend(
        axes[0].lines[: len(cases[0].muscle_names)],
        cases[0].muscle_names,
        loc="outside right upper",
        fontsize=8,
    )
    return fig


def forces_figure(result: AnalysisResult) -> Figure:
    """Muscle forces against time, one panel per load."""
    return _per_case_figure(result, activation=False)


def activations_figure(result: AnalysisResult) -> Figure:
    """Muscle activations against time, one panel per load."""
    return _per_case_figure(result, activation=True)


def moments_figure(result: AnalysisResult) -> Figure:
    """Joint moments against time: one panel per coordinate, one line per load."""
    names = result.kinematics.names
    fig = new_figure(7.5, 2.4 * len(names) + 0.4)
    axes = fig.subplots(len(names), 1, sharex=True, squeeze=False)[:, 0]
    colors = _load_colors(len(result.cases))
    for j, (ax, name) in enumerate(zip(axes, names, strict=True)):
        for case, color in zip(result.cases, colors, strict=True):
            ax.plot(case.time_s, case.moment_n_m[:, j], color=color, label=f"{case.load_kg:g} kg")
        ax.set_ylabel(f"{name} (N m)")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7, ncol=min(len(result.cases), 5))
    axes[-1].set_xlabel("time (s)")
    return fig


def _load_colors(n: int) -> list[tuple[float, ...]]:
    from matplotlib import colormaps

    cmap = colormaps["viridis"]
    return [tuple(cmap(x)) for x in np.linspace(0.0, 0.85, max(n, 1))][:n]


def recruitment_map_figure(result: AnalysisResult) -> Figure:
    """Peak activation per muscle and load, with its value written in each cell."""
    names = result.muscle_names
    peak = np.array([case.activation.max(axis=0) for case in result.cases]).T  # (m, L)
    fig = new_figure(1.2 + 0.9 * len(result.cases), 0.45 * len(names) + 1.4)
    ax = fig.add_subplot()
    mesh = ax.imshow(peak, cmap="magma_r", vmin=0.0, vmax=1.0, aspect="auto")
    fig.colorbar(mesh, ax=ax, label="peak activation (-)")
    for (i, j), value in np.ndenumerate(peak):
        ax.text(j, i, f"{value:.2f}", ha="center", va="center", fontsize=7,
                color="white" if value > 0.6 else "black")  # fmt: skip
    ax.set_xticks(range(len(result.cases)), [f"{c.load_kg:g}" for c in result.cases])
    ax.set_yticks(range(len(names)), names)
    ax.set_xlabel("hand load (kg)")
    return fig


def forces_vs_elbow_figure(result: AnalysisResult) -> Figure:
    """Muscle forces against the elbow angle (degrees) for the heaviest load."""
    case = max(result.cases, key=lambda c: c.load_kg)
    elbow_deg = np.degrees(result.kinematics.q_rad[:, -1])
    fig = new_figure(6.5, 3.8)
    ax = fig.add_subplot()
    for i, name in enumerate(case.muscle_names):
        ax.plot(elbow_deg, case.muscle_force_n[:, i], color=muscle_color(name), label=name)
    ax.set_xlabel(f"{result.kinematics.names[-1]} (deg)")
    ax.set_ylabel("muscle force (N)")
    ax.set_title(f"{case.load_kg:g} kg in the hand", fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    return fig


_DRAWERS = {
    "forces": forces_figure,
    "activations": activations_figure,
    "moments": moments_figure,
    "recruitment_map": recruitment_map_figure,
    "forces_vs_elbow": forces_vs_elbow_figure,
}


def draw_analysis_figures(
    result: AnalysisResult, folder: Path, *, fmt: FigureFormat = "png", dpi: int = 100
) -> dict[str, Path]:
    """Draw every figure of :data:`ANALYSIS_FIGURE_CAPTIONS` into ``folder``.

    Returns
    -------
    dict of str to Path
        Figure id to file (``<id>.<fmt>``).
    """
    if fmt not in ("png", "svg", "pdf"):
        from armrecruit.errors import InputError

        raise InputError(
            f"expected a figure format png, svg or pdf; found {fmt!r}; fix: pass "
            "figure_format='png' (--figure-format png)"
        )
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    files = {}
    for key, draw in _DRAWERS.items():
        path = folder / f"{key}.{fmt}"
        draw(result).savefig(path, dpi=dpi, format=fmt)
        files[key] = path
    return files


# --------------------------------------------------------------------------- text and tables
def _totals(result: AnalysisResult | AnalysisTotals) -> AnalysisTotals:
    from armrecruit.results import AnalysisTotals

    return result if isinstance(result, AnalysisTotals) else AnalysisTotals.of(result)


def _peak_rows(result: AnalysisResult | AnalysisTotals) -> list[tuple[str, ...]]:
    rows = []
    for case in _totals(result).cases:
        for name, (peak_a, mean_a, peak_f) in case.peaks().items():
            rows.append(
                (
                    format_cell(case.load_kg),
                    name,
                    f"{peak_a:.3f}",
                    f"{mean_a:.3f}",
                    f"{peak_f:.1f}",
                )
            )
    return rows


_PEAK_HEADER = ("load (kg)", "muscle", "peak activation", "mean activation", "peak force (N)")


def _feasibility_rows(result: AnalysisResult) -> list[tuple[str, ...]]:
    rows = []
    for case in result.cases:
        bad = case.infeasible_frames
        first = "-" if bad.size == 0 else f"{case.time_s[bad[0]]:.4g}"
        rows.append((format_cell(case.load_kg), str(case.feasible.size), str(bad.size), first))
    return rows


def summary_text(result: AnalysisResult | AnalysisTotals) -> str:
    """The compact answer for the terminal: per load and muscle, peak and mean activation
    and peak force; then the infeasible frames of each load (of a result, or of the totals
    of a run streamed to files)."""
    totals = _totals(result)
    rows = _peak_rows(totals)
    widths = [max(len(h), *(len(r[i]) for r in rows)) for i, h in enumerate(_PEAK_HEADER)]

    def line(cells: Sequence[str]) -> str:
        return "  ".join(
            cell.ljust(w) if i == 1 else cell.rjust(w)
            for i, (cell, w) in enumerate(zip(cells, widths, strict=True))
        )

    lines = [line(_PEAK_HEADER), line(["-" * w for w in widths])]
    previous = None
    for row in rows:
        lines.append(line(row if row[0] != previous else ("", *row[1:])))
        previous = row[0]
    infeasible = [
        f"{case.load_kg:g} kg: {case.infeasible.count} of {case.n_frames}" for case in totals.cases
    ]
    lines.append("infeasible frames: " + "; ".join(infeasible))
    return "\n".join(lines)


def analysis_title(result: AnalysisResult) -> str:
    return f"Muscle recruitment: {result.source or 'motion in memory'} ({result.model.name})"


def analysis_sections(result: AnalysisResult) -> list[Section]:
    """The report: the answer first, then feasibility, figures, settings and model."""
    settings = result.settings
    kin = result.kinematics
    span = f"{kin.time_s.size} frames, {kin.time_s[0]:.4g} to {kin.time_s[-1]:.4g} s"
    ranges = "; ".join(
        f"{name} {np.degrees(kin.q_rad[:, j].min()):.1f} to "
        f"{np.degrees(kin.q_rad[:, j].max()):.1f} deg"
        for j, name in enumerate(kin.names)
    )
    return [
        Section(
            "Which muscles, how hard",
            paragraphs=(
                f"Motion: {result.source or 'in memory'} ({span}; {ranges}). Model: "
                f"{result.model.name}. Loads: {', '.join(f'{x:g}' for x in result.loads_kg)} kg.",
            ),
            tables=(Table(_PEAK_HEADER, tuple(_peak_rows(result))),),
            figures=("recruitment_map",),
        ),
        Section(
            "Can the muscles hold it?",
            paragraphs=(
                "A frame is infeasible when no activations within the bounds produce the "
                "joint moments; frame_status.csv lists each frame, its moment deficit and the "
                "muscles at their upper bound.",
            ),
            tables=(
                Table(
                    ("load (kg)", "frames", "infeasible frames", "first infeasible (s)"),
                    tuple(_feasibility_rows(result)),
                ),
            ),
        ),
        Section("Over the motion", figures=("forces", "activations", "moments", "forces_vs_elbow")),
        Section(
            "Settings and model",
            paragraphs=(
                f"Settings: {settings.describe()}.",
                f"Model {result.model.name}: {result.model.description}",
                f"Sources: {result.model.source}",
            ),
        ),
    ]
