"""Big files: output that keeps up with the solver (issue 14, "Big files").

Run: ``python benchmarks/bench_big_files.py [n_frames] [--no-check]`` (default 1,000,000).

Prints

1. the ``.sto`` writer alone (:func:`armrecruit.io.storage_write.write_storage`) on an
   n x 7 table: values per second on one core (goal >= 1e6/s) and the extra memory it
   allocates (tracemalloc peak; the table itself excluded); the same for Parquet;
2. end to end, file to files, in a fresh process each (so the peak RSS is the run's own):
   exactly ``armrecruit analyze MOTION --load-kg 2 5 --no-report [--format parquet] --out
   DIR`` (:func:`armrecruit.cli.main`) on an n-frame motion file, once as text and once as
   Parquet. Above 2**18 frames that run streams its files block by block
   (:func:`armrecruit.export.analyze_to_files`). For each: the import and the run's time,
   the total (goal <= 10 s) and the peak RSS (goal <= 600 MB). Wall time and CPU time are
   both printed: on a shared machine the CPU time is the per-core figure. Inside the run,
   each stage (reading the motion, kinematics, inverse dynamics per load, muscle geometry +
   force capacity, the static-optimization solver calls, writing the files) is timed over
   its calls with its own peak RSS (Linux ``/proc/self/clear_refs``) and the RSS it leaves
   behind. A streamed run writes each block in a second thread while the next block is
   solved, so there the write overlaps the muscles and the solver: their times add up to
   more than the run's, CPU times are the process's, and peaks are shared;
3. (unless ``--no-check``) on min(n, 300,000) frames, the streamed files against the
   in-memory path's (:func:`armrecruit.export.write_analysis`): every text file byte for
   byte, every Parquet table read back to the same schema, metadata and values.

Every answer is checked before it is reported: the written ``.sto`` reads back to the same
doubles (a 20,000-row file, bit for bit) and the big file has the stated number of rows;
the end-to-end muscle forces read back (``read_sto``) with every frame, finite.
"""

from __future__ import annotations

import json
import os
import resource
import subprocess
import sys
import tempfile
import time
import tracemalloc
from pathlib import Path

import numpy as np

LOADS_KG = (2.0, 5.0)
RATE_HZ = 1000.0


def motion(n_frames: int) -> tuple[np.ndarray, np.ndarray]:
    """Repeated reaching (rad): shoulder +-17 deg at 0.2 Hz, elbow 6..86 deg at 0.5 Hz."""
    time_s = np.arange(n_frames) / RATE_HZ
    shoulder = 0.3 * np.sin(2 * np.pi * 0.2 * time_s)
    elbow = 0.8 + 0.7 * np.sin(2 * np.pi * 0.5 * time_s)
    return time_s, np.column_stack([shoulder, elbow])


def check_exact_round_trip(folder: Path) -> None:
    from armrecruit.io.storage import read_storage
    from armrecruit.io.storage_write import write_storage

    rng = np.random.default_rng(1)
    time_s = np.arange(20_000) / RATE_HZ
    data = rng.standard_normal((20_000, 7)) * 10.0 ** rng.integers(-30, 30, (20_000, 7))
    back = read_storage(
        write_storage(
            folder / "check.sto", "c", time_s, data, [f"m{i}" for i in range(7)], in_degrees=False
        )
    )
    assert np.array_equal(back.data, data) and np.array_equal(back.time_s, time_s)


def bench_writers(n_frames: int, folder: Path) -> None:
    from armrecruit.io.storage_write import write_storage, write_storage_parquet

    check_exact_round_trip(folder)
    time_s, _ = motion(n_frames)
    data = np.abs(np.sin(np.outer(time_s, np.arange(1, 8)))) * 400.0 + 1.0 / 3.0
    labels = [f"muscle_{i}" for i in range(7)]
    n_values = data.size + time_s.size
    writers = [("sto", write_storage, "forces.sto")]
    try:
        import pyarrow.parquet  # noqa: F401 - imported before the timing

        writers.append(("parquet", write_storage_parquet, "forces.parquet"))
    except ImportError:
        print("parquet: pyarrow not installed (pip install 'armrecruit[parquet]')")
    write_storage(folder / "warm.sto", "w", time_s[:9], data[:9], labels, in_degrees=False)
    for kind, writer, name in writers:
        start, cpu = time.perf_counter(), time.process_time()
        path = writer(folder / name, "Forces", time_s, data, labels, in_degrees=False)
        wall, cpu = time.perf_counter() - start, time.process_time() - cpu
        tracemalloc.start()  # a second run, traced (tracing slows Python's allocations)
        writer(folder / name, "Forces", time_s, data, labels, in_degrees=False)
        _, peak = tracemalloc.get_traced_memory()
        tracemalloc.stop()
        if kind == "sto":
            with path.open("rb") as handle:
                head = handle.read(200).decode()
            assert f"nRows={n_frames}\n" in head
            last = path.read_bytes()[-400:].decode().splitlines()[-1].split("\t")
            assert np.array_equal(np.array(last, dtype=float), [time_s[-1], *data[-1]])
        size_mb = path.stat().st_size / 1e6
        print(
            f"writer {kind:7s}: {n_frames} x 8 values in {wall:.2f} s wall, {cpu:.2f} s CPU = "
            f"{n_values / cpu / 1e6:.1f} million values per CPU-second "
            f"({n_values / wall / 1e6:.1f} per wall second), {size_mb:.0f} MB file, "
            f"extra memory {peak / 1e6:.0f} MB (the table is {data.nbytes / 1e6:.0f} MB)"
        )


