"""Result types of the pipeline: joint moments and static optimization per hand load.

Each result records the settings it was solved with (:class:`AnalysisSettings`), holds
read-only arrays with time on axis 0, prints as a few lines (``repr``), renders as a small
table in a notebook (``_repr_html_``), converts to a long pandas table (``to_dataframe``)
and draws its curves (``plot_*``, matplotlib axes returned). pandas and matplotlib are
imported only when those methods are called.
"""

from __future__ import annotations

import html
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import TYPE_CHECKING, Any

import numpy as np

from armrecruit.analysis.averages import time_average
from armrecruit.dynamics.inverse import JointMoments
from armrecruit.kinematics.derivatives import Kinematics
from armrecruit.model.model import ArmModel
from armrecruit.muscles.force import ForceCapacity
from armrecruit.muscles.geometry import GeometryState
from armrecruit.optimization.static import StaticOptimizationResult
from armrecruit.settings import AnalysisSettings

if TYPE_CHECKING:  # pragma: no cover
    import pandas as pd
    from matplotlib.axes import Axes

__all__ = [
    "SUMMARY_COLUMNS",
    "AnalysisResult",
    "AnalysisTotals",
    "CaseResult",
    "CaseTotals",
    "FrameSpan",
    "MomentsResult",
    "case_label",
    "find_load",
    "frames_text",
    "summarize_cases",
]


def find_load(loads_kg: Sequence[float], load_kg: float) -> int:
    """Index of ``load_kg`` in ``loads_kg`` (equal to 1e-12 kg), or a KeyError listing them."""
    for index, load in enumerate(loads_kg):
        if math.isclose(load, load_kg, abs_tol=1e-12):
            return index
    raise KeyError(f"no case with load {load_kg:g} kg; loads: {[f'{x:g}' for x in loads_kg]}")


def case_label(load_kg: float, passive: bool = True) -> str:
    """``"5 kg"``, or ``"5 kg (no passive)"``: how messages name a load case."""
    return f"{load_kg:g} kg" + ("" if passive else " (no passive)")


def frames_text(label: str, time_s: np.ndarray, frames: np.ndarray) -> str:
    """``"5 kg: 3 frames, t = 0.983 s to 1 s"``: a case's flagged frames, in one phrase
    (``label`` names the case, e.g. :func:`case_label`); every command says it this way
    (:meth:`FrameSpan.text`)."""
    return FrameSpan.of(time_s, frames).text(label)


def _html_table(header: Sequence[str], rows: Sequence[Sequence[Any]], caption: str) -> str:
    head = "".join(f"<th>{html.escape(str(cell))}</th>" for cell in header)
    body = "".join(
        "<tr>" + "".join(f"<td>{html.escape(str(cell))}</td>" for cell in row) + "</tr>"
        for row in rows
    )
    return (
        f"<table><caption>{html.escape(caption)}</caption><thead><tr>{head}</tr></thead>"
        f"<tbody>{body}</tbody></table>"
    )


def _span(time_s: np.ndarray) -> str:
    if time_s.size == 0:
        return "no frames"
    return f"{time_s.size} frames, {time_s[0]:.4g}-{time_s[-1]:.4g} s"


