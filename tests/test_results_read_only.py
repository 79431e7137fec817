"""Result arrays are read-only: a write raises instead of changing another case's result."""

from __future__ import annotations

import numpy as np
import pytest

import armrecruit


@pytest.fixture(scope="module")
def result() -> armrecruit.AnalysisResult:
    return armrecruit.analyze(loads_kg=(0.0, 2.0))


def _arrays(obj: object) -> dict[str, np.ndarray]:
    return {k: v for k, v in vars(obj).items() if isinstance(v, np.ndarray)}


def test_every_result_array_is_read_only(result: armrecruit.AnalysisResult) -> None:
    case = result.cases[1]
    holders = [case.moments, case.geometry, case.capacity, case.optimization, result.kinematics]
    for holder in holders:
        arrays = _arrays(holder)
        assert arrays, type(holder).__name__
        for name, array in arrays.items():
            with pytest.raises(ValueError, match="read-only"):
                array[...] = 0.0
            assert not array.flags.writeable, f"{type(holder).__name__}.{name}"


def test_cases_cannot_change_each_other(result: armrecruit.AnalysisResult) -> None:
    first, second = result.cases
    before = second.optimization.activation.copy()
    with pytest.raises(ValueError):
        first.optimization.activation[0, 0] = 1.0
    np.testing.assert_array_equal(second.optimization.activation, before)


def test_the_callers_arrays_stay_writable() -> None:
    from armrecruit.dynamics.inverse import JointMoments

    time_s, moment = np.linspace(0, 1, 5), np.zeros((5, 2))
    JointMoments(time_s=time_s, moment_n_m=moment, names=("a", "b"), load_kg=0.0)
    moment[0, 0] = 1.0  # still the caller's to change
    assert time_s.flags.writeable
