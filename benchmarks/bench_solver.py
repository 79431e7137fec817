"""Benchmark of the static-optimization solver on realistic arm instances.

Run: ``python benchmarks/bench_solver.py [--frames N]``. For each exponent (p = 2, 1.5, 3)
the answer is checked first (KKT conditions <= 1e-9 on a sample, every frame converged),
then timed (best of ``--repeats``): ``solve_activations`` on the large batch, and
``solve_static_optimization`` on it and on a 121-frame motion (per-call overhead, compare
OpenSim's 0.5-0.8 s static optimization). The first-run compile time is measured in a fresh
process with an empty numba cache (``NUMBA_CACHE_DIR`` set to a new temporary folder).

Instances: 7 muscles, 2 joints, moment arms of a few cm with arm-like signs (at the elbow
4 flexors positive, 3 extensors negative; at the shoulder the biceps heads positive, TRIlong
negative, the rest zero), F0 ~ 300-1000 N scaled by force-length-velocity factors, moments
drawn so that most frames are feasible, some saturate muscles and a few are out of reach.

Goals (issue 8): >= 1e7 frames/s at p = 2 and >= 1e6 at p != 2 on 2 cores, compile <= 3 s.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

from armrecruit.optimization import kkt_residuals, solve_activations, solve_static_optimization

MUSCLES = ("TRIlong", "TRIlat", "TRImed", "BIClong", "BICshort", "BRA", "BRD")
COORDINATES = ("r_shoulder_elev", "r_elbow_flex")
F0_N = np.array([798.5, 624.3, 624.3, 624.5, 435.6, 987.3, 300.0])
# (shoulder, elbow) moment arm ranges in m; sign gives the action
ELBOW_ARM_M = np.array([-0.022, -0.020, -0.020, 0.040, 0.040, 0.020, 0.055])
SHOULDER_ARM_M = np.array([-0.025, 0.0, 0.0, 0.030, 0.020, 0.0, 0.0])

_COLD_RUN = (
    "import time, numpy as np\n"
    "t, c = time.perf_counter(), time.process_time()\n"
    "from armrecruit.optimization import solve_static_optimization as s\n"
    "from bench_solver import make_instances, MUSCLES, COORDINATES\n"
    "r, fa, fp, m = make_instances(100)\n"
    "s(r, fa, fp, m, muscle_names=MUSCLES, coordinate_names=COORDINATES)\n"
    "print(time.perf_counter() - t, time.process_time() - c)\n"
)


def make_instances(n: int, seed: int = 0):
    """Moment arms (n, 2, 7), active and passive force (n, 7), moments (n, 2)."""
    rng = np.random.default_rng(seed)
    scale = rng.uniform(0.6, 1.3, size=(n, 2, 7))
    moment_arm = np.stack([SHOULDER_ARM_M, ELBOW_ARM_M])[None] * scale
    active = F0_N * rng.uniform(0.5, 1.0, size=(n, 7))
    passive = F0_N * rng.uniform(0.0, 0.02, size=(n, 7))
    # moments: a random activation pattern pushed beyond the box for some frames
    a_draw = rng.uniform(0.0, 1.0, size=(n, 7)) * rng.uniform(0.2, 1.6, size=(n, 1))
    moment = np.einsum("nkm,nm->nk", moment_arm, a_draw * active + passive)
    return moment_arm, active, passive, moment


def _slsqp_frame(a_matrix, b):
    from scipy.optimize import minimize  # here: the cold-run child imports this module

    res = minimize(
        lambda a: a @ a,
        np.full(7, 0.5),
        jac=lambda a: 2 * a,
        constraints=[{"type": "eq", "fun": lambda a: a_matrix @ a - b, "jac": lambda a: a_matrix}],
        bounds=[(0.0, 1.0)] * 7,
        method="SLSQP",
        options={"ftol": 1e-12, "maxiter": 300},
    )
    return res.x


def cold_compile_s() -> tuple[float, float]:
    """Wall and CPU seconds of the first solve in a fresh process with an empty numba cache
    (imports included; CPU time is the figure to trust on a loaded machine)."""
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        here = os.path.dirname(os.path.abspath(__file__))
        env["PYTHONPATH"] = os.pathsep.join(filter(None, [here, env.get("PYTHONPATH")]))
        out = subprocess.run(
            [sys.executable, "-c", _COLD_RUN], env=env, capture_output=True, text=True, check=True
        )
    wall, cpu = out.stdout.strip().splitlines()[-1].split()
    return float(wall), float(cpu)


def check(a_matrix, b, p: float) -> None:
    """KKT <= 1e-9 on a sample and every frame converged, or exit before timing."""
    sol = solve_activations(a_matrix, b, exponent=p)
    n = len(b)
    sample = np.random.default_rng(1).choice(n, size=min(100_000, n), replace=False)
    res = kkt_residuals(
        a_matrix[sample], sol.target[sample], sol.activation[sample], sol.multiplier[sample],
        exponent=p,
    )  # fmt: skip
    worst = float(res.worst.max())
    at_bound = (sol.activation >= 1.0 - 1e-9).any(axis=1).mean()
    counts = np.bincount(sol.status, minlength=5).tolist()
    print(
        f"p = {p:g} check: KKT worst {worst:.1e} on {len(sample):,} frames; feasible "
        f"{sol.feasible.mean():.1%}, saturated {at_bound:.1%}, Newton iterations mean "
        f"{sol.iterations.mean():.2f} max {sol.iterations.max()}; status counts {counts}"
    )
    if worst > 1e-9 or not sol.converged.all():
        raise SystemExit("check failed: not timing a wrong answer")


def best_time(fn, repeats: int) -> float:
    """Best wall time of ``repeats`` calls."""
    return best_times(fn, repeats)[0]


def best_times(fn, repeats: int) -> tuple[float, float]:
    """Best wall and best CPU time (all threads) of ``repeats`` calls."""
    wall = cpu = np.inf
    for _ in range(repeats):
        t, c = time.perf_counter(), time.process_time()
        fn()
        wall = min(wall, time.perf_counter() - t)
        cpu = min(cpu, time.process_time() - c)
    return wall, cpu


def assist_sweep(r, fa, fp, moment) -> None:
    """Minimal and weighted assist on a sizing sweep: 41 loads x 3 caps of a 121-frame motion
    (moments scaled by the load), stacked into one solve per cap and mode."""
    from armrecruit.optimization import TorqueActuators

    scale = np.linspace(0.5, 2.5, 41)
    stack = [np.concatenate([x] * len(scale)) for x in (r, fa, fp)]
    target = np.concatenate([moment * s for s in scale])
    for label, act in (
        ("minimal, elbow, X = 20 N m", TorqueActuators(("r_elbow_flex",), peak_torque_n_m=20.0)),
        ("minimal, both joints", TorqueActuators(COORDINATES)),
        ("weighted T = 10 N m, both", TorqueActuators(COORDINATES, optimal_torque_n_m=10.0)),
    ):

        def sweep(act=act):
            for cap in (0.3, 0.5, 0.8):
                solve_static_optimization(
                    *stack, target, max_activation=cap, actuators=act,
                    muscle_names=MUSCLES, coordinate_names=COORDINATES,
                )  # fmt: skip

        sweep()
        print(f"assist sweep 41 loads x 3 caps x 121 frames, {label}: {best_time(sweep, 3):.3f} s")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=1_000_000)
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    n = args.frames

    wall, cpu = cold_compile_s()
    print(f"first run, cold numba cache (fresh process): {wall:.2f} s wall, {cpu:.2f} s CPU")
    t0 = time.perf_counter()
    r, fa, fp, moment = make_instances(100)
    solve_static_optimization(r, fa, fp, moment, muscle_names=MUSCLES, coordinate_names=COORDINATES)
    print(f"first call in this process (cache load or compile): {time.perf_counter() - t0:.2f} s")

    r, fa, fp, moment = make_instances(n)
    a_matrix = r * fa[:, None, :]
    b = moment - np.einsum("nkm,nm->nk", r, fp)
    for p in (2.0, 1.5, 3.0):
        check(a_matrix, b, p)
        wall, cpu = best_times(lambda p=p: solve_activations(a_matrix, b, exponent=p), args.repeats)
        print(
            f"p = {p:g} solve_activations        : {n / wall:,.0f} frames/s wall, "
            f"{n / cpu:,.0f} frames per CPU-second ({n:,} frames)"
        )
    full = best_time(
        lambda: solve_static_optimization(
            r, fa, fp, moment, muscle_names=MUSCLES, coordinate_names=COORDINATES
        ),
        args.repeats,
    )
    print(f"p = 2 solve_static_optimization: {n / full:,.0f} frames/s ({n:,} frames)")

    # a motion of 121 frames: per-call overhead, best of 15 x 200 calls
    r, fa, fp, moment = make_instances(121, seed=2)
    calls = 200
    small = best_time(
        lambda: [
            solve_static_optimization(
                r, fa, fp, moment, muscle_names=MUSCLES, coordinate_names=COORDINATES
            )
            for _ in range(calls)
        ],
        15,
    )
    print(f"p = 2 solve_static_optimization: {small / calls * 1e6:.0f} us per call for 121 frames")

    assist_sweep(r, fa, fp, moment)

    # library alternative: scipy SLSQP per frame (on a smaller count)
    sol = solve_activations(a_matrix, b)
    count = 300
    t = time.perf_counter()
    ref = np.array([_slsqp_frame(a_matrix[i], sol.target[i]) for i in range(count)])
    dt = time.perf_counter() - t
    agree = np.abs(ref - sol.activation[:count]).max()
    print(
        f"scipy SLSQP per frame    : {count / dt:,.0f} frames/s "
        f"({count} frames; max |da| vs ours {agree:.1e})"
    )


if __name__ == "__main__":
    main()
