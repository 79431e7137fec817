"""Frame blocks on threads for compiled kernels that release the GIL (``nogil``).

Frames are independent in these kernels, so running blocks of frames side by side gives
bitwise the answer of one pass; threads cost no compile time, unlike numba's
``parallel=True``. A motion shorter than :data:`PARALLEL_MIN_FRAMES` frames runs in one
call on the calling thread (no views, no threads).
"""

from __future__ import annotations

import itertools
import os
import threading
from collections.abc import Callable

import numpy as np

__all__ = ["PARALLEL_MIN_FRAMES", "frame_workers", "run_in_frame_blocks"]

#: Frames per thread at least; fewer frames run in one call.
PARALLEL_MIN_FRAMES = 20_000


def frame_workers(n: int, min_frames: int | None = None) -> int:
    """Threads for ``n`` frames: one below ``min_frames`` (default
    :data:`PARALLEL_MIN_FRAMES`) frames per thread, else the usable cores."""
    if min_frames is None:
        min_frames = PARALLEL_MIN_FRAMES
    if n < min_frames:
        return 1
    try:
        cores = len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        cores = os.cpu_count() or 1
    return max(1, min(cores, n // min_frames))


def run_in_frame_blocks(
    run: Callable[[slice], None],
    n: int,
    *,
    min_frames: int | None = None,
    blocks_per_worker: int = 1,
) -> None:
    """Call ``run(rows)`` on contiguous blocks covering ``0..n``, on
    :func:`frame_workers` ``(n, min_frames)`` threads (the calling thread among them).

    One thread: a single call ``run(slice(0, n))``. Otherwise the blocks (one per thread,
    or up to ``blocks_per_worker`` per thread, each of at least ``min_frames`` frames; the
    same number for every thread, so that equal threads finish together: 100,000 frames in
    five blocks of 20,000 left one of two threads a third block, 20 % longer) are taken in
    turn from a queue, so that a thread the OS holds back (a busy machine) leaves its share
    to the others instead of making them wait at the end. Returns when all are
    done; the first error of any block is raised after every thread has stopped (no block
    is started after an error).
    """
    workers = frame_workers(n, min_frames)
    if workers == 1:
        run(slice(0, n))
        return
    smallest = PARALLEL_MIN_FRAMES if min_frames is None else min_frames
    count = workers * max(1, min(blocks_per_worker, n // (smallest * workers)))
    edges = np.linspace(0, n, count + 1).astype(int)
    blocks = iter([slice(int(lo), int(hi)) for lo, hi in itertools.pairwise(edges)])
    lock = threading.Lock()
    errors: list[BaseException] = []

    def work() -> None:
        while True:
            with lock:
                rows = None if errors else next(blocks, None)
            if rows is None:
                return
            try:
                run(rows)
            except BaseException as error:
                with lock:
                    errors.append(error)
                return

    threads = [threading.Thread(target=work) for _ in range(workers - 1)]
    for thread in threads:
        thread.start()
    try:
        work()
    finally:
        for thread in threads:
            thread.join()
    if errors:
        raise errors[0]
