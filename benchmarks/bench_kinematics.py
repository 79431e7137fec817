"""Kinematics: is each private scipy helper and the Butterworth design cache worth keeping?

Run ``python benchmarks/bench_kinematics.py``. The answer is checked first: for 121 and
10^5 frames, ``compute_kinematics`` must equal bit for bit the same pipeline written with
scipy's public API (``sosfiltfilt``, ``make_interp_spline``, ``BSpline.derivative``). Then,
at both sizes, the best of several runs of each step is printed, the private path beside the
public one:

* the two filter passes: ``scipy.signal._sosfilt._sosfilt`` against ``signal.sosfilt``;
* the spline(s): the collocation matrix assembled by ``_dierckx._coloc`` and
  ``_handle_lhs_derivatives`` and factored once, against one ``make_interp_spline`` per spline;
* the Butterworth design: from ``BUTTERWORTH_DESIGNS`` against ``butter`` + ``sosfilt_zi``;
* one spline evaluation at the motion's times: ``_dierckx.evaluate_spline`` (the C call of
  ``BSpline.__call__``, checked bit for bit) against ``BSpline.__call__``;
* ``compute_kinematics`` end to end.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np
from scipy import signal
from scipy.interpolate import BSpline, make_interp_spline

from armrecruit.io.trajectory import Trajectory
from armrecruit.kinematics import filter as lowpass
from armrecruit.kinematics import spline
from armrecruit.kinematics.derivatives import compute_kinematics
from armrecruit.kinematics.filter import BUTTERWORTH_ORDER, pad_odd_reflection
from armrecruit.kinematics.spline import NATURAL_QUINTIC_BC

FS_HZ = 120.0
CUTOFF_HZ = 6.0
SIZES = (121, 100_000)


def motion(n: int) -> Trajectory:
    t = np.arange(n) / FS_HZ
    q = np.column_stack([0.3 * np.sin(2.0 * t), 0.8 + 0.7 * np.sin(3.0 * t)])
    q += 1e-3 * np.random.default_rng(0).standard_normal(q.shape)
    return Trajectory(t, q, ("r_shoulder_elev", "r_elbow_flex"))


def public_kinematics(trajectory: Trajectory, source: str) -> tuple[np.ndarray, ...]:
    """The low-pass and spline kinematics with scipy's public API only."""
    t, q, n = trajectory.time_s, trajectory.angles_rad, trajectory.time_s.size
    sos = signal.butter(BUTTERWORTH_ORDER, CUTOFF_HZ / (0.5 * FS_HZ), output="sos")
    record_q = signal.sosfiltfilt(sos, pad_odd_reflection(q, n // 2), axis=0, padlen=0)
    record_t = pad_odd_reflection(t, n // 2)
    fit = make_interp_spline(record_t, record_q, k=5, bc_type=NATURAL_QUINTIC_BC, axis=0)
    speed = fit.derivative(1)
    if source == "angles":
        return record_q[n // 2 : n // 2 + n], speed(t), fit.derivative(2)(t)
    again = make_interp_spline(record_t, speed(record_t), k=5, bc_type=NATURAL_QUINTIC_BC, axis=0)
    return record_q[n // 2 : n // 2 + n], speed(t), again.derivative(1)(t)


def check_answer() -> None:
    for n in SIZES:
        trajectory = motion(n)
        for source in ("angles", "speeds"):
            kin = compute_kinematics(trajectory, lowpass_hz=CUTOFF_HZ, accelerations_from=source)
            for ours, theirs in zip(
                (kin.q_rad, kin.qd_rad_s, kin.qdd_rad_s2),
                public_kinematics(trajectory, source),
                strict=True,
            ):
                if not np.array_equal(ours, theirs):
                    raise SystemExit(f"wrong answer at {n} frames ({source}): not bit-equal")
    print("check: compute_kinematics == public-scipy pipeline bit for bit (121, 1e5 frames): ok")


def best_us(function: Callable[[], object], budget_s: float = 0.5) -> float:
    """Best time of one call (us), over repeats filling about ``budget_s``."""
    function()
    start = time.perf_counter()
    function()
    once = max(time.perf_counter() - start, 1e-7)
    number = max(1, min(2000, int(0.05 / once)))
    repeats = max(3, min(20, int(budget_s / (once * number))))
    best = float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        for _ in range(number):
            function()
        best = min(best, (time.perf_counter() - start) / number)
    return best * 1e6


def rows(n: int) -> list[tuple[str, float, float]]:
    trajectory = motion(n)
    record_t = pad_odd_reflection(trajectory.time_s, n // 2)
    record_q = pad_odd_reflection(trajectory.angles_rad, n // 2)
    sos, zi = (a.copy() for a in lowpass.BUTTERWORTH_DESIGNS.get(CUTOFF_HZ / (0.5 * FS_HZ)))

    def public_passes() -> None:
        x = np.ascontiguousarray(record_q.T)
        y = signal.sosfilt(sos, x, axis=-1, zi=zi[:, np.newaxis] * x[:, :1])[0]
        signal.sosfilt(sos, y[:, ::-1], axis=-1, zi=zi[:, np.newaxis] * y[:, -1:])

    def public_splines(count: int) -> Callable[[], None]:
        def run() -> None:
            for _ in range(count):
                make_interp_spline(record_t, record_q, k=5, bc_type=NATURAL_QUINTIC_BC, axis=0)

        return run

    def private_splines(count: int) -> Callable[[], None]:
        def run() -> None:
            factor = spline._NaturalQuintic(record_t)
            for _ in range(count):
                factor.coefficients(record_q)

        return run

    def design() -> None:
        signal.sosfilt_zi(signal.butter(BUTTERWORTH_ORDER, 0.1, output="sos"))

    factor = spline._NaturalQuintic(record_t)
    knots, coefficients = factor.knots, factor.coefficients(record_q)
    assert np.array_equal(  # the kept evaluation is BSpline's, bit for bit
        spline._evaluate(knots, coefficients, 5, trajectory.time_s),
        BSpline.construct_fast(knots, coefficients, 5, axis=0)(trajectory.time_s),
    )

    def kinematics(source: str) -> Callable[[], object]:
        return lambda: compute_kinematics(
            trajectory, lowpass_hz=CUTOFF_HZ, accelerations_from=source
        )

    return [
        ("filter, 2 passes", best_us(lambda: lowpass._sosfiltfilt_steady(sos, zi, record_q)),
         best_us(public_passes)),
        ("1 spline (angles)", best_us(private_splines(1)), best_us(public_splines(1))),
        ("2 splines (speeds)", best_us(private_splines(2)), best_us(public_splines(2))),
        ("Butterworth design", best_us(lambda: lowpass.BUTTERWORTH_DESIGNS.get(0.1)),
         best_us(design)),
        ("spline evaluation", best_us(lambda: spline._evaluate(
            knots, coefficients, 5, trajectory.time_s)), best_us(lambda: BSpline.construct_fast(
            knots, coefficients, 5, axis=0)(trajectory.time_s))),
        ("compute_kinematics angles", best_us(kinematics("angles")),
         best_us(lambda: public_kinematics(trajectory, "angles"))),
        ("compute_kinematics speeds", best_us(kinematics("speeds")),
         best_us(lambda: public_kinematics(trajectory, "speeds"))),
    ]  # fmt: skip


def main() -> None:
    check_answer()
    for n in SIZES:
        print(f"\n{n} frames x 2 coordinates, 6 Hz low-pass (best of runs, microseconds)")
        print(f"  {'step':<28}{'kept (private/cached)':>24}{'public scipy':>16}{'ratio':>8}")
        for name, kept_us, public_us in rows(n):
            print(f"  {name:<28}{kept_us:>24.1f}{public_us:>16.1f}{public_us / kept_us:>8.1f}")


if __name__ == "__main__":
    main()
