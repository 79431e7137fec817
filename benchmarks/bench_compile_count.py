"""First-run compile of the solver counted in instructions (valgrind's callgrind).

Run: ``python benchmarks/bench_compile_count.py [SRC_ROOT ...]`` (default: this clone).
Each ``SRC_ROOT`` is a checkout (its ``src`` and ``benchmarks`` folders are used), for
example a ``git worktree`` of another commit. For each, a fresh process with an empty
``NUMBA_CACHE_DIR`` imports the package and solves 100 frames at p = 2 (the cold run of
``bench_solver.py``) under ``valgrind --tool=callgrind``, and the instructions it executed
are printed. On a machine whose speed drifts, wall-clock pairs of cold compiles cannot tell
a 10 % change from the drift; the instruction count does not drift (it varies by ~0.2 %
between runs of the same code). Under valgrind one run takes ~3.5 minutes; the roots run
one after the other.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

_COLD_RUN = (
    "import sys\n"
    "root = sys.argv[1]\n"
    "sys.path[:0] = [root + '/src', root + '/benchmarks']\n"
    "from armrecruit.optimization import solve_static_optimization as s\n"
    "from bench_solver import make_instances, MUSCLES, COORDINATES\n"
    "r, fa, fp, m = make_instances(100)\n"
    "s(r, fa, fp, m, muscle_names=MUSCLES, coordinate_names=COORDINATES)\n"
)


def instructions(root: Path) -> int:
    """Instructions of the cold first solve with the package of ``root``."""
    with tempfile.TemporaryDirectory() as scratch:
        env = dict(os.environ, NUMBA_CACHE_DIR=str(Path(scratch) / "numba"))
        run = subprocess.run(
            [
                "valgrind", "--tool=callgrind", f"--callgrind-out-file={scratch}/out",
                sys.executable, "-c", _COLD_RUN, str(root),
            ],
            env=env, capture_output=True, text=True, check=True,
        )  # fmt: skip
    found = re.search(r"I\s+refs:\s+([\d,]+)", run.stderr)
    if found is None:
        raise SystemExit(
            f"bench_compile_count: no instruction count in valgrind's output:\n{run.stderr}"
        )
    return int(found.group(1).replace(",", ""))


def main() -> None:
    if shutil.which("valgrind") is None:
        raise SystemExit("bench_compile_count: needs valgrind on the PATH (apt install valgrind)")
    roots = [Path(arg).resolve() for arg in sys.argv[1:]] or [Path(__file__).resolve().parents[1]]
    for root in roots:
        if not (root / "src" / "armrecruit").is_dir():
            raise SystemExit(
                f"bench_compile_count: expected a checkout with src/armrecruit, found {root}"
            )
        print(
            f"cold first solve (100 frames, p = 2): {instructions(root) / 1e9:.2f}e9 "
            f"instructions  [{root}]"
        )


if __name__ == "__main__":
    main()
