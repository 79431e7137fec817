"""Inverse-dynamics throughput, beside OpenSim's InverseDynamicsTool on the tutorial motion.

Run ``python benchmarks/bench_inverse_dynamics.py [path/to/opensim-arm26]``. The answer is
checked first (against OpenSim's reference file on the 121-frame tutorial motion); then the
best of several runs of ``generalized_forces`` on 10^6 frames and the wall time of OpenSim's
tool on the tutorial file are printed side by side.
"""

from __future__ import annotations

import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from armrecruit.dynamics.inverse import generalized_forces, inverse_dynamics
from armrecruit.io.trajectory import read_trajectory
from armrecruit.kinematics.derivatives import compute_kinematics
from armrecruit.model.model import load_model

DEFAULT_ARM26_DIR = Path(__file__).resolve().parents[1].parent / "shared/reference/opensim-arm26"
FRAMES = 10**6
REPEATS = 7
CHECK_RTOL = 1e-6  # of the peak moment; measured ~2e-9 (docs/validation.md)


def read_sto(path: Path) -> np.ndarray:
    lines = path.read_text().splitlines()
    end = next(i for i, line in enumerate(lines) if line.strip() == "endheader")
    return np.loadtxt(lines[end + 2 :], ndmin=2)


def check_answer(arm26_dir: Path) -> None:
    motion = arm26_dir / "InverseKinematics" / "arm26_InverseKinematics.mot"
    reference = read_sto(arm26_dir / "InverseDynamics/UnfilteredResults/arm26_InverseDynamics.sto")
    moments = inverse_dynamics(load_model("arm26"), compute_kinematics(read_trajectory(motion)))
    error = np.max(np.abs(moments.moment_n_m - reference[:, 1:]) / np.abs(reference[:, 1:]).max(0))
    if not error <= CHECK_RTOL:
        raise SystemExit(f"wrong answer: max error {error:.2e} of peak > {CHECK_RTOL:g}")
    print(f"check: tutorial motion vs OpenSim reference, max error {error:.1e} of peak: ok")


def time_ours() -> float:
    model = load_model("arm26")
    rng = np.random.default_rng(0)
    q = rng.uniform([-1.5, 0.0], [3.0, 2.2], (FRAMES, 2))
    qd, qdd = rng.normal(0, 3, (FRAMES, 2)), rng.normal(0, 30, (FRAMES, 2))
    best = np.inf
    for _ in range(REPEATS):
        start = time.perf_counter()
        generalized_forces(model, q, qd, qdd, load_kg=5.0)
        best = min(best, time.perf_counter() - start)
    return best


def time_opensim(arm26_dir: Path) -> float | None:
    try:
        from armrecruit.opensim_tools.inverse_dynamics import run_opensim_inverse_dynamics

        motion = arm26_dir / "InverseKinematics" / "arm26_InverseKinematics.mot"
        best = np.inf
        with tempfile.TemporaryDirectory() as workdir:
            for _ in range(3):
                start = time.perf_counter()
                run_opensim_inverse_dynamics(arm26_dir / "arm26.osim", motion, workdir=workdir)
                best = min(best, time.perf_counter() - start)
        return best
    except ImportError as error:
        print(f"OpenSim not timed: {error}")
        return None


def main(argv: list[str]) -> None:
    arm26_dir = Path(argv[1]) if len(argv) > 1 else DEFAULT_ARM26_DIR
    check_answer(arm26_dir)
    ours_s = time_ours()
    opensim_s = time_opensim(arm26_dir)
    print(f"cores: {os.cpu_count()}")
    print(
        f"armrecruit inverse_dynamics: {FRAMES:.0e} frames in {ours_s * 1e3:.1f} ms "
        f"(best of {REPEATS}) = {FRAMES / ours_s:.3g} frames/s"
    )
    if opensim_s is not None:
        print(
            f"OpenSim InverseDynamicsTool: 121 frames in {opensim_s * 1e3:.1f} ms wall "
            f"(best of 3, includes model load and file I/O) = {121 / opensim_s:.3g} frames/s"
        )


if __name__ == "__main__":
    main(sys.argv)