# --------------------------------------------------------------------------- joint moments
@dataclass(frozen=True, repr=False)
class MomentsResult:
    """Kinematics and joint moments of one motion for one or more hand loads.

    Attributes
    ----------
    model : ArmModel
    kinematics : Kinematics
    cases : tuple of JointMoments
        One per hand load, in the order requested.
    settings : AnalysisSettings
        The filter and derivative settings used (the solver settings are unused here).
    source : str
        Where the motion came from.
    """

    model: ArmModel
    kinematics: Kinematics
    cases: tuple[JointMoments, ...]
    settings: AnalysisSettings = field(default_factory=AnalysisSettings)
    source: str = ""

    @property
    def loads_kg(self) -> tuple[float, ...]:
        return tuple(moments.load_kg for moments in self.cases)

    def case(self, load_kg: float) -> JointMoments:
        """The joint moments for hand load ``load_kg``."""
        return self.cases[find_load(self.loads_kg, load_kg)]

    def to_dataframe(self) -> pd.DataFrame:
        """Long table: ``load_kg, frame, time_s, coordinate, q_rad, qd_rad_s, qdd_rad_s2,
        moment_n_m``, one row per load, frame and coordinate."""
        import pandas as pd

        kin = self.kinematics
        n, k = kin.q_rad.shape
        blocks = []
        for moments in self.cases:
            blocks.append(
                pd.DataFrame(
                    {
                        "load_kg": np.full(n * k, moments.load_kg),
                        "frame": np.repeat(np.arange(n), k),
                        "time_s": np.repeat(kin.time_s, k),
                        "coordinate": np.tile(np.array(kin.names, dtype=object), n),
                        "q_rad": kin.q_rad.ravel(),
                        "qd_rad_s": kin.qd_rad_s.ravel(),
                        "qdd_rad_s2": kin.qdd_rad_s2.ravel(),
                        "moment_n_m": moments.moment_n_m.ravel(),
                    }
                )
            )
        return pd.concat(blocks, ignore_index=True)

    def plot_moments(self, ax: Axes | None = None) -> Axes:
        """Joint moments against time, one line per coordinate and load."""
        from armrecruit.report.plots import plot_lines

        series = {
            f"{name} {moments.load_kg:g} kg": moments.moment_n_m[:, j]
            for moments in self.cases
            for j, name in enumerate(moments.names)
        }
        return plot_lines(self.kinematics.time_s, series, ylabel="joint moment (N m)", ax=ax)

    def __repr__(self) -> str:
        peaks = ", ".join(
            f"{m.load_kg:g} kg: " + "/".join(f"{v:.3g}" for v in np.abs(m.moment_n_m).max(axis=0))
            for m in self.cases
        )
        return "\n".join(
            [
                f"MomentsResult(model={self.model.name!r}, {_span(self.kinematics.time_s)})",
                f"  source: {self.source or 'in memory'}",
                f"  coordinates: {', '.join(self.kinematics.names)}",
                f"  peak |moment| (N m): {peaks}",
            ]
        )

    def _repr_html_(self) -> str:
        rows = [
            [f"{m.load_kg:g}", *(f"{v:.4g}" for v in np.abs(m.moment_n_m).max(axis=0))]
            for m in self.cases
        ]
        names = self.cases[0].names if self.cases else ()
        header = ["load (kg)", *(f"peak |{name}| (N m)" for name in names)]
        return _html_table(header, rows, f"{self.model.name}: {_span(self.kinematics.time_s)}")


