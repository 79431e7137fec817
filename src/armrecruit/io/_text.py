"""Shared helpers of the text readers: decoding, numeric cells, time checks, messages.

Every problem becomes an :class:`~armrecruit.errors.InputError` whose message is one line:
what was expected, what was found, how to fix it (``docs/conventions.md``).
"""

from __future__ import annotations

import math
import os
import stat
from collections.abc import Iterable, Sequence
from pathlib import Path

import numpy as np

from armrecruit.errors import InputError

__all__ = [
    "CONVENTIONS",
    "MAX_COLUMNS",
    "MAX_INPUT_BYTES",
    "MAX_INPUT_BYTES_ENV",
    "TIME_RESOLUTION",
    "check_row_width",
    "check_time_increasing",
    "check_time_resolution",
    "freeze_arrays",
    "input_error",
    "max_input_bytes",
    "number",
    "parse_numeric_rows",
    "read_bytes_checked",
    "read_text",
    "require_rows",
    "show",
    "show_list",
    "time_scale",
]

CONVENTIONS = "docs/conventions.md"

#: Largest input file read by default (bytes, 1 GiB); raise it with ``max_bytes=`` or the
#: environment variable ``ARMRECRUIT_MAX_INPUT_BYTES`` (docs/conventions.md).
MAX_INPUT_BYTES = 2**30
MAX_INPUT_BYTES_ENV = "ARMRECRUIT_MAX_INPUT_BYTES"
#: Most columns read from a motion file (time included).
MAX_COLUMNS = 10_000
#: Smallest time step, as a fraction of the largest |time|, that a double still resolves
#: (about 4500 ulps); a finer grid cannot be differentiated.
TIME_RESOLUTION = 1e-12
# Below this |time| (s) the difference of two times cannot overflow (a quarter of the
# largest double).
_NO_OVERFLOW_S = np.finfo(np.float64).max / 4.0

# Accepted names of the time column (compared lower-case, spaces removed) -> factor to s.
_TIME_NAMES = {
    **dict.fromkeys(("time", "t", "time_s", "time(s)", "time[s]"), 1.0),
    **dict.fromkeys(("time_ms", "time(ms)", "time[ms]"), 1e-3),
}
# Longest excerpt of a file's content quoted in a message (keeps messages one short line).
_SHOW_CHARS = 24
# Bytes looked at for binary content before the rest of a file is read.
_SNIFF_BYTES = 8192
_NOT_REGULAR = (
    (stat.S_ISDIR, "a folder"),
    (stat.S_ISCHR, "a character device"),
    (stat.S_ISBLK, "a block device"),
    (stat.S_ISFIFO, "a named pipe (FIFO)"),
    (stat.S_ISSOCK, "a socket"),
)


def show(token: str) -> str:
    """Quote a piece of file content for a one-line message (repr, shortened)."""
    if len(token) > _SHOW_CHARS:
        token = token[:_SHOW_CHARS] + "..."
    return repr(token)


def show_list(tokens: Iterable[str], limit: int = 4) -> str:
    """Quote at most ``limit`` items for a one-line message, then say how many in all."""
    tokens = list(tokens)
    shown = ", ".join(show(token) for token in tokens[:limit])
    return shown + (f", ... ({len(tokens)} in all)" if len(tokens) > limit else "")


def time_scale(label: str) -> float | None:
    """Seconds per unit of a time column named ``label``, None if it is no time column.

    ``time``, ``t``, ``time_s``, ``Time (s)``, ``time[s]`` are seconds (1.0); ``time_ms``,
    ``Time (ms)``, ``time[ms]`` milliseconds (1e-3); case and spaces do not matter.
    """
    return _TIME_NAMES.get("".join(label.lower().split()))


def number(value: float) -> str:
    """A float for a message: its shortest repr, never numpy's ``np.float64(...)``."""
    return repr(float(value))


def max_input_bytes(max_bytes: int | None = None) -> int:
    """The size limit of input files: ``max_bytes``, else the environment, else the default.

    Raises
    ------
    InputError
        ``max_bytes`` or ``ARMRECRUIT_MAX_INPUT_BYTES`` is not a positive integer.
    """
    if max_bytes is None:
        text = os.environ.get(MAX_INPUT_BYTES_ENV, "").strip()
        if not text:
            return MAX_INPUT_BYTES
        try:
            max_bytes = int(text)
        except ValueError:
            raise input_error(
                f"a positive integer (bytes) in {MAX_INPUT_BYTES_ENV}",
                show(text),
                f"set it to a number of bytes, e.g. {MAX_INPUT_BYTES}, or unset it",
            ) from None
    if isinstance(max_bytes, bool) or not isinstance(max_bytes, int) or max_bytes <= 0:
        raise input_error(
            "max_bytes a positive integer",
            show(str(max_bytes)),
            f"pass a number of bytes, e.g. {MAX_INPUT_BYTES}",
        )
    return max_bytes


