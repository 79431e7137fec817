"""The pipeline: every stage wired in exactly one place.

::

    motion ──read──> Trajectory ──differentiate──> Kinematics ──┬─ inverse dynamics (per load)
                                                                 │        └─> JointMoments
                                                                 └─ muscle geometry + force
                                                                          └─> ForceCapacity
    JointMoments + ForceCapacity ──static optimization (all loads at once)──> CaseResult

Each stage is a pure function of frozen dataclasses; this module only connects them. The
command-line interface (:mod:`armrecruit.cli`) parses arguments and calls these functions;
the results are written by :mod:`armrecruit.io.results`.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

import numpy as np

from armrecruit.dynamics.inverse import JointMoments, inverse_dynamics
from armrecruit.errors import InputError
from armrecruit.io.builtin import default_trajectory
from armrecruit.io.trajectory import Trajectory, read_trajectory
from armrecruit.kinematics.derivatives import Kinematics, compute_kinematics
from armrecruit.model.checks import warn_outside_ranges
from armrecruit.model.model import ArmModel, load_model
from armrecruit.muscles.force import ForceCapacity
from armrecruit.muscles.geometry import GeometryState
from armrecruit.muscles.muscle_set import MuscleSet, muscle_set_from_model
from armrecruit.optimization.static import (
    StaticOptimizationResult,
    select_frames,
    solve_static_optimization,
)

if TYPE_CHECKING:  # pragma: no cover
    import pandas as pd

__all__ = [
    "AnalysisResult",
    "AnalysisSettings",
    "CaseResult",
    "MomentsResult",
    "analyze",
    "compute_joint_moments",
    "load_motion",
    "prepare_kinematics",
    "write_analysis",
]

Motion = str | Path | Trajectory | None
DerivativeMethod = Literal["spline", "finite-difference"]
AccelerationSource = Literal["angles", "speeds"]


# --------------------------------------------------------------------------- stages wired here
def load_motion(
    motion: Motion,
    *,
    angle_unit: Literal["deg", "rad"] | None = None,
    column_map: Mapping[str, str] | None = None,
) -> Trajectory:
    """Return ``motion`` as a :class:`Trajectory`: a path is read, ``None`` is the built-in one.

    Parameters
    ----------
    motion : path, Trajectory or None
        A ``.mot``/``.sto``/``.csv`` file, an in-memory trajectory, or ``None`` for the
        built-in elbow flexion (:func:`armrecruit.io.builtin.default_trajectory`).
    angle_unit : {"deg", "rad"}, optional
        Unit of a file that does not state it.
    column_map : mapping, optional
        Renames file columns to model coordinates (``{"elbow": "r_elbow_flex"}``).
    """
    if motion is None or isinstance(motion, Trajectory):
        given = [
            name
            for name, value in (("angle_unit", angle_unit), ("column_map", column_map))
            if value
        ]
        if given:
            what = "the built-in motion" if motion is None else "an in-memory Trajectory"
            raise InputError(
                f"expected {given[0].replace('_', ' ')} only with a motion file; found it with "
                f"{what}, which is already in radians with the model's column names; fix: "
                "pass a motion file, or drop --angle-unit/--map"
            )
        return default_trajectory() if motion is None else motion
    if isinstance(motion, str | Path):
        return read_trajectory(motion, angle_unit=angle_unit, column_map=column_map)
    raise InputError(
        f"expected a motion file path, a Trajectory or None; found {type(motion).__name__}; "
        "fix: pass a .mot/.sto/.csv path or armrecruit.read_trajectory(path)"
    )


def _resolve_model(model: str | Path | ArmModel) -> ArmModel:
    return model if isinstance(model, ArmModel) else load_model(model)


def _validate_loads(loads_kg: float | Iterable[float]) -> tuple[float, ...]:
    loads = (float(loads_kg),) if np.ndim(loads_kg) == 0 else tuple(map(float, loads_kg))  # type: ignore[arg-type]
    if not loads:
        raise InputError("expected at least one hand load; found none; fix: pass --load-kg 0")
    bad = [load for load in loads if not math.isfinite(load) or load < 0.0]
    if bad:
        raise InputError(
            f"expected hand loads >= 0 kg; found {bad[0]:g} kg; fix: pass non-negative loads"
        )
    labels = [f"{load:g}" for load in loads]  # the case folders are named load_{L:g}kg
    repeated = sorted({label for label in labels if labels.count(label) > 1})
    if repeated:
        raise InputError(
            f"expected distinct hand loads; found {repeated[0]} kg more than once (as %g); "
            "fix: list each load once"
        )
    return loads


def prepare_kinematics(
    trajectory: Trajectory,
    model: ArmModel,
    *,
    lowpass_hz: float | None = None,
    derivatives: DerivativeMethod = "spline",
    accelerations_from: AccelerationSource = "angles",
) -> Kinematics:
    """Select the model's coordinates from ``trajectory``, then filter and differentiate.

    Raises
    ------
    InputError
        When a coordinate of the model has no column in the trajectory.
    """
    missing = [name for name in model.coordinates if name not in trajectory.names]
    if missing:
        raise InputError(
            f"expected a column for each model coordinate {list(model.coordinates)}; "
            f"found no column {missing[0]!r} in {trajectory.source or 'the motion'} (columns: "
            f"{list(trajectory.names)}); fix: rename it with --map FILE_COLUMN={missing[0]}"
        )
    if trajectory.names == tuple(model.coordinates):
        selected = trajectory  # already the model's columns, in order (and validated)
    else:
        columns = [trajectory.names.index(name) for name in model.coordinates]
        selected = Trajectory(
            time_s=trajectory.time_s,
            angles_rad=trajectory.angles_rad[:, columns],
            names=tuple(model.coordinates),
            source=trajectory.source,
        )
    warn_outside_ranges(model, selected)
    return compute_kinematics(
        selected,
        lowpass_hz=lowpass_hz,
        derivatives=derivatives,
        accelerations_from=accelerations_from,
    )


# --------------------------------------------------------------------------- joint moments
@dataclass(frozen=True)
class MomentsResult:
    """Kinematics and joint moments of one motion for one or more hand loads.

    Attributes
    ----------
    model : ArmModel
    kinematics : Kinematics
    cases : tuple of JointMoments
        One per hand load, in the order requested.
    """

    model: ArmModel
    kinematics: Kinematics
    cases: tuple[JointMoments, ...]

    def case(self, load_kg: float) -> JointMoments:
        """The joint moments for hand load ``load_kg``."""
        for moments in self.cases:
            if math.isclose(moments.load_kg, load_kg, abs_tol=1e-12):
                return moments
        raise KeyError(
            f"no case with load {load_kg:g} kg; loads: {[c.load_kg for c in self.cases]}"
        )


def compute_joint_moments(
    motion: Motion = None,
    *,
    model: str | Path | ArmModel = "arm26",
    loads_kg: float | Iterable[float] = (0.0,),
    lowpass_hz: float | None = None,
    angle_unit: Literal["deg", "rad"] | None = None,
    derivatives: DerivativeMethod = "spline",
    column_map: Mapping[str, str] | None = None,
) -> MomentsResult:
    """Kinematics and inverse dynamics of a motion, for each hand load.

    Mirrors ``armrecruit moments``. Accelerations are the second derivative of the angle
    spline, as OpenSim's InverseDynamicsTool computes them.

    Parameters
    ----------
    motion : path, Trajectory or None
        See :func:`load_motion`; ``None`` is the built-in elbow flexion.
    model : {"arm26", "paper"}, path or ArmModel
    loads_kg : float or iterable of float
        Hand loads (kg), each a point mass at the model's hand point.
    lowpass_hz : float, optional
        OpenSim-style low-pass cut-off for the angles (Hz); ``None`` for none.
    angle_unit : {"deg", "rad"}, optional
        Unit of a file that does not state it.
    derivatives : {"spline", "finite-difference"}
    column_map : mapping, optional

    Returns
    -------
    MomentsResult
    """
    arm = _resolve_model(model)
    loads = _validate_loads(loads_kg)
    trajectory = load_motion(motion, angle_unit=angle_unit, column_map=column_map)
    kinematics = prepare_kinematics(trajectory, arm, lowpass_hz=lowpass_hz, derivatives=derivatives)
    cases = tuple(inverse_dynamics(arm, kinematics, load_kg=load) for load in loads)
    return MomentsResult(model=arm, kinematics=kinematics, cases=cases)


# --------------------------------------------------------------------------- static optimization
@dataclass(frozen=True)
class AnalysisSettings:
    """The options of one analysis, recorded with its results."""

    passive: bool = True
    ideal_muscles: bool = False
    min_activation: float = 0.0
    exponent: float = 2.0
    reserves_n_m: float | None = None
    lowpass_hz: float | None = None
    derivatives: DerivativeMethod = "spline"
    accelerations_from: AccelerationSource = "angles"


@dataclass(frozen=True)
class CaseResult:
    """Everything computed for one hand load (and passive setting).

    Attributes
    ----------
    load_kg : float
    passive : bool
        Whether passive fiber force was included.
    moments : JointMoments
    geometry : GeometryState
    capacity : ForceCapacity
    optimization : StaticOptimizationResult
    """

    load_kg: float
    passive: bool
    moments: JointMoments
    geometry: GeometryState
    capacity: ForceCapacity
    optimization: StaticOptimizationResult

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


@dataclass(frozen=True)
class AnalysisResult:
    """The result of :func:`analyze`: one :class:`CaseResult` per load (and passive setting).

    Attributes
    ----------
    model : ArmModel
    kinematics : Kinematics
    settings : AnalysisSettings
    cases : tuple of CaseResult
    source : str
        Where the motion came from.
    """

    model: ArmModel
    kinematics: Kinematics
    settings: AnalysisSettings
    cases: tuple[CaseResult, ...]
    source: str = ""
    extra: Mapping[str, Any] = field(default_factory=dict)

    @property
    def loads_kg(self) -> tuple[float, ...]:
        return tuple(case.load_kg for case in self.cases)

    def case(self, load_kg: float, *, passive: bool | None = None) -> CaseResult:
        """The case for hand load ``load_kg`` (and passive setting, if both were run)."""
        for case in self.cases:
            if math.isclose(case.load_kg, load_kg, abs_tol=1e-12) and (
                passive is None or case.passive == passive
            ):
                return case
        raise KeyError(f"no case with load {load_kg:g} kg (passive={passive})")

    def summary_rows(self) -> list[dict[str, Any]]:
        """One row per case and muscle: average/maximum force and maximum activation."""
        from armrecruit.analysis.summary import summarize_cases

        return summarize_cases(self.cases)

    def to_dataframe(self) -> pd.DataFrame:
        """Long table, one row per case, frame and muscle (needs pandas).

        Columns: ``load_kg, passive, time_s, frame, muscle, force_n, activation,
        passive_force_n, feasible``.
        """
        from armrecruit.analysis.tables import cases_to_dataframe

        return cases_to_dataframe(self.cases)


def _solve_cases(
    muscles: MuscleSet,
    kinematics: Kinematics,
    moments: Sequence[JointMoments],
    settings: AnalysisSettings,
) -> tuple[CaseResult, ...]:
    """Solve all loads at once: geometry and capacity depend on the motion only."""
    geometry, capacity = muscles.evaluate(
        kinematics.q_rad,
        kinematics.qd_rad_s,
        passive=settings.passive,
        ideal=settings.ideal_muscles,
    )
    n_cases, n_frames = len(moments), kinematics.time_s.size

    def stack(values: np.ndarray) -> np.ndarray:  # one copy per case, frames on axis 0
        return values if n_cases == 1 else np.concatenate([values] * n_cases, axis=0)

    stacked = solve_static_optimization(
        stack(geometry.moment_arm_m),
        stack(capacity.active_force_n),
        stack(capacity.passive_force_n),
        moments[0].moment_n_m
        if n_cases == 1
        else np.concatenate([m.moment_n_m for m in moments], axis=0),
        exponent=settings.exponent,
        min_activation=settings.min_activation,
        reserves_n_m=settings.reserves_n_m,
        muscle_names=muscles.names,
        coordinate_names=tuple(kinematics.names),
    )
    cases = []
    for index, joint_moments in enumerate(moments):
        rows = slice(index * n_frames, (index + 1) * n_frames)
        cases.append(
            CaseResult(
                load_kg=joint_moments.load_kg,
                passive=settings.passive,
                moments=joint_moments,
                geometry=geometry,
                capacity=capacity,
                optimization=stacked if n_cases == 1 else select_frames(stacked, rows),
            )
        )
    return tuple(cases)


def analyze(
    motion: Motion = None,
    *,
    model: str | Path | ArmModel = "paper",
    loads_kg: float | Iterable[float] = (0.0,),
    passive: bool = True,
    ideal_muscles: bool = False,
    min_activation: float = 0.0,
    exponent: float = 2.0,
    reserves_n_m: float | None = None,
    lowpass_hz: float | None = None,
    angle_unit: Literal["deg", "rad"] | None = None,
    derivatives: DerivativeMethod = "spline",
    accelerations_from: AccelerationSource = "angles",
    column_map: Mapping[str, str] | None = None,
) -> AnalysisResult:
    """Muscle forces and activations of a motion, for each hand load (``armrecruit analyze``).

    Static optimization at every frame (Anderson & Pandy 2001):

    .. math::

        \\min_a \\sum_i a_i^p \\quad \\text{s.t.} \\quad
        \\sum_i r_{ji}(q)\\,\\bigl(a_i F_i^{act}(q, \\dot q) + F_i^{pas}(q)\\bigr) = M_j,
        \\quad a_{min} \\le a_i \\le 1,

    with Thelen (2003) muscles and a rigid tendon; ``M_j`` from inverse dynamics with the
    hand load.

    Parameters
    ----------
    motion : path, Trajectory or None
        See :func:`load_motion`; ``None`` is the built-in elbow flexion.
    model : {"paper", "arm26"}, path or ArmModel
        The model must have muscles.
    loads_kg : float or iterable of float
        Hand loads (kg).
    passive : bool
        Include passive fiber force (a fixed term in the moment balance).
    ideal_muscles : bool
        ``F = a F0`` (OpenSim's ``use_muscle_physiology=false``).
    min_activation : float
        Lower activation bound (OpenSim 4.6 enforces 0.01).
    exponent : float
        Cost exponent ``p > 1``.
    reserves_n_m : float, optional
        Optimal torque of one reserve actuator per coordinate (unbounded control, same cost).
    lowpass_hz : float, optional
        OpenSim-style low-pass of the angles (Hz).
    angle_unit : {"deg", "rad"}, optional
    derivatives : {"spline", "finite-difference"}
    accelerations_from : {"angles", "speeds"}
        ``"speeds"`` differentiates a spline of the speeds, as OpenSim's static optimization.
    column_map : mapping, optional

    Returns
    -------
    AnalysisResult
    """
    arm = _resolve_model(model)
    loads = _validate_loads(loads_kg)
    settings = AnalysisSettings(
        passive=bool(passive),
        ideal_muscles=bool(ideal_muscles),
        min_activation=float(min_activation),
        exponent=float(exponent),
        reserves_n_m=None if reserves_n_m is None else float(reserves_n_m),
        lowpass_hz=lowpass_hz,
        derivatives=derivatives,
        accelerations_from=accelerations_from,
    )
    muscles = muscle_set_from_model(arm)
    trajectory = load_motion(motion, angle_unit=angle_unit, column_map=column_map)
    kinematics = prepare_kinematics(
        trajectory,
        arm,
        lowpass_hz=lowpass_hz,
        derivatives=derivatives,
        accelerations_from=accelerations_from,
    )
    moments = [inverse_dynamics(arm, kinematics, load_kg=load) for load in loads]
    cases = _solve_cases(muscles, kinematics, moments, settings)
    return AnalysisResult(
        model=arm,
        kinematics=kinematics,
        settings=settings,
        cases=cases,
        source=trajectory.source,
    )


def write_analysis(result: AnalysisResult, folder: Path, *, subfolder: str = "") -> list[Path]:
    """Write the files of ``armrecruit analyze`` for every case of ``result`` into ``folder``.

    Per load ``L``: ``{subfolder}/load_{L}kg/`` with ``kinematics.sto``,
    ``joint_moments.sto``, ``muscle_forces.sto``, ``activations.sto``,
    ``passive_forces.sto`` and ``frame_status.csv``; ``summary.csv`` in ``folder`` (only when
    ``subfolder`` is empty; :func:`reproduce` writes one summary for all settings).
    """
    from armrecruit.analysis.summary import SUMMARY_COLUMNS
    from armrecruit.io.results import (
        load_folder_name,
        write_csv,
        write_frame_status,
        write_kinematics,
        write_moments,
        write_muscle_results,
    )

    written: list[Path] = []
    for case in result.cases:
        case_folder = Path(folder) / subfolder / load_folder_name(case.load_kg)
        case_folder.mkdir(parents=True)
        written.append(write_kinematics(case_folder, result.kinematics))
        written.append(write_moments(case_folder, case.moments))
        written += write_muscle_results(
            case_folder, case.time_s, case.optimization, case.capacity.passive_force_n
        )
        written.append(write_frame_status(case_folder, case.time_s, case.optimization))
    if not subfolder:
        written.append(
            write_csv(Path(folder) / "summary.csv", SUMMARY_COLUMNS, result.summary_rows())
        )
    return written
