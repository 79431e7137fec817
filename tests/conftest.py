"""Shared fixtures.

The OpenSim reference outputs live in ``../shared/reference`` beside the clone (CI lays it
there). They are read in place, never copied. A missing reference is a failure, not a skip.
"""

from __future__ import annotations

import os
from collections import OrderedDict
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
    # the real EEG (alphatheta/tests/conftest.py; a pip download when the cache is off)
    "alphatheta/tests/test_cli.py": "alphatheta/tests/test_cli.py",
    "alphatheta/tests/test_validation_mne.py": "alphatheta/tests/test_cli.py",
}
# The longest scopes (CPU seconds measured in one run, rounded), handed out first so that
# neither worker ends the run alone on one of them; xdist's own order (most tests first)
# would put the few-test numba-cache module last. The rest keep xdist's order.
XDIST_LONGEST_FIRST = (
    "tests/test_study_reproduce.py",  # ~14 s: reproductions with figures
    "tests/validation/test_static_optimization_opensim.py",  # ~12 s: nine OpenSim runs
    "tests/optimization/test_reference.py",  # ~11 s: per-frame scipy references
    "tests/hostile/test_outputs_numba_cache.py",  # ~5 s: two subprocesses without a cache
    "tests/report",  # ~8 s: one reproduction with figures and a subprocess drawing again
    "alphatheta/tests/test_cli.py",  # ~8 s
    "tests/validation/test_arm26_geometry_opensim.py",  # ~7 s: OpenSim sampling
    "alphatheta/tests/hostile/test_fuzz.py",  # ~6 s: hypothesis through the CLI
    "tests/uncertainty/test_cli_outputs.py",  # ~6 s
    "tests/optimization/test_assist.py",  # ~6 s
)


@pytest.hookimpl(optionalhook=True, tryfirst=True)
def pytest_xdist_make_scheduler(config: pytest.Config, log: object) -> object | None:
    """loadscope, with the modules of :data:`XDIST_SHARED_SCOPES` as one scope each and
    the scopes of :data:`XDIST_LONGEST_FIRST` sent out first."""
    try:
        from xdist.scheduler import LoadScopeScheduling
    except ImportError:  # another xdist layout: its own scheduler
        return None

    # the two methods overridden below are xdist's (3.x); without them, xdist's own order
    if config.getvalue("dist") != "loadscope" or not all(
        hasattr(LoadScopeScheduling, name) for name in ("_split_scope", "_assign_work_unit")
    ):
        return None

    class SharedScopeScheduling(LoadScopeScheduling):
        ordered = False

        def _split_scope(self, nodeid: str) -> str:
            for prefix, scope in XDIST_SHARED_SCOPES.items():
                if nodeid.startswith(prefix):
                    return scope
            return super()._split_scope(nodeid)

        def _assign_work_unit(self, node: object) -> None:
            # the queue is complete before the first unit goes out; it is xdist 3.x's
            # OrderedDict (anything else keeps xdist's order)
            if not self.ordered and isinstance(self.workqueue, OrderedDict):
                self.ordered = True
                for scope in reversed(XDIST_LONGEST_FIRST):
                    if scope in self.workqueue:
                        self.workqueue.move_to_end(scope, last=False)
            super()._assign_work_unit(node)

    return SharedScopeScheduling(config, log)
