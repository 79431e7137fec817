"""Writing results: OpenSim-compatible ``.sto`` files (or Parquet) and CSV tables.

Every command writes into a staging folder beside its destination and swaps it into place
only when everything succeeded (:func:`atomic_output_dir`, the output-folder contract of
:mod:`armrecruit.io.output_folder` and ``docs/output_folders.md``), so a failed run leaves
the previous output as it was.

The result writers take ``format="sto"`` (text: ``.sto`` files and ``frame_status.csv``) or
``format="parquet"`` (the same tables as ``.parquet``, needs pyarrow: the ``parquet``
extra), and an optional ``metadata`` mapping (model, load, settings, armrecruit version...)
written into each table's header (:func:`armrecruit.io.storage_write.write_storage`).
"""

from __future__ import annotations

import csv
import dataclasses
import os
from collections.abc import Iterable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import IO, TYPE_CHECKING, Any

import numpy as np

from armrecruit.errors import InputError
from armrecruit.io.output_folder import (
    OUTPUT_MARKER,
    atomic_output_dir,
    check_output_destination,
)
from armrecruit.io.storage_write import (
    BLOCK_ROWS,
    FORMATS,
    KIND_BOOL,
    KIND_CODE,
    KIND_FLOAT,
    check_metadata,
    copy_storage,
    format_rows,
    require_pyarrow,
    write_atomically,
    write_storage,
    write_storage_parquet,
)

if TYPE_CHECKING:  # pragma: no cover
    from armrecruit.dynamics.inverse import JointMoments
    from armrecruit.kinematics.derivatives import Kinematics
    from armrecruit.optimization.static import StaticOptimizationResult

__all__ = [
    "FORMATS",
    "KINEMATICS_TABLE",
    "MOMENTS_TABLE",
    "MUSCLE_TABLES",
    "OUTPUT_MARKER",
    "FrameStatusStream",
    "atomic_output_dir",
    "check_output_destination",
    "kinematics_labels",
    "load_folder_name",
    "moment_labels",
    "provenance_metadata",
    "write_csv",
    "write_frame_status",
    "write_kinematics",
    "write_moments",
    "write_muscle_results",
    "write_table",
]


def load_folder_name(load_kg: float) -> str:
    """Folder of one load case, ``load_{L}kg`` with ``L`` formatted by ``%g``."""
    return f"load_{load_kg:g}kg"


def provenance_metadata(
    *,
    model: str,
    load_kg: float | None = None,
    settings: object = None,
    source: str | os.PathLike[str] | None = None,
) -> dict[str, str]:
    """Header fields recording how a result was made, for the writers' ``metadata``.

    Keys ``armrecruit_version``, ``model``, then ``load_kg``, ``settings``, ``source`` when
    given. A dataclass ``settings`` (``AnalysisSettings``) is written field by field as
    ``name: value, ...`` (booleans ``true``/``false``, ``None`` as ``none``): OpenSim splits a
    header line at its last ``=``, so no value may hold one.

    >>> from dataclasses import dataclass
    >>> @dataclass
    ... class Settings:
    ...     passive: bool = True
    ...     min_activation: float = 0.01
    >>> provenance_metadata(model="arm26", load_kg=2.0, settings=Settings())["settings"]
    'passive: true, min_activation: 0.01'
    """
    from armrecruit._version import __version__

    fields = {"armrecruit_version": __version__, "model": " ".join(str(model).split())}
    if load_kg is not None:
        fields["load_kg"] = f"{float(load_kg):g}"
    if settings is not None:
        if dataclasses.is_dataclass(settings) and not isinstance(settings, type):
            items = [(f.name, getattr(settings, f.name)) for f in dataclasses.fields(settings)]
            fields["settings"] = ", ".join(f"{k}: {_setting_text(v)}" for k, v in items)
        else:
            fields["settings"] = " ".join(str(settings).split())
    if source is not None:
        fields["source"] = " ".join(str(source).split()).replace("=", ":")
    return check_metadata(fields)


def _setting_text(value: object) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    return "none" if value is None else str(value).replace("=", ":")


def _check_format(format: str) -> str:
    if format not in FORMATS:
        raise InputError(
            f"expected format {' or '.join(repr(f) for f in FORMATS)}; found {format!r}; "
            "fix: pass format='sto' (text) or format='parquet'"
        )
    return format


