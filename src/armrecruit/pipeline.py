"""The pipeline: every stage wired in exactly one place.

::

    motion ──read──> Trajectory ──differentiate──> Kinematics ──┬─ inverse dynamics (per load)
                                                                 │        └─> JointMoments
                                                                 └─ muscle geometry + force
                                                                          └─> ForceCapacity
    JointMoments + ForceCapacity ──static optimization (all loads at once)──> CaseResult

Each stage is a pure function of frozen dataclasses; this module only connects them: the
model is built once (:func:`armrecruit.arm.build_arm`), every load case is solved through
the one solve path (:func:`armrecruit.solve.solve_cases`), and the results
(:mod:`armrecruit.results`) record the settings (:mod:`armrecruit.settings`) they were
solved with. The command-line interface (:mod:`armrecruit.cli`) parses arguments and calls
these functions; files are written by :mod:`armrecruit.export`.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np

from armrecruit.arm import BuiltArm, resolve_arm
from armrecruit.dynamics.inverse import JointMoments, inverse_dynamics
from armrecruit.errors import InputError
from armrecruit.io.builtin import default_trajectory
from armrecruit.io.trajectory import Trajectory, read_trajectory
from armrecruit.kinematics.derivatives import Kinematics, compute_kinematics
from armrecruit.model.checks import warn_outside_ranges
from armrecruit.model.model import ArmModel
from armrecruit.results import AnalysisResult, CaseResult, MomentsResult
from armrecruit.settings import (
    AccelerationSource,
    AnalysisSettings,
    DerivativeMethod,
    resolve_settings,
)
from armrecruit.solve import (
    BLOCK_FRAMES,
    armrecruit_warned,
    frame_blocks,
    issue_once,
    solve_cases,
)

__all__ = [
    "ModelLike",
    "Motion",
    "PreparedAnalysis",
    "RangeWarningInBlock",
    "analyze",
    "compute_joint_moments",
    "load_motion",
    "prepare_analysis",
    "prepare_kinematics",
    "solve_blocks",
    "solve_prepared",
    "validate_loads",
]

Motion = str | Path | Trajectory | None
ModelLike = str | Path | ArmModel | BuiltArm


# --------------------------------------------------------------------------- stages wired here
def load_motion(
    motion: Motion,
    *,
    angle_unit: Literal["deg", "rad"] | None = None,
    column_map: Mapping[str, str] | None = None,
    fixed_rad: Mapping[str, float] | None = None,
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
    fixed_rad : mapping, optional
        Coordinates held constant (rad), added to the motion
        (:func:`armrecruit.io.trajectory.fix_coordinates`): an elbow-only recording with a
        still shoulder is ``{"r_shoulder_elev": 0.0}``.
    """
    trajectory = _read_motion(motion, angle_unit=angle_unit, column_map=column_map)
    if fixed_rad:
        from armrecruit.io.trajectory import fix_coordinates

        trajectory = fix_coordinates(trajectory, fixed_rad)
    return trajectory


def _read_motion(
    motion: Motion,
    *,
    angle_unit: Literal["deg", "rad"] | None,
    column_map: Mapping[str, str] | None,
) -> Trajectory:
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
                "pass a motion file, or drop angle_unit/column_map (--angle-unit/--map)"
            )
        return default_trajectory() if motion is None else motion
    if isinstance(motion, str | Path):
        return read_trajectory(motion, angle_unit=angle_unit, column_map=column_map)
    raise InputError(
        f"expected a motion file path, a Trajectory or None; found {type(motion).__name__}; "
        "fix: pass a .mot/.sto/.csv path or armrecruit.read_trajectory(path)"
    )


