"""Joint-angle trajectories: the ``Trajectory`` contract and the file front door.

``read_trajectory`` reads ``.mot``/``.sto`` (OpenSim Storage) and ``.csv`` files, settles the
angle unit (the file's own statement first, then the caller's ``angle_unit``; a file that
states nothing is refused without one) and converts every coordinate to radians.
``describe_trajectory`` summarizes a file for ``armrecruit inspect`` without needing a unit.
``fix_coordinates`` adds coordinates held constant (an elbow-only recording plus a still
shoulder).
"""

from __future__ import annotations

import math
import os
import warnings
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np

from armrecruit.errors import InputError, UnitWarning
from armrecruit.io._text import (
    CONVENTIONS,
    check_time_resolution,
    input_error,
    number,
    show,
    show_list,
)
from armrecruit.io.csv import read_csv
from armrecruit.io.storage import read_storage

__all__ = [
    "DEGREES_LOOK_LIKE_RADIANS",
    "GAP_FACTOR",
    "MILLISECONDS_MIN_FRAMES",
    "RADIANS_LIMIT",
    "Trajectory",
    "TrajectoryInfo",
    "describe_trajectory",
    "fix_coordinates",
    "read_trajectory",
]

AngleUnit = Literal["deg", "rad"]

# A step longer than this multiple of the median step is reported as a gap (dropped frames).
GAP_FACTOR = 1.5

# Unit plausibility (docs/conventions.md): angles declared in degrees that all stay within
# this magnitude look like radians (a warning); angles declared in radians beyond
# RADIANS_LIMIT look like degrees (refused).
DEGREES_LOOK_LIKE_RADIANS = 3.2
RADIANS_LIMIT = 2.0 * math.pi
# A time column with median steps of 1 s or more over at least this many frames looks like
# milliseconds (a warning).
MILLISECONDS_MIN_FRAMES = 1000

_STORAGE_SUFFIXES = (".mot", ".sto")
_CSV_SUFFIXES = (".csv",)
# Result files (not angles): column-name endings and words of the table name.
_RESULT_ENDINGS = ("_moment", "_force", "_activation", "_n_m", "_torque")
_RESULT_WORDS = ("force", "moment", "activation", "inverse dynamics", "static optimization")


@dataclass(frozen=True)
class Trajectory:
    """Joint angles over time, in radians.

    Attributes
    ----------
    time_s : ndarray, shape (n,)
        Strictly increasing time (s). Read-only.
    angles_rad : ndarray, shape (n, k)
        Every non-time column of the file, in radians. Read-only.
    names : tuple of str
        The k column names as in the file (after any ``column_map`` renaming).
    source : str
        File path or description.

    Raises
    ------
    InputError
        On construction, when the shapes disagree, a value is not finite or time is not
        strictly increasing.
    """

    time_s: np.ndarray
    angles_rad: np.ndarray
    names: tuple[str, ...]
    source: str = ""

    def __post_init__(self) -> None:
        time_s = np.array(self.time_s, dtype=np.float64)
        angles_rad = np.array(self.angles_rad, dtype=np.float64)
        names = tuple(self.names)
        expected_shape = (time_s.size, len(names))
        if time_s.ndim != 1 or angles_rad.shape != expected_shape:
            raise InputError(
                f"expected time_s (n,) and angles_rad (n, {len(names)}) for names {names}; "
                f"found {time_s.shape} and {angles_rad.shape}; fix: pass time on axis 0 and "
                "one column per name"
            )
        if time_s.size == 0 or not (np.isfinite(time_s).all() and np.isfinite(angles_rad).all()):
            raise InputError(
                "expected at least one frame of finite time and angles; found none or NaN/inf; "
                "fix: fill or drop missing samples"
            )
        if (time_s[1:] <= time_s[:-1]).any():  # np.diff(time_s) <= 0 for finite times
            raise InputError(
                "expected strictly increasing time_s; found equal or decreasing steps; "
                "fix: sort the frames and drop duplicates"
            )
        check_time_resolution(time_s, self.source or "the trajectory")
        time_s.setflags(write=False)
        angles_rad.setflags(write=False)
        object.__setattr__(self, "time_s", time_s)
        object.__setattr__(self, "angles_rad", angles_rad)
        object.__setattr__(self, "names", names)

    @classmethod
    def _from_checked(
        cls, time_s: np.ndarray, angles_rad: np.ndarray, names: tuple[str, ...], source: str
    ) -> Trajectory:
        """A trajectory of arrays a reader has already checked, made read-only in place.

        For :func:`read_trajectory` only: its readers refuse what ``__post_init__`` refuses
        (shapes, non-finite values, time not strictly increasing or not resolvable), and
        both arrays are new, float64 and owned by no one else, so they are neither checked
        again nor copied.
        """
        trajectory = object.__new__(cls)
        for key, value in (("time_s", time_s), ("angles_rad", angles_rad)):
            array = np.ascontiguousarray(value, dtype=np.float64)
            array.setflags(write=False)
            object.__setattr__(trajectory, key, array)
        object.__setattr__(trajectory, "names", tuple(names))
        object.__setattr__(trajectory, "source", source)
        return trajectory


