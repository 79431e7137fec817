"""Writing results: OpenSim-compatible ``.sto`` files and CSV tables, never half-written.

Every command writes into a temporary folder beside its destination and renames it into
place only when everything succeeded (:func:`atomic_output_dir`), so a failed run leaves no
output at all.
"""

from __future__ import annotations

import csv
import os
import shutil
import tempfile
from collections.abc import Iterable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from armrecruit.errors import InputError
from armrecruit.io.storage import write_storage

if TYPE_CHECKING:  # pragma: no cover
    from armrecruit.dynamics.inverse import JointMoments
    from armrecruit.kinematics.derivatives import Kinematics
    from armrecruit.optimization.static import StaticOptimizationResult

__all__ = [
    "OUTPUT_MARKER",
    "atomic_output_dir",
    "check_output_destination",
    "load_folder_name",
    "write_csv",
    "write_frame_status",
    "write_kinematics",
    "write_moments",
    "write_muscle_results",
]


def load_folder_name(load_kg: float) -> str:
    """Folder of one load case, ``load_{L}kg`` with ``L`` formatted by ``%g``."""
    return f"load_{load_kg:g}kg"


#: Every armrecruit output folder holds this file; only such a folder (or an empty one) is
#: ever replaced by a new run, so ``--out`` can never delete a folder armrecruit did not write.
OUTPUT_MARKER = ".armrecruit-output"


def check_output_destination(
    destination: str | Path, *, inputs: Iterable[str | Path | None] = ()
) -> None:
    """Refuse an output folder that a run must not replace (see :func:`atomic_output_dir`).

    Call it before the work starts, so bad ``--out`` fails fast; :func:`atomic_output_dir`
    checks again.

    Parameters
    ----------
    destination : path
        The ``--out`` folder.
    inputs : iterable of path or None
        The run's input files; none may lie inside ``destination``, which is replaced whole.

    Raises
    ------
    InputError
        See :func:`atomic_output_dir`.
    """
    destination = Path(destination)
    if destination.exists() and not destination.is_dir():
        raise InputError(
            f"expected an output folder; found a file at {destination}; "
            "fix: pass --out with a folder path"
        )
    resolved = destination.resolve()
    working = Path.cwd().resolve()
    if resolved == working or resolved in working.parents or resolved.parent == resolved:
        raise InputError(
            f"expected a new or previous output folder for --out; found {destination}, which "
            "is the working folder or one of its parents; fix: pass --out with a subfolder, "
            "e.g. --out results"
        )
    previous_output = (destination / OUTPUT_MARKER).exists()
    if destination.is_dir() and not previous_output and any(destination.iterdir()):
        raise InputError(
            f"expected an empty folder or a previous armrecruit output at {destination}; "
            "found a folder with other files (armrecruit replaces its output folder "
            "whole); fix: pass --out with a new folder"
        )
    resolved_out = destination.resolve()
    for item in inputs:
        if item is not None and resolved_out in Path(item).resolve().parents:
            raise InputError(
                f"expected input files outside the output folder {destination} (it is "
                f"replaced whole); found {item} inside it; fix: move the file or pass "
                "another --out"
            )


@contextmanager
def atomic_output_dir(
    destination: str | Path, *, inputs: Iterable[str | Path | None] = ()
) -> Iterator[Path]:
    """Yield a temporary folder that replaces ``destination`` only if the block succeeds.

    The folder is staged beside ``destination`` and renamed into place at the end, so a
    failed run leaves nothing behind and a reader never sees half the files. An existing
    ``destination`` is replaced only if it is empty or holds :data:`OUTPUT_MARKER` (it is a
    previous armrecruit output); a folder of anything else is refused.

    Parameters
    ----------
    destination : path
        The ``--out`` folder.
    inputs : iterable of path or None
        The run's input files, which must not lie inside ``destination``.

    Raises
    ------
    InputError
        When ``destination`` is a file, the working folder or one of its parents, a folder
        of files armrecruit did not write, holds one of ``inputs``, or its parent cannot
        be created.
    """
    destination = Path(destination)
    check_output_destination(destination, inputs=inputs)
    try:
        destination.parent.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise InputError(
            f"expected a writable place for {destination}; found {error.strerror}; "
            "fix: pass --out in a writable folder"
        ) from None
    staging = Path(tempfile.mkdtemp(prefix=f".{destination.name}.", dir=destination.parent))
    retired: Path | None = None
    try:
        yield staging
        (staging / OUTPUT_MARKER).write_text(
            "This folder was written by armrecruit; a new run with the same --out replaces it.\n",
            encoding="utf-8",
        )
        if destination.exists():
            retired = Path(
                tempfile.mkdtemp(prefix=f".{destination.name}.old.", dir=destination.parent)
            )
            os.replace(destination, retired / destination.name)
            try:
                os.replace(staging, destination)
            except OSError:
                os.replace(retired / destination.name, destination)  # put the old one back
                raise
        else:
            os.replace(staging, destination)
    finally:
        if staging.exists():
            shutil.rmtree(staging, ignore_errors=True)
        # the old output is deleted only once something is back in its place
        if retired is not None and destination.exists():
            shutil.rmtree(retired, ignore_errors=True)


