"""Tables written block by block: the streaming counterpart of :mod:`.storage_write`.

A :class:`TableStream` is opened with the table's name, frame times and labels (so a
``.sto`` header, which states ``nRows``, is written first), takes the rows block after block
(:meth:`TableStream.append`) and is closed at the end. The bytes of a ``.sto`` file are those
:func:`armrecruit.io.storage_write.write_storage` writes for the whole table; a Parquet file
holds one row group per block, with the columns, schema metadata and values of
:func:`armrecruit.io.storage_write.write_storage_parquet`'s file.

The file is written at its final path, so open streams only in a staging folder
(:func:`armrecruit.io.results.atomic_output_dir`), which is removed if the run fails.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import IO, Any

import numpy as np

from armrecruit.errors import InputError
from armrecruit.io.storage_write import (
    check_metadata,
    check_rows,
    check_table_names,
    format_rows,
    parquet_header,
    require_pyarrow,
    storage_header,
)

__all__ = ["TableStream"]


class TableStream:
    """One ``.sto`` or ``.parquet`` table written block by block.

    Parameters
    ----------
    path : path
        The file (its folder must exist); its suffix is not changed.
    name : str
        The table's name (first header line).
    time_s : ndarray, shape (n,)
        Every frame's time: the header states ``nRows = n``; blocks give their rows.
    labels : sequence of str
        The data columns (time is written first by itself).
    in_degrees : bool
    metadata : mapping, optional
        Header fields, as :func:`armrecruit.io.storage_write.write_storage`.
    format : {"sto", "parquet"}

    Raises
    ------
    InputError
        As :func:`~armrecruit.io.storage_write.write_storage` (checked on opening for the
        name, labels, metadata and times; on each block for its values).
    """

    def __init__(
        self,
        path: str | os.PathLike[str],
        name: str,
        time_s: np.ndarray,
        labels: Sequence[str],
        *,
        in_degrees: bool = False,
        metadata: Mapping[str, Any] | None = None,
        format: str = "sto",
    ) -> None:
        self.time_s = np.asarray(time_s, dtype=np.float64)
        self.labels = tuple(labels)
        check_rows(self.time_s, np.empty((self.time_s.size, 0)), 0)
        check_table_names(name, self.labels)
        fields = check_metadata(metadata)
        self.path = Path(path)
        self.format = format
        self._written = 0
        self._handle: IO[bytes] = open(self.path, "xb", buffering=1 << 20)  # noqa: SIM115
        self._parquet: Any = None
        if format == "sto":
            head = storage_header(
                name, self.time_s.size, self.labels, in_degrees=in_degrees, fields=fields
            )
            self._handle.write(head.encode("utf-8"))
        else:
            self._open_parquet(name, in_degrees, fields)

    def _open_parquet(self, name: str, in_degrees: bool, fields: dict[str, str]) -> None:
        parquet = require_pyarrow()
        import pyarrow as pa

        self._schema = pa.schema(
            [(label, pa.float64()) for label in ("time", *self.labels)],
            metadata=parquet_header(
                name, self.time_s.size, self.labels, in_degrees=in_degrees, fields=fields
            ),
        )
        # no dictionary pages, as write_storage_parquet (floats rarely repeat)
        self._parquet = parquet.ParquetWriter(self._handle, self._schema, use_dictionary=False)

    def rows_text(self, rows: slice, data: np.ndarray) -> bytes:
        """The text of rows ``rows`` (``data``: their values, one column per label), as the
        ``.sto`` file holds it; checked as :func:`write_storage` checks the whole table."""
        data = self._checked(rows, data)
        return format_rows([self.time_s[rows], *data.T], slice(None), "\t")

    def append(self, rows: slice, data: np.ndarray) -> None:
        """Write the next block: frames ``rows`` (consecutive, from where the last ended)."""
        if self.format == "sto":
            self.append_text(rows, self.rows_text(rows, data))
            return
        import pyarrow as pa

        data = self._checked(rows, data)
        columns = [self.time_s[rows], *(np.ascontiguousarray(c) for c in data.T)]
        self._parquet.write_table(pa.Table.from_arrays(columns, schema=self._schema))
        self._written = rows.stop

    def append_text(self, rows: slice, text: bytes) -> None:
        """Write the next block's text (:meth:`rows_text` of a table with the same rows)."""
        self._next(rows)
        self._handle.write(text)
        self._written = rows.stop

    def _next(self, rows: slice) -> None:
        if rows.start != self._written or rows.stop > self.time_s.size:
            raise InputError(
                f"expected the rows from {self._written} of {self.path.name}; found rows "
                f"{rows.start}:{rows.stop}; fix: append the blocks in order"
            )

    def _checked(self, rows: slice, data: np.ndarray) -> np.ndarray:
        self._next(rows)
        data = np.asarray(data, dtype=np.float64)
        data = data[:, np.newaxis] if data.ndim == 1 else data
        check_rows(self.time_s[rows], data, len(self.labels))
        return data

    def close(self) -> Path:
        """Finish the file (every row written), flush it to disk; returns its path."""
        if self._written != self.time_s.size:
            self.abort()
            raise InputError(
                f"expected {self.time_s.size} rows in {self.path.name}; found "
                f"{self._written}; fix: append every block before closing"
            )
        if self._parquet is not None:
            self._parquet.close()
        self._handle.flush()
        os.fsync(self._handle.fileno())
        self._handle.close()
        return self.path

    def abort(self) -> None:
        """Close the file without finishing it (its folder is discarded)."""
        if not self._handle.closed:
            self._handle.close()