def write_table(
    folder: Path,
    stem: str,
    name: str,
    time_s: np.ndarray,
    data: np.ndarray,
    labels: Sequence[str],
    *,
    metadata: Mapping[str, str] | None = None,
    format: str = "sto",
) -> Path:
    """Write ``{stem}.sto`` (or ``{stem}.parquet``) in ``folder``; radians, SI units."""
    writer = write_storage if _check_format(format) == "sto" else write_storage_parquet
    path = Path(folder) / f"{stem}.{format}"
    return writer(path, name, time_s, data, labels, in_degrees=False, metadata=metadata)


def write_csv(path: str | Path, columns: Sequence[str], rows: Iterable[Mapping[str, Any]]) -> Path:
    """Write ``rows`` (mappings keyed by ``columns``) as a CSV file with a header.

    Floats are written with ``repr`` precision; booleans as ``true``/``false``.
    """
    path = Path(path)

    def cell(value: Any) -> str:
        if isinstance(value, bool | np.bool_):
            return "true" if value else "false"
        if isinstance(value, float | np.floating):
            return repr(float(value))
        return "" if value is None else str(value)

    with path.open("w", newline="", encoding="utf-8") as handle:
        writer = csv.writer(handle, lineterminator="\n")
        writer.writerow(columns)
        for row in rows:
            writer.writerow([cell(row.get(name)) for name in columns])
    return path


def write_kinematics(
    folder: Path,
    kinematics: Kinematics,
    *,
    metadata: Mapping[str, str] | None = None,
    format: str = "sto",
    rows_of: Path | None = None,
) -> Path:
    """``kinematics.sto``: ``<coord>``, ``<coord>_speed``, ``<coord>_accel`` in radians.

    ``rows_of``: a ``kinematics.sto`` written before from the same ``kinematics`` (another
    load case's); its rows are copied under this file's header instead of being formatted
    again (the same bytes, :func:`armrecruit.io.storage_write.copy_storage`). Text only.
    """
    labels = kinematics_labels(kinematics.names)
    if rows_of is not None and _check_format(format) == "sto":
        path = Path(folder) / f"{KINEMATICS_TABLE[0]}.sto"
        return copy_storage(
            rows_of, path, KINEMATICS_TABLE[1], labels, in_degrees=False, metadata=metadata
        )
    data = np.hstack([kinematics.q_rad, kinematics.qd_rad_s, kinematics.qdd_rad_s2])
    return write_table(
        folder,
        *KINEMATICS_TABLE,
        kinematics.time_s,
        data,
        labels,
        metadata=metadata,
        format=format,
    )


#: (file stem, table name) of the kinematics and of the joint moments.
KINEMATICS_TABLE = ("kinematics", "Kinematics")
MOMENTS_TABLE = ("joint_moments", "Inverse Dynamics")


def kinematics_labels(names: Sequence[str]) -> list[str]:
    """The columns of ``kinematics.sto``: ``<coord>``, ``<coord>_speed``, ``<coord>_accel``."""
    return [*names, *(f"{name}_speed" for name in names), *(f"{name}_accel" for name in names)]


def moment_labels(names: Sequence[str]) -> list[str]:
    """The columns of ``joint_moments.sto``: ``<coord>_moment``."""
    return [f"{name}_moment" for name in names]


def write_moments(
    folder: Path,
    moments: JointMoments,
    *,
    metadata: Mapping[str, str] | None = None,
    format: str = "sto",
) -> Path:
    """``joint_moments.sto``: ``<coord>_moment`` in N m."""
    return write_table(
        folder,
        *MOMENTS_TABLE,
        moments.time_s,
        moments.moment_n_m,
        moment_labels(moments.names),
        metadata=metadata,
        format=format,
    )


def write_muscle_results(
    folder: Path,
    time_s: np.ndarray,
    result: StaticOptimizationResult,
    passive_force_n: np.ndarray,
    *,
    metadata: Mapping[str, str] | None = None,
    format: str = "sto",
) -> list[Path]:
    """``muscle_forces.sto``, ``activations.sto``, ``passive_forces.sto`` (columns = muscles)."""
    names = list(result.muscle_names)
    values = (result.muscle_force_n, result.activation, passive_force_n)
    return [
        write_table(folder, stem, title, time_s, data, names, metadata=metadata, format=format)
        for (stem, title), data in zip(MUSCLE_TABLES, values, strict=True)
    ]


#: The tables of :func:`write_muscle_results`: (file stem, table name), in the order of
#: its values (muscle forces, activations, passive forces).
MUSCLE_TABLES = (
    ("muscle_forces", "Static Optimization forces (N)"),
    ("activations", "Static Optimization activations"),
    ("passive_forces", "Passive fiber forces along the tendon (N)"),
)


