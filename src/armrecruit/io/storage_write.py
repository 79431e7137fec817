"""Writing OpenSim Storage files (``.sto``/``.mot``) fast, and the same tables as Parquet.

Layout of a written ``.sto`` (OpenSim 4.6's ``Storage`` and ``TimeSeriesTable`` load it;
``tests/io/test_storage_write.py`` checks both)::

    Static Optimization forces (N)    <- the table's name
    version=1
    nRows=1000
    nColumns=8                        <- time included
    inDegrees=no
    armrecruit_version=0.1.0          <- provenance: one key=value line per metadata entry
    model=arm26
    endheader
    time    bic_long    ...           <- tab separated
    0.0     12.5        ...

Values are written with 17 significant digits (``'%.17g' % x``, which reads back as the same
double) by a compiled kernel (:mod:`armrecruit.io._format_kernel`), in blocks of
:data:`BLOCK_ROWS` rows: about 10 million values per second of one core's time, four times
Python's own formatting, and a bounded extra memory of one block
(``benchmarks/bench_big_files.py``).

Metadata values may not contain ``=``: OpenSim's ``TimeSeriesTable`` splits a header line at
its last ``=``, so ``settings=passive=true`` would turn into the key ``settings=passive``.
"""

from __future__ import annotations

import contextlib
import os
import re
from collections.abc import Callable, Iterable, Mapping, Sequence
from itertools import chain
from pathlib import Path
from types import ModuleType
from typing import IO, Any

import numpy as np

from armrecruit.errors import InputError, OptionalDependencyError
from armrecruit.io._columns import KIND_BOOL, KIND_CODE, KIND_FLOAT
from armrecruit.io._text import show

__all__ = [
    "FORMATS",
    "KIND_BOOL",
    "KIND_CODE",
    "KIND_FLOAT",
    "RESERVED_HEADER_KEYS",
    "check_rows",
    "check_table_names",
    "copy_storage",
    "format_rows",
    "parquet_header",
    "require_pyarrow",
    "storage_header",
    "write_atomically",
    "write_storage",
    "write_storage_parquet",
]

#: The file formats the result writers offer (``format=``).
FORMATS = ("sto", "parquet")
#: Header keys that the Storage format itself uses (compared case-insensitively).
RESERVED_HEADER_KEYS = frozenset({"version", "nrows", "ncolumns", "indegrees", "endheader"})
_KEY = re.compile(r"^[A-Za-z_][A-Za-z0-9_.\-]*$")
#: Rows formatted per ``%`` operation: large enough to amortize the call, small enough that
#: the block's Python floats (about 100 B per value) stay a few tens of MB.
BLOCK_ROWS = 16_384


def require_pyarrow() -> ModuleType:
    """Import ``pyarrow.parquet``, or raise a one-line error naming the extra to install."""
    try:
        import pyarrow.parquet as parquet
    except ImportError:
        raise OptionalDependencyError(
            "expected pyarrow for format='parquet'; found it is not installed; fix: "
            "pip install 'armrecruit[parquet]' or use format='sto'"
        ) from None
    return parquet


def _check_label(label: str, what: str) -> None:
    if not label or any(ch.isspace() for ch in label):
        raise InputError(
            f"expected a non-empty {what} without spaces, tabs or line breaks; found "
            f"{show(label)}; fix: use names like 'r_elbow_flex'"
        )


def check_metadata(metadata: Mapping[str, Any] | None) -> dict[str, str]:
    """Metadata as header fields: one-word keys, one-line values without ``=``.

    Raises
    ------
    InputError
        A key is not a word (letters, digits, ``_ . -``), is one the format reserves
        (:data:`RESERVED_HEADER_KEYS`), or a value holds ``=`` or a line break.
    """
    fields: dict[str, str] = {}
    for key, raw in (metadata or {}).items():
        value = str(raw).strip()
        if not isinstance(key, str) or not _KEY.match(key):
            raise InputError(
                f"expected metadata keys made of letters, digits, '_', '.' or '-'; found "
                f"{show(str(key))}; fix: rename the key, e.g. 'model_file'"
            )
        if key.lower() in RESERVED_HEADER_KEYS:
            raise InputError(
                f"expected metadata keys other than the format's own "
                f"({', '.join(sorted(RESERVED_HEADER_KEYS))}); found {show(key)}; "
                "fix: rename the key"
            )
        if "=" in value or "\n" in value or "\r" in value:
            raise InputError(
                f"expected a one-line metadata value without '=' for {key}; found "
                f"{show(value)}; fix: write it as 'a: 1, b: 2'"
            )
        fields[key] = value
    return fields


