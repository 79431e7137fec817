"""Own data (issue 11, item 3): names as written, time headers, fixed coordinates, units."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest

from armrecruit.errors import InputError, UnitWarning
from armrecruit.io.storage import write_storage
from armrecruit.io.trajectory import (
    Trajectory,
    describe_trajectory,
    fix_coordinates,
    read_trajectory,
)

ELBOW_DEG = np.linspace(0.0, 90.0, 11)


def _csv(tmp_path: Path, header: str, scale: float = 1.0) -> Path:
    path = tmp_path / "m.csv"
    rows = "".join(
        f"{i * 0.1 * scale!r},{q!r},{q / 2!r}\n" for i, q in enumerate(ELBOW_DEG.tolist())
    )
    path.write_text(header + "\n" + rows)
    return path


def test_column_map_takes_the_name_as_written_or_stripped(tmp_path: Path) -> None:
    path = _csv(tmp_path, "time,elbow_deg,shoulder_deg")
    target = {"elbow_deg": "r_elbow_flex", "shoulder_deg": "r_shoulder_elev"}
    as_written = read_trajectory(path, column_map=target)
    stripped = read_trajectory(
        path, column_map={"elbow": "r_elbow_flex", "shoulder": "r_shoulder_elev"}
    )
    assert as_written.names == stripped.names == ("r_elbow_flex", "r_shoulder_elev")
    np.testing.assert_array_equal(as_written.angles_rad[:, 0], np.deg2rad(ELBOW_DEG))
    with pytest.raises(InputError, match="'elbow_rad'"):
        read_trajectory(path, column_map={"elbow_rad": "r_elbow_flex"})


@pytest.mark.parametrize(
    ("header", "scale"),
    [("time", 1.0), ("Time (s)", 1.0), ("t", 1.0), ("time_s", 1.0), ("TIME", 1.0),
     ("time_ms", 1000.0), ("Time (ms)", 1000.0)],
)  # fmt: skip
def test_common_time_headers_are_accepted(header: str, scale: float, tmp_path: Path) -> None:
    path = _csv(tmp_path, f"{header},elbow_deg,shoulder_deg", scale)
    np.testing.assert_allclose(read_trajectory(path).time_s, np.arange(11) * 0.1, rtol=1e-12)


def test_fix_coordinates_adds_constant_columns() -> None:
    elbow = Trajectory(np.arange(5) / 120.0, np.deg2rad(ELBOW_DEG[:5, None]), ("r_elbow_flex",))
    fixed = fix_coordinates(elbow, {"r_shoulder_elev": 0.25})
    assert fixed.names == ("r_elbow_flex", "r_shoulder_elev")
    np.testing.assert_array_equal(fixed.angles_rad[:, 1], 0.25)
    np.testing.assert_array_equal(fixed.angles_rad[:, 0], elbow.angles_rad[:, 0])
    assert "fixed r_shoulder_elev=0.25 rad" in fixed.source
    with pytest.raises(InputError, match="does not already hold"):
        fix_coordinates(elbow, {"r_elbow_flex": 0.0})
    with pytest.raises(InputError, match="a finite angle"):
        fix_coordinates(elbow, {"r_shoulder_elev": float("nan")})
    with pytest.raises(InputError, match="a number"):
        fix_coordinates(elbow, {"r_shoulder_elev": "0"})  # type: ignore[dict-item]


def test_radians_declared_as_degrees_warn_once(tmp_path: Path) -> None:
    path = tmp_path / "r.csv"
    angles = np.linspace(0.0, 1.6, 11).tolist()
    path.write_text("time,elbow_deg\n" + "".join(f"{i / 10},{q}\n" for i, q in enumerate(angles)))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        read_trajectory(path)
    units = [w for w in caught if issubclass(w.category, UnitWarning)]
    assert len(units) == 1 and "looks like radians" in str(units[0].message)
    assert "--angle-unit rad" in str(units[0].message)  # the CLI's way to say it
    assert "\n" not in str(units[0].message)
    with warnings.catch_warnings():
        warnings.simplefilter("error", UnitWarning)
        read_trajectory(_csv(tmp_path, "time,elbow_deg,shoulder_deg"))  # 0-90 deg: no warning


def test_degrees_declared_as_radians_are_refused(tmp_path: Path) -> None:
    path = _csv(tmp_path, "time,elbow_rad,shoulder_rad")
    with pytest.raises(
        InputError,
        match=r"found 90.0 in column 'elbow_rad', which looks like degrees.*--angle-unit deg",
    ):
        read_trajectory(path)
    path.write_text("time,elbow\n0,0\n0.1,6.28\n")
    assert read_trajectory(path, angle_unit="rad").angles_rad.max() == 6.28


def test_describe_shows_ranges_in_degrees(tmp_path: Path) -> None:
    info = describe_trajectory(_csv(tmp_path, "time,elbow_deg,shoulder_deg"))
    assert info.ranges == ((0.0, 90.0), (0.0, 45.0)) and not info.is_result
    assert "  elbow: 0 to 90 deg" in info.to_text()
    radians = tmp_path / "r.sto"
    write_storage(
        radians,
        "Coordinates",
        np.arange(3.0),
        np.c_[[0.0, 0.5, np.pi / 2]],
        ["q"],
        in_degrees=False,
    )
    assert "  q: 0 to 90 deg" in describe_trajectory(radians).to_text()


@pytest.mark.parametrize(
    ("title", "labels"),
    [
        ("Inverse Dynamics", ["r_shoulder_elev_moment", "r_elbow_flex_moment"]),
        ("Static Optimization forces (N)", ["TRIlong", "BIClong"]),
        ("Results", ["BRA", "BICshort"]),
    ],
)
def test_describe_does_not_talk_about_angle_units_for_result_files(
    title: str, labels: list[str], tmp_path: Path
) -> None:
    path = tmp_path / "results.sto"
    write_storage(path, title, np.arange(3.0), np.ones((3, 2)) * 300.0, labels, in_degrees=False)
    info = describe_trajectory(path)
    text = info.to_text()
    assert info.is_result and info.angle_unit is None
    assert "angle unit" not in text and "deg" not in text and "results" in text


def test_an_elbow_only_csv_runs_with_a_fixed_shoulder(tmp_path: Path) -> None:
    from armrecruit.pipeline import analyze

    path = tmp_path / "elbow.csv"
    t = np.arange(121) / 120.0
    rows = "".join(f"{a!r},{b!r}\n" for a, b in zip(t.tolist(), (90.0 * t).tolist(), strict=True))
    path.write_text("Time (s),elbow_deg\n" + rows)
    motion = read_trajectory(path, column_map={"elbow_deg": "r_elbow_flex"})
    result = analyze(fix_coordinates(motion, {"r_shoulder_elev": 0.0}), model="arm26")
    assert result.cases[0].feasible.all()