@dataclass(frozen=True)
class TrajectoryInfo:
    """Summary of a trajectory file (``armrecruit inspect``).

    Attributes
    ----------
    columns : tuple of str
        Coordinate column names (time excluded, suffixes stripped).
    angle_unit : {"deg", "rad"} or None
        The unit stated by the file or given by the caller; None when neither states one,
        and for a result file.
    sample_rate_hz : float
        Median of 1/dt (Hz); NaN for a single frame.
    duration_s : float
        Last minus first time (s).
    frames : int
        Number of rows.
    gaps : tuple of (float, float)
        ``(time_s, dt_s)`` for every step longer than ``GAP_FACTOR`` (1.5) times the median
        step: the time of the frame before the gap (s) and the step (s).
    source : str
        The file path.
    ranges : tuple of (float, float)
        ``(min, max)`` of each column: in degrees when ``angle_unit`` is known, otherwise
        in the file's units (empty when not computed).
    is_result : bool
        True for a result file (joint moments, muscle forces or activations): its columns
        are not angles and no angle unit is reported.
    """

    columns: tuple[str, ...]
    angle_unit: AngleUnit | None
    sample_rate_hz: float
    duration_s: float
    frames: int
    gaps: tuple[tuple[float, float], ...]
    source: str = ""
    ranges: tuple[tuple[float, float], ...] = ()
    is_result: bool = False

    def to_text(self) -> str:
        """Human-readable summary, one field per line (``armrecruit inspect``).

        Returns
        -------
        str
            Source, frames, duration, sampling rate, angle unit, columns with their ranges,
            and gaps; for a result file the kind of file instead of an angle unit.

        Examples
        --------
        >>> info = TrajectoryInfo(("r_elbow_flex",), "deg", 120.0, 1.0, 121, ((0.4, 0.025),))
        >>> print(info.to_text())  # doctest: +NORMALIZE_WHITESPACE
        frames:        121
        duration:      1 s
        sampling rate: 120 Hz
        angle unit:    deg
        columns:       r_elbow_flex
        gaps:          1 (dt > 1.5 x median dt)
          at 0.4 s: dt = 0.025 s
        """
        lines = [f"source:        {self.source}"] if self.source else []
        lines += [
            f"frames:        {self.frames}",
            f"duration:      {self.duration_s:.6g} s",
            f"sampling rate: {self.sample_rate_hz:.6g} Hz",
        ]
        if self.is_result:
            lines.append("content:       results (moments, forces or activations), not angles")
        else:
            unit = self.angle_unit or "not stated (pass --angle-unit deg or rad to analyze)"
            lines.append(f"angle unit:    {unit}")
        lines.append(f"columns:       {', '.join(self.columns)}")
        if self.ranges:
            in_degrees = bool(self.angle_unit) and not self.is_result
            lines.append("ranges:" if in_degrees or self.is_result else "ranges (file units):")
            lines += [
                f"  {name}: {low:.6g} to {high:.6g}{_range_unit(name) if in_degrees else ''}"
                for name, (low, high) in zip(self.columns, self.ranges, strict=True)
            ]
        lines.append(f"gaps:          {len(self.gaps)} (dt > {GAP_FACTOR:g} x median dt)")
        lines += [f"  at {time_s:.6g} s: dt = {dt_s:.6g} s" for time_s, dt_s in self.gaps]
        return "\n".join(lines)


