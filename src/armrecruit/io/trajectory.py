"""Joint-angle trajectories: the ``Trajectory`` contract and the file front door.

``read_trajectory`` reads ``.mot``/``.sto`` (OpenSim Storage) and ``.csv`` files, settles the
angle unit (the file's own statement first, then the caller's ``angle_unit``; a file that
states nothing is refused without one) and converts every coordinate to radians.
``describe_trajectory`` summarizes a file for ``armrecruit inspect`` without needing a unit.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np

from armrecruit.errors import InputError
from armrecruit.io._text import CONVENTIONS, input_error, show
from armrecruit.io.csv import read_csv
from armrecruit.io.storage import read_storage

__all__ = [
    "GAP_FACTOR",
    "Trajectory",
    "TrajectoryInfo",
    "describe_trajectory",
    "read_trajectory",
]

AngleUnit = Literal["deg", "rad"]

# A step longer than this multiple of the median step is reported as a gap (dropped frames).
GAP_FACTOR = 1.5

_STORAGE_SUFFIXES = (".mot", ".sto")
_CSV_SUFFIXES = (".csv",)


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
        time_s.setflags(write=False)
        angles_rad.setflags(write=False)
        object.__setattr__(self, "time_s", time_s)
        object.__setattr__(self, "angles_rad", angles_rad)
        object.__setattr__(self, "names", names)


@dataclass(frozen=True)
class TrajectoryInfo:
    """Summary of a trajectory file (``armrecruit inspect``).

    Attributes
    ----------
    columns : tuple of str
        Coordinate column names (time excluded, suffixes stripped).
    angle_unit : {"deg", "rad"} or None
        The unit stated by the file or given by the caller; None when neither states one.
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
    """

    columns: tuple[str, ...]
    angle_unit: AngleUnit | None
    sample_rate_hz: float
    duration_s: float
    frames: int
    gaps: tuple[tuple[float, float], ...]
    source: str = ""

    def to_text(self) -> str:
        """Human-readable summary, one field per line (``armrecruit inspect``).

        Returns
        -------
        str
            Source, frames, duration, sampling rate, angle unit, columns and gaps.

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
        unit = self.angle_unit or "not stated (pass --angle-unit deg or rad to analyze)"
        lines = [f"source:        {self.source}"] if self.source else []
        lines += [
            f"frames:        {self.frames}",
            f"duration:      {self.duration_s:.6g} s",
            f"sampling rate: {self.sample_rate_hz:.6g} Hz",
            f"angle unit:    {unit}",
            f"columns:       {', '.join(self.columns)}",
            f"gaps:          {len(self.gaps)} (dt > {GAP_FACTOR:g} x median dt)",
        ]
        lines += [f"  at {time_s:.6g} s: dt = {dt_s:.6g} s" for time_s, dt_s in self.gaps]
        return "\n".join(lines)


def _check_angle_unit(angle_unit: object) -> AngleUnit | None:
    if angle_unit is None or angle_unit in ("deg", "rad"):
        return angle_unit  # type: ignore[return-value]
    raise InputError(
        f"expected angle_unit 'deg' or 'rad'; found {angle_unit!r}; fix: pass --angle-unit "
        "deg or rad"
    )


def _read_table(
    path: Path,
) -> tuple[np.ndarray, np.ndarray, tuple[str, ...], AngleUnit | None, str]:
    """Read any supported file: time, data (file unit), names, stated unit, how stated."""
    suffix = path.suffix.lower()
    if suffix in _STORAGE_SUFFIXES:
        table = read_storage(path)
        unit: AngleUnit | None = (
            None if table.in_degrees is None else ("deg" if table.in_degrees else "rad")
        )
        how = f"inDegrees={'yes' if table.in_degrees else 'no'}"
        return table.time_s, table.data, table.labels, unit, how
    if suffix in _CSV_SUFFIXES:
        csv_table = read_csv(path)
        how = f"column suffix _{csv_table.angle_unit}"
        return csv_table.time_s, csv_table.data, csv_table.labels, csv_table.angle_unit, how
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
            f"--angle-unit to agree with {path}",
            f"the file states {stated} ({how}) but {given} was given",
            "drop --angle-unit (the file's statement is used) or correct the file",
        )
    return stated if stated is not None else given


