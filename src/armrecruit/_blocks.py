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


def run_in_frame_blocks(run: Callable[[slice], None], n: int) -> None:
    """Call ``run(rows)`` on :func:`frame_workers` contiguous blocks covering ``0..n``.

    The first block runs on the calling thread, the others on one thread each; returns
    when all are done, re-raising the first block's error (a thread's error is raised
    after the join).
    """
    edges = np.linspace(0, n, frame_workers(n) + 1).astype(int)
    blocks = [slice(int(lo), int(hi)) for lo, hi in itertools.pairwise(edges)]
    errors: list[BaseException] = []

    def guarded(rows: slice) -> None:
        try:
            run(rows)
        except BaseException as error:
            errors.append(error)

    threads = [threading.Thread(target=guarded, args=(rows,)) for rows in blocks[1:]]
    for thread in threads:
        thread.start()
    try:
        run(blocks[0])
    finally:
        for thread in threads:
            thread.join()
    if errors:
        raise errors[0]
