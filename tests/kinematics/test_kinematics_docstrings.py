"""Every docstring example of armrecruit.io and armrecruit.kinematics runs and holds."""

from __future__ import annotations

import doctest
import importlib

import pytest

MODULES = [
    "armrecruit.io.storage",
    "armrecruit.io.csv",
    "armrecruit.io.trajectory",
    "armrecruit.kinematics.filter",
    "armrecruit.kinematics.spline",
    "armrecruit.kinematics.finite_difference",
    "armrecruit.kinematics.derivatives",
]


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name: str) -> None:
    result = doctest.testmod(importlib.import_module(name), optionflags=doctest.ELLIPSIS)
    assert result.failed == 0


def test_examples_exist() -> None:
    finder = doctest.DocTestFinder()
    examples = sum(
        len(test.examples)
        for name in MODULES
        for test in finder.find(importlib.import_module(name))
    )
    assert examples >= 6
