"""OpenSim Storage files (``.mot``, ``.sto``): read (:func:`write_storage` is re-exported
from :mod:`armrecruit.io.storage_write`).

Layout (OpenSim's ``Storage`` and ``STOFileAdapter``)::

    Coordinates              <- first line: the table's name
    version=1                <- key=value header fields
    nRows=121                <- number of data rows (optional; checked when present)
    nColumns=3               <- number of columns including time (optional; checked)
    inDegrees=yes            <- angle unit of the data (yes | no; optional)
    Angles are in degrees.   <- free text (kept out of ``header``)
    endheader
    time  r_shoulder_elev  r_elbow_flex      <- column labels, time first
    0.0   -0.0339  -0.0544                    <- numeric rows, tab or whitespace separated

See ``docs/conventions.md`` for the rule on ``inDegrees``.
"""

from __future__ import annotations

import os
import re
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from armrecruit.io._text import (
    CONVENTIONS,
    MAX_COLUMNS,
    check_row_width,
    check_time_increasing,
    check_time_resolution,
    freeze_arrays,
    input_error,
    read_text,
    require_rows,
    show,
    show_list,
    time_scale,
)
from armrecruit.io.storage_write import write_storage  # the writer lives in its own module

__all__ = ["StorageTable", "read_storage", "write_storage"]

_KIND = "an OpenSim Storage file (.mot/.sto)"
# A header field is "key=value" with a one-word key; other header lines are free text.
_FIELD = re.compile(r"^\s*([A-Za-z_][A-Za-z0-9_.\-]*)\s*=(.*)$")
_YES_NO = {"yes": True, "true": True, "no": False, "false": False}
# The bytes of a data block: tab, line ends and printable ASCII (space to '~').
_PLAIN_BYTES = b"\t\r\n" + bytes(range(0x20, 0x7F))
# A number as np.loadtxt reads it (for the message naming a bad cell only). One way to
# split a run of digits: "\d+\.?\d*" let the regex engine try every split of a long run
# before failing (10,000 digits and a letter took 3.7 s, growing with the square).
_NUMBER = re.compile(r"[+-]?(?:(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][+-]?\d+)?|inf(?:inity)?|nan)", re.I)


@dataclass(frozen=True)
class StorageTable:
    """The content of an OpenSim Storage file.

    Attributes
    ----------
    name : str
        The table's name (first header line; empty when that line is a ``key=value`` field).
    time_s : ndarray, shape (n,)
        Time of each row (s; a ``time_ms`` column is converted), strictly increasing.
        Read-only.
    data : ndarray, shape (n, m)
        Every column after time, in the file's units. Read-only.
    labels : tuple of str
        The m column labels after ``time``.
    in_degrees : bool or None
        The ``inDegrees`` field: True for ``yes``, False for ``no``, None when absent.
    header : dict of str to str
        Every ``key=value`` header field as written (keys keep their case).
    """

    name: str
    time_s: np.ndarray
    data: np.ndarray
    labels: tuple[str, ...]
    in_degrees: bool | None
    header: dict[str, str] = field(default_factory=dict)

    def __post_init__(self) -> None:
        freeze_arrays(self, "time_s", "data")


def _field(header: dict[str, str], key: str) -> str | None:
    """Look a header field up case-insensitively."""
    for name, value in header.items():
        if name.lower() == key.lower():
            return value
    return None


def _split_labels(line: str, number: int, path: Path) -> list[str]:
    """The labels of the label line; at most ``MAX_COLUMNS`` are split off."""
    # Tab-separated label lines may hold labels with spaces; otherwise any whitespace splits.
    if "\t" in line:
        labels = [label.strip() for label in line.strip().split("\t", MAX_COLUMNS)]
        labels = [label for label in labels if label]
    else:
        labels = line.split(maxsplit=MAX_COLUMNS)
    if len(labels) > MAX_COLUMNS:
        raise input_error(
            f"at most {MAX_COLUMNS} columns (time included) on line {number} of {path}",
            "more",
            "export only the coordinates the analysis needs",
        )
    return labels


