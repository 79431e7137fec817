"""The ``uncertainty`` and ``batch`` commands: parse, call the API, write; nothing else.

:func:`add_parsers` adds both subcommands to ``armrecruit``'s subparsers; each sets
``run`` to :func:`run_uncertainty` or :func:`run_batch`, which return the exit code (0; 1
when some sample-frames are infeasible; bad input raises
:class:`armrecruit.errors.InputError`, which the CLI's ``main`` turns into exit 2).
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
from armrecruit.errors import InputError

__all__ = ["add_parsers", "run_batch", "run_uncertainty"]

PROG = "armrecruit"


def _motion_options(parser: argparse.ArgumentParser) -> None:
    """The motion and solver options of ``armrecruit analyze`` (:mod:`armrecruit.cli_options`)."""
    add_motion_options(parser)
    add_model_option(parser)
    add_load_options(parser, (0.0,))
    add_muscle_options(parser)


def add_parsers(subparsers: Any) -> None:
    """Add ``uncertainty`` and ``batch`` to ``armrecruit``'s subparsers."""
    unc = subparsers.add_parser(
        "uncertainty", help="Monte Carlo / Sobol over model parameters (docs/uncertainty.md)"
    )
    _motion_options(unc)
    unc.add_argument("--samples", type=int, default=100, help="Monte Carlo samples")
    unc.add_argument("--seed", type=int, default=0, help="seed (same seed, same bits)")
    unc.add_argument("--preset", choices=("pm10", "literature", "none"))
    unc.add_argument("--parameters", type=Path, metavar="SPEC.toml", help="parameter spec")
    unc.add_argument("--sobol", action="store_true", help="also Sobol indices (SALib)")
    unc.add_argument(
        "--findings", action=argparse.BooleanOptionalAction, default=True,
        help="run the study's cases per sample for the findings' probabilities",
    )  # fmt: skip
    unc.add_argument(
        "--scheduler", help="tcp://HOST:8786 or 'local' (Dask); env ARMRECRUIT_SCHEDULER"
    )
    unc.add_argument("--workers", type=int, help="local threads (default: all cores)")
    unc.add_argument("--quiet", action="store_true", help="no progress bar")
    unc.add_argument("--out", type=Path, required=True, help="output folder")
    unc.set_defaults(run=run_uncertainty)

    batch = subparsers.add_parser(
        "batch",
        help="run every trial of a manifest CSV (a cohort)",
        description=(
            "Run every trial of a manifest CSV. Required columns: trial, motion, model, "
            "load_kg (one row per trial; load_kg is one load or several separated by ';', "
            "an empty motion is the built-in elbow flexion, paths are relative to the "
            "manifest's folder). Optional columns, the options of "
            "'armrecruit analyze' under the same names (an empty cell takes the default): "
            "passive, ideal_muscles (true/false), min_activation, exponent, reserves_n_m, "
            "lowpass_hz (numbers), angle_unit (deg/rad), derivatives, accelerations_from."
        ),
    )
    batch.add_argument("manifest", type=Path, help="CSV: trial, motion, model, load_kg, ...")
    batch.add_argument("--out", type=Path, required=True, help="output folder")
    batch.set_defaults(run=run_batch)


def run_uncertainty(args: argparse.Namespace) -> int:
    """``armrecruit uncertainty``: check --out, run the study, write it atomically."""
    from armrecruit.export import check_output_destination, write_uncertainty_result
    from armrecruit.uncertainty.api import uncertainty

    inputs = [args.motion, args.parameters]
    check_output_destination(args.out, inputs=inputs)
    settings = settings_from_args(args)
    if settings.kinematics is not None:
        raise InputError(
            "expected the zero-lag kinematics for an uncertainty study; found --kinematics "
            f"{settings.kinematics}; fix: drop --kinematics"
        )
    result = uncertainty(
        args.motion,
        model=args.model,
        loads_kg=args.load_kg,
        samples=args.samples,
        seed=args.seed,
        preset=args.preset,
        parameters=args.parameters,
        sobol=args.sobol,
        findings=args.findings,
        scheduler=args.scheduler,
        workers=args.workers,
        progress=not args.quiet,
        passive=settings.passive,
        ideal_muscles=settings.ideal_muscles,
        min_activation=settings.min_activation,
        exponent=settings.exponent,
        reserves_n_m=settings.reserves_n_m,
        lowpass_hz=settings.lowpass_hz,
        angle_unit=args.angle_unit,
        derivatives=settings.derivatives,
        accelerations_from=settings.accelerations_from,
        column_map=column_map(args.map),
        fixed_rad=fixed_coordinates(args),
    )
    write_uncertainty_result(result, args.out, inputs=inputs)
    print(f"{PROG}: wrote {result.n_samples} samples' bands and probabilities to {args.out}")
    if result.infeasible_share > 0.0:
        print(
            f"{PROG}: {100 * result.infeasible_share:.2f} % of sample-load-frames are "
            "infeasible (the muscles cannot produce the moments); see holdable_load.csv",
            file=sys.stderr,
        )
        return 1
    return 0


def run_batch(args: argparse.Namespace) -> int:
    """``armrecruit batch``: every trial of a manifest, one folder each, plus the cohort."""
    from armrecruit.export import check_output_destination, write_cohort_result
    from armrecruit.uncertainty.batch import read_manifest, run_manifest

    check_output_destination(args.out, inputs=[args.manifest])
    trials = read_manifest(args.manifest)
    check_output_destination(args.out, inputs=[args.manifest, *(t.motion for t in trials)])
    cohort = run_manifest(trials)
    write_cohort_result(cohort, args.out, inputs=[args.manifest])
    print(f"{PROG}: wrote {len(trials)} trial(s) and the cohort tables to {args.out}")
    return 1 if not cohort.all_feasible else 0
