"""The one-call parse of a Storage file's numbers equals the per-line reader, or defers."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from armrecruit.io import storage
from armrecruit.io.storage import read_storage

HEAD = "Coordinates\nversion=1\ninDegrees=yes\nendheader\ntime\ta\tb\n"


def _per_line(lines: list[str]) -> np.ndarray:
    return np.array([line.split() for line in lines if line.split()], dtype=np.float64)


def test_plain_block_equals_per_line_parse() -> None:
    rng = np.random.default_rng(0)
    values = rng.standard_normal((200, 3)) * 10.0 ** rng.integers(-12, 12, (200, 3))
    values[:, 0] = np.arange(200) * 0.01
    lines = ["\t".join(f"{v:.17g}" for v in row) for row in values[:100]]
    lines += ["  ".join(f"{v:14.8f}" for v in row) for row in values[100:]]
    lines.insert(50, "")
    lines.insert(70, "   \t ")
    parsed = storage._parse_plain_block(lines, 3)
    assert parsed is not None
    np.testing.assert_array_equal(parsed, _per_line(lines))


@pytest.mark.parametrize(
    "rows",
    [
        ["0 1 2", "0.1 1"],  # short row
        ["0 1 2", "0.1 1 2 3"],  # long row
        ["0 1 2", "0.1 x 2"],  # not a number
        ["0 1 2", "0.1 nan 2"],  # not finite
        ["0 1 2", "0 1 2"],  # time not increasing
        ["0 1_000 2"],  # Python float reads it, loadtxt does not
        ["0 \u0661 2"],  # a non-ASCII digit
        ["0 1 2 # note"],  # '#' is no comment marker in a Storage file
        ["0 1 2\x0b"],  # a control character (vertical tab)
        ["0 1 2\x7f"],  # DEL, not printable
        ["0 1\x00 2"],  # NUL
        ["", "  "],  # no data
    ],
)
def test_unusual_blocks_are_left_to_the_per_line_reader(rows: list[str]) -> None:
    assert storage._parse_plain_block(rows, 3) is None


def test_only_printable_ascii_and_tabs_are_plain() -> None:
    # one extra character in a 3-column row: a space or a tab keeps it a plain row; any other
    # printable character makes a 4th cell (not plain either), a control character is refused
    for char in map(chr, range(128)):
        plain = storage._parse_plain_block([f"0\t1 {char} 2"], 3) is not None
        assert plain == (char in " \t"), repr(char)


def test_file_read_is_the_same_on_both_paths(tmp_path: Path, monkeypatch) -> None:
    body = "".join(f"{i / 120:.8f}\t{np.sin(i / 9):.8f}\t{np.cos(i / 7):.8f}\n" for i in range(121))
    path = tmp_path / "m.mot"
    path.write_text(HEAD + body, encoding="utf-8")
    fast = read_storage(path)
    monkeypatch.setattr(storage, "_parse_plain_block", lambda lines, n: None)
    slow = read_storage(path)
    np.testing.assert_array_equal(fast.time_s, slow.time_s)
    np.testing.assert_array_equal(fast.data, slow.data)
    assert (fast.name, fast.labels, fast.in_degrees, fast.header) == (
        slow.name,
        slow.labels,
        slow.in_degrees,
        slow.header,
    )
    assert not fast.data.flags.writeable and not fast.time_s.flags.writeable