# ------------------------------------------------------------------ end to end, one process
_END_TO_END = r"""
import contextlib, io, json, resource, sys, time
from pathlib import Path
import numpy as np
motion_path, out, fmt = Path(sys.argv[1]), Path(sys.argv[2]), sys.argv[3]
loads = json.loads(sys.argv[4])
stages, cpu, rss = {}, {}, {}
inner, inner_cpu, inner_peak, inner_delta = {}, {}, {}, {}
def status(key):
    with open("/proc/self/status") as handle:
        for line in handle:
            if line.startswith(key):
                return int(line.split()[1]) / 1024
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
def peak_mb():  # VmHWM: this process's own peak (ru_maxrss keeps the parent's from fork)
    return status("VmHWM:")
run_peak = [0.0]  # the run's peak before the last reset
def so_far():  # the run's peak RSS so far, resets included
    return max(run_peak[0], peak_mb())
def reset_peak():  # the next VmHWM is the peak from here on (Linux clear_refs 5)
    run_peak[0] = so_far()
    try:
        with open("/proc/self/clear_refs", "w") as handle:
            handle.write("5")
    except OSError:
        pass
def timed(owner, name, stage):  # stage time, CPU, peak RSS and retained RSS, over its calls
    function = getattr(owner, name)
    def wrapper(*args, **kwargs):
        reset_peak()
        before, tick, tock = status("VmRSS:"), time.perf_counter(), time.process_time()
        try:
            return function(*args, **kwargs)
        finally:
            inner[stage] = inner.get(stage, 0.0) + time.perf_counter() - tick
            inner_cpu[stage] = inner_cpu.get(stage, 0.0) + time.process_time() - tock
            inner_peak[stage] = max(inner_peak.get(stage, 0.0), peak_mb())
            inner_delta[stage] = inner_delta.get(stage, 0.0) + status("VmRSS:") - before
    setattr(owner, name, wrapper)
tick, tock = time.perf_counter(), time.process_time()
import armrecruit.pipeline as pipeline
import armrecruit.solve as solve
from armrecruit import cli, export
from armrecruit.muscles.muscle_set import MuscleSet
timed(pipeline, "load_motion", "read motion")
timed(pipeline, "prepare_kinematics", "kinematics")
timed(pipeline, "_inverse_dynamics", "inverse dynamics")
timed(MuscleSet, "evaluate", "muscles")
timed(solve, "solve_static_optimization", "solver")
# the streamed files (kinematics, moments first); append_case runs on the writer threads,
# so its times add up over the threads, beside the solve
for method in ("__init__", "append_case", "close"):
    timed(export.AnalysisFileStream, method, "write")
timed(export, "write_analysis", "write")  # the in-memory path, if the run takes it
totals = []
analyze_to_files = export.analyze_to_files
def keep(*args, **kwargs):
    totals.append(analyze_to_files(*args, **kwargs))
    return totals[-1]
export.analyze_to_files = keep
stages["import"], cpu["import"] = time.perf_counter() - tick, time.process_time() - tock
rss["import"] = so_far()
tick, tock = time.perf_counter(), time.process_time()
argv = ["analyze", str(motion_path), "--load-kg", *map(str, loads), "--no-report",
        "--format", fmt, "--out", str(out)]
with contextlib.redirect_stdout(io.StringIO()) as printed:
    code = cli.main(argv)  # exactly `armrecruit analyze ... --no-report`
stages["armrecruit analyze"] = time.perf_counter() - tick
cpu["armrecruit analyze"] = time.process_time() - tock
rss["armrecruit analyze"] = so_far()
feasible = sum(c.n_frames - c.infeasible.count for c in totals[0].cases)
print(json.dumps({"stages": stages, "cpu": cpu, "rss": rss, "inner": inner,
                  "inner_cpu": inner_cpu, "inner_peak": inner_peak, "inner_delta": inner_delta,
                  "code": code, "feasible": feasible}))
"""