def _validated(
    name: str, time_s: Any, data: Any, labels: Sequence[str]
) -> tuple[np.ndarray, np.ndarray, tuple[str, ...]]:
    time_s = np.asarray(time_s, dtype=np.float64)
    data = np.asarray(data, dtype=np.float64)
    labels = tuple(labels)
    if data.ndim == 1:
        data = data[:, np.newaxis]
    check_rows(time_s, data, len(labels))
    check_table_names(name, labels)
    return time_s, data, labels


def check_rows(time_s: np.ndarray, data: np.ndarray, n_labels: int) -> None:
    """Check rows to write: shapes (n,) and (n, n_labels), n > 0, finite, increasing time.

    Raises
    ------
    InputError
        As :func:`write_storage` says.
    """
    if time_s.ndim != 1 or data.ndim != 2 or data.shape != (time_s.size, n_labels):
        raise InputError(
            f"expected time_s of shape (n,) and data of shape (n, {n_labels}) (one column "
            f"per label); found {time_s.shape} and {data.shape}; fix: pass matching arrays"
        )
    if time_s.size == 0:
        raise InputError("expected at least one row to write; found none; fix: pass data")
    if not (np.isfinite(time_s).all() and np.isfinite(data).all()):
        raise InputError(
            "expected finite time and data to write; found NaN or inf; fix: fill or drop "
            "missing samples first"
        )
    if (time_s[1:] <= time_s[:-1]).any():
        raise InputError(
            "expected strictly increasing time_s to write; found equal or decreasing steps; "
            "fix: sort the rows and drop duplicates"
        )


def check_table_names(name: str, labels: tuple[str, ...]) -> None:
    """Check a table's name (one line, no ``=``) and column labels (words, unique, no
    ``time``).

    Raises
    ------
    InputError
        As :func:`write_storage` says.
    """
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


