"""``armrecruit reproduce`` end to end: the CLI in a temporary folder, the files and their
columns, findings that follow from the results, a golden value, atomic output, the API."""

from __future__ import annotations

import contextlib
import csv
import io
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from armrecruit.analysis.findings import FINDING_COLUMNS
from armrecruit.analysis.recruitment import RECRUITMENT_COLUMNS, RecruitmentCriteria
from armrecruit.study import reproduce
from armrecruit.study_result import REPRODUCE_SUMMARY_COLUMNS

LOADS = (0.0, 2.0, 3.0, 5.0, 8.0)
MUSCLES = ("BIClong", "BICshort", "BRA", "BRD", "TRIlong", "TRIlat", "TRImed")


def _read(path: Path) -> list[dict[str, str]]:
    with path.open(newline="", encoding="utf-8") as handle:
        return list(csv.DictReader(handle))


def _header(path: Path) -> list[str]:
    with path.open(newline="", encoding="utf-8") as handle:
        return next(csv.reader(handle))


@pytest.fixture(scope="module")
def cli_run(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, str]:
    """One default ``armrecruit reproduce --quiet`` run: its folder and its stderr."""
    from armrecruit.cli import main

    out = tmp_path_factory.mktemp("cli") / "r"
    err = io.StringIO()
    # exit 0 although the paper model (arm26's per-head shoulder moment arms, issue 10)
    # cannot hold 5 and 8 kg over the whole motion: infeasible frames at the study's loads
    # are part of the reproduction's answer (flagged, reported); only unconverged frames
    # exit 1. Pigeon's constants (paper-pigeon) held them.
    with contextlib.redirect_stderr(err):
        code = main(["reproduce", "--out", str(out), "--quiet"])
    assert code == 0, err.getvalue()
    return out, err.getvalue()


@pytest.fixture(scope="module")
def cli_out(cli_run: tuple[Path, str]) -> Path:
    return cli_run[0]


def test_reproduce_notes_the_loads_the_muscles_cannot_hold(cli_run):
    # the default run (no second reproduction with figures for this): the note names the
    # loads held by no activation, in order, and --quiet (no progress lines) keeps it
    err = cli_run[1]
    assert "note: the muscles cannot hold 5 kg, 8 kg through the whole motion" in err
    assert "solved" not in err


def test_cli_writes_every_file(cli_out: Path):
    for name in (
        "summary.csv",
        "recruitment.csv",
        "sweep.csv",
        "sweep_muscles.csv",
        "load_limits.csv",
        "table2_comparison.csv",
        "findings.csv",
        "solver_status.csv",
        "variants.csv",
        "table2_capacity.csv",
        "timings.csv",
        "report.html",
        "report.md",
    ):
        assert (cli_out / name).is_file(), name
    for setting in ("passive", "no_passive"):
        for load in LOADS:
            folder = cli_out / setting / f"load_{load:g}kg"
            for name in ("muscle_forces.sto", "activations.sto", "frame_status.csv"):
                assert (folder / name).is_file(), folder / name
    assert len(list((cli_out / "figures").glob("*.png"))) == 8
    leftovers = [p.name for p in cli_out.parent.iterdir() if p.name.startswith(".")]
    assert leftovers == []  # the staging folder was renamed into place


def test_cli_summary_has_one_row_per_muscle_load_and_setting(cli_out: Path):
    assert _header(cli_out / "summary.csv") == list(REPRODUCE_SUMMARY_COLUMNS)
    rows = _read(cli_out / "summary.csv")
    keys = {(r["muscle"], float(r["load_kg"]), r["passive"]) for r in rows}
    assert keys == {(m, L, p) for m in MUSCLES for L in LOADS for p in ("true", "false")}
    assert len(rows) == len(keys)
    assert _header(cli_out / "recruitment.csv") == list(RECRUITMENT_COLUMNS)
    assert _header(cli_out / "findings.csv") == list(FINDING_COLUMNS)


def test_a_finding_recomputed_independently_from_summary_csv(cli_out: Path):
    """The biceps-saturation half of the 5-8 kg finding, from the max activations alone."""
    rows = _read(cli_out / "summary.csv")
    peak = {
        (r["muscle"], float(r["load_kg"])): float(r["max_activation"])
        for r in rows
        if r["passive"] == "true"
    }
    biceps_saturate = all(peak[(m, L)] >= 0.999 for m in ("BIClong", "BICshort") for L in (5, 8))
    findings = {r["finding"]: r for r in _read(cli_out / "findings.csv")}
    row = findings[
        "At 5-8 kg all seven muscles are active and the biceps heads reach full activation"
    ]
    if not biceps_saturate:
        assert row["reproduced"] == "no"
    for muscle in ("BIClong", "BICshort"):
        assert f"{muscle} peak a={peak[(muscle, 5.0)]:.3g}" in row["evidence"]


