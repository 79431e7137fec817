"""``armrecruit assist`` in-process, through a parser that registers only this command.

:mod:`armrecruit.cli` registers it with :func:`armrecruit.assist.cli.add_parser`; this
harness builds the same kind of parser (argparse errors become InputError, exit 2).
"""

from __future__ import annotations

import argparse
import csv
from pathlib import Path

import numpy as np
import pytest

from armrecruit.assist.cli import add_parser
from armrecruit.errors import InputError
from armrecruit.io import read_storage

from .conftest import ELBOW


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # type: ignore[override]
        raise InputError(f"{message}; fix: see '{self.prog} --help'")


def run_cli(argv: list[str]) -> int:
    parser = _Parser(prog="armrecruit")
    add_parser(parser.add_subparsers(dest="command", required=True, parser_class=_Parser))
    try:
        args = parser.parse_args(argv)
        return args.run(args)
    except InputError:
        return 2


def _rows(path: Path) -> list[dict[str, str]]:
    with path.open(encoding="utf-8") as handle:
        return list(csv.DictReader(handle))


def test_gravity_compensation_sweep_writes_every_file(tmp_path: Path) -> None:
    out = tmp_path / "out"
    argv = ["assist", "--joints", ELBOW, "--load-kg", "0", "1", "--max-activation", "1", "0.8"]
    code = run_cli([*argv, "--gravity-compensation", "0.5", "--out", str(out)])
    assert code == 0
    for cap in ("1", "0.8"):
        for load in ("0", "1"):
            folder = out / f"max_activation_{cap}" / f"load_{load}kg"
            for name in (
                "muscle_forces.sto",
                "activations.sto",
                "passive_forces.sto",
                "assist_torques.sto",
                "frame_status.csv",
            ):
                assert (folder / name).is_file(), folder / name
            torques = read_storage(folder / "assist_torques.sto")
            assert torques.labels == (f"assist_{ELBOW}",)
            assert torques.data.shape == (121, 1)
    summary = _rows(out / "assist_summary.csv")
    assert len(summary) == 4 and summary[0]["coordinate"] == ELBOW
    effect = _rows(out / "assist_effect.csv")
    assert len(effect) == 4 * 7
    html = (out / "report.html").read_text(encoding="utf-8")
    assert html.count("data:image/png;base64,") == 3 and "http" not in html
    for name in ("assist_torque", "assist_activations", "assist_design"):
        assert (out / "figures" / f"{name}.png").is_file()


def test_infeasible_frames_exit_1(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    out = tmp_path / "out"
    argv = ["assist", "--joints", ELBOW, "--load-kg", "5", "--max-activation", "0.5"]
    assert run_cli([*argv, "--gravity-compensation", "1", "--out", str(out)]) == 1
    err = capsys.readouterr().err
    status = _rows(out / "max_activation_0.5" / "load_5kg" / "frame_status.csv")
    flagged = [row for row in status if row["feasible"] == "false"]
    assert flagged
    # the phrase analyze uses too (results.frames_text), on one line
    assert [line for line in err.splitlines() if "infeasible" in line] == [err.splitlines()[-1]]
    first, last = float(flagged[0]["time"]), float(flagged[-1]["time"])
    span = f"t = {first:.4g} s" if len(flagged) == 1 else f"t = {first:.4g} s to {last:.4g} s"
    assert f"5 kg at A = 0.5: {len(flagged)} frame" in err and span in err


@pytest.mark.parametrize(
    "extra",
    [
        ["--joints", "r_wrist", "--fraction", "0.5"],
        ["--joints", ELBOW, "--max-activation", "0", "--fraction", "0.5"],
        ["--joints", ELBOW, "--max-activation", "1.2", "--fraction", "0.5"],
        ["--joints", ELBOW, "--max-activation", "0.005", "--min-activation", "0.01"],
        ["--joints", ELBOW, "--optimal-torque-n-m", "0"],
        ["--joints", ELBOW, "--peak-torque-n-m", "-1"],
        ["--joints", ELBOW, "--profile", "PROFILE", "--fraction", "0.5"],
        ["--joints", ELBOW, "--profile", "PROFILE_SHORT"],
        ["--joints", ELBOW, "--profile", "PROFILE_NO_COLUMN"],
        ["--fraction", "0.5"],
    ],
)
def test_bad_input_exits_2_and_writes_nothing(tmp_path: Path, extra: list[str]) -> None:
    profiles = {
        "PROFILE": "time,assist_r_elbow_flex\n0,1\n1,1\n",
        "PROFILE_SHORT": "time,assist_r_elbow_flex\n0,1\n0.5,1\n",
        "PROFILE_NO_COLUMN": "time,assist_elbow\n0,1\n1,1\n",
    }
    for index, item in enumerate(extra):
        if item in profiles:
            path = tmp_path / f"{item.lower()}.csv"
            path.write_text(profiles[item], encoding="utf-8")
            extra[index] = str(path)
    out = tmp_path / "out"
    assert run_cli(["assist", *extra, "--out", str(out)]) == 2
    assert not out.exists()
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []


def test_profile_inside_out_is_refused(tmp_path: Path) -> None:
    out = tmp_path / "out"
    out.mkdir()
    (out / ".armrecruit-output").write_text("", encoding="utf-8")
    profile = out / "p.csv"
    profile.write_text("time,assist_r_elbow_flex\n0,1\n1,1\n", encoding="utf-8")
    assert run_cli(["assist", "--joints", ELBOW, "--profile", str(profile), "--out", str(out)]) == 2
    assert profile.is_file()


def test_motion_and_solver_options_reach_the_solve(tmp_path: Path) -> None:
    out = tmp_path / "out"
    argv = ["assist", "--joints", ELBOW, "--fraction", "0.5", "--min-activation", "0.02"]
    argv += ["--no-passive", "--exponent", "3", "--lowpass-hz", "6", "--out", str(out)]
    assert run_cli(argv) == 0
    act = read_storage(out / "max_activation_1" / "load_0kg" / "activations.sto").data
    assert act.min() >= 0.02 - 1e-12
    passive = read_storage(out / "max_activation_1" / "load_0kg" / "passive_forces.sto").data
    assert np.all(passive == 0.0)


def test_opensim_settings_and_reserves(tmp_path: Path) -> None:
    out = tmp_path / "out"
    argv = ["assist", "--joints", ELBOW, "--settings", "opensim", "--reserves", "5"]
    assert run_cli([*argv, "--optimal-torque-n-m", "10", "--out", str(out)]) == 0
    act = read_storage(out / "max_activation_1" / "load_0kg" / "activations.sto").data
    assert act.min() >= 0.01 - 1e-12
    status = _rows(out / "max_activation_1" / "load_0kg" / "frame_status.csv")
    assert any(float(row["reserve_r_shoulder_elev_n_m"]) != 0.0 for row in status)