def _range_unit(name: str) -> str:
    """The unit of a column's range in degrees: speeds and accelerations by their suffix."""
    if name.endswith("_speed"):
        return " deg/s"
    if name.endswith("_accel"):
        return " deg/s^2"
    return " deg"


def _check_angle_unit(angle_unit: object) -> AngleUnit | None:
    if angle_unit is None or angle_unit in ("deg", "rad"):
        return angle_unit  # type: ignore[return-value]
    raise InputError(
        f"expected angle_unit 'deg' or 'rad'; found {show(str(angle_unit))}; fix: pass "
        "angle_unit='deg' or 'rad'"
    )


@dataclass(frozen=True)
class _Table:
    """Any supported file, read: time (s), data (file unit), names, how the unit is stated."""

    time_s: np.ndarray
    data: np.ndarray
    names: tuple[str, ...]
    written: tuple[str, ...]
    unit: AngleUnit | None
    how: str
    title: str = ""


def _read_table(path: Path, max_bytes: int | None) -> _Table:
    """Read a ``.mot``/``.sto``/``.csv`` file."""
    suffix = path.suffix.lower()
    if suffix in _STORAGE_SUFFIXES:
        table = read_storage(path, max_bytes=max_bytes)
        unit: AngleUnit | None = (
            None if table.in_degrees is None else ("deg" if table.in_degrees else "rad")
        )
        how = f"inDegrees={'yes' if table.in_degrees else 'no'}"
        return _Table(table.time_s, table.data, table.labels, table.labels, unit, how, table.name)
    if suffix in _CSV_SUFFIXES:
        csv_table = read_csv(path, max_bytes=max_bytes)
        how = f"column suffix _{csv_table.angle_unit}"
        written = csv_table.columns_as_written or csv_table.labels
        return _Table(
            csv_table.time_s, csv_table.data, csv_table.labels, written, csv_table.angle_unit, how
        )
    if path.is_dir():
        found = f"a folder at {path}"
    else:
        found = f"{path} with suffix {show(path.suffix) if path.suffix else 'none'}"
    raise input_error(
        "a trajectory file ending in .mot, .sto or .csv",
        found,
        "export the motion as an OpenSim .mot/.sto or a CSV file",
    )


def _resolve_unit(
    stated: AngleUnit | None, how: str, given: AngleUnit | None, path: Path
) -> AngleUnit | None:
    if stated is not None and given is not None and stated != given:
        raise input_error(
            f"angle_unit to agree with {path}",
            f"the file states {stated} ({how}) but {given} was given",
            "drop angle_unit (the file's statement is used) or correct the file",
        )
    return stated if stated is not None else given


def _rename(table: _Table, column_map: Mapping[str, str], path: Path) -> tuple[str, ...]:
    """The names after ``column_map``; a source may be a name as written or as stripped."""
    names = list(table.names)
    for source, target in column_map.items():
        if source in table.names:
            names[table.names.index(source)] = target
        elif source in table.written:
            names[table.written.index(source)] = target
        else:
            raise input_error(
                f"column_map sources among the columns {show_list(table.written, 8)} of {path}",
                show(source),
                "map only columns the file has (spelling and case matter)",
            )
    if len(set(names)) != len(names):
        raise input_error(
            f"unique column names after column_map for {path}",
            show_list(names, 8),
            "map each column to a different coordinate",
        )
    return tuple(names)


def _check_plausible_units(table: _Table, unit: AngleUnit, path: Path) -> None:
    """Warn on degrees that look like radians, refuse radians that look like degrees, warn
    on seconds that look like milliseconds."""
    magnitude = np.abs(table.data)
    largest = float(magnitude.max())
    if unit == "rad" and largest > RADIANS_LIMIT:
        column = int(np.argmax(magnitude.max(axis=0)))
        raise input_error(
            f"angles in radians (|angle| <= 2 pi) in {path}",
            f"{number(largest)} in column {show(table.written[column])}, which looks like degrees",
            "state degrees (inDegrees=yes, a _deg suffix, --angle-unit deg or angle_unit='deg')",
        )
    if unit == "deg" and largest <= DEGREES_LOOK_LIKE_RADIANS:
        warnings.warn(
            f"{path}: every angle stays within {DEGREES_LOOK_LIKE_RADIANS:g} deg in magnitude "
            f"(largest {largest:.3g}), which looks like radians read as degrees; if so, state "
            "radians (inDegrees=no, a _rad suffix, --angle-unit rad or angle_unit='rad')",
            UnitWarning,
            stacklevel=3,
        )
    if table.time_s.size < MILLISECONDS_MIN_FRAMES:
        return
    median_step_s = float(np.median(np.diff(table.time_s)))
    if median_step_s >= 1.0:
        warnings.warn(
            f"{path}: time steps of {median_step_s:.6g} s over "
            f"{table.time_s.size} frames look like milliseconds; if so, name the time column "
            "time_ms",
            UnitWarning,
            stacklevel=3,
        )