def test_table2_comparison_follows_from_summary_and_the_study(cli_out: Path, reference_dir):
    ours = {
        (r["muscle"], float(r["load_kg"])): (float(r["avg_force_n"]), float(r["max_force_n"]))
        for r in _read(cli_out / "summary.csv")
        if r["passive"] == "true"
    }
    paper = {
        (r["muscle"], float(r["load_kg"])): (float(r["avg_force_n"]), float(r["max_force_n"]))
        for r in _read(reference_dir / "paper_table2.csv")
    }
    rows = _read(cli_out / "table2_comparison.csv")
    assert len(rows) == len(paper) == 35
    for r in rows:
        key = (r["muscle"], float(r["load_kg"]))
        assert float(r["paper_avg_force_n"]) == paper[key][0]
        assert float(r["ours_max_force_n"]) == pytest.approx(ours[key][1], rel=1e-12)
        diff = ours[key][0] - paper[key][0]
        assert float(r["avg_diff_n"]) == pytest.approx(diff, rel=1e-9, abs=1e-9)
        assert float(r["avg_diff_pct"]) == pytest.approx(100 * diff / paper[key][0], rel=1e-9)


def test_load_limit_is_consistent_with_the_sweep(cli_out: Path):
    (limit,) = _read(cli_out / "load_limits.csv")
    sweep = _read(cli_out / "sweep.csv")
    feasible = {float(r["load_kg"]): r["feasible"] == "true" for r in sweep}
    max_load = float(limit["max_feasible_load_kg"])
    assert all(ok for load, ok in feasible.items() if load <= max_load)
    if limit["first_infeasible_load_kg"]:
        assert not feasible[float(limit["first_infeasible_load_kg"])]
        assert limit["limiting_muscles"]  # someone is at the upper bound


def test_golden_biclong_force_paper_model_2kg_passive():
    """Regression values recorded once from our own run (2026-12, built-in motion, paper
    model, default solver settings), not from the study. They legitimately change when the
    built-in motion, the paper preset (segments, muscles, Pigeon geometry anchoring), the
    Thelen curves, the spline derivatives or the solver's optimum change; update them then,
    saying why in the commit. Updated for issue 10 (the paper preset took arm26's per-head
    shoulder moment arms and lengths; BRD anchored at full extension): BIClong, with its
    weaker shoulder lever, carries more (was 141.27 / 236.62 N, the values of what is
    now the paper-pigeon preset)."""
    result = reproduce(out=None, loads_kg=(2.0,), fine_sweep_kg=None, figures=False)
    entry = result.recruitment_of(2.0, passive=True)
    i = entry.index("BIClong")
    assert entry.avg_force_n[i] == pytest.approx(272.96789291253515, rel=1e-6)
    assert entry.peak_force_n[i] == pytest.approx(493.39823193845274, rel=1e-6)


def test_a_stricter_threshold_changes_a_finding_computed_from_results():
    """At 0 kg without passive force BICshort peaks between 0.05 and 0.075 (our run), and
    the triceps heads exceed 0.075 only over the last ~30 ms: with the default criteria
    BICshort counts as recruited; at 0.075 held for 10 ms it does not while the triceps
    still do. The no-load finding follows the numbers rather than a stored verdict. Run on
    ``paper-pigeon`` (the paper preset before issue 10), where these numbers were measured;
    the paper preset now reproduces the finding at the default criteria (BICshort ~0.04)."""
    default = reproduce(
        model="paper-pigeon", out=None, loads_kg=(0.0,), fine_sweep_kg=None, figures=False
    )
    strict = reproduce(
        model="paper-pigeon",
        out=None,
        loads_kg=(0.0,),
        fine_sweep_kg=None,
        figures=False,
        criteria=RecruitmentCriteria(activation_threshold=0.075, min_duration_s=0.01),
    )
    peak = default.recruitment_of(0.0, passive=False)
    expected = {"BIClong", "TRIlat", "TRImed"}
    for result in (default, strict):
        entry = result.recruitment_of(0.0, passive=False)
        finding = result.finding("no_load_recruitment")
        assert finding.reproduced == (set(entry.recruited_muscles()) == expected)
    bicshort = peak.peak_activation[peak.index("BICshort")]
    assert 0.05 <= bicshort < 0.075
    assert default.finding("no_load_recruitment").reproduced is False
    assert strict.finding("no_load_recruitment").reproduced is True
    # without the 2 and 3 kg cases the brachialis finding cannot be checked
    assert default.finding("bra_joins_2_3kg").reproduced is None


