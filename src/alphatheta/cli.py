"""Command line: ``alphatheta analyze`` and ``alphatheta compare``.

The CLI parses arguments, calls :mod:`alphatheta.pipeline` and writes tables and the
report. Exit codes: 0 success, 2 bad input or usage (one-line message on stderr, no
traceback, no output folder), 1 when the output cannot be written.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import NoReturn

from alphatheta import __version__, tables
from alphatheta.analysis import AnalysisSettings
from alphatheta.bands import DEFAULT_BANDS, Band
from alphatheta.errors import InputError, input_error
from alphatheta.outputs import staged_output_dir
from alphatheta.pipeline import run_analysis, run_comparison, run_group_comparison
from alphatheta.report import render_report
from alphatheta.spectrum import WelchSettings

__all__ = ["main"]

EXIT_OK, EXIT_WRITE_FAILED, EXIT_BAD_INPUT = 0, 1, 2


class _UsageError(Exception):
    pass


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:
        raise _UsageError(f"{self.prog}: error: {message}")


def _channels(values: Sequence[str] | None) -> list[str] | None:
    if not values:
        return None
    return [name.strip() for value in values for name in value.split(",") if name.strip()]


def _band(text: str) -> tuple[str, float, float]:
    try:
        name, low, high = text.split(":")
        return name.strip(), float(low), float(high)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected NAME:LOW_HZ:HIGH_HZ, e.g. alpha:8:12; found {text!r}") from None


def _range(text: str) -> tuple[float, float]:
    try:
        low, high = (float(v) for v in text.split(":"))
        return low, high
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected LOW_HZ:HIGH_HZ, e.g. 1:30; found {text!r}") from None


def _build_parser() -> argparse.ArgumentParser:
    common = _Parser(add_help=False)
    common.add_argument("--fs", type=float, metavar="HZ", dest="fs_hz",
                        help="sampling rate in Hz (CSV without a time column, .npy)")
    common.add_argument("--channels", nargs="+", metavar="NAME",
                        help="channels to analyse (space- or comma-separated)")
    common.add_argument("--out", required=True, type=Path, metavar="DIR",
                        help="output folder")
    common.add_argument("--window-s", type=float, default=4.0,
                        help="Welch window in seconds (default 4)")
    common.add_argument("--overlap", type=float, default=0.5,
                        help="window overlap fraction (default 0.5)")
    common.add_argument("--reject-ptp-uv", type=float, default=None, metavar="UV",
                        help="drop windows whose peak-to-peak amplitude exceeds UV microvolts")
    common.add_argument("--integration", choices=("trapezoid", "simpson"),
                        default="trapezoid", help="band-power integration rule")
    common.add_argument("--band", action="append", type=_band, metavar="NAME:LOW:HIGH",
                        help="a band (repeat; replaces the default delta/theta/alpha/beta; "
                        "alpha and theta are required)")
    common.add_argument("--total-range", type=_range, default=(1.0, 30.0),
                        metavar="LOW:HIGH", help="range for relative power (default 1:30)")
    parser = _Parser(prog="alphatheta",
                     description="Alpha/theta EEG analysis before vs after a treatment.")
    parser.add_argument("--version", action="version", version=f"alphatheta {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    analyze = sub.add_parser("analyze", parents=[common],
                             help="band powers, ratios and median frequencies of a recording")
    analyze.add_argument("file", type=Path, help="EDF, BDF, CSV, .npy or .npz recording")
    compare = sub.add_parser("compare", parents=[common],
                             help="compare recordings before and after a treatment")
    compare.add_argument("pre", type=Path,
                         help="recording before, or a CSV of subject,pre,post pairs")
    compare.add_argument("post", type=Path, nargs="?", help="recording after")
    return parser


def _settings(args: argparse.Namespace) -> AnalysisSettings:
    bands = tuple(Band(*b) for b in args.band) if args.band else DEFAULT_BANDS
    for required in ("alpha", "theta"):
        if required not in {b.name for b in bands}:
            raise input_error(f"no {required} band", expected="bands named alpha and theta",
                              found=", ".join(b.name for b in bands),
                              fix=f"add --band {required}:LOW:HIGH")
    return AnalysisSettings(
        welch=WelchSettings(window_s=args.window_s, overlap_fraction=args.overlap),
        bands=bands, total_range_hz=tuple(args.total_range), integration=args.integration,
        reject_ptp_uv=args.reject_ptp_uv)


def _run_analyze(args: argparse.Namespace) -> str:
    analysis = run_analysis(args.file, fs_hz=args.fs_hz, channels=_channels(args.channels),
                            settings=_settings(args))
    with staged_output_dir(args.out) as staging:
        tables.write_band_powers(analysis, staging / "band_powers.csv")
        tables.write_ratios(analysis, staging / "ratios.csv")
        tables.write_windows([(str(args.file), analysis)], staging / "windows.csv")
    s = analysis.spectrum
    return (f"analysed {len(analysis.channel_names)} rows ({', '.join(analysis.channel_names)});"
            f" windows kept {s.n_windows_kept}, dropped {s.n_windows_dropped}; wrote "
            f"{args.out / 'band_powers.csv'} and {args.out / 'ratios.csv'}")


def _is_pairs_list(path: Path) -> bool:
    if path.suffix.lower() != ".csv" or not path.is_file():
        return False
    with path.open(encoding="utf-8-sig") as handle:
        header = handle.readline().strip().lower().replace(" ", "").split(",")
    return {"subject", "pre", "post"} <= set(header)


def _run_compare(args: argparse.Namespace) -> str:
    settings = _settings(args)
    channels = _channels(args.channels)
    if args.post is None:
        if not _is_pairs_list(args.pre):
            raise input_error(
                f"compare got one file, {args.pre}",
                expected="PRE and POST recordings, or a CSV with header subject,pre,post",
                found="one file that is not a list of pairs",
                fix="pass both recordings or a subject,pre,post list")
        group = run_group_comparison(args.pre, fs_hz=args.fs_hz, channels=channels,
                                     settings=settings)
        first = group.comparisons[0]
        html_text = render_report(first, stats=group.statistics,
                                  pre_label=f"{group.subjects[0]}: {first.pre_analysis.source}",
                                  post_label=f"{group.subjects[0]}: "
                                  f"{first.post_analysis.source}")
        with staged_output_dir(args.out) as staging:
            tables.write_summary(group.comparisons, staging / "summary.csv",
                                 subjects=group.subjects)
            tables.write_statistics(group.statistics, staging / "statistics.csv")
            tables.write_windows(
                [(f"{s}:{when}", getattr(c, f"{when}_analysis"))
                 for s, c in zip(group.subjects, group.comparisons, strict=True)
                 for when in ("pre", "post")], staging / "windows.csv")
            (staging / "report.html").write_text(html_text, encoding="utf-8")
        return (f"compared {len(group.subjects)} subjects; wrote summary.csv, "
                f"statistics.csv and report.html to {args.out}")
    comparison = run_comparison(args.pre, args.post, fs_hz=args.fs_hz, channels=channels,
                                settings=settings)
    html_text = render_report(comparison, pre_label=str(args.pre), post_label=str(args.post))
    with staged_output_dir(args.out) as staging:
        tables.write_summary([comparison], staging / "summary.csv")
        tables.write_windows([("pre", comparison.pre_analysis),
                              ("post", comparison.post_analysis)], staging / "windows.csv")
        (staging / "report.html").write_text(html_text, encoding="utf-8")
    return f"wrote summary.csv and report.html to {args.out}"


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line.

    Parameters
    ----------
    argv : sequence of str, optional
        Arguments without the program name (default ``sys.argv[1:]``).

    Returns
    -------
    int
        0 on success, 2 for bad input or usage, 1 if the output could not be written.
    """
    parser = _build_parser()
    try:
        args = parser.parse_args(None if argv is None else list(argv))
        message = _run_analyze(args) if args.command == "analyze" else _run_compare(args)
    except _UsageError as exc:
        print(parser.format_usage().rstrip(), file=sys.stderr)
        print(exc, file=sys.stderr)
        return EXIT_BAD_INPUT
    except InputError as exc:
        print(f"alphatheta: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except SystemExit as exc:  # --help and --version
        return int(exc.code or 0)
    except OSError as exc:
        print(f"alphatheta: error: cannot write output: {exc}", file=sys.stderr)
        return EXIT_WRITE_FAILED
    print(message)
    return EXIT_OK


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