def read_trajectory(
    path: str | os.PathLike[str],
    *,
    angle_unit: AngleUnit | None = None,
    column_map: Mapping[str, str] | None = None,
    max_bytes: int | None = None,
) -> Trajectory:
    """Read a joint-angle trajectory and convert it to radians.

    Parameters
    ----------
    path : str or os.PathLike
        ``.mot`` or ``.sto`` (OpenSim Storage) or ``.csv`` file.
    angle_unit : {"deg", "rad"}, optional
        Unit of the angle columns when the file does not state it (no ``inDegrees=`` line,
        no ``_deg``/``_rad`` suffixes). When both state a unit they must agree.
    column_map : mapping of str to str, optional
        Renames columns, ``{"name in file": "model coordinate"}``; the name in the file may
        be written as in the file (``shoulder_deg``) or without its unit suffix
        (``shoulder``). Unmapped columns keep their (stripped) names.
    max_bytes : int, optional
        Largest file read (bytes); default ``ARMRECRUIT_MAX_INPUT_BYTES`` or 1 GiB.

    Returns
    -------
    Trajectory
        Time (s) and every non-time column in radians.

    Raises
    ------
    InputError
        The suffix is not supported; the file cannot be read (see
        :func:`~armrecruit.io.storage.read_storage`, :func:`~armrecruit.io.csv.read_csv`);
        no unit is stated anywhere; file and ``angle_unit`` disagree; angles in radians
        exceed 2 pi (they look like degrees); ``column_map`` names a column the file does
        not have or makes two names equal.

    Warns
    -----
    UnitWarning
        Angles in degrees all within 3.2 in magnitude (they look like radians), or time
        steps of 1 s or more over 1000 frames or more (they look like milliseconds).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> folder = pathlib.Path(tempfile.mkdtemp())
    >>> _ = (folder / "m.csv").write_text("time,r_elbow_flex_deg\\n0,0\\n0.5,90\\n")
    >>> trajectory = read_trajectory(folder / "m.csv")
    >>> trajectory.names, trajectory.angles_rad[:, 0].round(4).tolist()
    (('r_elbow_flex',), [0.0, 1.5708])
    """
    path = path if isinstance(path, Path) else Path(path)
    given = _check_angle_unit(angle_unit)
    table = _read_table(path, max_bytes)
    unit = _resolve_unit(table.unit, table.how, given, path)
    if unit is None:
        raise input_error(
            f"an angle unit for {path}",
            "the file does not state its angle unit (no inDegrees= line, no _deg/_rad "
            "column suffix)",
            f"pass angle_unit='deg' or 'rad' (--angle-unit; see {CONVENTIONS})",
        )
    _check_plausible_units(table, unit, path)
    names = _rename(table, column_map, path) if column_map else table.names
    angles_rad = np.deg2rad(table.data) if unit == "deg" else np.array(table.data)
    # the reader checked what Trajectory checks; the table's arrays are this call's own
    return Trajectory._from_checked(table.time_s, angles_rad, names, str(path))