# --------------------------------------------------------------------------- one case
@dataclass(frozen=True, repr=False)
class CaseResult:
    """Everything computed for one hand load, with the settings it was solved with.

    Attributes
    ----------
    load_kg : float
    settings : AnalysisSettings
        The settings and bounds of the solve (passive force, activation box, exponent, ...).
    moments : JointMoments
        Inverse-dynamics moments (the physical ones, before any assist).
    geometry : GeometryState
    capacity : ForceCapacity
    optimization : StaticOptimizationResult
    """

    load_kg: float
    settings: AnalysisSettings
    moments: JointMoments
    geometry: GeometryState
    capacity: ForceCapacity
    optimization: StaticOptimizationResult

    @property
    def passive(self) -> bool:
        """Whether passive fiber force was included."""
        return self.settings.passive

    @property
    def time_s(self) -> np.ndarray:
        """Frame times (s), shape (n,)."""
        return self.moments.time_s

    @property
    def muscle_names(self) -> tuple[str, ...]:
        return self.optimization.muscle_names

    @property
    def moment_n_m(self) -> np.ndarray:
        """Joint moments from inverse dynamics (N m), shape (n, k)."""
        return self.moments.moment_n_m

    @property
    def muscle_force_n(self) -> np.ndarray:
        """Muscle forces along the tendon, active + passive (N), shape (n, m)."""
        return self.optimization.muscle_force_n

    @property
    def activation(self) -> np.ndarray:
        """Muscle activations, shape (n, m)."""
        return self.optimization.activation

    @property
    def feasible(self) -> np.ndarray:
        """Per frame: could the muscles produce the moments (or reserves were used)? (n,)"""
        return self.optimization.feasible

    @property
    def infeasible_frames(self) -> np.ndarray:
        """Indices of the frames the muscles cannot hold (no reserves)."""
        return np.flatnonzero(~self.optimization.feasible)

    @property
    def unconverged_frames(self) -> np.ndarray:
        """Indices of the frames where no solver reached the KKT tolerance (rare, p != 2)."""
        return np.flatnonzero(~self.optimization.converged)

    @property
    def all_feasible(self) -> bool:
        return bool(self.optimization.feasible.all())

    def peaks(self) -> dict[str, tuple[float, float, float]]:
        """Per muscle: (peak activation, mean activation, peak force in N)
        (:meth:`CaseTotals.peaks`)."""
        return CaseTotals.of(self, spans=False).peaks()

    def to_dataframe(self) -> pd.DataFrame:
        """Long table, one row per frame and muscle (see :meth:`AnalysisResult.to_dataframe`)."""
        return _cases_dataframe((self,))

    def plot_forces(self, ax: Axes | None = None) -> Axes:
        """Muscle forces (N) against time, one line per muscle."""
        from armrecruit.report.plots import plot_columns

        return plot_columns(
            self.time_s, self.muscle_names, self.muscle_force_n, ylabel="muscle force (N)", ax=ax
        )

    def plot_activations(self, ax: Axes | None = None) -> Axes:
        """Muscle activations against time, one line per muscle."""
        from armrecruit.report.plots import plot_columns

        return plot_columns(
            self.time_s, self.muscle_names, self.activation, ylabel="activation", ax=ax
        )

    def plot_moments(self, ax: Axes | None = None) -> Axes:
        """Inverse-dynamics joint moments (N m) against time."""
        from armrecruit.report.plots import plot_columns

        names, moment = self.moments.names, self.moment_n_m
        return plot_columns(self.time_s, names, moment, ylabel="joint moment (N m)", ax=ax)

    def __repr__(self) -> str:
        peaks = self.peaks()
        top = sorted(peaks.items(), key=lambda item: -item[1][2])[:3]
        return "\n".join(
            [
                f"CaseResult(load_kg={self.load_kg:g}, passive={self.passive}, "
                f"{_span(self.time_s)})",
                f"  feasible frames: {int(self.feasible.sum())}/{self.feasible.size}",
                "  strongest: "
                + ", ".join(f"{name} {force:.4g} N (a={a:.3g})" for name, (a, _, force) in top),
            ]
        )

    def _repr_html_(self) -> str:
        rows = [
            [name, f"{a:.3g}", f"{mean:.3g}", f"{force:.4g}"]
            for name, (a, mean, force) in self.peaks().items()
        ]
        caption = f"{self.load_kg:g} kg, passive {'on' if self.passive else 'off'}"
        return _html_table(
            ["muscle", "peak activation", "mean activation", "peak force (N)"], rows, caption
        )


def _cases_dataframe(cases: Sequence[CaseResult]) -> pd.DataFrame:
    """Long table: one row per case, frame and muscle."""
    import pandas as pd

    frames = []
    for case in cases:
        result = case.optimization
        n, m = result.activation.shape
        frames.append(
            pd.DataFrame(
                {
                    "load_kg": np.full(n * m, case.load_kg),
                    "passive": np.full(n * m, case.passive),
                    "frame": np.repeat(np.arange(n), m),
                    "time_s": np.repeat(case.time_s, m),
                    "muscle": np.tile(np.array(result.muscle_names, dtype=object), n),
                    "force_n": result.muscle_force_n.ravel(),
                    "activation": result.activation.ravel(),
                    "passive_force_n": case.capacity.passive_force_n.ravel(),
                    "feasible": np.repeat(result.feasible, m),
                }
            )
        )
    return pd.concat(frames, ignore_index=True)