def _frame_status_columns(
    time_s: np.ndarray, result: StaticOptimizationResult
) -> dict[str, np.ndarray]:
    """The numeric columns of ``frame_status``, name -> array of n values (see below).

    The last column, ``muscles_at_upper_bound``, is :func:`_upper_bound_patterns`.
    """
    coords = list(result.coordinate_names)
    columns: dict[str, np.ndarray] = {
        "time": np.asarray(time_s, dtype=np.float64),
        "feasible": np.asarray(result.feasible, dtype=bool),
        "converged": np.asarray(result.converged, dtype=bool),
        "max_residual_n_m": np.asarray(result.max_residual_n_m, dtype=np.float64),
        "moment_deficit_n_m": np.abs(result.moment_deficit_n_m).max(axis=1),
    }
    for j, c in enumerate(coords):
        columns[f"moment_deficit_{c}_n_m"] = result.moment_deficit_n_m[:, j]
    for j, c in enumerate(coords):
        columns[f"reserve_{c}_n_m"] = result.reserve_n_m[:, j]
    return columns


def _upper_bound_bits(result: StaticOptimizationResult) -> np.ndarray:
    """Per frame, the muscles at their upper bound as the bits of an integer."""
    at_bound = np.asarray(result.at_upper_bound, dtype=bool)
    return at_bound.astype(np.int64) @ (np.int64(1) << np.arange(at_bound.shape[1]))


def _upper_bound_patterns(result: StaticOptimizationResult) -> tuple[list[str], np.ndarray]:
    """The distinct texts "a;b" of the muscles at their upper bound, and each frame's code."""
    return _patterns(_upper_bound_bits(result), result.muscle_names)


def _patterns(bits: np.ndarray, muscle_names: Sequence[str]) -> tuple[list[str], np.ndarray]:
    """The distinct texts of ``bits`` (:func:`_upper_bound_bits`), and each frame's code."""
    patterns, codes = np.unique(bits, return_inverse=True)
    names = np.array(muscle_names)
    texts = [";".join(names[(int(p) >> np.arange(names.size)) & 1 == 1]) for p in patterns]
    return texts, codes.reshape(-1)


def _csv_quote(text: str) -> str:
    if any(ch in text for ch in ',"\n\r'):
        return '"' + text.replace('"', '""') + '"'
    return text


def write_frame_status(
    folder: Path,
    time_s: np.ndarray,
    result: StaticOptimizationResult,
    *,
    metadata: Mapping[str, str] | None = None,
    format: str = "sto",
) -> Path:
    """``frame_status.csv``: per frame feasibility, convergence, residual, deficit, reserves,
    saturation.

    ``moment_deficit_n_m`` is the largest |deficit| over the coordinates (0 where the frame
    is feasible); the per-coordinate deficits follow as ``moment_deficit_<coord>_n_m``.
    With ``format="parquet"``: ``frame_status.parquet``, the same columns (booleans as
    booleans), ``metadata`` in the schema. Formatted in blocks of rows, no loop per frame.
    """
    if _check_format(format) == "parquet":
        columns = _frame_status_columns(time_s, result)
        texts, codes = _upper_bound_patterns(result)
        return _write_frame_status_parquet(Path(folder), columns, texts, codes, metadata)
    text = _frame_status_text(time_s, result, header=True)
    return write_atomically(
        Path(folder) / "frame_status.csv", lambda handle: handle.writelines(text)
    )


def _frame_status_text(
    time_s: np.ndarray, result: StaticOptimizationResult, *, header: bool
) -> Iterator[bytes]:
    """The rows of ``frame_status.csv`` for the frames of ``result`` (after the label line,
    with ``header``), in blocks of :data:`BLOCK_ROWS` rows (no loop per frame)."""
    columns = _frame_status_columns(time_s, result)
    if header:
        yield (",".join([*columns, "muscles_at_upper_bound"]) + "\n").encode("utf-8")
    # booleans and the muscle text as kernel columns: 0/1 and codes into the distinct texts
    texts, codes = _upper_bound_patterns(result)
    kinds = [*(KIND_BOOL if v.dtype == bool else KIND_FLOAT for v in columns.values()), KIND_CODE]
    values = [*columns.values(), codes]
    quoted = [_csv_quote(text) for text in texts]
    for start in range(0, values[0].size, BLOCK_ROWS):
        rows = slice(start, start + BLOCK_ROWS)
        yield format_rows(values, rows, ",", kinds=kinds, codes=quoted)


