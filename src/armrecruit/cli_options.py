"""The command-line options shared by the commands, defined once.

``analyze``, ``moments``, ``reproduce``, ``assist``, ``uncertainty`` and ``batch`` read a
motion, a model and hand loads the same way, and the solving commands take the same muscle
and solver options; each command's module adds these to its parser and turns them into an
:class:`~armrecruit.settings.AnalysisSettings` with :func:`settings_from_args`.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from pathlib import Path

from armrecruit.errors import InputError
from armrecruit.settings import AnalysisSettings

__all__ = [
    "add_file_options",
    "add_load_options",
    "add_model_option",
    "add_motion_options",
    "add_muscle_options",
    "column_map",
    "fixed_coordinates",
    "settings_from_args",
]


def add_model_option(parser: argparse.ArgumentParser, default: str = "paper") -> None:
    """``--model``: a preset name (every one in
    :data:`armrecruit.model.model.PRESETS`) or a model ``.toml``."""
    from armrecruit.model.model import PRESETS

    parser.add_argument(
        "--model",
        default=default,
        help=f"a preset ({', '.join(PRESETS)}) or a model .toml (default {default})",
    )


def column_map(items: Sequence[str] | None) -> dict[str, str] | None:
    if not items:
        return None
    mapping = {}
    for item in items:
        source, sep, target = item.partition("=")
        if not sep or not source or not target:
            raise InputError(
                f"expected --map FILE_COLUMN=COORDINATE; found {item!r}; "
                "fix: for example --map elbow=r_elbow_flex"
            )
        mapping[source] = target
    return mapping


def add_file_options(parser: argparse.ArgumentParser) -> None:
    """How to read a motion file: its angle unit, column renaming and fixed coordinates."""
    parser.add_argument(
        "--angle-unit", choices=("deg", "rad"), help="unit of a file that does not state it"
    )
    parser.add_argument(
        "--map",
        action="append",
        metavar="FILE_COLUMN=COORDINATE",
        help="rename a motion column to a model coordinate (repeatable)",
    )
    parser.add_argument(
        "--fixed",
        action="append",
        metavar="COORDINATE=VALUE",
        help="hold a coordinate the file does not have constant, in degrees (radians with "
        "--angle-unit rad), e.g. --fixed r_shoulder_elev=0 for an elbow-only recording "
        "(repeatable)",
    )


def add_motion_options(parser: argparse.ArgumentParser) -> None:
    """The optional motion file and how to read, filter and differentiate it."""
    parser.add_argument(
        "motion",
        nargs="?",
        type=Path,
        help="motion file (.mot, .sto, .csv); default: built-in elbow flexion 0-90 deg in 1 s",
    )
    add_file_options(parser)
    parser.add_argument("--lowpass-hz", type=float, help="OpenSim-style low-pass cut-off (Hz)")
    parser.add_argument(
        "--derivatives",
        choices=("spline", "finite-difference"),
        help="quintic spline as OpenSim (default) or the study's finite differences",
    )
    parser.add_argument(
        "--kinematics",
        metavar="causal[:SPEC]",
        help="causal filtering and differentiation (past samples only, as 'armrecruit "
        "stream'), e.g. causal:butterworth,cutoff_hz=15 or causal:kalman; default: zero-lag",
    )


def add_load_options(parser: argparse.ArgumentParser, default: Sequence[float]) -> None:
    parser.add_argument(
        "--load-kg",
        type=float,
        nargs="+",
        default=list(default),
        metavar="KG",
        help=f"hand loads in kg (default: {' '.join(f'{x:g}' for x in default)})",
    )


def add_muscle_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--settings",
        choices=("default", "opensim"),
        default="default",
        help="'opensim': OpenSim 4.6 static optimization's choices (no passive force, "
        "minimum activation 0.01, accelerations from the speeds, 6 Hz low-pass); the "
        "options below override it",
    )
    parser.add_argument(
        "--passive",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="include passive fiber force (default: on)",
    )
    parser.add_argument(
        "--ideal-muscles",
        action="store_true",
        default=None,
        help="F = a F0 (no force-length-velocity)",
    )
    parser.add_argument(
        "--min-activation",
        type=float,
        help="lower activation bound (default 0; OpenSim 4.6: 0.01)",
    )
    parser.add_argument("--exponent", type=float, help="cost exponent p, 1.2 <= p <= 4 (default 2)")
    parser.add_argument(
        "--reserves",
        type=float,
        metavar="T",
        help="reserve actuator per coordinate, torque u*T N m",
    )
    parser.add_argument(
        "--accelerations-from",
        choices=("angles", "speeds"),
        help="'speeds' differentiates a spline of the speeds, as OpenSim's static optimization "
        "(default 'angles')",
    )


def fixed_coordinates(args: argparse.Namespace) -> dict[str, float] | None:
    """``--fixed COORDINATE=VALUE`` options as ``{coordinate: rad}`` (degrees unless
    ``--angle-unit rad``), or None when none were given."""
    import math

    items = getattr(args, "fixed", None)
    if not items:
        return None
    in_degrees = getattr(args, "angle_unit", None) != "rad"
    fixed = {}
    for item in items:
        name, sep, text = item.partition("=")
        try:
            value = float(text)
        except ValueError:
            value = math.nan
        if not sep or not name or not math.isfinite(value):
            raise InputError(
                f"expected --fixed COORDINATE=VALUE with a number; found {item[:40]!r}; "
                "fix: for example --fixed r_shoulder_elev=0"
            )
        fixed[name] = math.radians(value) if in_degrees else value
    return fixed


def settings_from_args(args: argparse.Namespace) -> AnalysisSettings:
    """The ``--settings`` preset with every option given on the command line applied."""
    base = AnalysisSettings.opensim() if args.settings == "opensim" else AnalysisSettings()
    options = {
        "passive": args.passive,
        "ideal_muscles": args.ideal_muscles,
        "min_activation": args.min_activation,
        "exponent": args.exponent,
        "reserves_n_m": args.reserves,
        "lowpass_hz": args.lowpass_hz,
        "derivatives": args.derivatives,
        "accelerations_from": args.accelerations_from,
        "kinematics": getattr(args, "kinematics", None),
    }
    given = {key: value for key, value in options.items() if value is not None}
    if "kinematics" in given and "lowpass_hz" not in given:
        given["lowpass_hz"] = None  # the causal filter replaces the preset's low-pass
    return base.replace(**given) if given else base
