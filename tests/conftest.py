"""Shared fixtures.

The OpenSim reference outputs live in ``../shared/reference`` beside the clone (CI lays it
there). They are read in place, never copied. A missing reference is a failure, not a skip.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

# One BLAS thread per process: xdist already runs one worker per core, and OpenBLAS's own
# threads (two per worker here) only spin against the other worker for the small matrices
# the tests use (~10% of the CPU time of the BLAS-heavy modules). Set before numpy loads
# (nothing imports it before this file); a value the caller set is kept.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

REPO_ROOT = Path(__file__).resolve().parents[1]
SHARED_DIR = Path(os.environ.get("ARMRECRUIT_SHARED", REPO_ROOT.parent / "shared"))
REFERENCE_DIR = SHARED_DIR / "reference"
ARM26_DIR = REFERENCE_DIR / "opensim-arm26"


def _require(path: Path) -> Path:
    if not path.exists():
        pytest.fail(
            f"reference file {path} is missing: the tests expect ../shared/reference beside "
            "the clone (or ARMRECRUIT_SHARED pointing at a shared/ folder)",
            pytrace=False,
        )
    return path


@pytest.fixture(scope="session")
def reference_dir() -> Path:
    """``shared/reference``: parameters, the study's Table 2 and OpenSim's arm26 files."""
    return _require(REFERENCE_DIR)


@pytest.fixture(scope="session")
def arm26_dir() -> Path:
    """``shared/reference/opensim-arm26``: arm26.osim, its motion and OpenSim's results."""
    return _require(ARM26_DIR)


@pytest.fixture(scope="session")
def arm26_motion(arm26_dir: Path) -> Path:
    """The tutorial motion the study used (121 frames, 120 Hz, degrees)."""
    return _require(arm26_dir / "InverseKinematics" / "arm26_InverseKinematics.mot")


@pytest.fixture(scope="session")
def arm26_osim(arm26_dir: Path) -> Path:
    """OpenSim's arm26 model file."""
    return _require(arm26_dir / "arm26.osim")


# --------------------------------------------------------------------------- xdist
# ``--dist loadscope`` sends a whole module to one worker, so a module-scoped fixture runs
# once. Modules that share one expensive session fixture are sent together as one scope
# (the fixture then runs once, not once per module or per worker).
XDIST_SHARED_SCOPES = {
    "tests/report/": "tests/report",  # the reproduction with figures (report/conftest.py)
}


@pytest.hookimpl(optionalhook=True, tryfirst=True)
def pytest_xdist_make_scheduler(config: pytest.Config, log: object) -> object | None:
    """loadscope, with the modules of :data:`XDIST_SHARED_SCOPES` as one scope each."""
    if config.getvalue("dist") != "loadscope":
        return None
    from xdist.scheduler import LoadScopeScheduling

    class SharedScopeScheduling(LoadScopeScheduling):
        def _split_scope(self, nodeid: str) -> str:
            for prefix, scope in XDIST_SHARED_SCOPES.items():
                if nodeid.startswith(prefix):
                    return scope
            return super()._split_scope(nodeid)

    return SharedScopeScheduling(config, log)
