"""The one solve path: load cases of one motion stacked into a single batched solve.

Every caller that runs static optimization on a motion (``analyze``, ``reproduce`` and its
ablations, load sweeps, assist, uncertainty) goes through :func:`solve_cases`. Muscle
geometry and force capacity depend on the motion only, so they are evaluated once; the
cases' target moments are stacked on the time axis, solved in one call of
:func:`armrecruit.optimization.static.solve_static_optimization`, and split again.

Large runs (more than :data:`STACKED_MAX_FRAMES` frames over all cases, issue 14 "Big
files") are not stacked: each case is solved against the same geometry and capacity arrays, in
blocks of :data:`BLOCK_FRAMES` frames written into the case's own result arrays. Frames are
independent in every solve path, so this gives bitwise the same answer as the stacked solve
without copying the per-frame geometry once per case or holding full-size temporaries. A
motion of more than :data:`STACKED_MAX_FRAMES` frames also has its muscle geometry and force
capacity evaluated in blocks of :data:`BLOCK_FRAMES` frames (elementwise per frame: bitwise
the one evaluation), without the full-length temporaries of the polynomials and curves; if
a block raises an armrecruit warning (an angle outside a fitted range), the motion is
evaluated whole instead, so the run gives the one warning, about the whole motion, as
before (other warnings, a library's, are issued once each).
"""

from __future__ import annotations

import warnings
from collections.abc import Callable, Iterator, Sequence
from dataclasses import fields, replace

import numpy as np

from armrecruit.arm import BuiltArm
from armrecruit.dynamics.inverse import JointMoments
from armrecruit.errors import ArmRecruitWarning, InputError
from armrecruit.kinematics.derivatives import Kinematics
from armrecruit.muscles.force import ForceCapacity
from armrecruit.muscles.geometry import GeometryState
from armrecruit.muscles.muscle_set import MuscleSet
from armrecruit.optimization.static import (
    StaticOptimizationResult,
    TorqueActuators,
    select_frames,
    solve_static_optimization,
)
from armrecruit.results import CaseResult
from armrecruit.settings import AnalysisSettings

__all__ = [
    "BLOCK_FRAMES",
    "STACKED_MAX_FRAMES",
    "armrecruit_warned",
    "frame_blocks",
    "issue_once",
    "solve_cases",
    "stack_frames",
]

#: Frames over all cases up to which the cases are stacked into one solve (2**18: the
#: stacked inputs and the solver's temporaries stay near 150 MB; the 10^5-frame benchmark
#: of ``benchmarks/bench_analyze.py`` keeps its one solve).
STACKED_MAX_FRAMES = 1 << 18

#: Frames per solve of a large run, solved case by case in blocks of this many frames
#: (2**16: the solver's temporaries of a block stay near 30 MB, and a block still spans both
#: cores, see ``optimization.solver._PARALLEL_MIN_FRAMES``).
BLOCK_FRAMES = 1 << 16


def stack_frames(blocks: Sequence[np.ndarray]) -> np.ndarray:
    """Concatenate ``blocks`` on the time axis (axis 0): the one place cases are stacked.

    A single block is returned as it is (no copy).
    """
    blocks = list(blocks)
    return blocks[0] if len(blocks) == 1 else np.concatenate(blocks, axis=0)


def _enforced(
    names: tuple[str, ...],
    moment_arm: np.ndarray,
    targets: list[np.ndarray],
    coordinates: Sequence[str] | None,
) -> tuple[tuple[str, ...], np.ndarray, list[np.ndarray]]:
    """The coordinates whose moment balance is enforced, their moment arms and targets."""
    if coordinates is None:
        return names, moment_arm, targets
    unknown = [name for name in coordinates if name not in names]
    if unknown or not coordinates:
        raise InputError(
            f"expected coordinates among {list(names)}; found {list(coordinates)}; fix: "
            "name the model's coordinates"
        )
    columns = [names.index(name) for name in coordinates]
    return tuple(coordinates), moment_arm[:, columns, :], [t[:, columns] for t in targets]


