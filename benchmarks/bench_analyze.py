"""End-to-end speed of ``armrecruit.analyze``, and side by side with OpenSim 4.6.

Run: ``python benchmarks/bench_analyze.py [path/to/opensim-arm26]`` (default: the
``shared/reference/opensim-arm26`` folder beside the repository).

Prints

1. ``armrecruit.analyze`` on a 100,000-frame trajectory (goal >= 1,000,000 frames/s), run
   again on the same motion (as a load sweep or a notebook loop does: the kept spline
   factorization of its time grid is reused) and as a new motion (the factorizations
   cleared before each call), then the time of each stage of that run (kinematics,
   inverse dynamics, muscle geometry and force capacity, the static-optimization call)
   called alone, and the time outside the solver call (the whole run minus the solver
   call);
2. on OpenSim's 121-frame tutorial motion, ``armrecruit.analyze`` (model ``arm26``, the
   settings that match OpenSim: no passive force, a >= 0.01, accelerations from the speeds,
   6 Hz low-pass) against OpenSim 4.6's AnalyzeTool + StaticOptimization on the same motion,
   in the same process (goal: >= 1000x faster). OpenSim needs the ``opensim`` extra.

Each answer is checked before it is timed: the 100k-frame run must be feasible with KKT-level
moment residuals, and on the tutorial motion our forces must agree with OpenSim's to 2 N.
Timings are the best of several repetitions (the machine is shared; the best is the most
reproducible figure).
"""

from __future__ import annotations

import sys
import tempfile
import time
import warnings
from collections.abc import Callable
from pathlib import Path

import numpy as np

import armrecruit
from armrecruit.io.trajectory import Trajectory
from armrecruit.kinematics.spline import SPLINE_FACTORS

REPO = Path(__file__).resolve().parents[1]
DEFAULT_ARM26 = REPO.parent / "shared" / "reference" / "opensim-arm26"
MATCH_OPENSIM = {
    "model": "arm26",
    "passive": False,
    "min_activation": 0.01,
    "accelerations_from": "speeds",
    "lowpass_hz": 6.0,
}


def best_time_s(run: Callable[[], object], *, repeats: int) -> float:
    """Best wall time of ``repeats`` calls (s)."""
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        run()
        times.append(time.perf_counter() - start)
    return min(times)


def long_trajectory(n_frames: int = 100_000, rate_hz: float = 1000.0) -> Trajectory:
    """Repeated reaching: shoulder +-17 deg at 0.2 Hz, elbow 6..86 deg at 0.5 Hz."""
    time_s = np.arange(n_frames) / rate_hz
    shoulder = 0.3 * np.sin(2 * np.pi * 0.2 * time_s)
    elbow = 0.8 + 0.7 * np.sin(2 * np.pi * 0.5 * time_s)
    return Trajectory(
        time_s, np.column_stack([shoulder, elbow]), ("r_shoulder_elev", "r_elbow_flex")
    )


def stage_times_s(model_name: str, trajectory: Trajectory) -> dict[str, float]:
    """Best wall time of each stage of ``analyze`` (default settings), called alone."""
    from armrecruit.arm import resolve_arm
    from armrecruit.optimization.static import solve_static_optimization
    from armrecruit.pipeline import prepare_kinematics
    from armrecruit.settings import AnalysisSettings

    arm = resolve_arm(model_name)
    muscles = arm.require_muscles()
    settings = AnalysisSettings()
    kinematics = prepare_kinematics(trajectory, arm, settings=settings)
    moments = armrecruit.inverse_dynamics(
        arm.model, kinematics, load_kg=0.0, chain=arm.chain(0.0)
    ).moment_n_m
    geometry, capacity = muscles.evaluate(kinematics.q_rad, kinematics.qd_rad_s)
    stages: dict[str, Callable[[], object]] = {
        "kinematics (filter, spline derivatives)": lambda: prepare_kinematics(
            trajectory, arm, settings=settings
        ),
        "inverse dynamics": lambda: armrecruit.inverse_dynamics(
            arm.model, kinematics, load_kg=0.0, chain=arm.chain(0.0)
        ),
        "muscle geometry + force capacity": lambda: muscles.evaluate(
            kinematics.q_rad, kinematics.qd_rad_s
        ),
        "static optimization call (solver)": lambda: solve_static_optimization(
            geometry.moment_arm_m,
            capacity.active_force_n,
            capacity.passive_force_n,
            moments,
            exponent=settings.exponent,
            min_activation=settings.min_activation,
            max_activation=settings.max_activation,
            reserves_n_m=settings.reserves_n_m,
            muscle_names=muscles.names,
            coordinate_names=kinematics.names,
        ),
    }
    return {label: best_time_s(run, repeats=5) for label, run in stages.items()}