def _parse_header(lines: list[str], path: Path) -> tuple[int, str, dict[str, str]]:
    """Return the index of the ``endheader`` line, the name and the header fields."""
    end = next((i for i, line in enumerate(lines) if line.strip().lower() == "endheader"), None)
    if end is None:
        raise input_error(
            f"an 'endheader' line in the header of {path}",
            f"end of file after {len(lines)} line(s) without it",
            f"add the header described in {CONVENTIONS} or export the file from OpenSim again",
        )
    name = ""
    header: dict[str, str] = {}
    for i, line in enumerate(lines[:end]):
        match = _FIELD.match(line)
        if match is None:
            if i == 0:
                name = line.strip()
            continue
        key, value = match.group(1), match.group(2).strip()
        header.setdefault(key, value)
    return end, name, header


def _in_degrees(header: dict[str, str], path: Path) -> bool | None:
    value = _field(header, "inDegrees")
    if value is None:
        return None
    try:
        return _YES_NO[value.lower()]
    except KeyError:
        raise input_error(
            f"'inDegrees=yes' or 'inDegrees=no' in the header of {path}",
            f"inDegrees={show(value)}",
            "write yes or no",
        ) from None


def _check_count(header: dict[str, str], key: str, actual: int, what: str, path: Path) -> None:
    value = _field(header, key)
    if value is None:
        return
    try:
        stated = int(value)
    except ValueError:
        raise input_error(
            f"an integer in the header field {key} of {path}",
            f"{key}={show(value)}",
            f"write the {what} or delete the line",
        ) from None
    if stated != actual:
        raise input_error(
            f"{stated} {what} in {path} (header {key}={stated})",
            f"{actual}",
            f"correct {key} or restore the missing data (a truncated file?)",
        )


def _first_bad_row(lines: list[str], first_line: int, columns: list[str], path: Path) -> None:
    """Raise the error naming the first line ``np.loadtxt`` could not read (error path only)."""
    for offset, line in enumerate(lines):
        cells = line.split()
        if not cells:
            continue
        check_row_width(cells, len(columns), first_line + offset, path, "column label")
        for column, cell in enumerate(cells):
            if _NUMBER.fullmatch(cell) is None:
                raise input_error(
                    f"a number on line {first_line + offset}, column {column + 1} "
                    f"({show(columns[column])}) of {path}",
                    show(cell),
                    "correct or remove that row",
                )
    raise input_error(  # pragma: no cover - loadtxt and the checks above agree
        f"numbers in the data rows of {path}",
        "cells numpy cannot read as float",
        "remove unusual characters from the data rows",
    )


def _refuse_unusual_characters(lines: list[str], first_line: int, path: Path, joined: str) -> None:
    """Data rows hold tabs and printable ASCII only (a non-ASCII digit, a control
    character or a vertical tab is refused, naming its line); ``joined`` is
    ``"".join(lines)``."""
    # deleting the allowed bytes must leave nothing (C speed)
    if joined.isascii() and not joined.encode("ascii").translate(None, _PLAIN_BYTES):
        return
    for offset, line in enumerate(lines):
        bad = next((ch for ch in line if ch != "\t" and not (" " <= ch <= "~")), None)
        if bad is not None:
            raise input_error(
                f"numbers, spaces and tabs (printable ASCII) on line {first_line + offset} "
                f"of {path}",
                f"the character {bad!r} (U+{ord(bad):04X})",
                "remove it or save the numbers as plain ASCII text",
            )


def _parse_rows(lines: list[str], first_line: int, columns: list[str], path: Path) -> np.ndarray:
    """The data rows (the lines after the labels, blank lines skipped) as a float array.

    One ``np.loadtxt`` call reads them; any problem (a short or long row, a cell that is
    not a number, NaN, time not increasing) raises the error that names the line.

    Parameters
    ----------
    lines : list of str
        The lines after the column labels.
    first_line : int
        1-based line number of ``lines[0]``.
    columns : list of str
        The column labels, time first (>= 2).
    path : Path
        The file (for messages).

    Returns
    -------
    ndarray, shape (n, len(columns))
    """
    joined = "".join(lines)
    _refuse_unusual_characters(lines, first_line, path, joined)
    if not joined or joined.isspace():  # = not joined.strip()
        require_rows([], f"the column labels (line {first_line - 1})", path)
    n_columns = len(columns)
    try:
        values = np.loadtxt(lines, dtype=np.float64, comments=None, ndmin=2)
    except ValueError:
        values = None
    if values is None or (values.size and values.shape[1] != n_columns):
        _first_bad_row(lines, first_line, columns, path)
    finite = np.isfinite(values)
    increasing = bool((values[1:, 0] > values[:-1, 0]).all())
    if finite.all() and increasing:
        return values
    line_numbers = [first_line + i for i, line in enumerate(lines) if line.split()]
    if not finite.all():
        row, column = (int(i) for i in np.argwhere(~finite)[0])
        raise input_error(
            f"a finite number on line {line_numbers[row]}, column {column + 1} "
            f"({show(columns[column])}) of {path}",
            f"{show(lines[line_numbers[row] - first_line].split()[column])} "
            f"({int((~finite).sum())} non-finite cell(s) in all)",
            "fill or remove missing samples before the analysis",
        )
    check_time_increasing(values[:, 0], line_numbers, path)
    return values  # pragma: no cover - check_time_increasing raised


