"""Benchmark of the static-optimization solver on realistic arm instances.

Run: ``python benchmarks/bench_solver.py [--frames N]``. The answer is checked first (KKT
conditions on a sample, every frame converged), then timed: the large batch, and a
121-frame motion (per-call overhead, compare OpenSim's 0.5-0.8 s static optimization).
The first call reports compile time (cold, after clearing ``optimization/__pycache__``)
or cache-load time (warm). Instances: 7 muscles, 2 joints,
moment arms of a few cm with arm-like signs (at the elbow 4 flexors positive, 3 extensors
negative; at the shoulder the biceps heads positive, TRIlong negative, the rest zero),
F0 ~ 300-1000 N scaled by force-length-velocity factors, moments drawn so that most frames
are feasible, some saturate muscles and a few are out of reach.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from scipy.optimize import minimize

from armrecruit.optimization.solver import kkt_residuals, solve_activations
from armrecruit.optimization.static import solve_static_optimization

MUSCLES = ("TRIlong", "TRIlat", "TRImed", "BIClong", "BICshort", "BRA", "BRD")
COORDINATES = ("r_shoulder_elev", "r_elbow_flex")
F0_N = np.array([798.5, 624.3, 624.3, 624.5, 435.6, 987.3, 300.0])
# (shoulder, elbow) moment arm ranges in m; sign gives the action
ELBOW_ARM_M = np.array([-0.022, -0.020, -0.020, 0.040, 0.040, 0.020, 0.055])
SHOULDER_ARM_M = np.array([-0.025, 0.0, 0.0, 0.030, 0.020, 0.0, 0.0])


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


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=1_000_000)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()

    t0 = time.perf_counter()
    r, fa, fp, moment = make_instances(100)
    solve_static_optimization(r, fa, fp, moment, muscle_names=MUSCLES, coordinate_names=COORDINATES)
    print(f"first call (JIT compile or cache load): {time.perf_counter() - t0:.2f} s")

    r, fa, fp, moment = make_instances(args.frames)
    a_matrix = r * fa[:, None, :]
    b = moment - np.einsum("nkm,nm->nk", r, fp)

    # check the answer before timing it
    sol = solve_activations(a_matrix, b)
    sample = np.random.default_rng(1).choice(
        args.frames, size=min(100_000, args.frames), replace=False
    )
    res = kkt_residuals(
        a_matrix[sample], sol.target[sample], sol.activation[sample], sol.multiplier[sample]
    )
    worst = float(res.worst.max())
    at_bound = (sol.activation >= 1.0 - 1e-9).any(axis=1).mean()
    print(
        f"check: KKT worst relative residual {worst:.2e} on {len(sample)} frames; "
        f"feasible {sol.feasible.mean():.1%}, frames with a saturated muscle {at_bound:.1%}, "
        f"mean Newton iterations {sol.iterations.mean():.2f} (max {sol.iterations.max()})"
    )
    counts = np.bincount(sol.status, minlength=5)
    print(
        f"       status counts (newton, face, boundary fallback, primal fallback, "
        f"unconverged): {counts.tolist()}"
    )
    if worst > 1e-9 or not sol.converged.all():
        raise SystemExit("check failed: not timing a wrong answer")

    best_kernel = np.inf
    best_full = np.inf
    for _ in range(args.repeats):
        t = time.perf_counter()
        solve_activations(a_matrix, b)
        best_kernel = min(best_kernel, time.perf_counter() - t)
        t = time.perf_counter()
        solve_static_optimization(
            r, fa, fp, moment, muscle_names=MUSCLES, coordinate_names=COORDINATES
        )
        best_full = min(best_full, time.perf_counter() - t)
    n = args.frames
    print(
        f"solve_activations        : {n / best_kernel:,.0f} frames/s "
        f"({best_kernel:.3f} s for {n:,})"
    )
    print(f"solve_static_optimization: {n / best_full:,.0f} frames/s ({best_full:.3f} s for {n:,})")

    # a motion of 121 frames: per-call overhead, best of 15 x 200 calls
    r, fa, fp, moment = make_instances(121, seed=2)
    calls = 200
    best_small = np.inf
    for _ in range(15):
        t = time.perf_counter()
        for _ in range(calls):
            solve_static_optimization(
                r, fa, fp, moment, muscle_names=MUSCLES, coordinate_names=COORDINATES
            )
        best_small = min(best_small, (time.perf_counter() - t) / calls)
    print(f"solve_static_optimization: {best_small * 1e6:.0f} us per call for 121 frames")

    # library alternative: scipy SLSQP per frame (on a smaller count)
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
