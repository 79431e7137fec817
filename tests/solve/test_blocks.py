"""Large runs are solved case by case in blocks of frames (``armrecruit.solve``, issue 14
"Big files"): every result array is bitwise the one of the stacked solve, in every solve
path (plain, reserves, enforced coordinates, weighted and minimal assist, infeasible frames).
Their muscle geometry and force capacity are evaluated in blocks too: bitwise the one
evaluation, for each model and muscle setting, and a motion outside a fitted range still
gives exactly the one warning of the unblocked run.
"""

from __future__ import annotations

import warnings
from dataclasses import fields

import numpy as np
import pytest

import armrecruit.solve as solve
from armrecruit.arm import resolve_arm
from armrecruit.errors import RangeWarning
from armrecruit.io.trajectory import Trajectory
from armrecruit.optimization.static import TorqueActuators
from armrecruit.pipeline import _inverse_dynamics, prepare_kinematics
from armrecruit.settings import AnalysisSettings

N_FRAMES = 3_000
BOTH = ("r_shoulder_elev", "r_elbow_flex")


@pytest.fixture(scope="module")
def arm():
    return resolve_arm("paper")


@pytest.fixture(scope="module")
def trajectory() -> Trajectory:
    """Reaching at 1 kHz: shoulder +-17 deg, elbow 6..86 deg."""
    time_s = np.arange(N_FRAMES) / 1000.0
    angles = np.column_stack(
        [0.3 * np.sin(2 * np.pi * 0.2 * time_s), 0.8 + 0.7 * np.sin(2 * np.pi * 5.0 * time_s)]
    )
    return Trajectory(time_s=time_s, angles_rad=angles, names=BOTH, source="reaching")


@pytest.mark.parametrize(
    ("settings", "options"),
    [
        (AnalysisSettings(), {}),
        (AnalysisSettings(reserves_n_m=1.0), {}),
        (AnalysisSettings(), {"coordinates": ["r_elbow_flex"]}),
        (AnalysisSettings(), {"actuators": TorqueActuators(("r_elbow_flex",), 5.0, 3.0)}),
        (AnalysisSettings(), {"actuators": TorqueActuators(("r_elbow_flex",), None, 3.0)}),
        (AnalysisSettings(), {"actuators": TorqueActuators(BOTH, None, 2.0)}),
    ],
)
def test_blocks_give_bitwise_the_stacked_solve(arm, trajectory, monkeypatch, settings, options):
    kinematics = prepare_kinematics(trajectory, arm, settings=settings)
    moments = [_inverse_dynamics(arm, kinematics, load) for load in (2.0, 5.0, 30.0)]
    monkeypatch.setattr(solve, "STACKED_MAX_FRAMES", 10 * N_FRAMES)  # 9,000 frames: stacked
    stacked = solve.solve_cases(arm, kinematics, moments, settings, **options)
    monkeypatch.setattr(solve, "STACKED_MAX_FRAMES", 777)
    monkeypatch.setattr(solve, "BLOCK_FRAMES", 777)  # 4 blocks per case, the last short
    blocked = solve.solve_cases(arm, kinematics, moments, settings, **options)
    if settings.reserves_n_m is None:  # 30 kg is out of reach: infeasible frames too
        assert any(not case.optimization.feasible.all() for case in stacked)
    assert_bitwise_equal_cases(stacked, blocked)


def assert_bitwise_equal(one, other) -> None:
    """Every field of two frozen results equal; arrays bit for bit, the second read-only."""
    for field in fields(one):
        a, b = getattr(one, field.name), getattr(other, field.name)
        if isinstance(a, np.ndarray):
            assert a.dtype == b.dtype and a.shape == b.shape, field.name
            assert a.tobytes() == b.tobytes(), field.name
            assert not b.flags.writeable
        else:
            assert a == b, field.name


def assert_bitwise_equal_cases(stacked, blocked) -> None:
    for one, other in zip(stacked, blocked, strict=True):
        assert one.load_kg == other.load_kg
        for part in ("optimization", "geometry", "capacity"):
            assert_bitwise_equal(getattr(one, part), getattr(other, part))


def solve_both_ways(arm, kinematics, settings, monkeypatch):
    """The cases solved unblocked (stacked, geometry whole), then in blocks of 777 frames."""
    moments = [_inverse_dynamics(arm, kinematics, load) for load in (2.0, 5.0)]
    with monkeypatch.context() as patch:
        patch.setattr(solve, "STACKED_MAX_FRAMES", 10 * N_FRAMES)
        stacked = solve.solve_cases(arm, kinematics, moments, settings)
    monkeypatch.setattr(solve, "STACKED_MAX_FRAMES", 777)
    monkeypatch.setattr(solve, "BLOCK_FRAMES", 777)
    return stacked, solve.solve_cases(arm, kinematics, moments, settings)


@pytest.mark.parametrize("model", ["paper", "arm26"])
@pytest.mark.parametrize(
    "settings",
    [AnalysisSettings(), AnalysisSettings(passive=False), AnalysisSettings(ideal_muscles=True)],
)
def test_blocked_muscle_evaluation_is_bitwise_the_whole_one(
    trajectory, monkeypatch, model, settings
):
    arm = resolve_arm(model)
    kinematics = prepare_kinematics(trajectory, arm, settings=settings)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # this motion is inside every fitted range
        stacked, blocked = solve_both_ways(arm, kinematics, settings, monkeypatch)
    assert_bitwise_equal_cases(stacked, blocked)