def fix_coordinates(trajectory: Trajectory, values_rad: Mapping[str, float]) -> Trajectory:
    """Add coordinates held constant, e.g. a still shoulder beside an elbow-only recording.

    Parameters
    ----------
    trajectory : Trajectory
        The recorded coordinates.
    values_rad : mapping of str to float
        ``{coordinate: angle in rad}``, one constant column each, appended in this order.

    Returns
    -------
    Trajectory
        The same frames with the added columns; ``source`` notes the fixed values.

    Raises
    ------
    InputError
        A name is already a column of the trajectory or empty, or a value is not a finite
        number.

    Examples
    --------
    >>> import numpy as np
    >>> elbow = Trajectory(np.arange(3) / 120, np.zeros((3, 1)), ("r_elbow_flex",))
    >>> fix_coordinates(elbow, {"r_shoulder_elev": 0.0}).names
    ('r_elbow_flex', 'r_shoulder_elev')
    """
    names = list(trajectory.names)
    columns = []
    for name, value in values_rad.items():
        if not isinstance(name, str) or not name.strip() or name in names:
            raise input_error(
                "a coordinate to fix that the trajectory does not already hold",
                f"{show(str(name))} (columns {show_list(trajectory.names, 8)})",
                "fix only coordinates missing from the motion, or drop the recorded column",
            )
        if isinstance(value, bool) or not isinstance(value, int | float | np.floating):
            raise input_error(
                f"a number (rad) for the fixed coordinate {show(name)}",
                show(repr(value)),
                "give the angle as a number",
            )
        if not math.isfinite(value):
            raise input_error(
                f"a finite angle (rad) for the fixed coordinate {show(name)}",
                number(value),
                "give a finite angle",
            )
        names.append(name)
        columns.append(np.full(trajectory.time_s.size, float(value)))
    fixed = ", ".join(f"{name}={number(value)} rad" for name, value in values_rad.items())
    return Trajectory(
        time_s=trajectory.time_s,
        angles_rad=np.column_stack([trajectory.angles_rad, *columns]),
        names=tuple(names),
        source=f"{trajectory.source} (fixed {fixed})" if fixed else trajectory.source,
    )


def _is_result(table: _Table) -> bool:
    """A result file: moments, forces or activations (by table name or column names)."""
    title = table.title.lower()
    if any(word in title for word in _RESULT_WORDS):
        return True
    if any(name.lower().endswith(_RESULT_ENDINGS) for name in table.names):
        return True
    from armrecruit.model.model import PRESETS, load_model

    muscles = {str(row["name"]) for preset in PRESETS for row in load_model(preset).muscle_table}
    return bool(muscles.intersection(table.names))


def describe_trajectory(
    path: str | os.PathLike[str],
    angle_unit: AngleUnit | None = None,
    *,
    max_bytes: int | None = None,
) -> TrajectoryInfo:
    """Summarize a trajectory file: columns, unit, ranges, rate, duration, frames, gaps.

    Works on a file that does not state its angle unit (``angle_unit`` is then None), and
    on result files (moments, forces, activations), for which no angle unit is reported.

    Parameters
    ----------
    path : str or os.PathLike
        ``.mot``, ``.sto`` or ``.csv`` file.
    angle_unit : {"deg", "rad"}, optional
        The unit the caller intends to pass; checked against the file's statement.
    max_bytes : int, optional
        Largest file read (bytes); default ``ARMRECRUIT_MAX_INPUT_BYTES`` or 1 GiB.

    Returns
    -------
    TrajectoryInfo
        The summary; each column's range in degrees when the unit is known.

    Raises
    ------
    InputError
        As :func:`read_trajectory`, except that a missing unit is allowed.
    """
    path = Path(path)
    given = _check_angle_unit(angle_unit)
    table = _read_table(path, max_bytes)
    is_result = _is_result(table)
    unit = None if is_result else _resolve_unit(table.unit, table.how, given, path)
    time_s = table.time_s
    dt_s = np.diff(time_s)
    if dt_s.size:
        median_dt_s = float(np.median(dt_s))
        sample_rate_hz = float(np.median(1.0 / dt_s))
        gap_index = np.flatnonzero(dt_s > GAP_FACTOR * median_dt_s)
        gaps = tuple((float(time_s[i]), float(dt_s[i])) for i in gap_index)
    else:
        sample_rate_hz, gaps = float("nan"), ()
    values = np.rad2deg(table.data) if unit == "rad" else table.data
    ranges = tuple(
        (float(low), float(high))
        for low, high in zip(values.min(axis=0), values.max(axis=0), strict=True)
    )
    return TrajectoryInfo(
        columns=table.names,
        angle_unit=unit,
        sample_rate_hz=sample_rate_hz,
        duration_s=float(time_s[-1] - time_s[0]),
        frames=int(time_s.size),
        gaps=gaps,
        source=str(path),
        ranges=ranges,
        is_result=is_result,
    )
