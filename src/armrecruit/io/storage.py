"""OpenSim Storage files (``.mot``, ``.sto``): read and write.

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

import contextlib
import os
import re
import tempfile
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from armrecruit.errors import InputError
from armrecruit.io._text import (
    CONVENTIONS,
    check_row_width,
    check_time_increasing,
    freeze_arrays,
    input_error,
    parse_numeric_rows,
    read_text,
    require_rows,
    show,
)

__all__ = ["StorageTable", "read_storage", "write_storage"]

_KIND = "an OpenSim Storage file (.mot/.sto)"
# A header field is "key=value" with a one-word key; other header lines are free text.
_FIELD = re.compile(r"^\s*([A-Za-z_][A-Za-z0-9_.\-]*)\s*=(.*)$")
_YES_NO = {"yes": True, "true": True, "no": False, "false": False}
# The bytes of a plain data block: tab and printable ASCII (space to '~').
_PLAIN_BYTES = b"\t" + bytes(range(0x20, 0x7F))


@dataclass(frozen=True)
class StorageTable:
    """The content of an OpenSim Storage file.

    Attributes
    ----------
    name : str
        The table's name (first header line; empty when that line is a ``key=value`` field).
    time_s : ndarray, shape (n,)
        Time of each row (s), strictly increasing. Read-only.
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


def _split_labels(line: str) -> list[str]:
    # Tab-separated label lines may hold labels with spaces; otherwise any whitespace splits.
    if "\t" in line:
        return [label.strip() for label in line.strip().split("\t") if label.strip()]
    return line.split()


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


def _parse_plain_block(lines: list[str], n_columns: int) -> np.ndarray | None:
    """The data rows in one ``np.loadtxt`` call, or None when the careful reader must decide.

    Used only when nothing can go wrong: printable-ASCII lines (so that whitespace and
    numbers mean the same to ``loadtxt`` as to ``str.split`` and ``float``), every row with
    ``n_columns`` finite numbers and strictly increasing time. Anything else (a short row, a
    bad cell, NaN, a time step backwards, ``1_000``, non-ASCII digits...) returns None, and
    the per-line reader raises the error that names the line, exactly as before.

    Parameters
    ----------
    lines : list of str
        The lines after the column labels (blank lines allowed).
    n_columns : int
        Number of column labels, time included (>= 2).

    Returns
    -------
    ndarray, shape (n, n_columns), or None
    """
    joined = "".join(lines)
    # printable ASCII and tabs only: deleting those bytes must leave nothing (C speed; the
    # same test as replace("\t", " ").isprintable() on ASCII text, at a quarter the cost)
    if not (
        joined.isascii()
        and not joined.encode("ascii").translate(None, _PLAIN_BYTES)
        and joined.strip()
    ):
        return None
    try:
        values = np.loadtxt(lines, dtype=np.float64, comments=None, ndmin=2)
    except ValueError:
        return None
    if values.shape[1] != n_columns or not np.isfinite(values).all():
        return None
    if (values[1:, 0] <= values[:-1, 0]).any():
        return None
    return values


def read_storage(path: str | os.PathLike[str]) -> StorageTable:
    """Read an OpenSim Storage file (``.mot`` or ``.sto``).

    Lines may end in LF or CRLF, an initial UTF-8 byte-order mark is ignored, cells may be
    separated by tabs or any whitespace, blank lines in the data are skipped.

    Parameters
    ----------
    path : str or os.PathLike
        The file.

    Returns
    -------
    StorageTable
        Name, time (s), data (file units), labels, ``inDegrees`` and header fields.

    Raises
    ------
    InputError
        The file is missing, empty, binary or not UTF-8; it has no ``endheader`` line, no
        column-label line or no leading ``time`` column; a row is short or long, a cell is
        not a finite number, time is not strictly increasing, or ``nRows``/``nColumns``
        disagree with the data. The message names the line (and column).

    References
    ----------
    OpenSim documentation, "Storage (.sto) File Format",
    https://opensimconfluence.atlassian.net/wiki/spaces/OpenSim/pages/53089972
    """
    path, text = read_text(path, _KIND)
    lines = text.splitlines()
    end, name, header = _parse_header(lines, path)
    in_degrees = _in_degrees(header, path)

    label_index = next((i for i in range(end + 1, len(lines)) if lines[i].strip()), None)
    if label_index is None:
        raise input_error(
            f"a column-label line (time first) after 'endheader' (line {end + 1}) of {path}",
            "end of file",
            "add the labels line, for example 'time<TAB>r_elbow_flex'",
        )
    columns = _split_labels(lines[label_index])
    if columns[0].lower() != "time":
        raise input_error(
            f"'time' as the first column label on line {label_index + 1} of {path}",
            show(columns[0]),
            "put the time column first and label it 'time'",
        )
    if len(columns) < 2:
        raise input_error(
            f"at least one data column after 'time' on line {label_index + 1} of {path}",
            "only 'time'",
            "export the coordinates together with time",
        )
    duplicated = sorted({c for c in columns if columns.count(c) > 1})
    if duplicated:
        raise input_error(
            f"unique column labels on line {label_index + 1} of {path}",
            f"{', '.join(show(c) for c in duplicated)} more than once",
            "rename or remove the duplicated columns",
        )

    fast = _parse_plain_block(lines[label_index + 1 :], len(columns))
    if fast is not None:
        _check_count(header, "nRows", fast.shape[0], "data rows", path)
        _check_count(header, "nColumns", len(columns), "columns (time included)", path)
        return StorageTable(
            name=name,
            time_s=fast[:, 0],
            data=fast[:, 1:],
            labels=tuple(columns[1:]),
            in_degrees=in_degrees,
            header=header,
        )

    rows: list[list[str]] = []
    line_numbers: list[int] = []
    for i in range(label_index + 1, len(lines)):
        cells = lines[i].split()
        if not cells:
            continue
        check_row_width(cells, len(columns), i + 1, path, "column label")
        rows.append(cells)
        line_numbers.append(i + 1)
    require_rows(rows, f"the column labels (line {label_index + 1})", path)
    values = parse_numeric_rows(rows, line_numbers, columns, path)
    _check_count(header, "nRows", len(rows), "data rows", path)
    _check_count(header, "nColumns", len(columns), "columns (time included)", path)
    time_s = np.ascontiguousarray(values[:, 0])
    check_time_increasing(time_s, line_numbers, path)
    return StorageTable(
        name=name,
        time_s=time_s,
        data=np.ascontiguousarray(values[:, 1:]),
        labels=tuple(columns[1:]),
        in_degrees=in_degrees,
        header=header,
    )


