"""Results in a notebook: short reprs, HTML tables, DataFrames, plots, recorded settings."""

from __future__ import annotations

import html
from html.parser import HTMLParser

import matplotlib
import numpy as np
import pytest

import armrecruit
from armrecruit.settings import AnalysisSettings

matplotlib.use("Agg")


@pytest.fixture(scope="module")
def analysis() -> armrecruit.AnalysisResult:
    return armrecruit.analyze(loads_kg=(0.0, 5.0))


@pytest.fixture(scope="module")
def moments() -> armrecruit.MomentsResult:
    return armrecruit.compute_joint_moments(loads_kg=(0.0, 2.0))


class _Tags(HTMLParser):
    def __init__(self) -> None:
        super().__init__()
        self.tags: list[str] = []

    def handle_starttag(self, tag: str, attrs: list) -> None:
        self.tags.append(tag)


def _results(analysis, moments):
    return [analysis, analysis.cases[0], moments]


def test_repr_is_at_most_ten_lines_and_under_2000_characters(analysis, moments) -> None:
    assert len(repr(armrecruit.analyze())) < 2000
    for result in _results(analysis, moments):
        text = repr(result)
        assert len(text.splitlines()) <= 10, text
        assert len(text) < 2000
    assert "5 kg" in repr(analysis) and "feasible" in repr(analysis)


def test_repr_html_is_a_table(analysis, moments) -> None:
    for result in _results(analysis, moments):
        parser = _Tags()
        parser.feed(result._repr_html_())
        assert parser.tags.count("table") == 1 and "td" in parser.tags
    assert html.escape("BIClong") in analysis._repr_html_()


def test_to_dataframe_on_every_result(analysis, moments) -> None:
    frame = analysis.to_dataframe()
    n, m = analysis.cases[0].activation.shape
    assert len(frame) == 2 * n * m
    np.testing.assert_array_equal(
        frame[frame.load_kg == 5.0].force_n.to_numpy(),
        analysis.case(5.0).muscle_force_n.ravel(),
    )
    assert len(analysis.cases[1].to_dataframe()) == n * m
    table = moments.to_dataframe()
    assert set(table.columns) >= {"load_kg", "coordinate", "moment_n_m", "q_rad"}
    np.testing.assert_array_equal(
        table[table.load_kg == 2.0].moment_n_m.to_numpy(), moments.case(2.0).moment_n_m.ravel()
    )


def test_plot_methods_return_axes_with_a_line_per_series(analysis, moments) -> None:
    from matplotlib.axes import Axes

    ax = analysis.plot_forces(5.0)
    assert isinstance(ax, Axes) and len(ax.lines) == len(analysis.muscle_names)
    np.testing.assert_array_equal(ax.lines[0].get_ydata(), analysis.case(5.0).muscle_force_n[:, 0])
    assert "N" in ax.get_ylabel()
    assert len(analysis.plot_activations().lines) == len(analysis.muscle_names)
    assert len(analysis.plot_moments().lines) == 2 * 2
    assert len(moments.plot_moments().lines) == 2 * 2
    assert len(analysis.cases[0].plot_moments().lines) == 2


def test_every_result_records_its_settings() -> None:
    settings = AnalysisSettings(passive=False, min_activation=0.02, exponent=3.0)
    result = armrecruit.analyze(loads_kg=(0.0, 2.0), settings=settings)
    assert result.settings == settings
    assert all(case.settings == settings for case in result.cases)
    shortcut = armrecruit.analyze(loads_kg=0.0, settings=settings, min_activation=0.05)
    assert shortcut.settings == settings.replace(min_activation=0.05)
    assert shortcut.cases[0].activation.min() >= 0.05 - 1e-12


def test_opensim_settings_are_opensims_choices() -> None:
    opensim = AnalysisSettings.opensim()
    assert (opensim.passive, opensim.min_activation, opensim.accelerations_from) == (
        False,
        0.01,
        "speeds",
    )
    assert opensim.lowpass_hz == 6.0
    assert AnalysisSettings.opensim(lowpass_hz=None).lowpass_hz is None


@pytest.mark.parametrize(
    ("changes", "name"),
    [
        ({"min_activation": -0.1}, "min_activation"),
        ({"max_activation": 1.5}, "max_activation"),
        ({"exponent": 1.0}, "exponent"),
        ({"reserves_n_m": 0.0}, "reserves_n_m"),
        ({"lowpass_hz": -6.0}, "lowpass_hz"),
        ({"derivatives": "magic"}, "derivatives"),
    ],
)
def test_bad_settings_name_the_python_argument(changes: dict, name: str) -> None:
    with pytest.raises(armrecruit.InputError, match=name) as caught:
        AnalysisSettings(**changes)
    assert "\n" not in str(caught.value)


def test_python_errors_name_python_arguments() -> None:
    with pytest.raises(armrecruit.InputError, match="loads_kg") as caught:
        armrecruit.analyze(loads_kg=())
    assert "\n" not in str(caught.value)
    with pytest.raises(armrecruit.InputError, match="settings=AnalysisSettings"):
        armrecruit.analyze(settings={"passive": False})  # type: ignore[arg-type]


def test_every_result_type_is_notebook_friendly() -> None:
    """ReproductionResult, AssistResult and UncertaintyResult too: a repr of at most 10
    lines, an HTML table, and a DataFrame."""
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        results = [
            armrecruit.reproduce(out=None, figures=False, variants=False, fine_sweep_kg=None),
            armrecruit.assist(model="paper", joints="r_elbow_flex", loads_kg=(0, 2),
                              max_activation=0.5),
            armrecruit.uncertainty(samples=4, loads_kg=(0,), preset="pm10", findings=False,
                                   workers=1),
        ]  # fmt: skip
    for result in results:
        text = repr(result)
        assert len(text.splitlines()) <= 10 and len(text) < 2000, type(result).__name__
        parser = _Tags()
        parser.feed(result._repr_html_())
        assert "table" in parser.tags and "td" in parser.tags
        assert len(result.to_dataframe()) > 0


def test_reproduction_and_assist_results_plot() -> None:
    import warnings

    from matplotlib.axes import Axes

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        study = armrecruit.reproduce(out=None, figures=False, variants=False, fine_sweep_kg=None)
        sized = armrecruit.assist(
            model="paper", joints=("r_elbow_flex", "r_shoulder_elev"), loads_kg=(0, 2),
            max_activation=(0.3, 0.5),
        )  # fmt: skip
    ax = study.plot_forces(8.0)
    assert isinstance(ax, Axes) and len(ax.lines) == 7
    np.testing.assert_array_equal(ax.lines[0].get_ydata(), study.case(8.0).muscle_force_n[:, 0])
    assert len(study.plot_activations(0.0, passive=False).lines) == 7
    assert len(study.plot_moments().lines) == 2 * len(study.loads_kg)
    ax = sized.plot_assist()  # heaviest load, lowest cap
    case = sized.case(2.0, 0.3)
    assert len(ax.lines) == 2
    np.testing.assert_array_equal(ax.lines[0].get_ydata(), case.assist_n_m[:, 0])
    assert len(sized.plot_activations(0.0, 0.5).lines) == 7
    assert len(sized.plot_forces().lines) == 7


def test_a_missing_case_lists_the_cases_solved() -> None:
    import armrecruit

    result = armrecruit.analyze(loads_kg=(0.0, 2.0))
    with pytest.raises(KeyError, match=r"7 kg.*the cases solved: 0 kg, 2 kg"):
        result.case(7.0)