def write_csv(path: str | Path, columns: Sequence[str], rows: Iterable[Mapping[str, Any]]) -> Path:
    """Write ``rows`` (mappings keyed by ``columns``) as a CSV file with a header.

    Floats are written with ``repr`` precision; booleans as ``true``/``false``.
    """
    path = Path(path)

    def cell(value: Any) -> str:
        if isinstance(value, bool | np.bool_):
            return "true" if value else "false"
        if isinstance(value, float | np.floating):
            return repr(float(value))
        return "" if value is None else str(value)

    with path.open("w", newline="", encoding="utf-8") as handle:
        writer = csv.writer(handle, lineterminator="\n")
        writer.writerow(columns)
        for row in rows:
            writer.writerow([cell(row.get(name)) for name in columns])
    return path


def write_kinematics(folder: Path, kinematics: Kinematics) -> Path:
    """``kinematics.sto``: ``<coord>``, ``<coord>_speed``, ``<coord>_accel`` in radians."""
    labels = [
        *kinematics.names,
        *(f"{name}_speed" for name in kinematics.names),
        *(f"{name}_accel" for name in kinematics.names),
    ]
    data = np.hstack([kinematics.q_rad, kinematics.qd_rad_s, kinematics.qdd_rad_s2])
    path = folder / "kinematics.sto"
    write_storage(path, "Kinematics", kinematics.time_s, data, labels, in_degrees=False)
    return path


def write_moments(folder: Path, moments: JointMoments) -> Path:
    """``joint_moments.sto``: ``<coord>_moment`` in N m."""
    path = folder / "joint_moments.sto"
    write_storage(
        path,
        "Inverse Dynamics",
        moments.time_s,
        moments.moment_n_m,
        [f"{name}_moment" for name in moments.names],
        in_degrees=False,
    )
    return path


def write_muscle_results(
    folder: Path,
    time_s: np.ndarray,
    result: StaticOptimizationResult,
    passive_force_n: np.ndarray,
) -> list[Path]:
    """``muscle_forces.sto``, ``activations.sto``, ``passive_forces.sto`` (columns = muscles)."""
    names = list(result.muscle_names)
    files = [
        ("muscle_forces.sto", "Static Optimization forces (N)", result.muscle_force_n),
        ("activations.sto", "Static Optimization activations", result.activation),
        ("passive_forces.sto", "Passive fiber forces along the tendon (N)", passive_force_n),
    ]
    paths = []
    for file_name, title, values in files:
        path = folder / file_name
        write_storage(path, title, time_s, values, names, in_degrees=False)
        paths.append(path)
    return paths


def write_frame_status(folder: Path, time_s: np.ndarray, result: StaticOptimizationResult) -> Path:
    """``frame_status.csv``: per frame feasibility, convergence, residual, deficit, reserves,
    saturation.

    ``moment_deficit_n_m`` is the largest |deficit| over the coordinates (0 where the frame
    is feasible); the per-coordinate deficits follow as ``moment_deficit_<coord>_n_m``.
    """
    coords = list(result.coordinate_names)
    columns = [
        "time",
        "feasible",
        "converged",
        "max_residual_n_m",
        "moment_deficit_n_m",
        *(f"moment_deficit_{c}_n_m" for c in coords),
        *(f"reserve_{c}_n_m" for c in coords),
        "muscles_at_upper_bound",
    ]
    deficit_max = np.abs(result.moment_deficit_n_m).max(axis=1)
    names = np.array(result.muscle_names)
    rows = []
    for frame, time in enumerate(time_s):  # formatting only; the numbers are computed above
        row: dict[str, Any] = {
            "time": float(time),
            "feasible": bool(result.feasible[frame]),
            "converged": bool(result.converged[frame]),
            "max_residual_n_m": float(result.max_residual_n_m[frame]),
            "moment_deficit_n_m": float(deficit_max[frame]),
            "muscles_at_upper_bound": ";".join(names[result.at_upper_bound[frame]]),
        }
        for j, c in enumerate(coords):
            row[f"moment_deficit_{c}_n_m"] = float(result.moment_deficit_n_m[frame, j])
            row[f"reserve_{c}_n_m"] = float(result.reserve_n_m[frame, j])
        rows.append(row)
    return write_csv(folder / "frame_status.csv", columns, rows)
