"""Shared helpers of the text readers: decoding, numeric cells, time checks, messages.

Every problem becomes an :class:`~armrecruit.errors.InputError` whose message is one line:
what was expected, what was found, how to fix it (``docs/conventions.md``).
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from armrecruit.errors import InputError

__all__ = [
    "CONVENTIONS",
    "check_row_width",
    "check_time_increasing",
    "freeze_arrays",
    "input_error",
    "parse_numeric_rows",
    "read_text",
    "require_rows",
    "show",
]

CONVENTIONS = "docs/conventions.md"

# Longest excerpt of a file's content quoted in a message (keeps messages one short line).
_SHOW_CHARS = 24


def show(token: str) -> str:
    """Quote a piece of file content for a one-line message (repr, shortened)."""
    if len(token) > _SHOW_CHARS:
        token = token[:_SHOW_CHARS] + "..."
    return repr(token)


def input_error(expected: str, found: str, fix: str) -> InputError:
    """Build the one-line "expected ...; found ...; fix: ..." error."""
    message = f"expected {expected}; found {found}; fix: {fix}"
    return InputError(" ".join(message.split()))


def read_text(path: str | os.PathLike[str], kind: str) -> tuple[Path, str]:
    """Read a whole text file as UTF-8 (an optional byte-order mark is dropped).

    Parameters
    ----------
    path : str or os.PathLike
        File to read.
    kind : str
        What the file should be, for messages (for example ``"an OpenSim Storage file"``).

    Returns
    -------
    path : Path
        The path as a :class:`~pathlib.Path`.
    text : str
        The decoded content.

    Raises
    ------
    InputError
        The file is missing, a folder, unreadable, empty, binary or not UTF-8.
    """
    path = Path(path)
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        raise input_error(
            f"{kind} at {path}", "no such file", "check the path and the working folder"
        ) from None
    except IsADirectoryError:
        raise input_error(f"{kind} at {path}", "a folder", "give the path of the file") from None
    except OSError as exc:
        raise input_error(
            f"a readable {kind} at {path}",
            f"{type(exc).__name__}: {exc.strerror or exc}",
            "check the file's permissions",
        ) from None
    if not raw.strip():
        raise input_error(
            f"{kind} with a header and data in {path}",
            "an empty file",
            "export the trajectory again",
        )
    nul_offset = raw.find(b"\x00")
    if nul_offset >= 0:
        raise input_error(
            f"a text file ({kind}) at {path}",
            f"binary content (a NUL byte at offset {nul_offset})",
            "give the text export, not a binary file",
        )
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise input_error(
            f"UTF-8 text ({kind}) in {path}",
            f"undecodable byte 0x{raw[exc.start]:02x} at offset {exc.start}",
            "save the file as UTF-8 text",
        ) from None
    return path, text


def freeze_arrays(table: object, *names: str) -> None:
    """Store the named attributes of a frozen dataclass as read-only float64 copies."""
    for key in names:
        array = np.array(getattr(table, key), dtype=np.float64)
        array.setflags(write=False)
        object.__setattr__(table, key, array)


def check_row_width(cells: Sequence[str], n_columns: int, line: int, path: Path, per: str) -> None:
    """Refuse a data row without exactly one cell per column.

    Parameters
    ----------
    cells : sequence of str
        The row's cells.
    n_columns : int
        Number of columns the header names.
    line : int
        1-based line number of the row (for messages).
    path : Path
        The file (for messages).
    per : str
        What a column is called in the file, for messages (``"column name"``).

    Raises
    ------
    InputError
        The row is short or long; the message names the line.
    """
    if len(cells) != n_columns:
        kind = "short" if len(cells) < n_columns else "long"
        raise input_error(
            f"{n_columns} cells (one per {per}) on line {line} of {path}",
            f"{len(cells)} (a {kind} row)",
            "repair or remove that row (a truncated or hand-edited file?)",
        )


def require_rows(rows: Sequence[object], after: str, path: Path) -> None:
    """Refuse a file without data rows; ``after`` names what they should follow."""
    if not rows:
        raise input_error(
            f"numeric rows after {after} of {path}",
            "none",
            "export the trajectory again",
        )


def parse_numeric_rows(
    rows: Sequence[Sequence[str]],
    line_numbers: Sequence[int],
    labels: Sequence[str],
    path: Path,
) -> np.ndarray:
    """Convert rows of text cells (all of equal length) to a finite float array.

    Parameters
    ----------
    rows : sequence of sequences of str
        Cells, one sequence per data row, each as long as ``labels``.
    line_numbers : sequence of int
        1-based line number of each row in the file (for messages).
    labels : sequence of str
        Column labels (for messages).
    path : Path
        The file (for messages).

    Returns
    -------
    ndarray, shape (n, len(labels))
        The values.

    Raises
    ------
    InputError
        A cell is not a number, or is NaN or infinite; the message names line and column.
    """
    try:
        values = np.array(rows, dtype=np.float64)
    except (ValueError, OverflowError):
        values = None
    if values is None:  # find the first bad cell (slow path, only for the message)
        for row, line in zip(rows, line_numbers, strict=True):
            for column, cell in enumerate(row):
                try:
                    float(cell)
                except (ValueError, OverflowError):
                    raise input_error(
                        f"a number on line {line}, column {column + 1} "
                        f"({show(labels[column])}) of {path}",
                        show(cell),
                        "correct or remove that row",
                    ) from None
        raise input_error(
            f"numbers in the data rows of {path}",
            "cells numpy cannot read as float",
            "remove unusual characters from the data rows",
        )
    values = values.reshape(len(rows), len(labels))
    bad = np.argwhere(~np.isfinite(values))
    if bad.size:
        row, column = (int(i) for i in bad[0])
        raise input_error(
            f"a finite number on line {line_numbers[row]}, column {column + 1} "
            f"({show(labels[column])}) of {path}",
            f"{rows[row][column]!r} ({len(bad)} non-finite cell(s) in all)",
            "fill or remove missing samples before the analysis",
        )
    return values


def check_time_increasing(time_s: np.ndarray, line_numbers: Sequence[int], path: Path) -> None:
    """Refuse a time column that is not strictly increasing.

    Parameters
    ----------
    time_s : ndarray, shape (n,)
        Time of each row (s).
    line_numbers : sequence of int
        1-based line number of each row (for messages).
    path : Path
        The file (for messages).

    Raises
    ------
    InputError
        Two consecutive rows have equal or decreasing time; the message names both lines.
    """
    bad = np.flatnonzero(np.diff(time_s) <= 0.0)
    if bad.size:
        i = int(bad[0])
        more = f" ({bad.size - 1} more such row pair(s))" if bad.size > 1 else ""
        raise input_error(
            f"strictly increasing time in {path}",
            f"time {time_s[i + 1]!r} s on line {line_numbers[i + 1]} after "
            f"{time_s[i]!r} s on line {line_numbers[i]}{more}",
            "remove duplicated or out-of-order rows",
        )