def solve_cases(
    arm: BuiltArm,
    kinematics: Kinematics,
    moments: Sequence[JointMoments],
    settings: AnalysisSettings,
    *,
    targets_n_m: Sequence[np.ndarray] | None = None,
    coordinates: Sequence[str] | None = None,
    capacity_map: Callable[[ForceCapacity], ForceCapacity] | None = None,
    actuators: TorqueActuators | None = None,
) -> tuple[CaseResult, ...]:
    """Static optimization of every load case of one motion, in one batched solve.

    Parameters
    ----------
    arm : BuiltArm
        The arm (with muscles).
    kinematics : Kinematics
        The motion, columns in the arm's coordinate order.
    moments : sequence of JointMoments
        Inverse-dynamics moments of each case (one per hand load), on the motion's frames.
    settings : AnalysisSettings
        Passive force, muscle model, activation bounds, exponent and reserves.
    targets_n_m : sequence of ndarray (n, k), optional
        The moments the muscles must produce in each case, when they differ from the
        inverse-dynamics ones (a prescribed assist takes its torque off); default
        ``moments[i].moment_n_m``.
    coordinates : sequence of str, optional
        Enforce the moment balance at these coordinates only (default: all); the results'
        arrays then have one column per enforced coordinate. Used by ablations (the
        elbow-only constraint).
    capacity_map : callable, optional
        Replaces the force capacity before the solve (ablations of how passive force
        enters, e.g. scaled by activation instead of a fixed term).
    actuators : TorqueActuators, optional
        Ideal torque actuators (an exoskeleton's optimal assist, weighted or minimal) solved
        with the muscles; their torques are ``optimization.assist_n_m``.

    Returns
    -------
    tuple of CaseResult
        One per case, in order; each records ``settings``.

    Raises
    ------
    InputError, ModelError
        No cases, cases of other frames, or an arm without muscles.
    """
    muscles = arm.require_muscles()
    if not moments:
        raise InputError("expected at least one load case; found none; fix: pass loads_kg=[0]")
    n_frames = kinematics.time_s.size
    targets = [m.moment_n_m for m in moments] if targets_n_m is None else list(targets_n_m)
    if len(targets) != len(moments) or any(t.shape[0] != n_frames for t in targets):
        raise InputError(
            f"expected one target of {n_frames} frames per load case; found "
            f"{[t.shape for t in targets]}; fix: compute the moments on the motion's frames"
        )
    geometry, capacity = _evaluate_muscles(muscles, kinematics, settings)
    if capacity_map is not None:
        capacity = capacity_map(capacity)
    names, moment_arm, targets = _enforced(
        tuple(kinematics.names), geometry.moment_arm_m, targets, coordinates
    )
    options = {
        "exponent": settings.exponent,
        "min_activation": settings.min_activation,
        "max_activation": settings.max_activation,
        "reserves_n_m": settings.reserves_n_m,
        "muscle_names": muscles.names,
        "coordinate_names": names,
        "actuators": actuators,
    }
    arrays = (moment_arm, capacity.active_force_n, capacity.passive_force_n)
    solved = _solve_all(arrays, targets, n_frames, options)
    return tuple(
        CaseResult(
            load_kg=joint_moments.load_kg,
            settings=settings,
            moments=joint_moments,
            geometry=geometry,
            capacity=capacity,
            optimization=optimization,
        )
        for joint_moments, optimization in zip(moments, solved, strict=True)
    )


def _evaluate_muscles(
    muscles: MuscleSet, kinematics: Kinematics, settings: AnalysisSettings
) -> tuple[GeometryState, ForceCapacity]:
    """Geometry and force capacity of the motion: whole, or (large runs) in blocks of frames."""
    q, qd = kinematics.q_rad, kinematics.qd_rad_s
    options = {"passive": settings.passive, "ideal": settings.ideal_muscles}
    if len(q) > STACKED_MAX_FRAMES:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            joined = _evaluate_in_blocks(muscles, q, qd, options, caught)
        if joined is not None:
            issue_once(caught)
            return joined
    return muscles.evaluate(q, qd, **options)


def armrecruit_warned(caught: list[warnings.WarningMessage]) -> bool:
    """Whether armrecruit warned (a range warning: its text is about the frames it saw)."""
    return any(issubclass(w.category, ArmRecruitWarning) for w in caught)