def bench_long(model_name: str) -> None:
    model = armrecruit.load_model(model_name)
    trajectory = long_trajectory()
    result = armrecruit.analyze(trajectory, model=model)  # also warms the compiled solver
    case = result.cases[0]
    assert case.all_feasible, "the benchmark trajectory must be feasible"
    assert case.optimization.max_residual_n_m.max() < 1e-6
    seconds = best_time_s(lambda: armrecruit.analyze(trajectory, model=model), repeats=5)
    n = trajectory.time_s.size
    rate = n / seconds
    print(f"analyze, {model_name:5s}, {n:,} frames: {seconds * 1e3:8.1f} ms", end="")
    print(f" = {rate:12,.0f} frames/s (goal 1,000,000; the same motion again)")

    def new_motion() -> object:
        SPLINE_FACTORS.clear()  # as a motion on a grid the process has not seen
        return armrecruit.analyze(trajectory, model=model)

    fresh_s = best_time_s(new_motion, repeats=5)
    print(f"  {'a new motion (spline factorizations cleared)':40s} {fresh_s * 1e3:8.1f} ms", end="")
    print(f" = {n / fresh_s:12,.0f} frames/s")
    stages = stage_times_s(model_name, trajectory)
    for label, stage_s in stages.items():
        print(f"  {label:40s} {stage_s * 1e3:8.1f} ms")
    outside_s = seconds - stages["static optimization call (solver)"]
    print(f"  {'outside the solver call (run - solver)':40s} {outside_s * 1e3:8.1f} ms")


def bench_versus_opensim(arm26_dir: Path) -> None:
    from armrecruit.opensim_tools.static_optimization import run_opensim_static_optimization

    osim = arm26_dir / "arm26.osim"
    motion = arm26_dir / "InverseKinematics" / "arm26_InverseKinematics.mot"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", armrecruit.RangeWarning)  # frame 0 is at -0.05 deg
        ours = armrecruit.analyze(motion, **MATCH_OPENSIM).cases[0].optimization
        with tempfile.TemporaryDirectory() as workdir:
            counter = iter(range(1000))

            def opensim_run() -> object:
                return run_opensim_static_optimization(
                    osim, motion, workdir=Path(workdir) / str(next(counter)), lowpass_hz=6.0
                )

            theirs = opensim_run()
            error_n = np.abs(ours.muscle_force_n - theirs.muscle_force_n).max()
            assert error_n < 2.0, f"armrecruit and OpenSim disagree by {error_n:.3f} N"
            opensim_s = best_time_s(opensim_run, repeats=3)
        file_s = best_time_s(lambda: armrecruit.analyze(motion, **MATCH_OPENSIM), repeats=50)

        def new_file() -> object:
            SPLINE_FACTORS.clear()  # as a file on a time grid the process has not seen
            return armrecruit.analyze(motion, **MATCH_OPENSIM)

        new_file_s = best_time_s(new_file, repeats=50)
        trajectory = armrecruit.read_trajectory(motion)
        model = armrecruit.load_model("arm26")
        options = {**MATCH_OPENSIM, "model": model}
        memory_s = best_time_s(lambda: armrecruit.analyze(trajectory, **options), repeats=200)
    print(f"tutorial motion, 121 frames (forces agree to {error_n:.3f} N):")
    print(f"  OpenSim 4.6 AnalyzeTool + StaticOptimization: {opensim_s * 1e3:10.1f} ms")
    for label, seconds in (
        ("armrecruit.analyze(file, model name):    ", file_s),
        ("  the same, spline factorization cleared:", new_file_s),
        ("armrecruit.analyze(trajectory, ArmModel):", memory_s),
    ):
        print(f"  {label}      {seconds * 1e3:10.3f} ms  ({opensim_s / seconds:7.0f}x, goal 1000x)")


def main(argv: list[str]) -> int:
    arm26_dir = Path(argv[1]) if len(argv) > 1 else DEFAULT_ARM26
    for name in ("paper", "arm26"):
        bench_long(name)
    try:
        bench_versus_opensim(arm26_dir)
    except armrecruit.OptionalDependencyError as error:
        print(f"OpenSim comparison skipped: {error}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
