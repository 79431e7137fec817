"""Shared helpers for the OpenSim cross-check harnesses (lazy import, hand load, results)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from armrecruit.errors import OptionalDependencyError

__all__ = [
    "DEFAULT_HAND_BODY",
    "DEFAULT_HAND_POINT_M",
    "add_hand_load",
    "import_opensim",
    "read_opensim_storage",
]

#: arm26's forearm body and its ``r_radius_styloid`` marker (forearm frame, m), where the
#: reference runs hold the load (shared/reference/parameters.md).
DEFAULT_HAND_BODY = "r_ulna_radius_hand"
DEFAULT_HAND_POINT_M = (-0.0011, -0.23559, 0.0943)


def import_opensim() -> Any:
    """Import OpenSim's Python package, or explain how to install it.

    Raises
    ------
    OptionalDependencyError
        When the ``opensim`` package is not installed.
    """
    try:
        import opensim
    except ImportError as error:  # pragma: no cover - the test extra installs it
        raise OptionalDependencyError(
            "expected OpenSim's Python package for this cross-check; found it is not "
            "installed; fix: pip install 'armrecruit[opensim]'"
        ) from error
    opensim.Logger.setLevelString("error")
    opensim.Logger.removeFileSink()  # no opensim.log in the caller's working directory
    return opensim


def add_hand_load(
    osim: Any,
    model: Any,
    load_kg: float,
    *,
    body_name: str = DEFAULT_HAND_BODY,
    point_m: Sequence[float] = DEFAULT_HAND_POINT_M,
) -> None:
    """Weld a point mass (no inertia) at ``point_m`` of body ``body_name``, in place."""
    hand = model.getBodySet().get(body_name)
    load = osim.Body("hand_load", float(load_kg), osim.Vec3(0.0), osim.Inertia(0.0, 0.0, 0.0))
    weld = osim.WeldJoint(
        "hand_load_weld",
        hand,
        osim.Vec3(*map(float, point_m)),
        osim.Vec3(0.0),
        load,
        osim.Vec3(0.0),
        osim.Vec3(0.0),
    )
    model.addBody(load)
    model.addJoint(weld)


def read_opensim_storage(path: str | Path) -> tuple[np.ndarray, np.ndarray, tuple[str, ...]]:
    """Read an OpenSim results file with OpenSim's own ``TimeSeriesTable``.

    Returns
    -------
    time_s : ndarray, shape (n,)
    values : ndarray, shape (n, m)
    labels : tuple of str
    """
    osim = import_opensim()
    table = osim.TimeSeriesTable(str(path))
    time_s = np.array(table.getIndependentColumn(), dtype=float)
    labels = tuple(table.getColumnLabels())
    values = np.column_stack([table.getDependentColumn(name).to_numpy() for name in labels])
    return time_s, values, labels
