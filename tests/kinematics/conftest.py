"""Fixtures of the kinematics tests: OpenSim's own processing of the tutorial motion."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest


@pytest.fixture(scope="session")
def opensim_quiet():
    """The ``opensim`` module with its console logging reduced to errors, no log file."""
    import opensim

    opensim.Logger.setLevelString("error")
    opensim.Logger.removeFileSink()
    return opensim


def storage_values(storage) -> tuple[np.ndarray, np.ndarray]:
    """Time (n,) and data (n, m) of an ``opensim.Storage``."""
    import opensim

    times = opensim.ArrayDouble()
    storage.getTimeColumn(times)
    n_rows = storage.getSize()
    n_columns = storage.getColumnLabels().getSize() - 1
    time_s = np.array([times.get(i) for i in range(n_rows)])
    data = np.array(
        [
            [storage.getStateVector(i).getData().get(j) for j in range(n_columns)]
            for i in range(n_rows)
        ]
    )
    return time_s, data


@pytest.fixture(scope="session")
def opensim_storage(opensim_quiet, arm26_motion: Path) -> Callable[..., object]:
    """Build OpenSim's Storage of the tutorial motion, optionally padded and filtered.

    ``make(cutoff_hz=None, radians=False)``: ``pad(size // 2)`` then ``lowpassIIR(cutoff)``
    when a cutoff is given (as InverseDynamicsTool does), then degrees -> radians.
    """
    opensim = opensim_quiet

    def make(cutoff_hz: float | None = None, radians: bool = False):
        storage = opensim.Storage(str(arm26_motion))
        if cutoff_hz is not None:
            storage.pad(storage.getSize() // 2)
            storage.lowpassIIR(cutoff_hz)
        if radians:
            for j in range(storage.getColumnLabels().getSize() - 1):
                storage.multiplyColumn(j, np.pi / 180.0)
        return storage

    return make


@pytest.fixture(scope="session")
def storage_to_numpy(opensim_quiet) -> Callable[[object], tuple[np.ndarray, np.ndarray]]:
    """``storage -> (time_s, data)`` for an ``opensim.Storage``."""
    return storage_values
