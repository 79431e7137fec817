"""``armrecruit assist``: parse the arguments and call :func:`armrecruit.assist.assist`.

Registered by :mod:`armrecruit.cli` with :func:`add_parser`; :func:`run` returns the exit
code of ``analyze``: 0, or 1 when some frames are infeasible (muscles and device cannot
hold them within the cap and the device limit; see ``frame_status.csv``). Bad input raises
:class:`armrecruit.errors.InputError` (exit 2 in :func:`armrecruit.cli.main`) before
anything is written.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from armrecruit.cli_options import (
    add_load_options,
    add_model_option,
    add_motion_options,
    add_muscle_options,
    column_map,
    fixed_coordinates,
    settings_from_args,
)

__all__ = ["add_parser", "run"]

PROG = "armrecruit"
EXIT_OK, EXIT_INFEASIBLE = 0, 1


def _add_assist_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--joints", nargs="+", required=True, metavar="COORD", help="assisted coordinates"
    )
    parser.add_argument(
        "--max-activation",
        type=float,
        nargs="+",
        default=[1.0],
        metavar="A",
        help="activation caps in (0, 1] (default 1); several make a sizing sweep",
    )
    parser.add_argument(
        "--optimal-torque-n-m",
        type=float,
        metavar="T",
        help="weighted optimal assist: cost sum a^p + sum |tau/T|^p (OpenSim's "
        "CoordinateActuator); without it the minimal assist",
    )
    parser.add_argument(
        "--peak-torque-n-m", type=float, metavar="X", help="device limit |tau| <= X N m"
    )
    prescribed = parser.add_mutually_exclusive_group()
    prescribed.add_argument(
        "--profile",
        type=Path,
        metavar="FILE",
        help="prescribed torque: .sto/.csv with time and assist_<coordinate> (N m)",
    )
    prescribed.add_argument(
        "--fraction", type=float, metavar="F", help="prescribed: F x the joint moment"
    )
    prescribed.add_argument(
        "--gravity-compensation",
        type=float,
        metavar="F",
        help="prescribed: F x the static gravity moment of forearm, hand and load",
    )
    parser.add_argument("--out", type=Path, required=True, help="output folder")


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Add the ``assist`` command to ``subparsers`` (of :mod:`argparse`); returns it.

    The parser's default ``run`` is :func:`run`.
    """
    parser = subparsers.add_parser(
        "assist",
        help="size an assistive joint torque (exoskeleton), or evaluate a device's",
    )
    add_motion_options(parser)
    add_model_option(parser)
    add_load_options(parser, (0.0,))
    add_muscle_options(parser)
    _add_assist_options(parser)
    parser.set_defaults(run=run)
    return parser


def _status_line(result: Any) -> str | None:
    """One line on the infeasible frames of each case, or None when all are feasible."""
    from armrecruit.results import frames_text

    parts = [
        frames_text(
            f"{case.load_kg:g} kg at A = {case.max_activation:g}",
            case.time_s,
            case.infeasible_frames,
        )
        for case in result.cases
        if case.infeasible_frames.size
    ]
    if not parts:
        return None
    return (
        "infeasible frames (muscles and device cannot hold them within the cap and the "
        "device limit): " + "; ".join(parts) + "; see frame_status.csv"
    )


def run(args: argparse.Namespace) -> int:
    """Run ``armrecruit assist`` for parsed ``args``; returns the exit code (0 or 1)."""
    from armrecruit.assist.api import assist
    from armrecruit.export import check_output_destination, write_assist_result
    from armrecruit.report.assist import assist_summary_text

    inputs = [args.motion, args.profile]
    check_output_destination(args.out, inputs=inputs)
    result = assist(
        args.motion,
        model=args.model,
        joints=args.joints,
        loads_kg=args.load_kg,
        max_activation=args.max_activation,
        optimal_torque_n_m=args.optimal_torque_n_m,
        peak_torque_n_m=args.peak_torque_n_m,
        profile=args.profile,
        fraction=args.fraction,
        gravity_compensation=args.gravity_compensation,
        settings=settings_from_args(args),
        angle_unit=args.angle_unit,
        column_map=column_map(args.map),
        fixed_rad=fixed_coordinates(args),
    )
    write_assist_result(result, args.out, inputs=inputs)
    print(assist_summary_text(result))
    print(f"{PROG}: wrote {len(result.cases)} assist case(s) to {args.out}")
    message = _status_line(result)
    if message:
        print(f"{PROG}: {message}", file=sys.stderr)
        return EXIT_INFEASIBLE
    return EXIT_OK
