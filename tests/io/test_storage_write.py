"""The fast writers: exact round trip, provenance headers OpenSim loads, Parquet, CSV, modes."""

from __future__ import annotations

import csv
import os
import sys
from pathlib import Path

import numpy as np
import pytest

from armrecruit.errors import InputError, OptionalDependencyError
from armrecruit.io import results, storage_write
from armrecruit.io.results import write_csv, write_frame_status, write_muscle_results
from armrecruit.io.storage import read_storage
from armrecruit.io.storage_write import BLOCK_ROWS, write_storage, write_storage_parquet

METADATA = {
    "armrecruit_version": "0.1.0",
    "model": "arm26 (built-in preset)",
    "load_kg": "2",
    "settings": "passive: true, min_activation: 0.01, exponent: 2",
    "source": "/data/my trial/elbow.mot",
}


def _awkward_values(n: int, m: int) -> np.ndarray:
    """Doubles whose shortest text is long, short, tiny, huge, negative, subnormal, zero."""
    rng = np.random.default_rng(7)
    values = rng.standard_normal((n, m)) * 10.0 ** rng.integers(-300, 300, size=(n, m))
    values.flat[:6] = [0.0, -0.0, 5e-324, 1.7976931348623157e308, 0.1, 1 / 3]
    return values


def test_round_trip_is_exact_across_blocks(tmp_path: Path) -> None:
    n = 2 * BLOCK_ROWS + 3  # three blocks, the last one short
    time_s = np.arange(n) / 1000.0
    data = _awkward_values(n, 3)
    path = write_storage(tmp_path / "x.sto", "x", time_s, data, ["a", "b", "c"], in_degrees=True)
    table = read_storage(path)
    np.testing.assert_array_equal(table.time_s, time_s)
    np.testing.assert_array_equal(table.data, data)  # bit-exact, -0.0 and subnormals included
    assert np.signbit(table.data.flat[1])
    assert table.header["nRows"] == str(n) and table.in_degrees is True


def test_metadata_lines_follow_the_format_fields(tmp_path: Path) -> None:
    path = write_storage(
        tmp_path / "m.sto",
        "M",
        [0.0, 1.0],
        [[1.0], [2.0]],
        ["q"],
        in_degrees=False,
        metadata=METADATA,
    )
    lines = path.read_text().splitlines()
    assert lines[:5] == ["M", "version=1", "nRows=2", "nColumns=2", "inDegrees=no"]
    assert lines[5:10] == [f"{k}={v}" for k, v in METADATA.items()]
    assert lines[10:12] == ["endheader", "time\tq"]
    assert read_storage(path).header == {
        "version": "1",
        "nRows": "2",
        "nColumns": "2",
        "inDegrees": "no",
        **METADATA,
    }


@pytest.mark.parametrize(
    ("metadata", "fragment"),
    [
        ({"settings": "passive=true"}, "without '='"),
        ({"model": "two\nlines"}, "without '='"),
        ({"nRows": "3"}, "other than the format's own"),
        ({"InDegrees": "yes"}, "other than the format's own"),
        ({"my key": "x"}, "metadata keys made of letters"),
        ({"": "x"}, "metadata keys made of letters"),
    ],
)
def test_bad_metadata_is_refused_and_nothing_written(
    tmp_path: Path, metadata: dict[str, str], fragment: str
) -> None:
    with pytest.raises(InputError, match=fragment) as excinfo:
        write_storage(
            tmp_path / "m.sto", "M", [0.0], [[1.0]], ["q"], in_degrees=False, metadata=metadata
        )
    assert "\n" not in str(excinfo.value) and "; fix: " in str(excinfo.value)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.opensim
def test_opensim_loads_the_provenance_header(tmp_path: Path, opensim_quiet) -> None:
    opensim = opensim_quiet
    time_s = np.linspace(0.0, 1.0, 11)
    data = np.column_stack([np.sin(time_s), np.cos(time_s) / 7.0])
    path = write_storage(
        tmp_path / "p.sto",
        "Static Optimization forces (N)",
        time_s,
        data,
        ["BIClong", "BRA"],
        in_degrees=False,
        metadata=METADATA,
    )
    storage = opensim.Storage(str(path))
    assert storage.getSize() == 11 and storage.getName() == "Static Optimization forces (N)"
    column = opensim.ArrayDouble()
    storage.getDataColumn("BRA", column)
    np.testing.assert_array_equal([column.get(i) for i in range(11)], data[:, 1])
    table = opensim.TimeSeriesTable(str(path))
    np.testing.assert_array_equal(table.getMatrix().to_numpy(), data)
    for key, value in METADATA.items():
        assert table.getTableMetaDataAsString(key) == value