def end_to_end(n_frames: int, folder: Path, fmt: str) -> None:
    from armrecruit.io.tables import read_sto

    motion_path = folder / "motion.sto"
    out = folder / f"out_{fmt}"
    run = subprocess.run(
        [sys.executable, "-c", _END_TO_END, str(motion_path), str(out), fmt, json.dumps(LOADS_KG)],
        capture_output=True,
        text=True,
        check=False,
    )
    if run.returncode != 0:
        raise SystemExit(f"end-to-end run ({fmt}) failed:\n{run.stderr}")
    report = json.loads(run.stdout.strip().splitlines()[-1])
    back = read_sto(out / f"load_{LOADS_KG[-1]:g}kg" / f"muscle_forces.{fmt}")
    assert len(back) == n_frames and np.isfinite(back.to_numpy()).all()
    assert np.array_equal(back.index.to_numpy(), np.arange(n_frames) / RATE_HZ)
    size_mb = sum(p.stat().st_size for p in out.rglob("*") if p.is_file()) / 1e6
    stages, cpu = report["stages"], report["cpu"]
    rss = report["rss"]
    parts = ", ".join(f"{k} {stages[k]:.2f}/{cpu[k]:.2f} s, {rss[k]:.0f} MB" for k in stages)
    print(
        f"end to end {fmt:7s}: {n_frames} frames x {len(LOADS_KG)} loads in "
        f"{sum(stages.values()):.1f} s wall, {sum(cpu.values()):.1f} s CPU; peak RSS "
        f"{max(rss.values()):.0f} MB (wall/CPU time, peak RSS so far: {parts}); "
        f"{size_mb:.0f} MB written; {report['feasible']} feasible frames; exit {report['code']}"
    )
    inner = report["inner"]
    inside = ", ".join(
        f"{k} {inner[k]:.2f}/{report['inner_cpu'][k]:.2f} s, peak {report['inner_peak'][k]:.0f} MB"
        f" ({report['inner_delta'][k]:+.0f} MB kept)"
        for k in inner
    )
    print(f"    inside (wall/CPU, peak RSS during the stage, RSS kept): {inside}")


def check_identical(n_frames: int, folder: Path) -> None:
    """The streamed files against the in-memory path's, on an n-frame motion: every text
    file byte for byte, every Parquet table read back to the same schema and values."""
    import pyarrow.parquet as pq

    from armrecruit import export, pipeline
    from armrecruit.io.storage_write import write_storage

    time_s, q = motion(n_frames)
    path = folder / "motion_check.sto"
    names = ["r_shoulder_elev", "r_elbow_flex"]
    write_storage(path, "Coordinates", time_s, q, names, in_degrees=False)
    for fmt in ("sto", "parquet"):
        memory, stream = folder / f"memory_{fmt}", folder / f"stream_{fmt}"
        result = pipeline.analyze(path, loads_kg=LOADS_KG)
        export.write_analysis(result, memory, inputs=[path], report=False, format=fmt)
        del result
        export.analyze_to_files(
            path, stream, inputs=[path], format=fmt, loads_kg=LOADS_KG, stream_above_frames=0
        )
        files = sorted(p.relative_to(memory) for p in memory.rglob("*") if p.is_file())
        assert files == sorted(p.relative_to(stream) for p in stream.rglob("*") if p.is_file())
        for name in files:
            if name.suffix == ".parquet":
                ours, theirs = pq.read_table(stream / name), pq.read_table(memory / name)
                assert ours.schema.equals(theirs.schema, check_metadata=True), name
                assert ours.equals(theirs), name
            else:
                assert (stream / name).read_bytes() == (memory / name).read_bytes(), name
        print(
            f"identical {fmt:7s}: {n_frames} frames x {len(LOADS_KG)} loads streamed in blocks "
            f"of 2**15 frames: {len(files)} files the same as the in-memory path's "
            f"({'bytes' if fmt == 'sto' else 'text bytes; Parquet schema, metadata and values'})"
        )


def main(n_frames: int, check: bool = True) -> None:
    from armrecruit.io.storage_write import write_storage

    load = ", ".join(f"{x:.2f}" for x in os.getloadavg())
    print(f"machine: {os.cpu_count()} cores, load average {load} (1, 5, 15 min)")
    with tempfile.TemporaryDirectory(prefix="bench_big_files_") as name:
        folder = Path(name)
        bench_writers(n_frames, folder)
        time_s, q = motion(n_frames)
        write_storage(
            folder / "motion.sto",
            "Coordinates",
            time_s,
            q,
            ["r_shoulder_elev", "r_elbow_flex"],
            in_degrees=False,
        )
        for fmt in ("sto", "parquet"):
            end_to_end(n_frames, folder, fmt)
        if check:
            check_identical(min(n_frames, 300_000), folder)
    own = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"(this process, writers alone: peak RSS {own:.0f} MB)")


if __name__ == "__main__":
    numbers = [arg for arg in sys.argv[1:] if not arg.startswith("--")]
    main(int(float(numbers[0])) if numbers else 1_000_000, "--no-check" not in sys.argv)
