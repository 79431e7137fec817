"""The p = 2 solver kernel of another commit against this tree's, side by side in one process.

Run: ``python benchmarks/bench_solver_ab.py [REV] [--pairs N]`` (default ``REV`` = ``HEAD``,
run from a clone). On a shared machine whose speed drifts between runs, figures of two
separate runs cannot tell a 10 % change from the drift; here both kernels run in the same
process, alternating, on the same 10^6 frames of ``bench_solver.make_instances``.

``REV``'s ``optimization/_kernels.py`` is written to a temporary folder and imported as a
module of its own (numba compiles it there; the first run takes the compile time), then

1. the answers are compared (first: a difference exits 1 before any timing): the statuses
   of ``solve_frames2`` on every frame, and its other outputs on the frames it settles (it
   leaves the rest unwritten for the general kernel), must be the same bits;
2. ``solve_frames2`` alone, one thread, ``--pairs`` alternating calls of each: best and
   median milliseconds;
3. ``solve_activations`` (the whole p = 2 solve, two threads), with the module's
   ``solve_frames2`` swapped for each kernel in turn: best and median frames per second,
   and the median and range of the old/new time ratio over the pairs.
"""

from __future__ import annotations

import argparse
import importlib.util
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from armrecruit.optimization import _kernels, solve_activations, solver
from armrecruit.optimization.status import KERNEL_PENDING
from bench_solver import make_instances  # this folder is the script's sys.path[0]

KERNEL = "src/armrecruit/optimization/_kernels.py"


def load_kernels(rev: str, folder: Path):
    """``REV``'s kernel module, imported from ``folder`` under a name of its own."""
    repo = Path(__file__).resolve().parents[1]
    source = subprocess.run(
        ["git", "show", f"{rev}:{KERNEL}"], cwd=repo, capture_output=True, text=True, check=True
    ).stdout
    path = folder / "kernels_at_rev.py"
    path.write_text(source)
    spec = importlib.util.spec_from_file_location("kernels_at_rev", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def run_kernel(kernel, a_matrix: np.ndarray, b: np.ndarray) -> tuple[float, tuple]:
    """Seconds of one single-threaded ``solve_frames2`` call over every frame, and its outputs."""
    out = solver._batch(a_matrix, b, 2.0, 0.0, 1.0, np.zeros(2))
    outputs = tuple(getattr(out, name) for name in solver._OUTPUTS)
    start = time.perf_counter()
    kernel(a_matrix, b, 0.0, 1.0, solver._RTOL, solver._MAX_ITER, *outputs)
    return time.perf_counter() - start, outputs


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("rev", nargs="?", default="HEAD")
    parser.add_argument("--pairs", type=int, default=9)
    args = parser.parse_args(argv)
    moment_arm, active, passive, moment = make_instances(1_000_000)
    a_matrix = moment_arm * active[:, None, :]
    b = moment - np.einsum("nkm,nm->nk", moment_arm, passive)
    this = _kernels.solve_frames2
    with tempfile.TemporaryDirectory() as folder:
        other = load_kernels(args.rev, Path(folder)).solve_frames2
        kernels = {args.rev: other, "this tree": this}
        outputs = {name: run_kernel(kernel, a_matrix, b)[1] for name, kernel in kernels.items()}
        status = [out[solver._OUTPUTS.index("status")] for out in outputs.values()]
        settled = (status[0] != KERNEL_PENDING) & (status[1] != KERNEL_PENDING)
        same = np.array_equal(status[0], status[1]) and all(
            np.array_equal(x[settled], y[settled]) for x, y in zip(*outputs.values(), strict=True)
        )  # pending frames' outputs are left unwritten for the general kernel
        print(
            f"solve_frames2 outputs bit for bit the same on the {settled.sum():,} of 10^6 "
            f"frames it settles (statuses on all): {same}"
        )
        if not same:
            return 1
        alone: dict[str, list[float]] = {name: [] for name in kernels}
        whole: dict[str, list[float]] = {name: [] for name in kernels}
        try:
            for _ in range(args.pairs):
                for name, kernel in kernels.items():
                    alone[name].append(run_kernel(kernel, a_matrix, b)[0])
                    _kernels.solve_frames2 = kernel
                    start = time.perf_counter()
                    solve_activations(a_matrix, b)
                    whole[name].append(time.perf_counter() - start)
        finally:
            _kernels.solve_frames2 = this
    for name in kernels:
        one, two = sorted(alone[name]), sorted(whole[name])
        print(
            f"{name:>10s}: kernel alone, 1 thread: best {one[0] * 1e3:6.1f} ms, median "
            f"{one[len(one) // 2] * 1e3:6.1f} ms; solve_activations: best "
            f"{1e6 / two[0]:11,.0f} frames/s, median {1e6 / two[len(two) // 2]:11,.0f}"
        )
    ratio = sorted(o / n for o, n in zip(*whole.values(), strict=True))
    print(
        f"{args.rev} / this tree, solve_activations time per pair: median "
        f"{ratio[len(ratio) // 2]:.3f} (range {ratio[0]:.3f}-{ratio[-1]:.3f})"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