def test_api_result_is_frozen_and_tabulates(tmp_path):
    result = reproduce(out=None, fine_sweep_kg=[0.0, 4.0, 8.0], figures=False)
    frame = result.to_dataframe()
    assert list(frame.columns) == list(REPRODUCE_SUMMARY_COLUMNS)
    assert len(frame) == 7 * 5 * 2
    assert result.all_feasible == all(c.all_feasible for c in result.cases)
    assert result.sweep is not None and result.sweep.loads_kg.tolist() == [0.0, 4.0, 8.0]
    assert {"prepare", "analyses", "tables", "numerical", "total"} <= set(result.timings_s)
    assert result.files == () and not (tmp_path / "results").exists()
    with pytest.raises(AttributeError):
        result.findings = ()  # type: ignore[misc]
    with pytest.raises(TypeError):
        result.timings_s["total"] = 0.0  # type: ignore[index]


def test_failed_write_leaves_the_old_output_untouched(tmp_path, monkeypatch):
    import armrecruit.report.figures as figures

    out = tmp_path / "r"
    out.mkdir()
    # a previous output (its marker lists its files), which a run may replace
    marker = '{"tool": "armrecruit", "version": "0.1.0", "files": ["keep.txt"]}'
    (out / ".armrecruit-output").write_text(marker)
    (out / "keep.txt").write_text("old")

    def broken(*args, **kwargs):
        raise RuntimeError("disk full")

    monkeypatch.setattr(figures, "draw_all", broken)
    with pytest.raises(RuntimeError, match="disk full"):
        reproduce(out=out, loads_kg=(0.0,), fine_sweep_kg=None)
    assert sorted(p.name for p in out.iterdir()) == [".armrecruit-output", "keep.txt"]
    assert [p.name for p in tmp_path.iterdir()] == ["r"]  # no staging folder left


def test_bad_inputs_are_input_errors_and_write_nothing(tmp_path):
    from armrecruit.errors import InputError

    out = tmp_path / "r"
    with pytest.raises(InputError, match="reference"):
        reproduce(out=out, reference_moments=tmp_path / "missing.sto")
    with pytest.raises(InputError, match="increasing"):
        reproduce(out=out, fine_sweep_kg=[0.0, 2.0, 1.0])
    with pytest.raises(InputError):
        reproduce(out=out, loads_kg=(-1.0,))
    assert not out.exists()


def test_progress_lines_and_timings(tmp_path):
    # one load, no sweep, no variants: every stage still reports (solve, figures, report);
    # the messages and timings do not depend on how many loads are solved
    messages: list[str] = []
    result = reproduce(
        out=tmp_path / "r", loads_kg=(0.0,), fine_sweep_kg=None, variants=False,
        progress=messages.append,
    )  # fmt: skip
    assert any(m.startswith("solved ") for m in messages)
    assert "drawing figures" in messages and "writing the report" in messages
    assert math.isfinite(result.timings_s["numerical"])
    assert Path("report.html") in result.files


def test_cli_reproduce_accepts_the_study_motion_and_references(tmp_path, arm26_dir, capsys):
    from armrecruit.cli import main

    code = main(
        [
            "reproduce",
            "--motion",
            str(arm26_dir / "InverseKinematics" / "arm26_InverseKinematics.mot"),
            "--reference-moments",
            str(arm26_dir / "InverseDynamics" / "UnfilteredResults" / "arm26_InverseDynamics.sto"),
            "--reference-forces",
            str(
                arm26_dir
                / "StaticOptimization"
                / "PhysiologicalResults"
                / "arm26_StaticOptimization_force.sto"
            ),
            "--load-kg",
            "0",
            "5",
            "--out",
            str(tmp_path / "r"),
        ]
    )
    assert code in (0, 1)
    err = capsys.readouterr().err
    assert "armrecruit: solved" in err  # progress lines without --quiet
    assert (tmp_path / "r" / "report.html").is_file()