@pytest.mark.parametrize("model", ["paper", "arm26"])
def test_a_motion_outside_the_range_warns_once_about_the_whole_motion(model, monkeypatch):
    """Blocks 2 and 4 leave the fitted ranges: the one warning of the unblocked run."""
    arm = resolve_arm(model)
    time_s = np.arange(N_FRAMES) / 1000.0
    elbow = 0.8 + 0.7 * np.sin(2 * np.pi * 2.0 * time_s)
    elbow[[900, 901, 2500]] = [2.6, 2.7, -0.5]  # 149, 155 and -29 deg
    angles = np.column_stack([0.3 * np.sin(2 * np.pi * 0.2 * time_s), elbow])
    motion = Trajectory(time_s=time_s, angles_rad=angles, names=BOTH, source="outside")
    settings = AnalysisSettings()
    with warnings.catch_warnings(record=True) as before:
        warnings.simplefilter("always")
        kinematics = prepare_kinematics(motion, arm, settings=settings)
    moments = [_inverse_dynamics(arm, kinematics, load) for load in (2.0, 5.0)]
    runs = {}
    for name, limit in (("whole", 10 * N_FRAMES), ("blocks", 777)):
        monkeypatch.setattr(solve, "STACKED_MAX_FRAMES", limit)
        monkeypatch.setattr(solve, "BLOCK_FRAMES", 777)
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            cases = solve.solve_cases(arm, kinematics, moments, settings)
        runs[name] = cases, [(w.category, str(w.message), w.filename, w.lineno) for w in caught]
    assert len(before) == 1  # the model's coordinate range check, once
    (stacked, whole), (blocked, in_blocks) = runs["whole"], runs["blocks"]
    assert whole and all(issubclass(w[0], RangeWarning) for w in whole)
    assert "(frames 900, 901, 2500)" in whole[-1][1] or "in 3 frames" in whole[-1][1]
    assert in_blocks == whole  # the same warnings, from the same line, once each
    assert_bitwise_equal_cases(stacked, blocked)


@pytest.mark.parametrize("format", ["sto", "parquet"])
def test_blocked_run_writes_the_same_bytes(trajectory, monkeypatch, tmp_path, format):
    """Every file ``analyze`` writes is byte for byte the one of the unblocked run."""
    if format == "parquet":
        pytest.importorskip("pyarrow")
    from armrecruit.export import write_analysis_files
    from armrecruit.pipeline import analyze

    written = {}
    for name, limit in (("whole", 10 * N_FRAMES), ("blocks", 777)):
        monkeypatch.setattr(solve, "STACKED_MAX_FRAMES", limit)
        monkeypatch.setattr(solve, "BLOCK_FRAMES", 777)
        folder = tmp_path / name
        folder.mkdir()
        files = write_analysis_files(
            analyze(trajectory, loads_kg=(2.0, 5.0)), folder, format=format
        )
        written[name] = {p.relative_to(folder): p.read_bytes() for p in files}
    assert len(written["whole"]) == 2 * 6 + 1
    assert written["blocks"] == written["whole"]


def test_a_library_warning_in_a_block_is_issued_once_and_keeps_the_blocks(
    arm, trajectory, monkeypatch
):
    """A warning that is not armrecruit's (here one per block, as numpy's overflow would be)
    keeps the blocked evaluation and is issued once, from where it was raised."""
    from armrecruit.muscles.muscle_set import MuscleSet

    evaluate = MuscleSet.evaluate
    calls = []

    def noisy(self, q_rad, qd_rad_s, **options):
        calls.append(len(q_rad))
        warnings.warn("a library's warning", RuntimeWarning, stacklevel=1)
        return evaluate(self, q_rad, qd_rad_s, **options)

    monkeypatch.setattr(MuscleSet, "evaluate", noisy)
    kinematics = prepare_kinematics(trajectory, arm, settings=AnalysisSettings())
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        stacked, blocked = solve_both_ways(arm, kinematics, AnalysisSettings(), monkeypatch)
    assert calls == [N_FRAMES, 777, 777, 777, N_FRAMES - 3 * 777]  # whole, then 4 blocks
    assert [str(w.message) for w in caught] == ["a library's warning"] * 2
    assert caught[0].lineno == caught[1].lineno and caught[0].filename == caught[1].filename
    assert_bitwise_equal_cases(stacked, blocked)


def test_every_case_kinematics_file_is_the_one_written_directly(trajectory, tmp_path):
    """The later cases copy the first case's kinematics rows: the same bytes as formatting
    them again under their own header (``analyze`` and ``moments``)."""
    from armrecruit.export import write_analysis_files, write_moments_result
    from armrecruit.io.results import provenance_metadata, write_kinematics
    from armrecruit.pipeline import analyze, compute_joint_moments

    short = Trajectory(
        time_s=trajectory.time_s[:400], angles_rad=trajectory.angles_rad[:400], names=BOTH
    )
    analysis = analyze(short, loads_kg=(0.0, 2.0, 5.0))
    (tmp_path / "analyze").mkdir()
    write_analysis_files(analysis, tmp_path / "analyze")
    moments = compute_joint_moments(short, model="paper", loads_kg=(0.0, 2.0, 5.0))
    write_moments_result(moments, tmp_path / "moments")
    for case in analysis.cases:
        for run, result, settings in (
            ("analyze", analysis, case.settings),
            ("moments", moments, moments.settings),
        ):
            folder = tmp_path / "direct" / run / f"{case.load_kg:g}"
            folder.mkdir(parents=True)
            meta = provenance_metadata(
                model=result.model.name,
                load_kg=case.load_kg,
                settings=settings,
                source=result.source,
            )
            direct = write_kinematics(folder, result.kinematics, metadata=meta)
            written = tmp_path / run / f"load_{case.load_kg:g}kg" / "kinematics.sto"
            assert written.read_bytes() == direct.read_bytes(), (run, case.load_kg)