def read_trajectory(
    path: str | os.PathLike[str],
    *,
    angle_unit: AngleUnit | None = None,
    column_map: Mapping[str, str] | None = None,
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
        Renames columns, ``{"name in file": "model coordinate"}``; unmapped columns keep
        their names.

    Returns
    -------
    Trajectory
        Time (s) and every non-time column in radians.

    Raises
    ------
    InputError
        The suffix is not supported; the file cannot be read (see
        :func:`~armrecruit.io.storage.read_storage`, :func:`~armrecruit.io.csv.read_csv`);
        no unit is stated anywhere; file and ``angle_unit`` disagree; ``column_map`` names
        a column the file does not have or makes two names equal.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> folder = pathlib.Path(tempfile.mkdtemp())
    >>> _ = (folder / "m.csv").write_text("time,r_elbow_flex_deg\\n0,0\\n0.5,90\\n")
    >>> trajectory = read_trajectory(folder / "m.csv")
    >>> trajectory.names, trajectory.angles_rad[:, 0].round(4).tolist()
    (('r_elbow_flex',), [0.0, 1.5708])
    """
    path = Path(path)
    given = _check_angle_unit(angle_unit)
    time_s, data, names, stated, how = _read_table(path)
    unit = _resolve_unit(stated, how, given, path)
    if unit is None:
        raise input_error(
            f"an angle unit for {path}",
            "the file does not state its angle unit (no inDegrees= line, no _deg/_rad "
            "column suffix)",
            f"pass --angle-unit deg or rad (see {CONVENTIONS})",
        )
    if column_map:
        unknown = [source for source in column_map if source not in names]
        if unknown:
            raise input_error(
                f"column_map sources among the columns {', '.join(map(show, names))} of {path}",
                f"{', '.join(map(show, unknown))}",
                "map only columns the file has (spelling and case matter)",
            )
        names = tuple(column_map.get(name, name) for name in names)
        if len(set(names)) != len(names):
            raise input_error(
                f"unique column names after column_map for {path}",
                ", ".join(map(show, names)),
                "map each column to a different coordinate",
            )
    angles_rad = np.deg2rad(data) if unit == "deg" else np.array(data)
    return Trajectory(time_s=time_s, angles_rad=angles_rad, names=names, source=str(path))


def describe_trajectory(
    path: str | os.PathLike[str], angle_unit: AngleUnit | None = None
) -> TrajectoryInfo:
    """Summarize a trajectory file: columns, unit, rate, duration, frames, gaps.

    Works on a file that does not state its angle unit (``angle_unit`` is then None).

    Parameters
    ----------
    path : str or os.PathLike
        ``.mot``, ``.sto`` or ``.csv`` file.
    angle_unit : {"deg", "rad"}, optional
        The unit the caller intends to pass; checked against the file's statement.

    Returns
    -------
    TrajectoryInfo
        The summary.

    Raises
    ------
    InputError
        As :func:`read_trajectory`, except that a missing unit is allowed.
    """
    path = Path(path)
    given = _check_angle_unit(angle_unit)
    time_s, _, names, stated, how = _read_table(path)
    unit = _resolve_unit(stated, how, given, path)
    dt_s = np.diff(time_s)
    if dt_s.size:
        median_dt_s = float(np.median(dt_s))
        sample_rate_hz = float(np.median(1.0 / dt_s))
        gap_index = np.flatnonzero(dt_s > GAP_FACTOR * median_dt_s)
        gaps = tuple((float(time_s[i]), float(dt_s[i])) for i in gap_index)
    else:
        sample_rate_hz, gaps = float("nan"), ()
    return TrajectoryInfo(
        columns=names,
        angle_unit=unit,
        sample_rate_hz=sample_rate_hz,
        duration_s=float(time_s[-1] - time_s[0]),
        frames=int(time_s.size),
        gaps=gaps,
        source=str(path),
    )
