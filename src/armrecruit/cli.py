"""Command-line interface: parses arguments and calls the pipeline, nothing else.

Exit codes: 0 success; 1 the run finished but some frames were infeasible (the muscles
cannot produce the moments) or, rarely, not converged (see ``frame_status.csv``); 2 bad
input (one line on stderr, no output written); 3 an internal error (one line;
``ARMRECRUIT_DEBUG=1`` shows the traceback).
"""

from __future__ import annotations

import argparse
import os
import sys
import traceback
import warnings
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from armrecruit.cli_options import (
    add_file_options,
    add_load_options,
    add_model_option,
    add_motion_options,
    add_muscle_options,
    column_map,
    fixed_coordinates,
    settings_from_args,
)
from armrecruit.errors import ArmRecruitError, InputError, OptionalDependencyError
from armrecruit.settings import STUDY_LOADS_KG

__all__ = ["main"]

PROG = "armrecruit"
EXIT_OK, EXIT_INFEASIBLE, EXIT_INPUT, EXIT_INTERNAL = 0, 1, 2, 3


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (exit 2), as every other bad input."""

    def error(self, message: str) -> None:  # type: ignore[override]
        raise InputError(f"{message}; fix: see '{self.prog} --help'")

    def parse_args(self, args=None, namespace=None):  # type: ignore[no-untyped-def,override]
        """As argparse, but arguments left over are reported with the help of the
        subcommand they were given to (``armrecruit analyze --help``)."""
        parsed, extras = self.parse_known_args(args, namespace)
        if extras:
            prog = getattr(parsed, "subcommand_prog", self.prog)
            raise InputError(
                f"unrecognized arguments: {' '.join(extras)}; fix: see '{prog} --help'"
            )
        return parsed


def _add_inspect(sub: Any) -> None:
    inspect = sub.add_parser("inspect", help="describe a motion file")
    inspect.add_argument("motion", type=Path)
    inspect.add_argument("--angle-unit", choices=("deg", "rad"))
    inspect.set_defaults(run=_run_inspect)


def _add_moments(sub: Any) -> None:
    moments = sub.add_parser("moments", help="kinematics and joint moments for each hand load")
    add_motion_options(moments)
    add_model_option(moments, "arm26")
    add_load_options(moments, (0.0,))
    moments.add_argument("--out", type=Path, required=True, help="output folder")
    moments.set_defaults(run=_run_moments)


def _add_analyze(sub: Any) -> None:
    analyze = sub.add_parser("analyze", help="muscle forces and activations (static optimization)")
    add_motion_options(analyze)
    add_model_option(analyze, "paper")
    add_load_options(analyze, (0.0,))
    add_muscle_options(analyze)
    analyze.add_argument("--out", type=Path, required=True, help="output folder")
    analyze.add_argument(
        "--no-report",
        action="store_true",
        help="skip the figures and report.html; then a motion of more than 2**18 frames is "
        "streamed to the files block by block (the same files, far less memory)",
    )
    analyze.add_argument(
        "--figure-format", choices=("png", "svg", "pdf"), default="png", help="default png"
    )
    analyze.add_argument(
        "--format",
        choices=("sto", "parquet"),
        default="sto",
        help="per-frame tables as OpenSim .sto text (default) or Parquet (large runs; needs "
        "the parquet extra)",
    )
    analyze.set_defaults(run=_run_analyze)


def _add_reproduce(sub: Any) -> None:
    reproduce = sub.add_parser(
        "reproduce", help="reproduce the study: sweeps, findings, figures, report"
    )
    reproduce.add_argument(
        "--motion", type=Path, help="motion file (default: built-in elbow flexion)"
    )
    add_file_options(reproduce)
    add_model_option(reproduce, "paper")
    add_load_options(reproduce, STUDY_LOADS_KG)
    reproduce.add_argument("--lowpass-hz", type=float, help="OpenSim-style low-pass cut-off (Hz)")
    reproduce.add_argument(
        "--derivatives",
        choices=("spline", "finite-difference"),
        help="quintic spline as OpenSim (default) or the study's finite differences",
    )
    reproduce.set_defaults(kinematics=None)
    add_muscle_options(reproduce)
    reproduce.add_argument(
        "--reference-moments", type=Path, help="OpenSim inverse-dynamics .sto to overlay"
    )
    reproduce.add_argument(
        "--reference-forces", type=Path, help="OpenSim static-optimization force .sto to overlay"
    )
    reproduce.add_argument(
        "--out", type=Path, default=Path("results"), help="output folder (default results)"
    )
    reproduce.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    reproduce.set_defaults(run=_run_reproduce)


def _build_parser() -> argparse.ArgumentParser:
    from armrecruit.assist.cli import add_parser as add_assist_parser
    from armrecruit.opensim_tools.fit_geometry import add_fit_geometry_parser
    from armrecruit.stream.cli import add_parser as add_stream_parser
    from armrecruit.uncertainty.cli import add_parsers as add_uncertainty_parsers

    parser = _Parser(prog=PROG, description="Muscle recruitment during elbow flexion.")
    parser.add_argument("--version", action="version", version=f"%(prog)s {_version()}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for add in (_add_inspect, _add_moments, _add_analyze, _add_reproduce):
        add(sub)
    add_assist_parser(sub)
    add_stream_parser(sub)
    add_uncertainty_parsers(sub)
    add_fit_geometry_parser(sub).set_defaults(run=_run_fit_geometry)
    for subparser in sub.choices.values():
        subparser.set_defaults(subcommand_prog=subparser.prog)
    return parser


def _version() -> str:
    from armrecruit._version import __version__

    return __version__


# --------------------------------------------------------------------------- commands
def _run_inspect(args: argparse.Namespace) -> int:
    from armrecruit.io.trajectory import describe_trajectory

    info = describe_trajectory(args.motion, angle_unit=args.angle_unit)
    print(info.to_text())
    return EXIT_OK


def _motion_kwargs(args: argparse.Namespace) -> dict[str, Any]:
    return {
        "angle_unit": args.angle_unit,
        "column_map": column_map(getattr(args, "map", None)),
        "fixed_rad": fixed_coordinates(args),
    }


def _run_moments(args: argparse.Namespace) -> int:
    from armrecruit.export import check_output_destination, write_moments_result
    from armrecruit.pipeline import compute_joint_moments

    check_output_destination(args.out, inputs=[args.motion])
    result = compute_joint_moments(
        args.motion,
        model=args.model,
        loads_kg=args.load_kg,
        lowpass_hz=args.lowpass_hz,
        derivatives=args.derivatives,
        kinematics=args.kinematics,
        **_motion_kwargs(args),
    )
    write_moments_result(result, args.out, inputs=[args.motion])
    print(f"{PROG}: wrote joint moments for {len(result.cases)} load case(s) to {args.out}")
    return EXIT_OK


def _run_analyze(args: argparse.Namespace) -> int:
    from armrecruit.export import analyze_to_files, check_output_destination, write_analysis
    from armrecruit.pipeline import analyze
    from armrecruit.report.analysis import summary_text

    check_output_destination(args.out, inputs=[args.motion])
    options = {
        "model": args.model,
        "loads_kg": args.load_kg,
        "settings": settings_from_args(args),
        **_motion_kwargs(args),
    }
    if args.no_report:  # the files only: a long motion is streamed to them block by block
        result: Any = analyze_to_files(
            args.motion, args.out, inputs=[args.motion], format=args.format, **options
        )
    else:
        result = analyze(args.motion, **options)
        write_analysis(
            result,
            args.out,
            inputs=[args.motion],
            figure_format=args.figure_format,
            format=args.format,
        )
    print(summary_text(result))
    where = "" if args.no_report else f"; report: {Path(args.out) / 'report.html'}"
    print(f"{PROG}: wrote {len(result.cases)} load case(s) to {args.out}{where}")
    message = result.status_text()
    if message:
        print(f"{PROG}: {message}", file=sys.stderr)
        return EXIT_INFEASIBLE
    return EXIT_OK


def _run_reproduce(args: argparse.Namespace) -> int:
    from armrecruit.study import reproduce

    progress: Callable[[str], None] | None = None
    if not args.quiet:

        def progress(message: str) -> None:
            print(f"{PROG}: {message}", file=sys.stderr, flush=True)

    if args.passive is not None:
        raise InputError(
            "expected no --passive/--no-passive for reproduce; found one; fix: drop it "
            "(reproduce solves every case with and without passive force)"
        )
    result = reproduce(
        motion=args.motion,
        model=args.model,
        loads_kg=args.load_kg,
        settings=settings_from_args(args),
        lowpass_hz=args.lowpass_hz,
        angle_unit=args.angle_unit,
        column_map=column_map(args.map),
        fixed_rad=fixed_coordinates(args),
        reference_moments=args.reference_moments,
        reference_forces=args.reference_forces,
        out=args.out,
        progress=progress,
    )
    print(f"{PROG}: wrote the report to {Path(args.out) / 'report.html'}")
    # Frames the muscles cannot hold at the study's loads are part of the answer (the
    # report's load limit and findings), not a failed run: only a solver failure exits 1.
    held = [case for case in result.cases if not case.all_feasible]
    if held:
        loads = sorted({f"{case.load_kg:g} kg" for case in held}, key=lambda t: float(t[:-3]))
        print(
            f"{PROG}: note: the muscles cannot hold {', '.join(loads)} through the whole "
            "motion (see the report's load limit and solver status)",
            file=sys.stderr,
        )
    unconverged = any(case.unconverged_frames.size for case in result.cases)
    return EXIT_INFEASIBLE if unconverged else EXIT_OK


def _run_fit_geometry(args: argparse.Namespace) -> int:
    return int(args.func(args))


# --------------------------------------------------------------------------- entry point
def _format_warning(message: warnings.WarningMessage | Warning | str) -> str:
    return f"{PROG}: warning: {message}"


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit code (see the module docstring)."""
    parser = _build_parser()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            args = parser.parse_args(_loads_before_motion(sys.argv[1:] if argv is None else argv))
            code = args.run(args)
        except SystemExit as exit_:  # --help and --version
            return int(exit_.code or 0)
        except (InputError, OptionalDependencyError) as error:
            # bad input prints exactly one line: warnings only matter when the run goes on
            print(f"{PROG}: error: {_one_line(error)}", file=sys.stderr)
            return EXIT_INPUT
        except ArmRecruitError as error:
            print(f"{PROG}: error: {_one_line(error)}", file=sys.stderr)
            return EXIT_INTERNAL
        except KeyboardInterrupt:
            print(f"{PROG}: interrupted; nothing was written", file=sys.stderr)
            return 130
        except BrokenPipeError:  # e.g. 'armrecruit inspect FILE | head': the reader left
            _silence_stdout()
            return EXIT_OK
        except Exception as error:
            if os.environ.get("ARMRECRUIT_DEBUG"):
                traceback.print_exc()
            print(
                f"{PROG}: internal error ({type(error).__name__}: {_one_line(error)}); nothing "
                "was written; "
                "rerun with ARMRECRUIT_DEBUG=1 for the traceback and please report it",
                file=sys.stderr,
            )
            return EXIT_INTERNAL
        _flush_warnings(caught)
    return code