def _write_frame_status_parquet(
    folder: Path,
    columns: Mapping[str, np.ndarray],
    texts: list[str],
    codes: np.ndarray,
    metadata: Mapping[str, str] | None,
) -> Path:
    """``frame_status.parquet``: the CSV's columns; the muscle text dictionary-encoded."""
    parquet = require_pyarrow()
    import pyarrow as pa

    fields = check_metadata(metadata)
    table_columns: dict[str, Any] = dict(columns)
    table_columns["muscles_at_upper_bound"] = pa.DictionaryArray.from_arrays(
        pa.array(codes.astype(np.int32)), pa.array(texts, type=pa.string())
    )
    table = pa.table(table_columns, metadata={k.encode(): v.encode() for k, v in fields.items()})
    return write_atomically(
        folder / "frame_status.parquet",
        lambda handle: parquet.write_table(
            table, handle, use_dictionary=["muscles_at_upper_bound"]
        ),
    )


class FrameStatusStream:
    """``frame_status.csv`` (or ``.parquet``) of a case written block by block.

    The CSV's bytes are those of :func:`write_frame_status` on the whole case. The Parquet
    file's dictionary of muscle texts must be the whole case's (the distinct patterns,
    sorted, as :func:`write_frame_status` writes it), known only after the last block: the
    blocks' other columns go to a temporary Parquet file beside it (one row group per
    block), each frame's pattern is kept (8 bytes), and :meth:`close` writes the file row
    group by row group with the dictionary column added.
    """

    def __init__(
        self,
        folder: Path,
        time_s: np.ndarray,
        *,
        metadata: Mapping[str, str] | None = None,
        format: str = "sto",
    ) -> None:
        self.folder, self.time_s = Path(folder), np.asarray(time_s, dtype=np.float64)
        self.format, self.metadata = _check_format(format), metadata
        self._bits = np.empty(self.time_s.size if format == "parquet" else 0, dtype=np.int64)
        self._names: tuple[str, ...] = ()
        self._columns: Any = None  # the temporary Parquet writer of the other columns
        self.path = self.folder / f"frame_status.{'csv' if format == 'sto' else 'parquet'}"
        self._scratch = self.folder / ".frame_status.columns.parquet"
        self._handle: IO[bytes] = open(  # noqa: SIM115
            self.path if format == "sto" else self._scratch, "xb", buffering=1 << 20
        )

    def append(self, rows: slice, result: StaticOptimizationResult) -> None:
        """The rows of frames ``rows`` (consecutive), ``result`` their solve."""
        time_s = self.time_s[rows]
        if self.format == "sto":
            header = rows.start == 0
            self._handle.writelines(_frame_status_text(time_s, result, header=header))
            return
        import pyarrow as pa

        self._names = result.muscle_names
        self._bits[rows] = _upper_bound_bits(result)
        table = pa.table(_frame_status_columns(time_s, result))
        if self._columns is None:
            self._columns = require_pyarrow().ParquetWriter(self._handle, table.schema)
        self._columns.write_table(table)

    def close(self) -> Path:
        """Finish the file; returns its path."""
        if self._columns is not None:
            self._columns.close()
            self._handle.close()
            self._write_parquet()
            return self.path
        self._handle.flush()
        os.fsync(self._handle.fileno())
        self._handle.close()
        return self.path

    def _write_parquet(self) -> None:
        parquet = require_pyarrow()
        import pyarrow as pa

        texts, codes = _patterns(self._bits, self._names)
        dictionary = pa.array(texts, type=pa.string())
        scratch = parquet.ParquetFile(self._scratch)
        fields = check_metadata(self.metadata)
        schema = scratch.schema_arrow.append(
            pa.field("muscles_at_upper_bound", pa.dictionary(pa.int32(), pa.string()))
        ).with_metadata({k.encode(): v.encode() for k, v in fields.items()})
        start = 0
        with open(self.path, "xb", buffering=1 << 20) as handle:
            writer = parquet.ParquetWriter(
                handle, schema, use_dictionary=["muscles_at_upper_bound"]
            )
            for group in range(scratch.num_row_groups):
                table = scratch.read_row_group(group)
                block = codes[start : start + table.num_rows].astype(np.int32)
                start += table.num_rows
                column = pa.DictionaryArray.from_arrays(pa.array(block), dictionary)
                table = table.append_column(schema.field("muscles_at_upper_bound"), column)
                writer.write_table(table.replace_schema_metadata(schema.metadata))
            writer.close()
            handle.flush()
            os.fsync(handle.fileno())
        self._scratch.unlink()

    def abort(self) -> None:
        """Close the file without finishing it (its folder is discarded)."""
        if not self._handle.closed:
            self._handle.close()
