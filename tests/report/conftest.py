"""One real reproduction (built-in motion, default loads and sweep) shared by the report
tests; written to a temporary folder."""

from __future__ import annotations

from pathlib import Path

import pytest


@pytest.fixture(scope="module")
def reproduction(tmp_path_factory: pytest.TempPathFactory):
    from armrecruit.study import reproduce

    out = tmp_path_factory.mktemp("reproduce") / "results"
    return reproduce(out=out)


@pytest.fixture(scope="module")
def out_dir(reproduction) -> Path:
    assert reproduction.out is not None
    return reproduction.out
