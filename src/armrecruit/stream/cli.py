"""``armrecruit stream``: the estimator on a pipe, one CSV line out per CSV line in.

Input (stdin): a header ``time,<coordinate>...`` (``time`` or ``time_s``; the model's
coordinates in any order, each optionally suffixed ``_deg`` or ``_rad``), then one line per
frame. Angles are radians unless the suffixes or ``--angle-unit`` say degrees. Lines that
are empty or start with ``#`` are skipped.

Output (stdout, flushed per line): a header, then per frame ``time_s``, the joint moments
(``<coordinate>_moment_n_m``), the activations (``<muscle>_activation``), the assist
torques when an assist is configured (``assist_<coordinate>_n_m``) and ``feasible`` (1/0).
Notes (a gap that restarted the filter) and errors go to stderr, one line each.

Exit codes: 0; 1 some frames infeasible; 2 bad input: a bad header or option, a row with
the wrong number of fields, time that does not increase, a first step that does not match
``--rate-hz`` or five irregular steps in a row (each stops the stream), or frames with
missing/NaN angles (each is reported and dropped, the estimator keeps its state, the stream
goes on; the exit code is 2).

With the ``lsl`` extra (``pip install 'armrecruit[lsl]'``, pylsl with liblsl included),
``--lsl-in NAME`` reads frames from a Lab Streaming Layer stream instead of stdin (one
channel per model coordinate, the LSL time stamps as time) and ``--lsl-out NAME``
publishes every output row but time on an LSL outlet, stamped with the frame's time.
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Callable, Iterator, Sequence
from typing import Any, TextIO

from armrecruit.cli_options import add_model_option
from armrecruit.errors import InputError, OptionalDependencyError

__all__ = ["add_parser", "main", "run"]

PROG = "armrecruit stream"
EXIT_OK, EXIT_INFEASIBLE, EXIT_INPUT = 0, 1, 2
_TIME_LABELS = ("time", "time_s")
_SUFFIXES = {"_deg": "deg", "_rad": "rad"}


def _configure(parser: argparse.ArgumentParser) -> argparse.ArgumentParser:
    add = parser.add_argument
    add_model_option(parser)
    add("--load-kg", type=float, default=0.0, help="hand load in kg (default 0)")
    add("--filter", default="causal", metavar="SPEC", help=(
        "causal filter: causal[:butterworth,cutoff_hz=F,order=N] (default: 2nd order, "
        "6 Hz), causal:savgol,window=W,degree=D,lag=L or causal:kalman,noise_rad=S,"
        "jerk_psd=Q"))  # fmt: skip
    add("--rate-hz", type=float, help="the stream's rate (default: from its first step)")
    add("--step-tolerance", type=float, default=0.1,
        help="relative step difference that counts as a gap (default 0.1)")  # fmt: skip
    add("--angle-unit", choices=("deg", "rad"), help="unit of unsuffixed columns (default rad)")
    add("--settings", choices=("default", "opensim"), default="default",
        help="'opensim': OpenSim 4.6 static optimization's muscle choices (no passive force, "
        "minimum activation 0.01); the options below override it")  # fmt: skip
    add("--passive", action=argparse.BooleanOptionalAction, default=None,
        help="include passive fiber force (default: on)")  # fmt: skip
    add("--ideal-muscles", action="store_true", default=None,
        help="F = a F0 (no force-length-velocity)")  # fmt: skip
    add("--min-activation", type=float, help="lower activation bound (default 0)")
    add("--max-activation", type=float, help="upper activation bound (default 1)")
    add("--exponent", type=float, help="cost exponent p, 1.2 <= p <= 4 (default 2)")
    add("--reserves", type=float, metavar="T", help="reserve actuator per coordinate (N m)")
    add("--assist-joints", nargs="+", metavar="COORD", help="coordinates the device assists")
    group = parser.add_mutually_exclusive_group()
    group.add_argument("--assist-fraction", type=float, metavar="F",
                       help="the device supplies F times the joint moment")  # fmt: skip
    group.add_argument("--assist-gravity", type=float, metavar="F",
                       help="the device supplies F times the forearm's gravity moment")  # fmt: skip
    add("--lsl-in", metavar="NAME", help="read frames from this LSL stream (lsl extra)")
    add("--lsl-out", metavar="NAME", help="also publish the estimates as this LSL stream")
    add("--lsl-timeout", type=float, default=5.0,
        help="seconds without an LSL sample that end the stream (default 5)")  # fmt: skip
    parser.set_defaults(run=run)
    return parser


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Add the ``stream`` command to an argparse ``subparsers`` object; returns its parser."""
    parser = subparsers.add_parser(
        "stream", help="per-frame causal estimates from frames on stdin (CSV in, CSV out)"
    )
    return _configure(parser)


