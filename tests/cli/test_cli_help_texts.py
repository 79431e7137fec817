"""What the CLI tells a user who asks for help or gets an argument wrong."""

from __future__ import annotations

from pathlib import Path

import pytest

from armrecruit.cli import main
from armrecruit.model.model import PRESETS
from armrecruit.uncertainty.batch import OPTIONAL_COLUMNS, REQUIRED_COLUMNS


def _help(capsys: pytest.CaptureFixture[str], *argv: str) -> str:
    assert main([*argv, "--help"]) == 0
    return " ".join(capsys.readouterr().out.split())


@pytest.mark.parametrize("command", ["moments", "analyze", "assist", "uncertainty", "stream"])
def test_model_help_names_every_preset(capsys: pytest.CaptureFixture[str], command: str) -> None:
    text = _help(capsys, command)
    if "--model" not in text:
        pytest.fail(f"'{command} --help' has no --model option")
    for preset in PRESETS:
        assert preset in text, (command, preset)


@pytest.mark.parametrize("command", ["analyze", "moments", "reproduce"])
def test_a_stray_argument_points_at_the_subcommand_help(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, command: str
) -> None:
    assert main([command, "--no-such-option", "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert "--no-such-option" in err
    assert f"'armrecruit {command} --help'" in err


def test_a_stray_argument_without_a_command_points_at_the_main_help(
    capsys: pytest.CaptureFixture[str],
) -> None:
    assert main(["--no-such-option"]) == 2
    assert "'armrecruit --help'" in capsys.readouterr().err


def test_help_for_every_command_still_works(capsys: pytest.CaptureFixture[str]) -> None:
    for command in ("inspect", "moments", "analyze", "reproduce", "assist", "stream"):
        assert _help(capsys, command)


def test_batch_help_lists_every_manifest_column(capsys: pytest.CaptureFixture[str]) -> None:
    text = _help(capsys, "batch")
    for column in (*REQUIRED_COLUMNS, *OPTIONAL_COLUMNS):
        assert column in text, column
