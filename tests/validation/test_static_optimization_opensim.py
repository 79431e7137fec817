"""Static optimization against OpenSim 4.6 itself, run on the spot on arm26.

Our side: the ``arm26`` preset (OpenSim's segments, the fitted path surrogate, its six
Thelen 2003 muscles), ``passive=False`` and ``min_activation=0.01`` (OpenSim 4.6's static
optimization ignores passive fiber force and enforces a = 0.01 for Thelen2003Muscle), and
OpenSim's kinematics processing (accelerations from a spline of the speeds).

Tolerances (issue: 2 N and 0.005 for every muscle and frame) are asserted as stated, and
tighter regression bounds guard what we measured (docs/validation.md): ~0.06 N and 1.3e-4
unloaded, ~0.25 N and 5e-4 with a hand load and reserves. What remains is IPOPT's own
tolerance (OpenSim logs constraint violations up to ~1e-5 N m with reserves) and the
geometry surrogate's residuals; OpenSim's filter start-up does not show at the ends.
"""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import linprog

import armrecruit
from armrecruit.opensim_tools.static_optimization import (
    OpenSimStaticOptimization,
    run_opensim_static_optimization,
)

pytestmark = pytest.mark.opensim

FORCE_TOL_N = 2.0  # the tolerance
ACTIVATION_TOL = 0.005
MIN_ACTIVATION = 0.01  # OpenSim 4.6 Thelen2003Muscle
RESERVE_N_M = 10.0
FAILED_FRAME_VIOLATION_N_M = 1e-4  # OpenSim's log: ~1e-14 when solved, >= 1e-2 when failed

UNLOADED = [
    # (lowpass_hz, use_muscle_physiology, regression bound on force N, on activation)
    (None, True, 0.15, 3e-4),
    (None, False, 0.15, 3e-4),
    (6.0, True, 0.15, 3e-4),
    (6.0, False, 0.15, 3e-4),
]
LOADED_WITH_RESERVES = [(2.0, 0.2, 4e-4), (5.0, 0.3, 6e-4), (8.0, 0.4, 8e-4)]


@pytest.fixture(scope="module")
def opensim_runs(
    arm26_osim: Path, arm26_motion: Path, tmp_path_factory: pytest.TempPathFactory
) -> dict[tuple, OpenSimStaticOptimization]:
    runs: dict[tuple, OpenSimStaticOptimization] = {}
    root = tmp_path_factory.mktemp("opensim_so")
    settings = [(lp, phys, 0.0, None) for lp, phys, *_ in UNLOADED]
    settings += [(6.0, True, load, RESERVE_N_M) for load, *_ in LOADED_WITH_RESERVES]
    settings += [(6.0, True, load, None) for load in (5.0, 8.0)]
    for index, (lowpass, physiology, load, reserves) in enumerate(settings):
        runs[(lowpass, physiology, load, reserves)] = run_opensim_static_optimization(
            arm26_osim,
            arm26_motion,
            workdir=root / f"run{index}",
            lowpass_hz=lowpass,
            use_muscle_physiology=physiology,
            load_kg=load,
            reserves_n_m=reserves,
            # IPOPT runs every infeasible frame to the iteration limit (about 3.5 s per
            # frame at 1000, 25 ms at 100, OpenSim's own default, which fails the same
            # frames). 30 fails the same frames again and solves every feasible frame to the
            # same forces as 100 (checked at 5 and 8 kg: identical flags, identical forces);
            # only the failed frames' logged violation is compared, never their values. A
            # feasible frame needing more than 30 iterations would show as a flag mismatch.
            max_iterations=1000 if reserves is not None or load == 0.0 else 30,
        )
    return runs


def _ours(
    motion: Path, *, min_activation: float = MIN_ACTIVATION, **options: object
) -> armrecruit.AnalysisResult:
    with warnings.catch_warnings():
        # the tutorial motion starts at -0.05 deg, just outside arm26's 0..130 deg range
        warnings.simplefilter("ignore", armrecruit.RangeWarning)
        return armrecruit.analyze(
            motion,
            model="arm26",
            passive=False,
            min_activation=min_activation,
            accelerations_from="speeds",
            **options,
        )


