"""The shipped arm26 geometry fit against OpenSim 4.6 at poses not used in the fit.

Goals (docs/geometry_fit.md): moment-arm RMS <= 0.3 mm and max <= 1 mm, length max <= 0.5 mm,
for all six muscles, including TRIlong across its five wrap switches at shoulder 112-113 deg.
Poses inside OpenSim's wrap-solver spikes (recorded in the data file, < 0.15 deg wide) are left
out: there OpenSim's own value is a solver failure, not the path.
"""

from __future__ import annotations

import contextlib
import io
import math
import warnings
from importlib import resources
from pathlib import Path

import numpy as np
import pytest

from armrecruit.errors import RangeWarning
from armrecruit.muscles.arm26_surrogate import Arm26SurrogateGeometry
from armrecruit.opensim_tools.fit_geometry import (
    _Sampler,
    fit_geometry,
    main,
    spike_mask,
    surrogate_errors,
)

pytestmark = pytest.mark.opensim

MM = 1e-3
# (length max, moment-arm RMS, moment-arm max) bounds in m: the goals, for every muscle.
GOAL = (0.5 * MM, 0.3 * MM, 1.0 * MM)


@pytest.fixture(scope="module")
def fresh_poses(arm26_osim: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    sampler = _Sampler(arm26_osim)
    rng = np.random.default_rng(2024)
    q = sampler.q_min_rad + (sampler.q_max_rad - sampler.q_min_rad) * rng.random((300, 2))
    truth = sampler.sample(q)
    source = resources.files("armrecruit.muscles").joinpath("data", "arm26_geometry.npz")
    with np.load(source, allow_pickle=False) as data:
        muscle, interval = data["spike_muscle"], data["spike_interval_rad"]
    spikes = [[tuple(interval[i]) for i in np.flatnonzero(muscle == j)] for j in range(6)]
    return q, truth, spike_mask(q[:, 0], spikes)


def test_goals_at_fresh_random_poses(fresh_poses) -> None:
    q, truth, excluded = fresh_poses
    geometry = Arm26SurrogateGeometry.from_package_data()
    assert np.all(np.isfinite(truth[~np.any(excluded, axis=1)]))
    assert excluded.sum() <= 3  # spikes cover < 0.3 deg of the 270 deg shoulder range
    errors = surrogate_errors(geometry, q, truth, exclude=excluded)
    length_max, arm_rms, arm_max = GOAL
    for i, name in enumerate(geometry.muscle_names):
        assert errors["length_max_m"][i] <= length_max, name
        assert np.all(errors["moment_arm_rms_m"][:, i] <= arm_rms), name
        assert np.all(errors["moment_arm_max_m"][:, i] <= arm_max), name


def test_trilong_goals_across_its_wrap_switches_at_shoulder_112_113_deg(arm26_osim: Path) -> None:
    # OpenSim's TRIlong path switches wrap solution five times within shoulder 112.06-113.17
    # deg and bends sharply within thousandths of a degree of each switch; random poses
    # rarely land there, so scan the band densely (0.002 deg, off the fit's nodes).
    sampler = _Sampler(arm26_osim)
    q1 = np.radians(np.arange(111.5, 113.5, 0.002) + 0.0007)
    q = np.column_stack([q1, np.full_like(q1, math.radians(37.3))])
    truth = sampler.sample(q)
    errors = surrogate_errors(Arm26SurrogateGeometry.from_package_data(), q, truth)
    length_max, arm_rms, arm_max = GOAL
    assert errors["length_max_m"][0] <= length_max
    assert np.all(errors["moment_arm_rms_m"][:, 0] <= arm_rms)
    assert np.all(errors["moment_arm_max_m"][:, 0] <= arm_max)


def test_speed_matches_opensim_path_lengthening_speed(arm26_osim: Path) -> None:
    import opensim

    opensim.Logger.setLevelString("error")
    model = opensim.Model(str(arm26_osim))
    state = model.initSystem()
    coordinates = [model.getCoordinateSet().get(i) for i in range(2)]
    muscles = [model.getMuscles().get(i) for i in range(6)]
    q = np.radians([[20.0, 45.0], [-40.0, 100.0], [60.0, 10.0]])
    qd = np.array([[1.0, -2.0], [0.5, 1.5], [-1.0, 0.7]])
    expected = np.empty((3, 6))
    for n in range(3):
        for j in range(2):
            coordinates[j].setValue(state, q[n, j], False)
            coordinates[j].setSpeedValue(state, qd[n, j])
        model.realizeVelocity(state)
        expected[n] = [m.getLengtheningSpeed(state) for m in muscles]
    got = Arm26SurrogateGeometry.from_package_data().evaluate(q, qd).lengthening_speed_m_s
    # OpenSim 4.6's speed is -r . qd with computeMomentArm (not dL/dq . qd: for TRIlong and
    # BIClong they differ by ~0.3 mm/s here); the fit's arm error (< 0.03 mm) times ~2 rad/s.
    np.testing.assert_allclose(got, expected, atol=1e-4)


def test_wrapping_muscles_moment_arm_differs_from_length_gradient(fresh_poses) -> None:
    # Why moment arms are fitted separately: for TRIlong and BIClong OpenSim's
    # computeMomentArm is not -dL/dq (docs/geometry_fit.md gives the measured size).
    q, truth, excluded = fresh_poses
    geometry = Arm26SurrogateGeometry.from_package_data()
    difference = np.abs(-geometry.length_gradient(q) - truth[:, 1:])
    difference[np.broadcast_to(excluded[:, None], difference.shape)] = 0.0
    assert np.max(difference[:, 0, 0]) > 1.0 * MM  # TRIlong about the shoulder
    assert np.max(difference[:, 0, 3]) > 1.0 * MM  # BIClong about the shoulder


@pytest.fixture(scope="module")
def coarse_fit(arm26_osim: Path, tmp_path_factory: pytest.TempPathFactory):
    """One coarse end-to-end fit (10 deg nodes, 0.5 deg scan), with the progress bar on.

    The 0.5 deg scan (0.2 deg took 6.2 s against 4.1 s) gives the same residuals of the
    four muscles below and forces within 2e-6 N of it on the tutorial motion.
    """
    folder = tmp_path_factory.mktemp("coarse")
    capture = io.StringIO()
    with contextlib.redirect_stderr(capture):
        report = fit_geometry(
            arm26_osim,
            out_path=folder / "fits" / "coarse.npz",
            grid=(28, 14),
            scan_step_rad=math.radians(0.5),
            n_holdout=100,
            progress=True,
        )
    return report, capture.getvalue()


def test_fit_runs_end_to_end_on_a_coarse_grid(coarse_fit) -> None:
    report, stderr = coarse_fit
    assert report.out_path.is_file()
    assert report.out_path.with_name("coarse_fit.json").is_file()
    geometry = Arm26SurrogateGeometry.from_npz(report.out_path)
    assert geometry.muscle_names == report.muscle_names
    # 10 deg nodes: the non-wrapping muscles are still within a few tenths of a mm.
    for name in ("TRIlat", "TRImed", "BICshort", "BRA"):
        i = report.muscle_names.index(name)
        assert report.length_max_m[i] < 0.1 * MM
        assert np.all(report.moment_arm_max_m[:, i] < 1.0 * MM)
    # a tqdm bar on stderr that ends at every pose sampled; units in the table's head
    assert f"{report.n_poses}/{report.n_poses}" in stderr
    assert "pose" in stderr
    head = report.residual_table_mm().splitlines()[0]
    assert head.count("(mm)") == 2 + 2 * 2 + 2


def test_a_model_toml_names_the_fitted_file(coarse_fit, arm26_motion: Path) -> None:
    from armrecruit.model.model import load_model
    from armrecruit.muscles.muscle_set import build_muscle_set
    from armrecruit.pipeline import analyze

    report, _ = coarse_fit
    text = resources.files("armrecruit.model").joinpath("presets", "arm26.toml").read_text()
    head = text[: text.index("[geometry]")]
    toml = report.out_path.parent.parent / "models" / "my_arm.toml"
    toml.parent.mkdir()
    # the path is relative to the TOML's folder, not to the working directory
    toml.write_text(head + '[geometry]\nkind = "surrogate"\npath = "../fits/coarse.npz"\n')
    model = load_model(toml)
    geometry = build_muscle_set(model).geometry
    expected = Arm26SurrogateGeometry.from_npz(report.out_path)
    q = np.radians([[10.0, 30.0], [45.0, 100.0]])
    qd = np.ones_like(q)
    ours, theirs = geometry.evaluate(q, qd), expected.evaluate(q, qd)
    np.testing.assert_array_equal(ours.length_m, theirs.length_m)
    np.testing.assert_array_equal(ours.moment_arm_m, theirs.moment_arm_m)
    # the whole pipeline runs on it, close to the shipped fit (coarse: within ~1 N)
    # the tutorial's -0.054 deg at frame 0 is within the 0.1 deg range tolerance: no warning
    with warnings.catch_warnings():
        warnings.simplefilter("error", RangeWarning)
        fitted, shipped = (analyze(arm26_motion, model=m, passive=False) for m in (toml, "arm26"))
    difference = np.abs(
        fitted.cases[0].optimization.muscle_force_n - shipped.cases[0].optimization.muscle_force_n
    )
    assert difference.max() < 2.0


def test_cli_main_reports_a_missing_model(tmp_path: Path, capsys) -> None:
    assert main([str(tmp_path / "missing.osim"), "--out", str(tmp_path / "x.npz")]) == 2
    assert "expected an OpenSim model file" in capsys.readouterr().err