def read_bytes_checked(path: Path, kind: str, max_bytes: int | None = None) -> bytes:
    """The bytes of a regular file of at most ``max_bytes``, refused early if binary.

    The file's type and size are looked at first, then its first 8 KiB are searched for a
    NUL byte, and only then is the rest read (never more than the limit).

    Raises
    ------
    InputError
        Missing, not a regular file (folder, device, FIFO, socket: the message says which),
        unreadable, larger than the limit, or binary.
    """
    limit = max_input_bytes(max_bytes)
    try:
        status = os.stat(path)
    except FileNotFoundError:
        raise input_error(
            f"{kind} at {path}", "no such file", "check the path and the working folder"
        ) from None
    except OSError as exc:
        raise _unreadable(path, kind, exc) from None
    if not stat.S_ISREG(status.st_mode):
        what = next((name for test, name in _NOT_REGULAR if test(status.st_mode)), "no file")
        raise input_error(f"{kind} at {path}", what, "give the path of a regular file")
    if status.st_size > limit:
        raise input_error(
            f"{kind} of at most {limit} bytes at {path}",
            f"{status.st_size} bytes",
            f"pass max_bytes= or set {MAX_INPUT_BYTES_ENV} to a larger limit (see {CONVENTIONS})",
        )
    try:  # os.read: the single read(2) of an unbuffered file object, without the object
        descriptor = os.open(path, os.O_RDONLY | getattr(os, "O_BINARY", 0))  # no CRLF mapping
        try:
            head = os.read(descriptor, _SNIFF_BYTES)
            _refuse_binary(head, path, kind)
            raw = (
                head + os.read(descriptor, limit + 1 - len(head))
                if len(head) == _SNIFF_BYTES
                else head
            )
        finally:
            os.close(descriptor)
    except OSError as exc:
        raise _unreadable(path, kind, exc) from None
    if len(raw) > limit:  # the file grew since stat
        raise input_error(
            f"{kind} of at most {limit} bytes at {path}",
            "more",
            f"pass max_bytes= or set {MAX_INPUT_BYTES_ENV} to a larger limit",
        )
    if len(raw) > _SNIFF_BYTES:
        _refuse_binary(raw, path, kind)
    return raw


def _unreadable(path: Path, kind: str, exc: OSError) -> InputError:
    return input_error(
        f"a readable {kind} at {path}",
        f"{type(exc).__name__}: {exc.strerror or exc}",
        "check the file's permissions",
    )


def _refuse_binary(raw: bytes, path: Path, kind: str) -> None:
    nul_offset = raw.find(b"\x00")
    if nul_offset >= 0:
        raise input_error(
            f"a text file ({kind}) at {path}",
            f"binary content (a NUL byte at offset {nul_offset})",
            "give the text export, not a binary file",
        )


def input_error(expected: str, found: str, fix: str) -> InputError:
    """Build the one-line "expected ...; found ...; fix: ..." error."""
    message = f"expected {expected}; found {found}; fix: {fix}"
    return InputError(" ".join(message.split()))


def read_text(
    path: str | os.PathLike[str], kind: str, max_bytes: int | None = None
) -> tuple[Path, str]:
    """Read a whole text file as UTF-8 (an optional byte-order mark is dropped).

    Parameters
    ----------
    path : str or os.PathLike
        File to read.
    kind : str
        What the file should be, for messages (for example ``"an OpenSim Storage file"``).
    max_bytes : int, optional
        Largest file accepted (bytes); default ``ARMRECRUIT_MAX_INPUT_BYTES`` or
        :data:`MAX_INPUT_BYTES` (1 GiB).

    Returns
    -------
    path : Path
        The path as a :class:`~pathlib.Path`.
    text : str
        The decoded content.

    Raises
    ------
    InputError
        The file is missing, not a regular file, unreadable, too large, empty, binary or
        not UTF-8.
    """
    path = path if isinstance(path, Path) else Path(path)
    raw = read_bytes_checked(path, kind, max_bytes)
    if not raw or raw.isspace():
        raise input_error(
            f"{kind} with a header and data in {path}",
            "an empty file",
            "export the trajectory again",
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
            f"{show(rows[row][column])} ({len(bad)} non-finite cell(s) in all)",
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
            f"time {number(time_s[i + 1])} s on line {line_numbers[i + 1]} after "
            f"{number(time_s[i])} s on line {line_numbers[i]}{more}",
            "remove duplicated or out-of-order rows",
        )


def check_time_resolution(time_s: np.ndarray, where: str) -> None:
    """Refuse strictly increasing times whose steps a double cannot resolve.

    Every step must be finite and larger than :data:`TIME_RESOLUTION` (1e-12) times the
    largest |time|: ``-1e308, 1, 2, ...`` is refused (its spline system is singular), a
    1e-12 s step near t = 0 is not.

    Parameters
    ----------
    time_s : ndarray, shape (n,)
        Finite, strictly increasing time (s).
    where : str
        The file or object, for messages.

    Raises
    ------
    InputError
        A step overflows or is below the resolution.
    """
    if time_s.size < 2:
        return
    # increasing time: the largest |t| is at an end (plain floats: no array reduction)
    largest_abs_s = max(abs(float(time_s[0])), abs(float(time_s[-1])))
    if largest_abs_s < _NO_OVERFLOW_S:  # no step can overflow: no errstate needed
        steps_s = time_s[1:] - time_s[:-1]
    else:
        with np.errstate(over="ignore"):
            steps_s = time_s[1:] - time_s[:-1]
    smallest_s = float(steps_s.min())
    if smallest_s > TIME_RESOLUTION * largest_abs_s and math.isfinite(float(steps_s.max())):
        return
    raise input_error(
        f"time steps resolvable at the time's magnitude in {where} (each step finite and "
        f"> {TIME_RESOLUTION:g} x max |t|)",
        f"times from {float(time_s[0]):.6g} s to {float(time_s[-1]):.6g} s with a smallest "
        f"step of {smallest_s:.3g} s",
        "correct the time column (a corrupted first or last row?)",
    )