# --------------------------------------------------------------------------- an analysis
@dataclass(frozen=True, repr=False)
class AnalysisResult:
    """The result of :func:`armrecruit.analyze`: one :class:`CaseResult` per hand load.

    Attributes
    ----------
    model : ArmModel
    kinematics : Kinematics
    settings : AnalysisSettings
    cases : tuple of CaseResult
    source : str
        Where the motion came from.
    extra : Mapping
        Anything a caller attaches (read-only).
    """

    model: ArmModel
    kinematics: Kinematics
    settings: AnalysisSettings
    cases: tuple[CaseResult, ...]
    source: str = ""
    extra: Mapping[str, Any] = field(default_factory=lambda: MappingProxyType({}))

    @property
    def loads_kg(self) -> tuple[float, ...]:
        return tuple(case.load_kg for case in self.cases)

    @property
    def muscle_names(self) -> tuple[str, ...]:
        return self.cases[0].muscle_names if self.cases else ()

    @property
    def all_feasible(self) -> bool:
        return all(case.all_feasible for case in self.cases)

    def case(self, load_kg: float, *, passive: bool | None = None) -> CaseResult:
        """The case for hand load ``load_kg`` (and passive setting, if given)."""
        for case in self.cases:
            if math.isclose(case.load_kg, load_kg, abs_tol=1e-12) and (
                passive is None or case.passive == passive
            ):
                return case
        solved = ", ".join(case_label(case.load_kg, case.passive) for case in self.cases)
        wanted = f"{load_kg:g} kg" + ("" if passive is None else f" (passive={passive})")
        raise KeyError(f"no case with load {wanted}; the cases solved: {solved or 'none'}")

    def status_text(self) -> str | None:
        """One line on the frames that are not valid solutions, or None when all are."""
        return AnalysisTotals.of(self).status_text()

    def summary_rows(self) -> list[dict[str, Any]]:
        """One row per case and muscle (``summary.csv``; :data:`SUMMARY_COLUMNS`)."""
        return summarize_cases(self.cases)

    def to_dataframe(self) -> pd.DataFrame:
        """Long table, one row per case, frame and muscle (needs pandas).

        Columns: ``load_kg, passive, frame, time_s, muscle, force_n, activation,
        passive_force_n, feasible``.
        """
        return _cases_dataframe(self.cases)

    def plot_forces(self, load_kg: float | None = None, ax: Axes | None = None) -> Axes:
        """Muscle forces of one case (default: the heaviest load) against time."""
        return self._pick(load_kg).plot_forces(ax=ax)

    def plot_activations(self, load_kg: float | None = None, ax: Axes | None = None) -> Axes:
        """Muscle activations of one case (default: the heaviest load) against time."""
        return self._pick(load_kg).plot_activations(ax=ax)

    def plot_moments(self, ax: Axes | None = None) -> Axes:
        """Joint moments of every case against time."""
        from armrecruit.report.plots import plot_lines

        series = {
            f"{name} {case.load_kg:g} kg": case.moment_n_m[:, j]
            for case in self.cases
            for j, name in enumerate(case.moments.names)
        }
        return plot_lines(self.kinematics.time_s, series, ylabel="joint moment (N m)", ax=ax)

    def _pick(self, load_kg: float | None) -> CaseResult:
        if load_kg is None:
            return max(self.cases, key=lambda case: case.load_kg)
        return self.case(load_kg)

    def __repr__(self) -> str:
        lines = [
            f"AnalysisResult(model={self.model.name!r}, {_span(self.kinematics.time_s)}, "
            f"loads_kg={[float(f'{x:g}') for x in self.loads_kg]})",
            f"  source: {self.source or 'in memory'}",
            f"  settings: passive={self.settings.passive}, min_activation="
            f"{self.settings.min_activation:g}, exponent={self.settings.exponent:g}, "
            f"lowpass_hz={self.settings.lowpass_hz}",
        ]
        for case in self.cases[:5]:
            peak = max(case.peaks().items(), key=lambda item: item[1][0], default=None)
            strongest = "" if peak is None else f", most active {peak[0]} a={peak[1][0]:.3g}"
            lines.append(
                f"  {case.load_kg:g} kg: {int(case.feasible.sum())}/{case.feasible.size} "
                f"feasible{strongest}"
            )
        if len(self.cases) > 5:
            lines.append(f"  ... {len(self.cases) - 5} more cases")
        return "\n".join(lines)

    def _repr_html_(self) -> str:
        rows = [
            [f"{case.load_kg:g}", name, f"{a:.3g}", f"{mean:.3g}", f"{force:.4g}"]
            for case in self.cases
            for name, (a, mean, force) in case.peaks().items()
        ]
        header = ["load (kg)", "muscle", "peak activation", "mean activation", "peak force (N)"]
        return _html_table(header, rows, f"{self.model.name}: {_span(self.kinematics.time_s)}")


