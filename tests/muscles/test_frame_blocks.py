"""Compiled kernels over frame blocks on threads: bitwise one pass; errors reach the caller."""

from __future__ import annotations

import time

import numpy as np
import pytest

from armrecruit import _blocks
from armrecruit.muscles.arm26_surrogate import Arm26SurrogateGeometry


@pytest.fixture
def four_blocks(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(_blocks, "PARALLEL_MIN_FRAMES", 1000)
    monkeypatch.setattr(_blocks.os, "sched_getaffinity", lambda pid: set(range(4)), raising=False)


def test_blocks_cover_every_frame_once(four_blocks: None) -> None:
    seen = np.zeros(4321, dtype=int)
    calls = []

    def run(rows: slice) -> None:
        calls.append(rows)
        seen[rows] += 1

    _blocks.run_in_frame_blocks(run, seen.size)
    assert len(calls) == 4
    assert (seen == 1).all()
    assert _blocks.frame_workers(999) == 1


def test_an_error_in_a_thread_reaches_the_caller(four_blocks: None) -> None:
    def run(rows: slice) -> None:
        if rows.start > 0:
            raise ValueError("block failed")

    with pytest.raises(ValueError, match="block failed"):
        _blocks.run_in_frame_blocks(run, 4000)


def test_surrogate_geometry_in_blocks_equals_one_pass(monkeypatch: pytest.MonkeyPatch) -> None:
    geometry = Arm26SurrogateGeometry.from_package_data()
    rng = np.random.default_rng(0)
    n = 9_001
    q = np.column_stack([rng.uniform(-0.5, 1.5, n), rng.uniform(0.0, 2.2, n)])
    qd = rng.uniform(-3.0, 3.0, (n, 2))
    one = geometry.evaluate(q, qd)
    monkeypatch.setattr(_blocks, "PARALLEL_MIN_FRAMES", 1000)
    monkeypatch.setattr(_blocks.os, "sched_getaffinity", lambda pid: set(range(4)), raising=False)
    blocks = geometry.evaluate(q, qd)
    for name in ("length_m", "lengthening_speed_m_s", "moment_arm_m"):
        assert getattr(one, name).tobytes() == getattr(blocks, name).tobytes(), name


def test_queued_blocks_cover_every_frame_once_and_stop_at_an_error(
    four_blocks: None,
) -> None:
    """More blocks than threads (the solver's queue): each frame once; after an error no
    new block starts, and the error reaches the caller."""
    seen = np.zeros(40_000, dtype=int)
    calls: list[slice] = []

    def run(rows: slice) -> None:
        calls.append(rows)
        seen[rows] += 1

    _blocks.run_in_frame_blocks(run, seen.size, min_frames=1000, blocks_per_worker=8)
    assert len(calls) == 32 and (seen == 1).all()

    started: list[slice] = []

    def fail_first(rows: slice) -> None:
        started.append(rows)
        if rows.start == 0:
            raise ValueError("block failed")
        time.sleep(0.02)  # the others are slow: the error lands long before the queue empties

    with pytest.raises(ValueError, match="block failed"):
        _blocks.run_in_frame_blocks(fail_first, seen.size, min_frames=1000, blocks_per_worker=8)
    assert len(started) < 32


@pytest.mark.parametrize(
    ("n", "count"),
    [(4_500, 4), (7_999, 4), (8_000, 8), (11_000, 8), (40_000, 32), (1_000_000, 32)],
)
def test_every_thread_gets_as_many_queued_blocks(four_blocks: None, n: int, count: int) -> None:
    """Equal threads finish together: the number of blocks is a multiple of the threads
    (4 here), each block at least min_frames long (at most 8 per thread), sizes within a
    frame of each other."""
    calls: list[slice] = []
    _blocks.run_in_frame_blocks(calls.append, n, min_frames=1000, blocks_per_worker=8)
    sizes = sorted(rows.stop - rows.start for rows in calls)
    assert len(sizes) == count and sum(sizes) == n
    assert sizes[0] >= 1000 and sizes[-1] - sizes[0] <= 1