def test_importing_the_study_loads_no_plotting_or_dataframe_library():
    code = (
        "import sys, armrecruit.study\n"
        "print(','.join(m for m in ('matplotlib', 'pandas') if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == ""


def test_tutorial_python_blocks_run(tmp_path, monkeypatch):
    """Every ```python block of docs/tutorial.md runs, in order, in a fresh folder."""
    import re

    tutorial = Path(__file__).resolve().parents[1] / "docs" / "tutorial.md"
    blocks = re.findall(r"```python\n(.*?)```", tutorial.read_text(encoding="utf-8"), re.S)
    assert len(blocks) >= 4
    monkeypatch.chdir(tmp_path)
    namespace: dict[str, object] = {"__name__": "tutorial"}
    for block in blocks:
        exec(compile(block, str(tutorial), "exec"), namespace)
    assert (tmp_path / "results" / "report.html").is_file()


def test_summary_header_is_the_force_summary_plus_recruitment(cli_out: Path):
    """summary.csv keeps its documented column order (docs/reproduction.md), built from the
    one definition of the force summary's columns."""
    from armrecruit.results import SUMMARY_COLUMNS

    documented = (
        "muscle,load_kg,passive,avg_force_n,max_force_n,max_activation,avg_activation,"
        "recruited,contributes,saturated,onset_s,offset_s,infeasible_frames"
    )
    assert ",".join(_header(cli_out / "summary.csv")) == documented
    docs = Path(__file__).resolve().parents[1] / "docs" / "reproduction.md"
    assert f"`{documented}`" in docs.read_text(encoding="utf-8")
    assert set(SUMMARY_COLUMNS) <= set(REPRODUCE_SUMMARY_COLUMNS)
    assert set(REPRODUCE_SUMMARY_COLUMNS) - set(SUMMARY_COLUMNS) <= set(RECRUITMENT_COLUMNS)


@pytest.mark.parametrize(
    ("option", "relative", "expected"),
    [
        (
            "--reference-moments",
            "InverseKinematics/arm26_InverseKinematics.mot",
            "r_shoulder_elev_moment, r_elbow_flex_moment",
        ),
        (
            "--reference-forces",
            "InverseDynamics/FilteredResults/arm26_InverseDynamics.sto",
            "a column named after a muscle",
        ),
        (
            "--reference-moments",
            "StaticOptimization/PhysiologicalResults/arm26_StaticOptimization_force.sto",
            "r_shoulder_elev_moment",
        ),
    ],
)
def test_cli_refuses_a_reference_without_the_expected_columns(
    tmp_path, arm26_dir, capsys, option, relative, expected
):
    """Joint angles are not moments: a motion file as --reference-moments (or moments as
    forces) exits 2 with one line, and nothing is written."""
    from armrecruit.cli import main

    out = tmp_path / "r"
    code = main(["reproduce", option, str(arm26_dir / relative), "--out", str(out), "--quiet"])
    assert code == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert expected in err and "found columns" in err and "fix: pass OpenSim's" in err
    assert not out.exists()
    assert [p.name for p in tmp_path.iterdir()] == []  # no staging folder either


@pytest.mark.filterwarnings("ignore::armrecruit.errors.RangeWarning")  # frame 0 at -3 deg
def test_opensim_reference_files_are_accepted_and_overlaid(tmp_path, arm26_dir):
    from armrecruit.report.figures import (
        FIGURE_CAPTIONS,
        figure_captions,
        reference_force_columns,
        reference_moment_columns,
    )

    result = reproduce(
        motion=arm26_dir / "InverseKinematics" / "arm26_InverseKinematics.mot",
        reference_moments=arm26_dir
        / "InverseDynamics"
        / "FilteredResults"
        / "arm26_InverseDynamics.sto",
        reference_forces=arm26_dir
        / "StaticOptimization"
        / "PhysiologicalResults"
        / "arm26_StaticOptimization_force.sto",
        loads_kg=(0.0,),
        fine_sweep_kg=None,
        out=tmp_path / "r",
    )
    moments = reference_moment_columns(result)
    assert list(moments) == ["r_shoulder_elev", "r_elbow_flex"]
    table = result.reference_moments
    assert table is not None
    np.testing.assert_array_equal(
        moments["r_elbow_flex"], table.data[:, table.labels.index("r_elbow_flex_moment")]
    )
    assert sorted(reference_force_columns(result)) == sorted(
        ("TRIlong", "TRIlat", "TRImed", "BIClong", "BICshort", "BRA")
    )  # arm26 has no BRD
    captions = figure_captions(result)
    assert captions["fig4_joint_moments"] != FIGURE_CAPTIONS["fig4_joint_moments"]
    assert "r_shoulder_elev, r_elbow_flex" in captions["fig4_joint_moments"]
    assert "BRA" in captions["fig5_forces_no_load"]
    report = (tmp_path / "r" / "report.md").read_text(encoding="utf-8")
    assert captions["fig4_joint_moments"] in report
    assert captions["fig5_forces_no_load"] in report


def test_cli_reproduce_reruns_with_any_solver_settings(tmp_path):
    """Issue 8: reproduce can be rerun with any solver settings, from Python and the CLI."""
    from armrecruit.cli import main
    from armrecruit.io.storage import read_storage
    from armrecruit.settings import AnalysisSettings

    out = tmp_path / "r"
    args = ["reproduce", "--settings", "opensim", "--load-kg", "0", "2", "--quiet"]
    assert main([*args, "--out", str(out)]) == 0
    activations = read_storage(out / "no_passive" / "load_2kg" / "activations.sto")
    assert activations.data.min() >= 0.01 - 1e-12
    result = reproduce(
        out=None, figures=False, variants=False, fine_sweep_kg=None, loads_kg=(0.0,),
        settings=AnalysisSettings(exponent=3.0, min_activation=0.02),
    )  # fmt: skip
    assert all(c.settings.exponent == 3.0 for c in result.cases)
    assert result.case(0.0).activation.min() >= 0.02 - 1e-12