def _silence_stdout() -> None:
    """Point stdout at /dev/null so the interpreter's final flush cannot fail again."""
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, sys.stdout.fileno())


_MAX_MESSAGE_CHARS = 2000


def _one_line(error: BaseException) -> str:
    """The error's message on one line, at most :data:`_MAX_MESSAGE_CHARS` characters."""
    text = " ".join(str(error).split())
    if len(text) > _MAX_MESSAGE_CHARS:
        text = text[: _MAX_MESSAGE_CHARS - 3] + "..."
    return text


def _loads_before_motion(argv: Sequence[str]) -> list[str]:
    """Move a motion file written after ``--load-kg`` values in front of the option.

    ``--load-kg 0 5 motion.mot`` would otherwise give argparse ``motion.mot`` as a load.
    Tokens after ``--load-kg`` that are numbers stay loads; the first one that is neither a
    number nor an option is the positional motion file.
    """
    args = list(argv)
    if "--load-kg" not in args:
        return args
    at = args.index("--load-kg")
    end = at + 1
    while end < len(args) and _is_number(args[end]):
        end += 1
    if end < len(args) and not args[end].startswith("-") and end > at + 1:
        motion = args.pop(end)
        args.insert(at, motion)
    return args


def _is_number(token: str) -> bool:
    try:
        float(token)
    except ValueError:
        return False
    return True


def _flush_warnings(caught: list[warnings.WarningMessage]) -> None:
    seen = set()
    for item in caught:
        text = str(item.message)
        if text not in seen and issubclass(item.category, UserWarning):
            seen.add(text)
            print(_format_warning(text), file=sys.stderr)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