def _estimator(args: argparse.Namespace) -> Any:
    from armrecruit.kinematics.causal import parse_causal_spec
    from armrecruit.settings import AnalysisSettings
    from armrecruit.stream.assist import Assist
    from armrecruit.stream.estimator import Estimator

    factors = (args.assist_fraction, args.assist_gravity)
    if (args.assist_joints is None) != all(f is None for f in factors):
        raise InputError(
            "expected --assist-joints together with --assist-fraction or --assist-gravity; "
            "found only one of them; fix: give both, or neither"
        )
    assist = None
    if args.assist_joints:
        assist = Assist(
            tuple(args.assist_joints),
            fraction=args.assist_fraction,
            gravity_compensation=args.assist_gravity,
        )
    # the muscle and solver choices of the preset (the filter is --filter's: causal)
    base = AnalysisSettings.opensim(lowpass_hz=None) if args.settings == "opensim" else None
    options = {
        "passive": args.passive,
        "ideal_muscles": args.ideal_muscles,
        "min_activation": args.min_activation,
        "max_activation": args.max_activation,
        "exponent": args.exponent,
        "reserves_n_m": args.reserves,
    }
    given = {key: value for key, value in options.items() if value is not None}
    settings = (base or AnalysisSettings()).replace(**given)
    return Estimator(
        args.model,
        settings=settings,
        load_kg=args.load_kg,
        assist=assist,
        filter=parse_causal_spec(args.filter),
        sample_rate_hz=args.rate_hz,
        step_tolerance=args.step_tolerance,
    )


def _columns(
    header: str, coordinates: Sequence[str], angle_unit: str | None
) -> tuple[list[int], float]:
    """Field index of each model coordinate, and the factor to radians."""
    labels = [label.strip() for label in header.split(",")]
    if labels[0] not in _TIME_LABELS:
        raise InputError(
            f"expected a header time,{','.join(coordinates)}; found {header.strip()!r}; "
            "fix: send the header line first, time first"
        )
    names, units = [], set()
    for label in labels[1:]:
        unit = next((u for s, u in _SUFFIXES.items() if label.endswith(s)), None)
        units.add(unit)
        names.append(label[: -len("_deg")] if unit else label)
    if sorted(names) != sorted(coordinates):
        raise InputError(
            f"expected the columns {list(coordinates)} after time; found {names}; fix: send "
            "one column per model coordinate"
        )
    stated = units - {None}
    if len(units) > 1 or (stated and angle_unit and stated != {angle_unit}):
        raise InputError(
            f"expected one angle unit; found suffixes {sorted(u or 'none' for u in units)} and "
            f"--angle-unit {angle_unit}; fix: suffix every column alike or drop the suffixes"
        )
    unit = stated.pop() if stated else (angle_unit or "rad")
    return [1 + names.index(c) for c in coordinates], (math.pi / 180.0 if unit == "deg" else 1.0)


def _field(text: str) -> float:
    text = text.strip()
    return math.nan if text == "" else float(text)


def _csv_frames(
    stream: TextIO, coordinates: Sequence[str], angle_unit: str | None
) -> Iterator[tuple[int, float, list[float]]]:
    """Read the header of ``stream`` now; then (line number, time, angles in rad) per line."""
    readline = stream.readline
    header, number = "", 0
    while not header.strip() or header.lstrip().startswith("#"):
        header = readline()
        number += 1
        if not header:
            raise InputError(
                "expected a header line time,<coordinate>...; found no input; fix: send the "
                "header first"
            )
    columns, to_rad = _columns(header, coordinates, angle_unit)
    return _csv_rows(readline, number, len(header.split(",")), columns, to_rad)


