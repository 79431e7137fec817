"""``analyze --no-report`` on a long motion streams its files block by block
(:func:`armrecruit.export.analyze_to_files`, issue 14 "Big files"): every text file is byte
for byte the in-memory path's (:func:`armrecruit.export.write_analysis`), a Parquet table
reads back to the same values, schema and metadata, the terminal lines, warnings and exit
code are the same, and a failure leaves no output. The motion here is short, with a small
block size, so the blocks' boundaries fall everywhere that matters.
"""

from __future__ import annotations

import os
import warnings
from pathlib import Path

import numpy as np
import pytest

import armrecruit.export as export
import armrecruit.pipeline as pipeline
import armrecruit.solve as solve
from armrecruit.cli import main
from armrecruit.errors import RangeWarning
from armrecruit.io.storage_write import write_storage
from armrecruit.settings import AnalysisSettings

N_FRAMES = 3_001
BLOCK = 700  # 4 full blocks and a short one
HEAVY_KG = 25.0  # the paper's muscles cannot hold it at the extended elbow


def _motion(folder: Path, *, elbow_offset_rad: float = 0.0) -> Path:
    """Reaching at 1 kHz (shoulder +-17 deg, elbow 6..86 deg) as a ``.sto`` file."""
    time_s = np.arange(N_FRAMES) / 1000.0
    angles = np.column_stack(
        [
            0.3 * np.sin(2 * np.pi * 0.2 * time_s),
            0.8 + elbow_offset_rad + 0.7 * np.sin(2 * np.pi * 0.5 * time_s),
        ]
    )
    path = folder / "motion.sto"
    names = ["r_shoulder_elev", "r_elbow_flex"]
    write_storage(path, "Coordinates", time_s, angles, names, in_degrees=False)
    return path


def _files(folder: Path) -> dict[str, bytes]:
    return {
        p.relative_to(folder).as_posix(): p.read_bytes()
        for p in sorted(folder.rglob("*"))
        if p.is_file()
    }


def _in_memory(motion: Path, out: Path, fmt: str = "sto", **options) -> None:
    result = pipeline.analyze(motion, **options)
    export.write_analysis(result, out, inputs=[motion], report=False, format=fmt)


def _streamed(motion: Path, out: Path, fmt: str = "sto", **options):
    return export.analyze_to_files(
        motion,
        out,
        inputs=[motion],
        format=fmt,
        stream_above_frames=0,
        block_frames=BLOCK,
        **options,
    )


@pytest.fixture(scope="module")
def motion(tmp_path_factory) -> Path:
    return _motion(tmp_path_factory.mktemp("motion"))


@pytest.fixture
def blocks_seen(monkeypatch) -> list[int]:
    """The frames of every solve of a run: one of every frame (the in-memory path), or one
    per block (streamed)."""
    seen: list[int] = []
    original = pipeline.solve_cases

    def spy(arm, kinematics, *args, **kwargs):
        seen.append(kinematics.time_s.size)
        return original(arm, kinematics, *args, **kwargs)

    monkeypatch.setattr(pipeline, "solve_cases", spy)
    return seen


@pytest.mark.parametrize(
    ("model", "settings", "loads"),
    [
        ("paper", AnalysisSettings(), (0.0, HEAVY_KG)),
        ("paper", AnalysisSettings(passive=False), (2.0, 5.0)),
        ("paper", AnalysisSettings(reserves_n_m=50.0), (HEAVY_KG,)),
        ("arm26", AnalysisSettings(), (0.0, 5.0)),
        ("arm26", AnalysisSettings(passive=False, reserves_n_m=10.0), (2.0, HEAVY_KG)),
    ],
)
def test_text_files_are_the_in_memory_bytes(motion, tmp_path, blocks_seen, model, settings, loads):
    options = {"model": model, "settings": settings, "loads_kg": loads}
    _in_memory(motion, tmp_path / "memory", **options)
    blocks_seen.clear()
    totals = _streamed(motion, tmp_path / "stream", **options)
    assert blocks_seen == [BLOCK] * 4 + [N_FRAMES - 4 * BLOCK]
    memory, stream = _files(tmp_path / "memory"), _files(tmp_path / "stream")
    assert list(stream) == list(memory)
    for name in memory:
        assert stream[name] == memory[name], name
    result = pipeline.analyze(motion, **options)
    assert totals.status_text() == result.status_text()
    assert totals.summary_rows() == result.summary_rows()


