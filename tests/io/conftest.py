"""Fixtures of the I/O tests: small valid files written into a temporary folder."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pytest

VALID_MOT = (
    "Coordinates\n"
    "version=1\n"
    "nRows=6\n"
    "nColumns=3\n"
    "inDegrees=yes\n"
    "Angles are in degrees.\n"
    "endheader\n"
    "time\tr_shoulder_elev\tr_elbow_flex\n"
    "0.0\t1.0\t0.0\n"
    "0.1\t1.5\t10.0\n"
    "0.2\t2.0\t20.0\n"
    "0.3\t2.5\t30.0\n"
    "0.4\t3.0\t40.0\n"
    "0.5\t3.5\t50.0\n"
)


@pytest.fixture()
def valid_mot_text() -> str:
    """A small valid ``.mot`` (6 rows, 2 coordinates, degrees)."""
    return VALID_MOT


@pytest.fixture()
def write_file(tmp_path: Path) -> Callable[[str, str | bytes], Path]:
    """Write text (or bytes, written as is) to ``tmp_path / name``; return the path."""

    def write(name: str, content: str | bytes) -> Path:
        path = tmp_path / name
        if isinstance(content, bytes):
            path.write_bytes(content)
        else:
            path.write_bytes(content.encode("utf-8"))
        return path

    return write


@pytest.fixture(scope="session")
def opensim_quiet():
    """The ``opensim`` module with its console logging reduced to errors, no log file."""
    import opensim

    opensim.Logger.setLevelString("error")
    opensim.Logger.removeFileSink()
    return opensim