def _assert_same_frames(ours_time_s: np.ndarray, theirs_time_s: np.ndarray) -> None:
    # OpenSim writes its times shifted by a few 1e-7 s
    assert ours_time_s.shape == theirs_time_s.shape
    np.testing.assert_allclose(theirs_time_s, ours_time_s, atol=1e-6)


@pytest.mark.parametrize(
    ("lowpass_hz", "physiology", "force_bound_n", "activation_bound"), UNLOADED
)
def test_unloaded_forces_and_activations_match_opensim(
    opensim_runs: dict,
    arm26_motion: Path,
    lowpass_hz: float | None,
    physiology: bool,
    force_bound_n: float,
    activation_bound: float,
) -> None:
    theirs = opensim_runs[(lowpass_hz, physiology, 0.0, None)]
    result = _ours(arm26_motion, lowpass_hz=lowpass_hz, ideal_muscles=not physiology)
    ours = result.cases[0].optimization
    assert ours.muscle_names == theirs.muscle_names
    _assert_same_frames(result.cases[0].time_s, theirs.time_s)
    assert ours.feasible.all()
    force_error = np.abs(ours.muscle_force_n - theirs.muscle_force_n)
    activation_error = np.abs(ours.activation - theirs.activation)
    assert force_error.max() <= FORCE_TOL_N
    assert activation_error.max() <= ACTIVATION_TOL
    assert force_error.max() <= force_bound_n
    assert activation_error.max() <= activation_bound


@pytest.mark.parametrize(("load_kg", "force_bound_n", "activation_bound"), LOADED_WITH_RESERVES)
def test_loaded_with_reserves_matches_opensim(
    opensim_runs: dict,
    arm26_motion: Path,
    load_kg: float,
    force_bound_n: float,
    activation_bound: float,
) -> None:
    theirs = opensim_runs[(6.0, True, load_kg, RESERVE_N_M)]
    result = _ours(arm26_motion, lowpass_hz=6.0, loads_kg=load_kg, reserves_n_m=RESERVE_N_M)
    ours = result.cases[0].optimization
    assert ours.feasible.all()
    force_error = np.abs(ours.muscle_force_n - theirs.muscle_force_n)
    activation_error = np.abs(ours.activation - theirs.activation)
    assert force_error.max() <= min(FORCE_TOL_N, force_bound_n)
    assert activation_error.max() <= min(ACTIVATION_TOL, activation_bound)
    # reserves carry a real share of the load (several N m at 5 kg) and agree to ~0.01 N m
    np.testing.assert_allclose(ours.reserve_n_m, theirs.reserve_n_m, atol=0.02)
    assert np.abs(ours.reserve_n_m).max() > 1.0


def _lp_feasible(a_matrix: np.ndarray, target: np.ndarray) -> np.ndarray:
    """Per frame: is there a in [0.01, 1]^m with A a = b? (HiGHS, zero objective)."""
    feasible = np.empty(target.shape[0], dtype=bool)
    for frame in range(target.shape[0]):  # independent reference: one LP per frame
        solution = linprog(
            np.zeros(a_matrix.shape[2]),
            A_eq=a_matrix[frame],
            b_eq=target[frame],
            bounds=[(MIN_ACTIVATION, 1.0)] * a_matrix.shape[2],
            method="highs",
        )
        feasible[frame] = solution.status == 0
    return feasible