def issue_once(caught: list[warnings.WarningMessage]) -> None:
    """Issue the other warnings the blocks recorded (a library's, say numpy's overflow),
    each distinct one once, from where it was raised, as one whole evaluation raises it."""
    seen = set()
    for w in caught:
        key = (w.category, str(w.message), w.filename, w.lineno)
        if key not in seen:
            seen.add(key)
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno, source=w.source)


def _evaluate_in_blocks(
    muscles: MuscleSet, q: np.ndarray, qd: np.ndarray, options: dict, caught: list
) -> tuple[GeometryState, ForceCapacity] | None:
    """:meth:`MuscleSet.evaluate` block by block, each block copied into full-length arrays;
    None as soon as a block has raised an armrecruit warning (recorded in ``caught``)."""
    n_frames = len(q)
    first: tuple[GeometryState, ForceCapacity] | None = None
    full: tuple[dict[str, np.ndarray], dict[str, np.ndarray]] = ({}, {})
    for rows in frame_blocks(n_frames):
        part = muscles.evaluate(q[rows], qd[rows], **options)
        if armrecruit_warned(caught):
            return None
        first = part if first is None else first
        for into, values in zip(full, part, strict=True):
            _copy_rows(into, values, rows, n_frames)
    assert first is not None  # n_frames > STACKED_MAX_FRAMES > 0
    return replace(first[0], **full[0]), replace(first[1], **full[1])


def frame_blocks(n_frames: int, block_frames: int | None = None) -> Iterator[slice]:
    """Consecutive blocks of ``block_frames`` (default :data:`BLOCK_FRAMES`) frames covering
    ``0..n_frames`` (the last one shorter)."""
    size = BLOCK_FRAMES if block_frames is None else block_frames
    for start in range(0, n_frames, size):
        yield slice(start, min(start + size, n_frames))


def _copy_rows(full: dict[str, np.ndarray], part: object, rows: slice, n_frames: int) -> None:
    """Copy the array fields of ``part`` (a frozen dataclass of one block of frames, time on
    axis 0) into ``full[name]`` at ``rows``; the full-length arrays are allocated on the first
    call (``full`` empty)."""
    if not full:
        full.update(
            {
                f.name: np.empty((n_frames, *value.shape[1:]), dtype=value.dtype)
                for f in fields(part)  # type: ignore[arg-type]
                if isinstance(value := getattr(part, f.name), np.ndarray)
            }
        )
    for name, values in full.items():
        values[rows] = getattr(part, name)


def _solve_all(
    arrays: tuple[np.ndarray, np.ndarray, np.ndarray],
    targets: list[np.ndarray],
    n_frames: int,
    options: dict,
) -> list[StaticOptimizationResult]:
    """One result per target: stacked in one solve, or (large runs) case by case in blocks."""
    n_cases = len(targets)
    if n_frames * n_cases > STACKED_MAX_FRAMES:
        return [_solve_in_blocks(arrays, target, options) for target in targets]
    stacked = solve_static_optimization(
        *(stack_frames([array] * n_cases) for array in arrays), stack_frames(targets), **options
    )
    if n_cases == 1:
        return [stacked]
    return [
        select_frames(stacked, slice(index * n_frames, (index + 1) * n_frames))
        for index in range(n_cases)
    ]


def _solve_in_blocks(
    arrays: tuple[np.ndarray, np.ndarray, np.ndarray], target: np.ndarray, options: dict
) -> StaticOptimizationResult:
    """One case solved in blocks of :data:`BLOCK_FRAMES` frames, each block's result copied
    into full-length arrays allocated at the first block (frames are independent, so the
    result is bitwise that of one solve)."""
    n_frames = len(target)
    first: StaticOptimizationResult | None = None
    full: dict[str, np.ndarray] = {}
    for rows in frame_blocks(n_frames):
        part = solve_static_optimization(
            *(array[rows] for array in arrays), target[rows], **options
        )
        first = part if first is None else first
        _copy_rows(full, part, rows, n_frames)
    assert first is not None  # n_frames > 0: the caller checked the targets' shapes
    return replace(first, **full)
