"""Hostile motion files (issue 14): each case exits 2 with one line, or reads correctly.

C1, C2, H1, H4, M2, M3, M5 and the millisecond time column; every case here failed
(exit 3, a hang, a wrong message or a silently wrong time) before the fix.
"""

from __future__ import annotations

import os
import warnings
from pathlib import Path

import numpy as np
import pytest

from armrecruit.cli import main
from armrecruit.errors import InputError, UnitWarning
from armrecruit.io.csv import read_csv
from armrecruit.io.storage import read_storage
from armrecruit.io.trajectory import Trajectory, read_trajectory

HEAD = "Coordinates\nversion=1\ninDegrees=yes\nendheader\n"


def _mot(path: Path, time_s: np.ndarray, elbow_deg: np.ndarray, labels: str = "") -> Path:
    labels = labels or "time\tr_shoulder_elev\tr_elbow_flex"
    rows = "".join(
        f"{t!r}\t0.0\t{q!r}\n" for t, q in zip(time_s.tolist(), elbow_deg.tolist(), strict=True)
    )
    path.write_text(HEAD + labels + "\n" + rows, encoding="utf-8")
    return path


def _one_line_exit_2(argv: list[str], out: Path, capsys: pytest.CaptureFixture[str]) -> str:
    code = main([*argv, "--out", str(out)])
    err = capsys.readouterr().err
    lines = [line for line in err.splitlines() if "warning" not in line]
    assert code == 2, err
    assert len(lines) == 1 and lines[0].startswith("armrecruit: error: expected "), err
    assert "Traceback" not in err and not out.exists()
    return lines[0]