def test_the_infeasible_case_is_flagged(motion, tmp_path):
    totals = _streamed(motion, tmp_path / "out", loads_kg=(0.0, HEAVY_KG))
    assert totals.cases[0].infeasible.count == 0
    assert 0 < totals.cases[1].infeasible.count < N_FRAMES
    assert "infeasible frames" in totals.status_text()


def test_parquet_reads_back_the_same(motion, tmp_path):
    import pyarrow.parquet as pq

    from armrecruit.io.tables import read_sto

    options = {"model": "paper", "loads_kg": (2.0, HEAVY_KG)}
    _in_memory(motion, tmp_path / "memory", "parquet", **options)
    _streamed(motion, tmp_path / "stream", "parquet", **options)
    memory, stream = _files(tmp_path / "memory"), _files(tmp_path / "stream")
    assert list(stream) == list(memory)
    for name in memory:
        if not name.endswith(".parquet"):
            assert stream[name] == memory[name], name
            continue
        ours, theirs = (
            pq.read_table(tmp_path / "stream" / name),
            pq.read_table(tmp_path / "memory" / name),
        )
        assert ours.schema.equals(theirs.schema, check_metadata=True), name
        assert ours.equals(theirs), name
        if "frame_status" not in name:
            back, expected = (
                read_sto(tmp_path / "stream" / name),
                read_sto(tmp_path / "memory" / name),
            )
            assert back.equals(expected) and back.attrs == expected.attrs, name
    forces = pq.ParquetFile(tmp_path / "stream" / "load_2kg" / "muscle_forces.parquet")
    assert forces.metadata.num_row_groups == 5


def _cli(args: list[str], capsys) -> tuple[int, str, str]:
    code = main(args)
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def test_the_cli_streams_with_the_same_lines_and_exit_code(
    motion, tmp_path, capsys, monkeypatch, blocks_seen
):
    args = ["analyze", str(motion), "--load-kg", "0", str(HEAVY_KG), "--no-report"]
    memory = _cli([*args, "--out", str(tmp_path / "memory")], capsys)
    assert blocks_seen == [N_FRAMES]  # below the threshold: the in-memory path
    blocks_seen.clear()
    monkeypatch.setattr(solve, "STACKED_MAX_FRAMES", 1000)
    monkeypatch.setattr(export, "STREAM_BLOCK_FRAMES", BLOCK)
    stream = _cli([*args, "--out", str(tmp_path / "stream")], capsys)
    assert blocks_seen == [BLOCK] * 4 + [N_FRAMES - 4 * BLOCK]
    assert memory[0] == stream[0] == 1
    assert stream[1] == memory[1].replace("memory", "stream")
    assert stream[2] == memory[2] and "infeasible frames" in stream[2]
    assert _files(tmp_path / "stream") == _files(tmp_path / "memory")


def test_a_range_warning_is_the_whole_motions(tmp_path, capsys, monkeypatch, blocks_seen):
    """Elbow angles past 130 deg in some blocks: the whole motion is solved at once, so
    the one warning names its frames, exactly as the in-memory run's."""
    motion = _motion(tmp_path, elbow_offset_rad=1.0)
    args = ["analyze", str(motion), "--no-report"]
    memory = _cli([*args, "--out", str(tmp_path / "memory")], capsys)
    assert "warning: expected elbow angles within 0..130 deg" in memory[2]
    blocks_seen.clear()
    monkeypatch.setattr(solve, "STACKED_MAX_FRAMES", 1000)
    monkeypatch.setattr(export, "STREAM_BLOCK_FRAMES", BLOCK)
    stream = _cli([*args, "--out", str(tmp_path / "stream")], capsys)
    assert blocks_seen[0] == BLOCK and blocks_seen[-1] == N_FRAMES  # tried, then whole
    assert stream[0] == memory[0] and stream[2] == memory[2]
    assert _files(tmp_path / "stream") == _files(tmp_path / "memory")