def test_files_get_the_umask_mode_not_0600(tmp_path: Path) -> None:
    old = os.umask(0o002)
    try:
        path = write_storage(tmp_path / "u.sto", "u", [0.0], [[1.0]], ["q"], in_degrees=False)
    finally:
        os.umask(old)
    assert path.stat().st_mode & 0o777 == 0o664


def test_a_failed_write_leaves_no_file(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    def full(*args: object) -> str:
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(storage_write, "format_rows", full)
    with pytest.raises(OSError, match="No space"):
        write_storage(tmp_path / "f.sto", "f", [0.0], [[1.0]], ["q"], in_degrees=False)
    assert list(tmp_path.iterdir()) == []


def test_parquet_holds_the_same_table_and_header(tmp_path: Path) -> None:
    pq = pytest.importorskip("pyarrow.parquet")
    time_s = np.arange(5) / 10.0
    data = _awkward_values(5, 2)
    path = write_storage_parquet(
        tmp_path / "x.parquet", "X", time_s, data, ["a", "b"], in_degrees=False, metadata=METADATA
    )
    table = pq.read_table(path)
    assert table.column_names == ["time", "a", "b"]
    np.testing.assert_array_equal(table.column("b").to_numpy(), data[:, 1])
    header = {k.decode(): v.decode() for k, v in table.schema.metadata.items()}
    assert header == {
        "name": "X",
        "version": "1",
        "nRows": "5",
        "nColumns": "3",
        "inDegrees": "no",
        **METADATA,
    }


def test_parquet_without_pyarrow_says_which_extra(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setitem(sys.modules, "pyarrow.parquet", None)  # import fails
    with pytest.raises(OptionalDependencyError, match=r"armrecruit\[parquet\]") as excinfo:
        write_storage_parquet(tmp_path / "x.parquet", "X", [0.0], [[1.0]], ["a"], in_degrees=False)
    assert "\n" not in str(excinfo.value)
    assert list(tmp_path.iterdir()) == []


# ------------------------------------------------------------------ result writers
@pytest.fixture(scope="module")
def case():
    from armrecruit.pipeline import analyze

    return analyze(loads_kg=[30.0]).cases[0]  # 30 kg: muscles saturate, frames infeasible


def _old_frame_status_rows(time_s, result) -> tuple[list[str], list[dict]]:
    """The rows the per-frame writer used to build (the reference for the fast one)."""
    coords = list(result.coordinate_names)
    columns = [
        "time",
        "feasible",
        "converged",
        "max_residual_n_m",
        "moment_deficit_n_m",
        *(f"moment_deficit_{c}_n_m" for c in coords),
        *(f"reserve_{c}_n_m" for c in coords),
        "muscles_at_upper_bound",
    ]
    names = np.array(result.muscle_names)
    rows = []
    for frame, time in enumerate(time_s):
        row = {
            "time": float(time),
            "feasible": bool(result.feasible[frame]),
            "converged": bool(result.converged[frame]),
            "max_residual_n_m": float(result.max_residual_n_m[frame]),
            "moment_deficit_n_m": float(np.abs(result.moment_deficit_n_m[frame]).max()),
            "muscles_at_upper_bound": ";".join(names[result.at_upper_bound[frame]]),
        }
        for j, c in enumerate(coords):
            row[f"moment_deficit_{c}_n_m"] = float(result.moment_deficit_n_m[frame, j])
            row[f"reserve_{c}_n_m"] = float(result.reserve_n_m[frame, j])
        rows.append(row)
    return columns, rows


def test_frame_status_csv_says_what_the_per_frame_writer_said(tmp_path: Path, case) -> None:
    assert case.optimization.at_upper_bound.any()  # the muscle column is exercised
    fast = write_frame_status(tmp_path, case.time_s, case.optimization)
    columns, rows = _old_frame_status_rows(case.time_s, case.optimization)
    slow = write_csv(tmp_path / "old.csv", columns, rows)
    with fast.open() as a, slow.open() as b:
        new, old = list(csv.reader(a)), list(csv.reader(b))
    assert new[0] == old[0] == columns and len(new) == len(old) == case.time_s.size + 1
    texts = {"feasible", "converged", "muscles_at_upper_bound"}
    for new_row, old_row in zip(new[1:], old[1:], strict=True):
        for name, x, y in zip(columns, new_row, old_row, strict=True):
            assert x == y if name in texts else float(x) == float(y), (name, x, y)
    assert {row[-1] for row in new[1:]} >= {"", "BIClong;BICshort"}


def test_float_text_is_percent_17g_and_reads_back_exactly() -> None:
    rng = np.random.default_rng(11)
    values = rng.standard_normal(20_000) * 10.0 ** rng.integers(-280, 280, size=20_000)
    values[:9] = [0.0, -0.0, 1e16, 1e17, 9.999999999999999e16, 1e-4, 1e-5, 2.0**53, 1 / 3]
    values[9:11] = [1e280, -1e-280]  # the kernel's range ends
    kernel = storage_write.format_rows([values], slice(None), ",").decode().splitlines()
    assert kernel == [f"{v:.17g}" for v in values]
    assert [float(line) for line in kernel] == values.tolist()
    outside = np.array([1e300, -1e-310, 5e-324, 1.5])  # formatted by Python instead
    lines = storage_write.format_rows([outside], slice(None), ",").decode().splitlines()
    assert lines == [f"{v:.17g}" for v in outside]


def test_frame_status_parquet_has_the_same_columns(tmp_path: Path, case) -> None:
    pq = pytest.importorskip("pyarrow.parquet")
    path = write_frame_status(
        tmp_path, case.time_s, case.optimization, format="parquet", metadata={"load_kg": "30"}
    )
    assert path.name == "frame_status.parquet"
    table = pq.read_table(path)
    columns, rows = _old_frame_status_rows(case.time_s, case.optimization)
    assert table.column_names == columns
    assert table.column("muscles_at_upper_bound").to_pylist() == [
        r["muscles_at_upper_bound"] for r in rows
    ]
    assert table.column("feasible").to_pylist() == [r["feasible"] for r in rows]
    assert table.schema.metadata[b"load_kg"] == b"30"


def test_result_writers_pass_metadata_and_format(tmp_path: Path, case) -> None:
    sto = write_muscle_results(
        tmp_path, case.time_s, case.optimization, case.capacity.passive_force_n, metadata=METADATA
    )
    assert [p.name for p in sto] == ["muscle_forces.sto", "activations.sto", "passive_forces.sto"]
    assert read_storage(sto[0]).header["model"] == METADATA["model"]
    np.testing.assert_array_equal(read_storage(sto[1]).data, case.optimization.activation)
    with pytest.raises(InputError, match="expected format 'sto' or 'parquet'"):
        results.write_moments(tmp_path, case.moments, format="csv")


def test_provenance_metadata_of_an_analysis_is_a_valid_header(tmp_path: Path) -> None:
    import doctest

    from armrecruit import __version__
    from armrecruit.pipeline import AnalysisSettings

    fields = results.provenance_metadata(
        model="arm26", load_kg=2.0, settings=AnalysisSettings(lowpass_hz=6.0), source="a b.mot"
    )
    assert fields["armrecruit_version"] == __version__ and fields["load_kg"] == "2"
    assert fields["settings"].startswith("passive: true, ideal_muscles: false, min_activation: 0")
    assert "lowpass_hz: 6.0" in fields["settings"] and "reserves_n_m: none" in fields["settings"]
    path = write_storage(
        tmp_path / "p.sto", "p", [0.0], [[1.0]], ["q"], in_degrees=False, metadata=fields
    )
    assert {k: read_storage(path).header[k] for k in fields} == fields
    finder = doctest.DocTestFinder().find(results.provenance_metadata)
    runner = doctest.DocTestRunner()
    for test in finder:
        runner.run(test)
    assert runner.summarize(verbose=False).failed == 0 and runner.tries >= 3


def test_copy_storage_writes_what_write_storage_writes(tmp_path):
    """Another header over the same rows: byte for byte the file ``write_storage`` writes."""
    from armrecruit.io.storage_write import copy_storage

    rng = np.random.default_rng(3)
    time_s = np.arange(5_000) / 100.0
    data = rng.standard_normal((5_000, 3)) * 10.0 ** rng.integers(-8, 8, (5_000, 3))
    labels = ["a", "b_speed", "c"]
    first = write_storage(
        tmp_path / "first.sto",
        "Kinematics",
        time_s,
        data,
        labels,
        in_degrees=False,
        metadata={"model": "paper", "load_kg": "2"},
    )
    expected = write_storage(
        tmp_path / "expected.sto",
        "Other name",
        time_s,
        data,
        labels,
        in_degrees=True,
        metadata={"model": "paper", "load_kg": "5", "source": "x.mot"},
    ).read_bytes()
    copied = copy_storage(
        first,
        tmp_path / "copied.sto",
        "Other name",
        labels,
        in_degrees=True,
        metadata={"model": "paper", "load_kg": "5", "source": "x.mot"},
    )
    assert copied.read_bytes() == expected
    with pytest.raises(InputError, match="written by armrecruit"):
        copy_storage(first, tmp_path / "bad.sto", "K", ["a", "b", "c"], in_degrees=False)
    assert not (tmp_path / "bad.sto").exists()