#: Columns of :func:`summarize_cases` (``summary.csv`` of ``analyze``; the first columns of
#: ``reproduce``'s).
SUMMARY_COLUMNS = (
    "muscle",
    "load_kg",
    "passive",
    "avg_force_n",
    "max_force_n",
    "max_activation",
    "avg_activation",
    "infeasible_frames",
)


def summarize_cases(cases: Sequence[CaseResult]) -> list[dict[str, Any]]:
    """One row per case and muscle (:data:`SUMMARY_COLUMNS`), case by case, muscle by muscle.

    ``avg_force_n`` and ``avg_activation`` are :func:`time_average`; ``max_force_n`` and
    ``max_activation`` are maxima over the frames; ``infeasible_frames`` counts the frames of
    the case that the muscles cannot hold (the same for every muscle of the case).
    """
    return [row for case in cases for row in CaseTotals.of(case, spans=False).summary_rows()]


# --------------------------------------------------------------------------- totals of a run
@dataclass(frozen=True)
class FrameSpan:
    """Flagged frames of a case, as messages name them: their count, first and last time."""

    count: int = 0
    first_s: float = 0.0
    last_s: float = 0.0

    @classmethod
    def of(cls, time_s: np.ndarray, frames: np.ndarray) -> FrameSpan:
        """The span of ``frames`` (indices into ``time_s``)."""
        if frames.size == 0:
            return cls()
        return cls(int(frames.size), float(time_s[frames[0]]), float(time_s[frames[-1]]))

    def then(self, later: FrameSpan) -> FrameSpan:
        """This span followed by ``later`` (a span of frames after all of these)."""
        if not self.count or not later.count:
            return later if not self.count else self
        return FrameSpan(self.count + later.count, self.first_s, later.last_s)

    def text(self, label: str) -> str:
        """``"5 kg: 3 frames, t = 0.983 s to 1 s"`` (:func:`frames_text`)."""
        if not self.count:
            return f"{label}: no frames"
        first, last = self.first_s, self.last_s
        span = f"t = {first:.4g} s" if self.count == 1 else f"t = {first:.4g} s to {last:.4g} s"
        return f"{label}: {self.count} frame{'s' if self.count > 1 else ''}, {span}"


