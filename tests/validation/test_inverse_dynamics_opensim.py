"""Inverse dynamics against OpenSim 4.6's InverseDynamicsTool on arm26 (docs/validation.md).

Tolerance: RMS error <= 0.1 % of the peak |moment| of each joint over the whole trial.
Both sides use the same model numbers and quintic interpolating splines with natural end
conditions, so the unfiltered cases agree to ~1e-9 (the files print 8 decimals); the 0.1 %
leaves room for the 6 Hz case, where OpenSim's filter recursion copies its first three
samples of each pass unfiltered and the filter of armrecruit.kinematics starts from a zero
state (0.09 % RMS, largest in the last frame). A wrong mass, COM, axis or a missing velocity
term moves the moments by > 1 %.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from armrecruit.dynamics.inverse import inverse_dynamics
from armrecruit.io.trajectory import read_trajectory
from armrecruit.kinematics.derivatives import compute_kinematics
from armrecruit.model.model import ArmModel, load_model
from armrecruit.opensim_tools.inverse_dynamics import (
    run_opensim_inverse_dynamics,
    write_motion_file,
)

pytestmark = pytest.mark.opensim

RMS_TOLERANCE = 1e-3  # fraction of the peak |moment| of each joint
LOADS_KG = (2.0, 5.0, 8.0)
COLUMNS = ("r_shoulder_elev_moment", "r_elbow_flex_moment")
# OpenSim's output times may be shifted by -2e-7 s; the motions are sampled at >= 100 Hz
TIME_MATCH_S = 1e-6


def read_sto(path: Path) -> tuple[np.ndarray, np.ndarray, tuple[str, ...]]:
    lines = path.read_text().splitlines()
    end = next(i for i, line in enumerate(lines) if line.strip() == "endheader")
    labels = tuple(lines[end + 1].split())
    data = np.loadtxt(lines[end + 2 :], ndmin=2)
    return data[:, 0], data[:, 1:], labels[1:]


def on_motion_frames(time_s: np.ndarray, values: np.ndarray, motion_time_s: np.ndarray):
    """Rows of ``values`` at the motion's frames (drops OpenSim's padded frames, if any)."""
    index = np.searchsorted(time_s, motion_time_s - TIME_MATCH_S)
    index = np.minimum(index, time_s.size - 1)
    assert np.all(np.abs(time_s[index] - motion_time_s) <= TIME_MATCH_S)
    return values[index]


def relative_rms(ours: np.ndarray, reference: np.ndarray) -> np.ndarray:
    """RMS error per joint as a fraction of the reference's peak |moment|."""
    return np.sqrt(np.mean((ours - reference) ** 2, axis=0)) / np.max(np.abs(reference), axis=0)


def our_moments(model: ArmModel, motion: Path, load_kg: float, lowpass_hz: float | None):
    kinematics = compute_kinematics(read_trajectory(motion), lowpass_hz=lowpass_hz)
    return kinematics.time_s, inverse_dynamics(model, kinematics, load_kg=load_kg).moment_n_m


@pytest.fixture(scope="module")
def arm26() -> ArmModel:
    return load_model("arm26")


@pytest.fixture(scope="module")
def second_motion(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Shoulder and elbow both moving: 2 s at 120 Hz (241 frames), inside arm26's ranges."""
    time_s = np.arange(241) / 120.0
    shoulder_rad = np.radians(20.0 + 35.0 * np.sin(2 * np.pi * 0.6 * time_s))
    elbow_rad = np.radians(65.0 - 55.0 * np.cos(2 * np.pi * 0.8 * time_s))
    path = tmp_path_factory.mktemp("motion") / "shoulder_elbow.mot"
    return write_motion_file(
        path,
        time_s,
        np.column_stack([shoulder_rad, elbow_rad]),
        ("r_shoulder_elev", "r_elbow_flex"),
    )


@pytest.mark.parametrize(
    ("folder", "lowpass_hz"), [("UnfilteredResults", None), ("FilteredResults", 6.0)]
)
def test_tutorial_reference_files(
    arm26, arm26_dir: Path, arm26_motion: Path, folder: str, lowpass_hz: float | None
) -> None:
    time_ref, moment_ref, labels = read_sto(
        arm26_dir / "InverseDynamics" / folder / "arm26_InverseDynamics.sto"
    )
    assert labels == COLUMNS
    time_s, ours = our_moments(arm26, arm26_motion, 0.0, lowpass_hz)
    reference = on_motion_frames(time_ref, moment_ref, time_s)
    assert np.all(relative_rms(ours, reference) <= RMS_TOLERANCE)


def test_harness_reproduces_the_reference_file(
    arm26_dir: Path, arm26_osim: Path, arm26_motion: Path, tmp_path: Path
) -> None:
    time_s, moments, labels = run_opensim_inverse_dynamics(
        arm26_osim, arm26_motion, lowpass_hz=6.0, workdir=tmp_path
    )
    time_ref, moment_ref, _ = read_sto(
        arm26_dir / "InverseDynamics" / "FilteredResults" / "arm26_InverseDynamics.sto"
    )
    assert labels == COLUMNS
    np.testing.assert_allclose(time_s, time_ref, atol=1e-8)
    np.testing.assert_allclose(moments, moment_ref, atol=1e-7)


@pytest.mark.parametrize("load_kg", LOADS_KG)
@pytest.mark.parametrize("which", ["tutorial", "shoulder_elbow"])
def test_hand_load_matches_opensim(
    arm26,
    arm26_osim: Path,
    arm26_motion: Path,
    second_motion: Path,
    tmp_path: Path,
    which: str,
    load_kg: float,
) -> None:
    motion = arm26_motion if which == "tutorial" else second_motion
    time_os, moment_os, labels = run_opensim_inverse_dynamics(
        arm26_osim, motion, load_kg=load_kg, workdir=tmp_path
    )
    assert labels == COLUMNS
    time_s, ours = our_moments(arm26, motion, load_kg, None)
    reference = on_motion_frames(time_os, moment_os, time_s)
    assert np.all(relative_rms(ours, reference) <= RMS_TOLERANCE)
    # the load matters far beyond the tolerance: a loaded OpenSim run is not the unloaded one
    _, unloaded = our_moments(arm26, motion, 0.0, None)
    assert np.all(relative_rms(unloaded, reference) > 100 * RMS_TOLERANCE)