def test_c1_a_time_column_spanning_a_huge_range_is_bad_input(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    time_s = np.r_[-1e308, np.arange(1.0, 121.0)]
    motion = _mot(tmp_path / "huge.mot", time_s, np.linspace(0.0, 90.0, 121))
    line = _one_line_exit_2(["analyze", str(motion)], tmp_path / "out", capsys)
    assert "time steps resolvable" in line and "-1e+308 s" in line
    # built in Python, the same trajectory is refused on construction
    with pytest.raises(InputError, match="time steps resolvable"):
        Trajectory(time_s, np.zeros((121, 1)), ("r_elbow_flex",))


def test_c1_a_singular_spline_system_is_bad_input_not_a_crash() -> None:
    # the spline called directly (no Trajectory check) refuses the singular system itself
    from armrecruit.kinematics.spline import natural_quintic_spline

    time_s = np.r_[-1e308, np.arange(1.0, 121.0)]
    with pytest.raises(InputError, match="a regular spline system"):
        natural_quintic_spline(time_s, np.zeros(121))


@pytest.mark.parametrize("cutoff", ["1e-9", "0.001", "60", "1e308"])
def test_c2_cutoffs_outside_the_valid_range_name_the_range(
    cutoff: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    motion = _mot(tmp_path / "m.mot", np.arange(121) / 120.0, np.linspace(0.0, 90.0, 121))
    line = _one_line_exit_2(
        ["analyze", str(motion), "--lowpass-hz", cutoff], tmp_path / "out", capsys
    )
    assert "[0.006, 60) Hz" in line


def test_h1_duplicate_labels_are_found_in_linear_time_and_columns_are_bounded(
    tmp_path: Path,
) -> None:
    # 200,000 labels took minutes with the quadratic check; now the column bound refuses at
    # once, and a duplicate among 5,000 labels is named (a few names quoted, not all)
    many = tmp_path / "many.mot"
    many.write_text(HEAD + "time\t" + "\t".join(f"c{i}" for i in range(200_000)) + "\n0\n")
    with pytest.raises(InputError, match="at most 10000 columns"):
        read_storage(many)
    labels = [f"c{i % 2500}" for i in range(5000)]
    dup = tmp_path / "dup.mot"
    dup.write_text(HEAD + "time\t" + "\t".join(labels) + "\n" + "0\t" * 5000 + "0\n")
    with pytest.raises(InputError, match="more than once") as excinfo:
        read_storage(dup)
    assert "(2500 in all)" in str(excinfo.value) and len(str(excinfo.value)) < 400
    wide = tmp_path / "wide.csv"
    wide.write_text("time," + ",".join(f"c{i}" for i in range(20_000)) + "\n")
    with pytest.raises(InputError, match="at most 10000 columns"):
        read_csv(wide)


def test_h4_files_beyond_the_size_limit_are_refused_before_reading(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    sparse = tmp_path / "sparse.mot"
    with sparse.open("wb") as handle:  # 4 GiB, sparse: nothing is written to disk
        handle.truncate(4 * 2**30)
    with pytest.raises(InputError, match=r"at most 1073741824 bytes .* found 4294967296 bytes"):
        read_storage(sparse)
    motion = _mot(tmp_path / "m.mot", np.arange(121) / 120.0, np.linspace(0.0, 90.0, 121))
    size = motion.stat().st_size
    with pytest.raises(InputError, match="ARMRECRUIT_MAX_INPUT_BYTES"):
        read_trajectory(motion, max_bytes=size - 1)
    assert read_trajectory(motion, max_bytes=size).time_s.size == 121
    monkeypatch.setenv("ARMRECRUIT_MAX_INPUT_BYTES", str(size - 1))
    with pytest.raises(InputError, match=f"at most {size - 1} bytes"):
        read_trajectory(motion)
    monkeypatch.setenv("ARMRECRUIT_MAX_INPUT_BYTES", "lots")
    with pytest.raises(InputError, match="a positive integer"):
        read_trajectory(motion)


def test_m2_a_huge_bad_cell_is_quoted_short(tmp_path: Path) -> None:
    cell = "9" * 10_000 + "x"
    for name, text in (
        ("m.mot", f"{HEAD}time\ta\n0\t1\n0.1\t{cell}\n"),
        ("n.mot", f"{HEAD}time\ta\n0\t1\n0.1\tnan{'0' * 10_000}\n"),
        ("m.csv", f"time,a_deg\n0,1\n0.1,{cell}\n"),
        ("n.csv", f"time,a_deg\n0,1\n0.1,{'9' * 400}e9999\n"),
    ):
        path = tmp_path / name
        path.write_text(text)
        with pytest.raises(InputError) as excinfo:
            read_trajectory(path)
        assert len(str(excinfo.value)) < 300, (name, len(str(excinfo.value)))


def test_m2_a_million_digit_bad_cell_is_named_at_once(tmp_path: Path) -> None:
    """The cell check splits a run of digits one way only: the earlier pattern (digits, an
    optional point, digits) tried every split before failing, 3.7 s for 10,000 digits and
    growing with the square (hours for this file); now the file is refused in linear time."""
    path = tmp_path / "m.mot"
    path.write_text(f"{HEAD}time\ta\n0\t1\n0.1\t{'9' * 1_000_000}x\n")
    with pytest.raises(InputError, match="line 7, column 2") as excinfo:
        read_trajectory(path)
    assert len(str(excinfo.value)) < 300


def test_m3_messages_show_plain_numbers(tmp_path: Path) -> None:
    path = tmp_path / "m.csv"
    path.write_text("time,a_deg\n0.25,1\n0.25,2\n")
    with pytest.raises(InputError) as excinfo:
        read_trajectory(path)
    assert "np.float64" not in str(excinfo.value) and "time 0.25 s on line 3" in str(excinfo.value)


@pytest.mark.parametrize("kind", ["char-device", "fifo", "folder"])
def test_m5_special_files_are_named_for_what_they_are(
    kind: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "motion.mot"
    if kind == "char-device":
        path.symlink_to("/dev/zero")
        expected = "a character device"
    elif kind == "fifo":
        os.mkfifo(path)
        expected = "a named pipe (FIFO)"
    else:
        path.mkdir()
        expected = "a folder"
    line = _one_line_exit_2(["analyze", str(path)], tmp_path / "out", capsys)
    assert f"found {expected}" in line


def test_a_millisecond_time_column_is_converted(tmp_path: Path) -> None:
    csv = tmp_path / "m.csv"
    csv.write_text("time_ms,r_elbow_flex_deg\n" + "".join(f"{i * 10},{i}\n" for i in range(10)))
    np.testing.assert_allclose(read_trajectory(csv).time_s, np.arange(10) * 0.01)
    mot = _mot(tmp_path / "m.mot", np.arange(10) * 10.0, np.arange(10.0) * 5, "time_ms\ta\tb")
    np.testing.assert_allclose(read_trajectory(mot).time_s, np.arange(10) * 0.01)


def test_seconds_that_look_like_milliseconds_warn_once(tmp_path: Path) -> None:
    motion = _mot(tmp_path / "m.mot", np.arange(2000) * 8.0, np.linspace(0.0, 90.0, 2000))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        read_trajectory(motion)
    messages = [str(w.message) for w in caught if issubclass(w.category, UnitWarning)]
    assert len(messages) == 1 and "look like milliseconds" in messages[0]