def validate_loads(loads_kg: float | Iterable[float]) -> tuple[float, ...]:
    """``loads_kg`` as a tuple of distinct, finite, non-negative loads (kg).

    Raises
    ------
    InputError
        No load, a negative or non-finite one, or two that print alike (``%g``: the case
        folders are named ``load_{L:g}kg``).
    """
    loads = (float(loads_kg),) if np.ndim(loads_kg) == 0 else tuple(map(float, loads_kg))  # type: ignore[arg-type]
    if not loads:
        raise InputError(
            "expected at least one hand load; found none; "
            "fix: pass loads_kg=[0] (--load-kg 0 on the command line)"
        )
    bad = [load for load in loads if not math.isfinite(load) or load < 0.0]
    if bad:
        raise InputError(
            f"expected hand loads >= 0 kg; found {bad[0]:g} kg; fix: pass non-negative loads"
        )
    labels = Counter(f"{load:g}" for load in loads) if len(loads) > 1 else {}  # load_{L:g}kg
    repeated = sorted(label for label, count in labels.items() if count > 1)
    if repeated:
        raise InputError(
            f"expected distinct hand loads; found {repeated[0]} kg more than once (as %g); "
            "fix: list each load once"
        )
    return loads


def prepare_kinematics(
    trajectory: Trajectory,
    model: ModelLike,
    *,
    settings: AnalysisSettings | None = None,
    lowpass_hz: float | None = None,
    derivatives: DerivativeMethod = "spline",
    accelerations_from: AccelerationSource = "angles",
) -> Kinematics:
    """Select the model's coordinates from ``trajectory``, then filter and differentiate.

    ``settings`` (when given) supplies ``lowpass_hz``, ``derivatives`` and
    ``accelerations_from`` in place of the keywords.

    Raises
    ------
    InputError
        When a coordinate of the model has no column in the trajectory.
    """
    if settings is not None:
        lowpass_hz = settings.lowpass_hz
        derivatives = settings.derivatives
        accelerations_from = settings.accelerations_from
    if isinstance(model, BuiltArm):
        model = model.model
    elif not isinstance(model, ArmModel):
        model = resolve_arm(model).model
    missing = [name for name in model.coordinates if name not in trajectory.names]
    if missing:
        raise InputError(
            f"expected a column for each model coordinate {list(model.coordinates)}; "
            f"found no column {missing[0]!r} in {trajectory.source or 'the motion'} (columns: "
            f"{list(trajectory.names)}); fix: rename it with --map FILE_COLUMN={missing[0]}, "
            f"or hold it still with --fixed {missing[0]}=0 (Python: column_map=, fixed_rad=)"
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
    if settings is not None and settings.kinematics is not None:
        from armrecruit.kinematics.causal import causal_kinematics

        return causal_kinematics(selected, settings.kinematics)
    return compute_kinematics(
        selected,
        lowpass_hz=lowpass_hz,
        derivatives=derivatives,
        accelerations_from=accelerations_from,
    )


# --------------------------------------------------------------------------- joint moments
def compute_joint_moments(
    motion: Motion = None,
    *,
    model: ModelLike = "arm26",
    loads_kg: float | Iterable[float] = (0.0,),
    settings: AnalysisSettings | None = None,
    lowpass_hz: float | None = None,
    angle_unit: Literal["deg", "rad"] | None = None,
    derivatives: DerivativeMethod | None = None,
    column_map: Mapping[str, str] | None = None,
    kinematics: str | None = None,
    fixed_rad: Mapping[str, float] | None = None,
) -> MomentsResult:
    """Kinematics and inverse dynamics of a motion, for each hand load (``armrecruit moments``).

    Accelerations are the second derivative of the angle spline, as OpenSim's
    InverseDynamicsTool computes them (unless ``settings`` says otherwise).

    Parameters
    ----------
    motion : path, Trajectory or None
        See :func:`load_motion`; ``None`` is the built-in elbow flexion.
    model : {"arm26", "paper"}, path, ArmModel or BuiltArm
    loads_kg : float or iterable of float
        Hand loads (kg), each a point mass at the model's hand point.
    settings : AnalysisSettings, optional
        Filter and derivative settings; the keywords below override it.
    lowpass_hz : float, optional
        OpenSim-style low-pass cut-off for the angles (Hz).
    angle_unit : {"deg", "rad"}, optional
        Unit of a file that does not state it.
    derivatives : {"spline", "finite-difference"}, optional
    column_map : mapping, optional
    kinematics : str, optional
        ``"causal[:SPEC]"`` for causal kinematics (:class:`AnalysisSettings`).
    fixed_rad : mapping, optional
        Coordinates held constant, rad (:func:`load_motion`).

    Returns
    -------
    MomentsResult
    """
    arm = resolve_arm(model)
    loads = validate_loads(loads_kg)
    chosen = resolve_settings(
        settings, lowpass_hz=lowpass_hz, derivatives=derivatives, kinematics=kinematics
    )
    trajectory = load_motion(
        motion, angle_unit=angle_unit, column_map=column_map, fixed_rad=fixed_rad
    )
    kinematics = prepare_kinematics(trajectory, arm, settings=chosen)
    cases = tuple(_inverse_dynamics(arm, kinematics, load) for load in loads)
    return MomentsResult(
        model=arm.model,
        kinematics=kinematics,
        cases=cases,
        settings=chosen,
        source=trajectory.source,
    )


def _inverse_dynamics(arm: BuiltArm, kinematics: Kinematics, load_kg: float) -> JointMoments:
    return inverse_dynamics(arm.model, kinematics, load_kg=load_kg, chain=arm.chain(load_kg))


# --------------------------------------------------------------------------- static optimization
def analyze(
    motion: Motion = None,
    *,
    model: ModelLike = "paper",
    loads_kg: float | Iterable[float] = (0.0,),
    settings: AnalysisSettings | None = None,
    angle_unit: Literal["deg", "rad"] | None = None,
    column_map: Mapping[str, str] | None = None,
    fixed_rad: Mapping[str, float] | None = None,
    passive: bool | None = None,
    ideal_muscles: bool | None = None,
    min_activation: float | None = None,
    max_activation: float | None = None,
    exponent: float | None = None,
    reserves_n_m: float | None = None,
    lowpass_hz: float | None = None,
    derivatives: DerivativeMethod | None = None,
    accelerations_from: AccelerationSource | None = None,
    kinematics: str | None = None,
) -> AnalysisResult:
    """Muscle forces and activations of a motion, for each hand load (``armrecruit analyze``).

    Static optimization at every frame (Anderson & Pandy 2001):

    .. math::

        \\min_a \\sum_i a_i^p \\quad \\text{s.t.} \\quad
        \\sum_i r_{ji}(q)\\,\\bigl(a_i F_i^{act}(q, \\dot q) + F_i^{pas}(q)\\bigr) = M_j,
        \\quad a_{min} \\le a_i \\le a_{max},

    with Thelen (2003) muscles and a rigid tendon; ``M_j`` from inverse dynamics with the
    hand load.

    Parameters
    ----------
    motion : path, Trajectory or None
        See :func:`load_motion`; ``None`` is the built-in elbow flexion.
    model : {"paper", "arm26"}, path, ArmModel or BuiltArm
        The model must have muscles.
    loads_kg : float or iterable of float
        Hand loads (kg).
    settings : AnalysisSettings, optional
        How to differentiate and solve (default ``AnalysisSettings()``;
        ``AnalysisSettings.opensim()`` for OpenSim 4.6's choices). The keyword shortcuts
        below, when given, override its fields.
    angle_unit : {"deg", "rad"}, optional
        Unit of a file that does not state it.
    column_map : mapping, optional
        Renames file columns to model coordinates.
    fixed_rad : mapping, optional
        Coordinates held constant, rad (:func:`load_motion`), e.g.
        ``{"r_shoulder_elev": 0.0}`` for an elbow-only recording.
    passive, ideal_muscles, min_activation, max_activation, exponent, reserves_n_m, \
lowpass_hz, derivatives, accelerations_from, kinematics : optional
        Shortcuts for the fields of :class:`~armrecruit.settings.AnalysisSettings`.

    Returns
    -------
    AnalysisResult
        Its cases and itself record the settings used.
    """
    chosen = resolve_settings(
        settings,
        passive=passive,
        ideal_muscles=ideal_muscles,
        min_activation=min_activation,
        max_activation=max_activation,
        exponent=exponent,
        reserves_n_m=reserves_n_m,
        lowpass_hz=lowpass_hz,
        derivatives=derivatives,
        accelerations_from=accelerations_from,
        kinematics=kinematics,
    )
    prepared = prepare_analysis(
        motion,
        model=model,
        loads_kg=loads_kg,
        settings=chosen,
        angle_unit=angle_unit,
        column_map=column_map,
        fixed_rad=fixed_rad,
    )
    return solve_prepared(prepared)


# --------------------------------------------------------------------------- block by block
@dataclass(frozen=True)
class PreparedAnalysis:
    """An analysis up to the muscles: what every block of frames of a streamed run shares.

    Attributes
    ----------
    arm : BuiltArm
    kinematics : Kinematics
        The whole motion's (the zero-lag filters need all of it).
    moments : tuple of JointMoments
        Each load case's, on every frame.
    settings : AnalysisSettings
    source : str
    """

    arm: BuiltArm
    kinematics: Kinematics
    moments: tuple[JointMoments, ...]
    settings: AnalysisSettings
    source: str = ""


def prepare_analysis(
    motion: Motion,
    *,
    model: ModelLike = "paper",
    loads_kg: float | Iterable[float] = (0.0,),
    settings: AnalysisSettings | None = None,
    angle_unit: Literal["deg", "rad"] | None = None,
    column_map: Mapping[str, str] | None = None,
    fixed_rad: Mapping[str, float] | None = None,
) -> PreparedAnalysis:
    """Read the motion, its kinematics and each load's joint moments (:func:`analyze` up
    to the muscles); the parameters are :func:`analyze`'s."""
    chosen = resolve_settings(settings)
    arm = resolve_arm(model)
    arm.require_muscles()
    loads = validate_loads(loads_kg)
    trajectory = load_motion(
        motion, angle_unit=angle_unit, column_map=column_map, fixed_rad=fixed_rad
    )
    kinematics = prepare_kinematics(trajectory, arm, settings=chosen)
    moments = tuple(_inverse_dynamics(arm, kinematics, load) for load in loads)
    return PreparedAnalysis(arm, kinematics, moments, chosen, trajectory.source)


def solve_prepared(prepared: PreparedAnalysis) -> AnalysisResult:
    """Every frame of every load case of ``prepared``, in one :func:`solve_cases`."""
    return AnalysisResult(
        model=prepared.arm.model,
        kinematics=prepared.kinematics,
        settings=prepared.settings,
        cases=solve_cases(prepared.arm, prepared.kinematics, prepared.moments, prepared.settings),
        source=prepared.source,
    )


class RangeWarningInBlock(Exception):
    """A block of frames raised a range warning (:func:`solve_blocks`): its text would name
    the block's frames, not the motion's."""


def solve_blocks(
    prepared: PreparedAnalysis, block_frames: int = BLOCK_FRAMES
) -> Iterator[tuple[slice, tuple[CaseResult, ...]]]:
    """Each block of ``block_frames`` frames, and every load case solved on it
    (:func:`solve_cases`: muscle geometry, capacity and the solve of the block only).

    Frames are independent, so the blocks' results are bitwise those of one solve. Other
    warnings are issued once each after the last block (as one whole solve issues them).

    Raises
    ------
    RangeWarningInBlock
        A block raised an armrecruit warning (an angle outside a fitted range); nothing of
        it is issued: solve the whole motion (:func:`solve_prepared`) for the warning.
    """
    import warnings

    caught: list[warnings.WarningMessage] = []
    for rows in frame_blocks(prepared.kinematics.time_s.size, block_frames):
        with warnings.catch_warnings(record=True) as recorded:
            warnings.simplefilter("always")
            cases = solve_cases(
                prepared.arm,
                _kinematics_rows(prepared.kinematics, rows),
                [_moments_rows(m, rows) for m in prepared.moments],
                prepared.settings,
            )
        if armrecruit_warned(recorded):
            raise RangeWarningInBlock
        caught += recorded
        yield rows, cases
    issue_once(caught)


def _kinematics_rows(kinematics: Kinematics, rows: slice) -> Kinematics:
    return Kinematics(
        time_s=kinematics.time_s[rows],
        q_rad=kinematics.q_rad[rows],
        qd_rad_s=kinematics.qd_rad_s[rows],
        qdd_rad_s2=kinematics.qdd_rad_s2[rows],
        names=kinematics.names,
    )


def _moments_rows(moments: JointMoments, rows: slice) -> JointMoments:
    return JointMoments(
        time_s=moments.time_s[rows],
        moment_n_m=moments.moment_n_m[rows],
        names=moments.names,
        load_kg=moments.load_kg,
    )