def _check_label(label: str, what: str) -> None:
    if not label or any(ch.isspace() for ch in label):
        raise InputError(
            f"expected a non-empty {what} without spaces, tabs or line breaks; found "
            f"{show(label)}; fix: use names like 'r_elbow_flex'"
        )


def write_storage(
    path: str | os.PathLike[str],
    name: str,
    time_s: np.ndarray,
    data: np.ndarray,
    labels: Sequence[str],
    *,
    in_degrees: bool,
) -> Path:
    """Write an OpenSim Storage file atomically (``version=1`` header, tab separated).

    Values are written with 17 significant digits (``%.17g``), so reading the file back
    gives the same doubles. The file is first written to a temporary file in the same folder
    and then moved over ``path`` with :func:`os.replace`, so a reader never sees half a file.

    Parameters
    ----------
    path : str or os.PathLike
        Destination (``.mot`` or ``.sto``); its folder must exist.
    name : str
        Table name, the first header line (one line, not containing ``=``).
    time_s : array_like, shape (n,)
        Strictly increasing time (s).
    data : array_like, shape (n, m)
        Finite values, one column per label, in the unit stated by ``in_degrees``.
    labels : sequence of str
        The m column labels (no whitespace, no ``time``).
    in_degrees : bool
        Whether angular columns are in degrees (``inDegrees=yes``) or radians (``no``).

    Returns
    -------
    Path
        The written file.

    Raises
    ------
    InputError
        Shapes disagree, a value is not finite, time is not strictly increasing, a label
        or the name cannot be written, or the folder does not exist.
    """
    path = Path(path)
    time_s = np.asarray(time_s, dtype=np.float64)
    data = np.asarray(data, dtype=np.float64)
    labels = tuple(labels)
    if data.ndim == 1:
        data = data[:, np.newaxis]
    if time_s.ndim != 1 or data.ndim != 2 or data.shape != (time_s.size, len(labels)):
        raise InputError(
            f"expected time_s of shape (n,) and data of shape (n, {len(labels)}) (one column "
            f"per label); found {time_s.shape} and {data.shape}; fix: pass matching arrays"
        )
    if time_s.size == 0:
        raise InputError("expected at least one row to write; found none; fix: pass data")
    if not (np.all(np.isfinite(time_s)) and np.all(np.isfinite(data))):
        raise InputError(
            "expected finite time and data to write; found NaN or inf; fix: fill or drop "
            "missing samples first"
        )
    if np.any(np.diff(time_s) <= 0.0):
        raise InputError(
            "expected strictly increasing time_s to write; found equal or decreasing steps; "
            "fix: sort the rows and drop duplicates"
        )
    if "\n" in name or "\r" in name or "=" in name or not name.strip():
        raise InputError(
            f"expected a one-line table name without '='; found {show(name)}; "
            "fix: use a plain name like 'Coordinates'"
        )
    for label in labels:
        _check_label(label, "column label")
        if label.lower() == "time":
            raise InputError(
                "expected data labels without 'time' (time is written first by itself); "
                f"found {show(label)}; fix: drop the time column from data"
            )
    if len(set(labels)) != len(labels):
        raise InputError(
            f"expected unique column labels; found {labels}; fix: rename the duplicates"
        )
    if not path.parent.is_dir():
        raise InputError(
            f"expected an existing folder for {path}; found no folder {path.parent}; "
            "fix: create the folder first"
        )

    n_rows, n_columns = data.shape[0], data.shape[1] + 1
    head = (
        f"{name.strip()}\nversion=1\nnRows={n_rows}\nnColumns={n_columns}\n"
        f"inDegrees={'yes' if in_degrees else 'no'}\nendheader\n"
        + "\t".join(("time", *labels))
        + "\n"
    )
    table = np.column_stack([time_s, data])
    handle = tempfile.NamedTemporaryFile(  # noqa: SIM115 - closed below, then replaced
        mode="w",
        encoding="utf-8",
        newline="\n",
        dir=path.parent,
        prefix=f".{path.name}.",
        suffix=".tmp",
        delete=False,
    )
    try:
        with handle:
            handle.write(head)
            np.savetxt(handle, table, fmt="%.17g", delimiter="\t")
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(handle.name, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(handle.name)
        raise
    return path