@pytest.mark.parametrize("load_kg", [5.0, 8.0])
def test_flagged_frames_are_exactly_the_infeasible_ones(
    opensim_runs: dict, arm26_motion: Path, load_kg: float
) -> None:
    theirs = opensim_runs[(6.0, True, load_kg, None)]
    result = _ours(arm26_motion, lowpass_hz=6.0, loads_kg=load_kg)
    case = result.cases[0]
    ours_infeasible = ~case.optimization.feasible
    # OpenSim: the frames where its optimizer failed (it only logs them)
    assert theirs.constraint_violation.shape == ours_infeasible.shape
    opensim_failed = theirs.constraint_violation > FAILED_FRAME_VIOLATION_N_M
    # a linear program on our own moment arms and capacities
    a_matrix = case.geometry.moment_arm_m * case.capacity.active_force_n[:, None, :]
    target = case.moments.moment_n_m - np.einsum(
        "tkm,tm->tk", case.geometry.moment_arm_m, case.capacity.passive_force_n
    )
    lp_infeasible = ~_lp_feasible(a_matrix, target)
    assert ours_infeasible.any()
    np.testing.assert_array_equal(ours_infeasible, lp_infeasible)
    np.testing.assert_array_equal(ours_infeasible, opensim_failed)
    # infeasible frames carry a deficit and are never reported as satisfying the moments
    deficit = np.abs(case.optimization.moment_deficit_n_m).max(axis=1)
    assert np.all(deficit[ours_infeasible] > 1e-6)
    assert np.all(deficit[~ours_infeasible] == 0.0)
    # feasible frames agree with OpenSim as in the unloaded case
    feasible = ~ours_infeasible
    force_error = np.abs(case.optimization.muscle_force_n - theirs.muscle_force_n)[feasible]
    assert force_error.max() <= FORCE_TOL_N


def test_tutorial_files_are_not_opensim_4_6_output(arm26_dir: Path, arm26_motion: Path) -> None:
    """The tutorial's own files came from an older OpenSim with a minimum activation of ~0.

    OpenSim 4.6 enforces 0.01 and lands up to ~20 N away from them, so we compare with 4.6
    run on the spot (above) and only record this distance (docs/validation.md).
    """
    folder = arm26_dir / "StaticOptimization" / "PhysiologicalResults"
    tutorial = armrecruit.io.read_storage(folder / "arm26_StaticOptimization_force.sto")
    with_floor = _ours(arm26_motion, lowpass_hz=6.0).cases[0].optimization
    distance_n = np.abs(with_floor.muscle_force_n - tutorial.data).max()
    assert 5.0 < distance_n < 25.0
    without_floor = _ours(arm26_motion, lowpass_hz=6.0, min_activation=0.0)
    without_floor = without_floor.cases[0].optimization
    assert np.abs(without_floor.muscle_force_n - tutorial.data).max() < distance_n / 2


def test_settings_opensim_alone_matches_opensim_from_the_command_line(
    opensim_runs: dict, arm26_motion: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """``analyze FILE --model arm26 --settings opensim`` with no further flag is within the
    2 N / 0.005 bar of OpenSim 4.6 run with the tutorial's 6 Hz low-pass."""
    from armrecruit.cli import main
    from armrecruit.io.storage import read_storage

    theirs = opensim_runs[(6.0, True, 0.0, None)]
    out = tmp_path / "out"
    code = main(
        [
            "analyze",
            str(arm26_motion),
            "--model",
            "arm26",
            "--settings",
            "opensim",
            "--out",
            str(out),
            "--no-report",
        ]
    )
    assert code == 0
    forces = read_storage(out / "load_0kg" / "muscle_forces.sto")
    activations = read_storage(out / "load_0kg" / "activations.sto")
    columns = [forces.labels.index(name) for name in theirs.muscle_names]
    assert np.abs(forces.data[:, columns] - theirs.muscle_force_n).max() <= FORCE_TOL_N
    assert np.abs(activations.data[:, columns] - theirs.activation).max() <= ACTIVATION_TOL
    # and the Python API says the same
    result = armrecruit.analyze(
        arm26_motion, model="arm26", settings=armrecruit.AnalysisSettings.opensim()
    )
    assert np.abs(result.cases[0].muscle_force_n - theirs.muscle_force_n).max() <= FORCE_TOL_N


def test_default_settings_are_far_from_opensim_which_is_why_the_switch_exists(
    opensim_runs: dict, arm26_motion: Path
) -> None:
    theirs = opensim_runs[(6.0, True, 0.0, None)]
    result = armrecruit.analyze(arm26_motion, model="arm26")
    assert np.abs(result.cases[0].muscle_force_n - theirs.muscle_force_n).max() > 20.0