def _csv_rows(
    readline: Callable[[], str], number: int, width: int, columns: list[int], to_rad: float
) -> Iterator[tuple[int, float, list[float]]]:
    while line := readline():
        number += 1
        if not line.strip() or line.lstrip().startswith("#"):
            continue
        fields = line.split(",")
        if len(fields) != width:
            raise InputError(
                f"expected {width} comma-separated fields as in the header; found {len(fields)} "
                f"on line {number}; fix: send one value per column"
            )
        try:
            time_s = float(fields[0])
            angles = [_field(fields[c]) * to_rad for c in columns]
        except ValueError:
            raise InputError(
                f"expected numbers on line {number}; found {line.strip()!r}; fix: send "
                "decimal numbers"
            ) from None
        yield number, time_s, angles


def _output_header(estimator: Any) -> list[str]:
    names = ["time_s"]
    names += [f"{c}_moment_n_m" for c in estimator.coordinate_names]
    names += [f"{m}_activation" for m in estimator.muscle_names]
    if estimator.assist is not None:
        names += [f"assist_{c}_n_m" for c in estimator.coordinate_names]
    return [*names, "feasible"]


def _row(estimate: Any) -> list[float]:
    values = [estimate.time_s, *estimate.moment_n_m.tolist(), *estimate.activation.tolist()]
    if estimate.assist_n_m is not None:
        values += estimate.assist_n_m.tolist()
    return [*values, 1.0 if estimate.feasible else 0.0]


def run(args: argparse.Namespace) -> int:
    """Run ``armrecruit stream``; returns the exit code (module docstring).

    Raises
    ------
    InputError
        Bad options, header or rows (the caller prints it and exits 2).
    """
    estimator = _estimator(args)
    coordinates = estimator.coordinate_names
    if args.lsl_in:
        from armrecruit.stream.lsl import lsl_frames

        frames = lsl_frames(args.lsl_in, len(coordinates), args.angle_unit, args.lsl_timeout)
    else:
        frames = _csv_frames(sys.stdin, coordinates, args.angle_unit)
    publish: Callable[[Sequence[float]], None] | None = None
    header = _output_header(estimator)
    if args.lsl_out:
        from armrecruit.stream.lsl import lsl_publisher

        publish = lsl_publisher(args.lsl_out, header[1:])
    return _loop(estimator, frames, header, publish)


def _loop(
    estimator: Any,
    frames: Iterator[tuple[int, float, list[float]]],
    header: list[str],
    publish: Callable[[Sequence[float]], None] | None,
) -> int:
    out = sys.stdout
    out.write(",".join(header) + "\n")
    out.flush()
    dropped = infeasible = 0
    for number, time_s, angles in frames:
        if not all(math.isfinite(a) for a in angles):
            dropped += 1
            print(
                f"{PROG}: error: expected finite angles; found {angles} at t = {time_s:g} s "
                f"(line {number}); the frame is dropped, the estimator keeps its state",
                file=sys.stderr,
                flush=True,
            )
            continue
        estimate = estimator.update(time_s, angles)
        if estimate.note:
            print(f"{PROG}: note: {estimate.note}", file=sys.stderr, flush=True)
        infeasible += not estimate.feasible
        row = _row(estimate)
        out.write(",".join(map(repr, row)) + "\n")  # shortest text that reads back exactly
        out.flush()
        if publish is not None:
            publish(row)
    if dropped:
        return EXIT_INPUT
    return EXIT_INFEASIBLE if infeasible else EXIT_OK


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # type: ignore[override]
        raise InputError(f"{message}; fix: see '{self.prog} --help'")


def main(argv: Sequence[str] | None = None) -> int:
    """``armrecruit stream`` on its own (``python -m armrecruit.stream.cli``): exit code."""
    parser = _configure(_Parser(prog=PROG, description=__doc__.splitlines()[0]))
    try:
        args = parser.parse_args(argv)
        return run(args)
    except SystemExit as exit_:  # --help
        return int(exit_.code or 0)
    except (InputError, OptionalDependencyError) as error:
        sys.stdout.flush()
        print(f"{PROG}: error: {error}", file=sys.stderr)
        return EXIT_INPUT
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
