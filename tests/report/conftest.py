"""One real reproduction (built-in motion, default loads and sweep) shared by the report
tests; written to a temporary folder. Session-scoped: both modules here run on one xdist
worker (``XDIST_SHARED_SCOPES`` in tests/conftest.py), so it is drawn once; the tests only
read it."""

from __future__ import annotations

from pathlib import Path

import pytest


@pytest.fixture(scope="session")
def reproduction(tmp_path_factory: pytest.TempPathFactory):
    from armrecruit.study import reproduce

    out = tmp_path_factory.mktemp("reproduce") / "results"
    return reproduce(out=out)


@pytest.fixture(scope="session")
def out_dir(reproduction) -> Path:
    assert reproduction.out is not None
    return reproduction.out
