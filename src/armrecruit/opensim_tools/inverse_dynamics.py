"""Run OpenSim's InverseDynamicsTool (optionally with a hand load) for cross-checks.

Needs the ``opensim`` extra (``pip install 'armrecruit[opensim]'``); ``opensim`` is imported
inside the functions, never at import time. The numerical core never imports this module.

References
----------
Delp SL et al. (2007) OpenSim: open-source software to create and analyze dynamic
simulations of movement. IEEE Trans Biomed Eng 54:1940-1950.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from armrecruit.errors import InputError
from armrecruit.io.storage import write_storage
from armrecruit.opensim_tools._opensim import (
    DEFAULT_HAND_BODY,
    DEFAULT_HAND_POINT_M,
    add_hand_load,
    import_opensim,
    read_opensim_storage,
)

__all__ = [
    "run_opensim_inverse_dynamics",
    "write_motion_file",
]


def write_motion_file(
    path: str | Path,
    time_s: np.ndarray,
    q_rad: np.ndarray,
    names: Sequence[str],
    *,
    in_degrees: bool = True,
) -> Path:
    """Write angles as an OpenSim motion (``.mot``) file for OpenSim's tools.

    Parameters
    ----------
    path : str or pathlib.Path
        File to write (its folder must exist).
    time_s : numpy.ndarray
        (n,) strictly increasing time, s.
    q_rad : numpy.ndarray
        (n, k) angles, rad.
    names : sequence of str
        k coordinate names (the file's column labels).
    in_degrees : bool, optional
        Write degrees (``inDegrees=yes``, the tutorial's convention) or radians.

    Returns
    -------
    pathlib.Path
        The path written (17 significant digits: the doubles round-trip exactly).

    Raises
    ------
    InputError
        Inconsistent shapes, non-finite values or time not strictly increasing.
    """
    q_rad = np.asarray(q_rad, dtype=float)
    values = np.degrees(q_rad) if in_degrees else q_rad
    return write_storage(path, "Coordinates", time_s, values, names, in_degrees=in_degrees)


def run_opensim_inverse_dynamics(
    osim_path: str | Path,
    motion_path: str | Path,
    *,
    load_kg: float = 0.0,
    hand_body: str = DEFAULT_HAND_BODY,
    hand_point_m: Sequence[float] = DEFAULT_HAND_POINT_M,
    lowpass_hz: float | None = None,
    workdir: str | Path,
) -> tuple[np.ndarray, np.ndarray, tuple[str, ...]]:
    """Joint moments from OpenSim's InverseDynamicsTool, muscles excluded.

    Parameters
    ----------
    osim_path : str or pathlib.Path
        OpenSim model (e.g. arm26.osim).
    motion_path : str or pathlib.Path
        Coordinates file (``.mot``; degrees or radians as its header says).
    load_kg : float, optional
        Hand load, kg, >= 0: when > 0 a body of this mass and zero inertia is welded to
        ``hand_body`` at ``hand_point_m``.
    hand_body : str, optional
        Body that holds the load.
    hand_point_m : sequence of 3 float, optional
        Load point in the ``hand_body`` frame, m.
    lowpass_hz : float or None, optional
        OpenSim's low-pass cut-off for the coordinates (None: no filter).
    workdir : str or pathlib.Path
        Directory for the model copy and the results file (created if missing).

    Returns
    -------
    time_s : numpy.ndarray
        (n,) OpenSim's output times, s (may be shifted by ~-2e-7 s from the motion's).
    moments_n_m : numpy.ndarray
        (n, k) generalized forces, N m.
    labels : tuple of str
        k column labels (``f"{coordinate}_moment"``).

    Raises
    ------
    OptionalDependencyError
        ``opensim`` is not installed.
    InputError
        Negative load, unknown hand body, missing files or a bad cut-off.
    """
    osim = import_opensim()
    load = float(load_kg)
    if not np.isfinite(load) or load < 0.0:
        raise InputError(f"expected load_kg >= 0, found {load_kg!r}; fix: give the hand load in kg")
    if lowpass_hz is not None and not lowpass_hz > 0.0:
        raise InputError(
            f"expected lowpass_hz > 0 or None, found {lowpass_hz!r}; fix: give a cut-off in Hz"
        )
    for path in (Path(osim_path), Path(motion_path)):
        if not path.is_file():
            raise InputError(f"expected an existing file, found none at {path}; fix: check it")
    workdir = Path(workdir)
    workdir.mkdir(parents=True, exist_ok=True)

    model = osim.Model(str(osim_path))
    if load > 0.0:
        bodies = model.getBodySet()
        if not bodies.contains(hand_body):
            raise InputError(
                f"expected a body named {hand_body!r} in {osim_path}, found none; fix: pass "
                "hand_body= one of the model's bodies"
            )
        add_hand_load(osim, model, load, body_name=hand_body, point_m=hand_point_m)
        model.finalizeConnections()
    model_file = workdir / f"model_load_{load:g}kg.osim"
    model.printToXML(str(model_file))

    motion = osim.Storage(str(motion_path))
    tool = osim.InverseDynamicsTool()
    tool.setName("armrecruit_id")
    tool.setModelFileName(str(model_file))
    tool.setCoordinatesFileName(str(Path(motion_path).resolve()))
    tool.setLowpassCutoffFrequency(-1.0 if lowpass_hz is None else float(lowpass_hz))
    tool.setStartTime(motion.getFirstTime())
    tool.setEndTime(motion.getLastTime())
    excluded = osim.ArrayStr()
    excluded.append("Muscles")
    tool.setExcludedForces(excluded)
    tool.setResultsDir(str(workdir))
    results_name = f"inverse_dynamics_load_{load:g}kg.sto"
    tool.setOutputGenForceFileName(results_name)
    if not tool.run():
        raise RuntimeError(f"OpenSim's InverseDynamicsTool failed on {motion_path}")

    return read_opensim_storage(workdir / results_name)