@dataclass(frozen=True)
class CaseTotals:
    """What ``summary.csv``, the terminal summary and the status line need of one case:
    per muscle averages and maxima over the frames, and the flagged frames.

    Built from a :class:`CaseResult` (:meth:`of`) or block by block by the streaming file
    path (:func:`armrecruit.pipeline.analyze_to_files`), with the same values.
    """

    load_kg: float
    passive: bool
    muscle_names: tuple[str, ...]
    n_frames: int
    avg_force_n: np.ndarray
    max_force_n: np.ndarray
    avg_activation: np.ndarray
    max_activation: np.ndarray
    infeasible: FrameSpan
    unconverged: FrameSpan

    @classmethod
    def of(cls, case: CaseResult, *, spans: bool = True) -> CaseTotals:
        """The totals of ``case``; without ``spans``, only the count of the infeasible frames
        (what ``summary.csv`` needs) and no unconverged ones."""
        result, time_s = case.optimization, case.time_s
        if spans:
            infeasible = FrameSpan.of(time_s, case.infeasible_frames)
            unconverged = FrameSpan.of(time_s, case.unconverged_frames)
        else:
            infeasible, unconverged = (
                FrameSpan(int(np.count_nonzero(~result.feasible))),
                FrameSpan(),
            )
        return cls(
            load_kg=case.load_kg,
            passive=case.passive,
            muscle_names=result.muscle_names,
            n_frames=int(time_s.size),
            avg_force_n=time_average(result.muscle_force_n, time_s),
            max_force_n=result.muscle_force_n.max(axis=0),
            avg_activation=time_average(result.activation, time_s),
            max_activation=result.activation.max(axis=0),
            infeasible=infeasible,
            unconverged=unconverged,
        )

    def peaks(self) -> dict[str, tuple[float, float, float]]:
        """Per muscle: (peak activation, mean activation, peak force in N); peaks are at
        least 0 (:meth:`CaseResult.peaks` too)."""
        return {
            name: (
                max(float(self.max_activation[i]), 0.0),
                float(self.avg_activation[i]),
                max(float(self.max_force_n[i]), 0.0),
            )
            for i, name in enumerate(self.muscle_names)
        }

    def summary_rows(self) -> list[dict[str, Any]]:
        """The case's rows of ``summary.csv`` (:data:`SUMMARY_COLUMNS`)."""
        return [
            {
                "muscle": muscle,
                "load_kg": self.load_kg,
                "passive": self.passive,
                "avg_force_n": float(self.avg_force_n[i]),
                "max_force_n": float(self.max_force_n[i]),
                "max_activation": float(self.max_activation[i]),
                "avg_activation": float(self.avg_activation[i]),
                "infeasible_frames": self.infeasible.count,
            }
            for i, muscle in enumerate(self.muscle_names)
        ]


@dataclass(frozen=True)
class AnalysisTotals:
    """The totals of every case of a run (:class:`CaseTotals`): what ``analyze`` prints and
    writes into ``summary.csv``, without the per-frame arrays."""

    model_name: str
    cases: tuple[CaseTotals, ...]
    source: str = ""

    @classmethod
    def of(cls, result: AnalysisResult) -> AnalysisTotals:
        cases = tuple(CaseTotals.of(case) for case in result.cases)
        return cls(model_name=result.model.name, cases=cases, source=result.source)

    @property
    def all_feasible(self) -> bool:
        return all(not case.infeasible.count for case in self.cases)

    def summary_rows(self) -> list[dict[str, Any]]:
        """One row per case and muscle (``summary.csv``; :data:`SUMMARY_COLUMNS`)."""
        return [row for case in self.cases for row in case.summary_rows()]

    def status_text(self) -> str | None:
        """One line on the frames that are not valid solutions, or None when all are."""
        infeasible = [
            c.infeasible.text(case_label(c.load_kg, c.passive))
            for c in self.cases
            if c.infeasible.count
        ]
        unconverged = [
            c.unconverged.text(case_label(c.load_kg, c.passive))
            for c in self.cases
            if c.unconverged.count
        ]
        parts = []
        if infeasible:
            parts.append(
                "infeasible frames (the muscles cannot produce the moments): "
                + "; ".join(infeasible)
            )
        if unconverged:
            parts.append("frames where the solver did not converge: " + "; ".join(unconverged))
        return " | ".join(parts) + "; see frame_status.csv" if parts else None
