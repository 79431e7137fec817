"""The docstring examples of the model and dynamics modules run and give what they show."""

from __future__ import annotations

import doctest

import pytest

import armrecruit.dynamics.inverse
import armrecruit.model.model


@pytest.mark.parametrize("module", [armrecruit.model.model, armrecruit.dynamics.inverse])
def test_docstring_examples(module) -> None:
    result = doctest.testmod(module, optionflags=doctest.ELLIPSIS)
    assert result.attempted > 0 and result.failed == 0