def write_atomically(path: Path, write: Callable[[IO[bytes]], None]) -> Path:
    """Call ``write(handle)`` on a temporary file beside ``path``, then rename it over ``path``.

    The file gets the umask's mode (``0o666 & ~umask``, not the ``0600`` of ``mkstemp``); it
    is flushed to disk before the rename, so a reader never sees half a file. On any error
    the temporary file is removed and the error propagates.
    """
    if not path.parent.is_dir():
        raise InputError(
            f"expected an existing folder for {path}; found no folder {path.parent}; "
            "fix: create the folder first"
        )
    for attempt in range(100):
        temporary = path.parent / f".{path.name}.{os.getpid()}-{attempt}.tmp"
        try:
            fd = os.open(temporary, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
            break
        except FileExistsError:
            continue
    else:  # pragma: no cover - 100 stale temporary files of this very process id
        raise FileExistsError(f"{temporary}: too many stale temporary files")
    try:
        with os.fdopen(fd, "wb", buffering=1 << 20) as handle:
            write(handle)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(temporary, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(temporary)
        raise
    return path


def _python_rows(block: np.ndarray, kinds: np.ndarray, separator: str, codes: Sequence[str]) -> str:
    """The kernel's text, formatted by Python (values it leaves to Python: |x| > 1e280...)."""
    cells: list[list[Any]] = []
    for j, kind in enumerate(kinds.tolist()):
        column = block[:, j]
        if kind == KIND_BOOL:
            cells.append(np.where(column != 0.0, "true", "false").tolist())
        elif kind == KIND_CODE:
            cells.append([codes[c] for c in column.astype(np.int64).tolist()])
        else:
            cells.append(column.tolist())
    marks = ["%s" if kind else "%.17g" for kind in kinds.tolist()]
    template = separator.join(marks) + "\n"
    return (template * block.shape[0]) % tuple(chain.from_iterable(zip(*cells, strict=True)))


def format_rows(
    columns: Sequence[np.ndarray],
    rows: slice,
    separator: str,
    *,
    kinds: Sequence[int] | None = None,
    codes: Sequence[str] = (),
) -> bytes:
    """Rows ``rows`` of ``columns`` as text lines (bytes), floats as ``'%.17g' % x``.

    ``kinds[j]`` (default all floats) makes column ``j`` a float, a boolean (0/1, written
    ``true``/``false``) or a code ``c`` written as ``codes[c]`` (see
    :func:`armrecruit.io._format_kernel.format_block`). Compiled: no Python loop per row
    or value; 17 significant digits read back as the same double.
    """
    from armrecruit.io import _format_kernel as kernel

    block = np.column_stack([np.asarray(c[rows], dtype=np.float64) for c in columns])
    n_rows, n_columns = block.shape
    kind_array = np.zeros(n_columns, dtype=np.int64) if kinds is None else np.asarray(kinds)
    encoded = [code.encode("utf-8") for code in codes]
    text = np.frombuffer(b"".join(encoded) or b" ", dtype=np.uint8)
    offsets = np.cumsum([0, *(len(code) for code in encoded)], dtype=np.int64)
    longest = max((len(code) for code in encoded), default=0)
    out = np.empty(n_rows * (n_columns * (27 + longest) + 1), dtype=np.uint8)
    count = kernel.format_block(
        block, kind_array, ord(separator), text, offsets, kernel.POW10_HI, kernel.POW10_LO, out
    )
    if count < 0:
        return _python_rows(block, kind_array, separator, codes).encode("utf-8")
    return out[:count].tobytes()


def storage_header(
    name: str, n_rows: int, labels: Iterable[str], *, in_degrees: bool, fields: Mapping[str, str]
) -> str:
    """The header and column-label line of a ``.sto`` file (see the module docstring)."""
    labels = tuple(labels)
    lines = [
        name.strip(),
        "version=1",
        f"nRows={n_rows}",
        f"nColumns={len(labels) + 1}",
        f"inDegrees={'yes' if in_degrees else 'no'}",
        *(f"{key}={value}" for key, value in fields.items()),
        "endheader",
        "\t".join(("time", *labels)),
    ]
    return "\n".join(lines) + "\n"


def parquet_header(
    name: str, n_rows: int, labels: Sequence[str], *, in_degrees: bool, fields: Mapping[str, str]
) -> dict[bytes, bytes]:
    """The schema metadata of a Parquet table: the fields of :func:`storage_header`
    (``name``, ``version``, ``nRows``, ``nColumns``, ``inDegrees``, then ``fields``)."""
    header = {
        "name": name.strip(),
        "version": "1",
        "nRows": str(n_rows),
        "nColumns": str(len(labels) + 1),
        "inDegrees": "yes" if in_degrees else "no",
        **fields,
    }
    return {key.encode(): value.encode() for key, value in header.items()}


def write_storage(
    path: str | os.PathLike[str],
    name: str,
    time_s: np.ndarray,
    data: np.ndarray,
    labels: Sequence[str],
    *,
    in_degrees: bool,
    metadata: Mapping[str, Any] | None = None,
) -> Path:
    """Write an OpenSim Storage file atomically (``version=1`` header, tab separated).

    Values are written with 17 significant digits (``%.17g``, by a compiled kernel), so
    reading the file back gives the same doubles. The file is first written
    to a temporary file in the same folder and then moved over ``path`` with
    :func:`os.replace`, so a reader never sees half a file. Rows are formatted in blocks of
    :data:`BLOCK_ROWS`: the extra memory is one block, whatever the length.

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
    metadata : mapping of str to str, optional
        Provenance (model, load, settings, armrecruit version, ...), one ``key=value``
        header line each, in the given order; OpenSim 4.6 loads such lines (as table
        metadata in ``TimeSeriesTable``). See :func:`check_metadata` for what is allowed.

    Returns
    -------
    Path
        The written file.

    Raises
    ------
    InputError
        Shapes disagree, a value is not finite, time is not strictly increasing, a label,
        the name or a metadata entry cannot be written, or the folder does not exist.
    OSError
        Writing failed (no space, no permission); no file is left behind.
    """
    time_s, data, labels = _validated(name, time_s, data, labels)
    fields = check_metadata(metadata)
    head = storage_header(name, time_s.size, labels, in_degrees=in_degrees, fields=fields)
    columns = [time_s, *data.T]

    def write(handle: IO[bytes]) -> None:
        handle.write(head.encode("utf-8"))
        for start in range(0, time_s.size, BLOCK_ROWS):
            rows = slice(start, start + BLOCK_ROWS)
            handle.write(format_rows(columns, rows, "\t"))

    return write_atomically(Path(path), write)


def copy_storage(
    source: str | os.PathLike[str],
    path: str | os.PathLike[str],
    name: str,
    labels: Sequence[str],
    *,
    in_degrees: bool,
    metadata: Mapping[str, Any] | None = None,
) -> Path:
    """Write ``path`` as :func:`write_storage` would write ``source``'s table under another
    name or metadata: the new header, then ``source``'s rows copied byte for byte.

    For tables written more than once with different headers (the kinematics of every load
    case): the rows are formatted once. ``source`` must be a file :func:`write_storage` wrote,
    with the column ``labels`` given here; its rows are not parsed again.

    Raises
    ------
    InputError
        ``source`` is not such a file (other labels, no header end), or the name, a label
        or a metadata entry cannot be written (as :func:`write_storage`).
    """
    labels = tuple(labels)
    check_table_names(name, labels)
    fields = check_metadata(metadata)
    with open(source, "rb") as handle:
        n_rows, body_at = _storage_body(handle, labels, source)

        def write(out: IO[bytes]) -> None:
            out.write(
                storage_header(name, n_rows, labels, in_degrees=in_degrees, fields=fields).encode()
            )
            handle.seek(body_at)
            while chunk := handle.read(1 << 22):
                out.write(chunk)

        return write_atomically(Path(path), write)


def _storage_body(
    handle: IO[bytes], labels: tuple[str, ...], source: str | os.PathLike[str]
) -> tuple[int, int]:
    """The row count and the byte offset of the first row of a file :func:`write_storage`
    wrote with column ``labels``."""
    head = handle.read(1 << 16)
    label_line = "\t".join(("time", *labels)).encode("utf-8") + b"\n"
    end = head.find(b"\nendheader\n")
    rows = re.search(rb"\nnRows=(\d+)\n", head)
    if end < 0 or rows is None or not head.startswith(label_line, end + 11):
        raise InputError(
            f"expected a .sto file written by armrecruit with columns time, {', '.join(labels)}; "
            f"found {show(str(source))} differs; fix: write it with write_storage"
        )
    return int(rows.group(1)), end + 11 + len(label_line)


def write_storage_parquet(
    path: str | os.PathLike[str],
    name: str,
    time_s: np.ndarray,
    data: np.ndarray,
    labels: Sequence[str],
    *,
    in_degrees: bool,
    metadata: Mapping[str, Any] | None = None,
) -> Path:
    """Write the table of :func:`write_storage` as a Parquet file (needs pyarrow).

    Columns ``time`` then ``labels`` (float64); the schema's key-value metadata holds the
    Storage header fields (``name``, ``version``, ``nRows``, ``nColumns``, ``inDegrees``,
    then ``metadata``), so :func:`armrecruit.io.tables.read_sto` gives the same ``attrs``
    for both formats. Parameters, returns and errors as :func:`write_storage`, plus
    :class:`~armrecruit.errors.OptionalDependencyError` when pyarrow is missing.
    """
    parquet = require_pyarrow()
    import pyarrow as pa

    time_s, data, labels = _validated(name, time_s, data, labels)
    fields = check_metadata(metadata)
    table = pa.table(
        {"time": time_s, **{label: data[:, j] for j, label in enumerate(labels)}},
        metadata=parquet_header(name, time_s.size, labels, in_degrees=in_degrees, fields=fields),
    )
    # no dictionary pages: floats rarely repeat, and trying costs 3x the write (snappy stays)
    return write_atomically(
        Path(path), lambda handle: parquet.write_table(table, handle, use_dictionary=False)
    )