def _labels(lines: list[str], end: int, path: Path) -> tuple[int, list[str], float]:
    """The index of the label line, the labels and the time column's seconds per unit."""
    label_index = next((i for i in range(end + 1, len(lines)) if lines[i].strip()), None)
    if label_index is None:
        raise input_error(
            f"a column-label line (time first) after 'endheader' (line {end + 1}) of {path}",
            "end of file",
            "add the labels line, for example 'time<TAB>r_elbow_flex'",
        )
    columns = _split_labels(lines[label_index], label_index + 1, path)
    scale = time_scale(columns[0])
    if scale is None:
        raise input_error(
            f"'time' (or time_s, time_ms) as the first column label on line "
            f"{label_index + 1} of {path}",
            show(columns[0]),
            "put the time column first and label it 'time'",
        )
    if len(columns) < 2:
        raise input_error(
            f"at least one data column after 'time' on line {label_index + 1} of {path}",
            "only 'time'",
            "export the coordinates together with time",
        )
    duplicated = (
        sorted(label for label, count in Counter(columns).items() if count > 1)
        if len(set(columns)) != len(columns)
        else ()
    )
    if duplicated:
        raise input_error(
            f"unique column labels on line {label_index + 1} of {path}",
            f"{show_list(duplicated)} more than once",
            "rename or remove the duplicated columns",
        )
    return label_index, columns, scale


def read_storage(path: str | os.PathLike[str], *, max_bytes: int | None = None) -> StorageTable:
    """Read an OpenSim Storage file (``.mot`` or ``.sto``).

    Lines may end in LF or CRLF, an initial UTF-8 byte-order mark is ignored, cells may be
    separated by tabs or any whitespace, blank lines in the data are skipped. The time
    column may be labelled ``time``, ``t``, ``time_s`` or ``time_ms`` (milliseconds,
    converted to seconds).

    Parameters
    ----------
    path : str or os.PathLike
        The file.
    max_bytes : int, optional
        Largest file read (bytes); default ``ARMRECRUIT_MAX_INPUT_BYTES`` or 1 GiB
        (``docs/conventions.md``).

    Returns
    -------
    StorageTable
        Name, time (s), data (file units), labels, ``inDegrees`` and header fields.

    Raises
    ------
    InputError
        The file is missing, not a regular file, larger than ``max_bytes``, empty, binary
        or not UTF-8; it has no ``endheader`` line, no column-label line, more than
        ``MAX_COLUMNS`` (10,000) columns or no leading time column; a row is short or long,
        a cell is not a finite number, time is not strictly increasing or not resolvable,
        or ``nRows``/``nColumns`` disagree with the data. The message names the line (and
        column).

    References
    ----------
    OpenSim documentation, "Storage (.sto) File Format",
    https://opensimconfluence.atlassian.net/wiki/spaces/OpenSim/pages/53089972
    """
    path, text = read_text(path, _KIND, max_bytes)
    lines = text.splitlines()
    end, name, header = _parse_header(lines, path)
    in_degrees = _in_degrees(header, path)
    label_index, columns, scale = _labels(lines, end, path)
    values = _parse_rows(lines[label_index + 1 :], label_index + 2, columns, path)
    _check_count(header, "nRows", values.shape[0], "data rows", path)
    _check_count(header, "nColumns", len(columns), "columns (time included)", path)
    time_s = values[:, 0] * scale if scale != 1.0 else values[:, 0]
    check_time_resolution(time_s, str(path))
    return StorageTable(
        name=name,
        time_s=time_s,
        data=values[:, 1:],
        labels=tuple(columns[1:]),
        in_degrees=in_degrees,
        header=header,
    )