def test_python_warnings_are_those_of_analyze(tmp_path):
    motion = _motion(tmp_path, elbow_offset_rad=1.0)
    with warnings.catch_warnings(record=True) as memory:
        warnings.simplefilter("always")
        pipeline.analyze(motion)
    with warnings.catch_warnings(record=True) as stream:
        warnings.simplefilter("always")
        _streamed(motion, tmp_path / "out")
    assert [str(w.message) for w in stream] == [str(w.message) for w in memory]
    assert any(issubclass(w.category, RangeWarning) for w in stream)


class _Stop(Exception):
    pass


@pytest.mark.parametrize("error", [_Stop, KeyboardInterrupt])
def test_a_failure_midway_leaves_the_previous_output(motion, tmp_path, monkeypatch, error):
    out = tmp_path / "out"
    _streamed(motion, out, loads_kg=(1.0,))
    before = _files(out)
    original = export.AnalysisFileStream.append_case
    calls = []

    def fail_third(self, index, rows, case):  # the writer threads append case by case
        calls.append(rows)
        if len(calls) == 3:
            raise error
        return original(self, index, rows, case)

    monkeypatch.setattr(export.AnalysisFileStream, "append_case", fail_third)
    with pytest.raises(error):
        _streamed(motion, out, loads_kg=(2.0, 3.0))
    assert _files(out) == before
    assert sorted(os.listdir(tmp_path)) == ["out"]  # no staging folder left behind


def test_a_short_motion_keeps_the_in_memory_path(motion, tmp_path, blocks_seen):
    export.analyze_to_files(motion, tmp_path / "out", inputs=[motion], loads_kg=(2.0,))
    assert blocks_seen == [N_FRAMES]


def test_an_interrupt_during_a_solve_leaves_the_previous_output(motion, tmp_path, monkeypatch):
    """Ctrl-C while a block is solved (the writer thread busy with the one before)."""
    out = tmp_path / "out"
    _streamed(motion, out, loads_kg=(1.0,))
    before = _files(out)
    original = pipeline.solve_cases
    calls = []

    def interrupt_third(*args, **kwargs):
        calls.append(1)
        if len(calls) == 3:
            raise KeyboardInterrupt
        return original(*args, **kwargs)

    monkeypatch.setattr(pipeline, "solve_cases", interrupt_third)
    with pytest.raises(KeyboardInterrupt):
        _streamed(motion, out, loads_kg=(2.0, 3.0))
    assert _files(out) == before
    assert sorted(os.listdir(tmp_path)) == ["out"]


@pytest.mark.parametrize(
    ("fmt", "loads_kg", "threads"),
    [("sto", (1.0, 2.0), 2), ("sto", (1.0,), 1), ("parquet", (1.0, 2.0), 1)],
)
def test_text_cases_are_written_on_two_threads_parquet_on_one(
    motion, tmp_path, monkeypatch, fmt, loads_kg, threads
):
    """Text formatting is CPU-bound (two writer threads, one case each); Parquet keeps one
    writer so that two cases' Arrow buffers are never held at once (the 600 MB bar)."""
    import threading

    seen: dict[int, set[str]] = {}
    original = export.AnalysisFileStream.append_case

    def spy(self, index, rows, case):
        assert self.writer_threads == threads
        seen.setdefault(index, set()).add(threading.current_thread().name)
        return original(self, index, rows, case)

    monkeypatch.setattr(export.AnalysisFileStream, "append_case", spy)
    _streamed(motion, tmp_path / "out", fmt, loads_kg=loads_kg)
    names = set().union(*seen.values())
    assert len(seen) == len(loads_kg)
    assert all(name.startswith("armrecruit-writer") for name in names)
    assert len(names) <= threads
