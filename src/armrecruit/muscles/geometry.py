"""Muscle-tendon geometry: lengths, lengthening speeds and moment arms over frames.

A geometry maps joint angles ``q_rad`` (n, k) and speeds ``qd_rad_s`` (n, k) to a
:class:`GeometryState`. The coordinates are, in order, ``("r_shoulder_elev",
"r_elbow_flex")`` (OpenSim's arm26 names).

Sign convention (OpenSim's): the moment arm of muscle *i* about coordinate *j* is

.. math:: r_{ji}(q) = -\\partial L_i / \\partial q_j,

so a positive moment arm means that muscle tension produces a positive generalized force
(flexion) at that coordinate, and the moment of all muscles is
:math:`M_j = \\sum_i r_{ji} F_i`. The lengthening speed follows from the chain rule,
:math:`\\dot L_i = -\\sum_j r_{ji} \\dot q_j`.

Implementations: :class:`armrecruit.muscles.pigeon.PigeonGeometry` (Pigeon et al. 1996
polynomials, the study's seven muscles) and
``armrecruit.muscles.arm26_surrogate.Arm26SurrogateGeometry`` (a fit of OpenSim's arm26).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from importlib import import_module
from typing import Any, Protocol, runtime_checkable

import numpy as np

from armrecruit._frozen import freeze_array_fields
from armrecruit.errors import InputError, ModelError

__all__ = [
    "COORDINATE_NAMES",
    "GeometryState",
    "MuscleGeometry",
    "geometry_from_spec",
]

#: The two coordinates every geometry works on, in column order.
COORDINATE_NAMES: tuple[str, str] = ("r_shoulder_elev", "r_elbow_flex")


@dataclass(frozen=True)
class GeometryState:
    """Muscle-tendon lengths, lengthening speeds and moment arms at each frame.

    Parameters
    ----------
    length_m : numpy.ndarray, shape (n, m)
        Muscle-tendon (path) length of each muscle, m.
    lengthening_speed_m_s : numpy.ndarray, shape (n, m)
        Time derivative of ``length_m``, m/s; positive = lengthening.
    moment_arm_m : numpy.ndarray, shape (n, k, m)
        Moment arm of muscle *i* about coordinate *j* at ``[:, j, i]``, m; OpenSim sign
        (``r = -dL/dq``): positive = the muscle produces a positive moment.
    muscle_names : tuple of str
        The m muscle names, in column order.
    coordinate_names : tuple of str
        The k coordinate names, in axis-1 order of ``moment_arm_m``.

    Raises
    ------
    InputError
        If the shapes disagree with each other or with the names.
    """

    length_m: np.ndarray
    lengthening_speed_m_s: np.ndarray
    moment_arm_m: np.ndarray
    muscle_names: tuple[str, ...]
    coordinate_names: tuple[str, ...]

    def __post_init__(self) -> None:
        n_muscles = len(self.muscle_names)
        n_coordinates = len(self.coordinate_names)
        length = np.asarray(self.length_m, dtype=float)
        if length.ndim != 2 or length.shape[1] != n_muscles:
            raise InputError(
                f"expected length_m of shape (n, {n_muscles}), found {length.shape}; "
                "fix: one column per muscle name, time on axis 0"
            )
        n_frames = length.shape[0]
        speed = np.asarray(self.lengthening_speed_m_s, dtype=float)
        if speed.shape != length.shape:
            raise InputError(
                f"expected lengthening_speed_m_s of shape {length.shape}, found {speed.shape}; "
                "fix: give one speed per frame and muscle"
            )
        arm = np.asarray(self.moment_arm_m, dtype=float)
        if arm.shape != (n_frames, n_coordinates, n_muscles):
            raise InputError(
                f"expected moment_arm_m of shape {(n_frames, n_coordinates, n_muscles)}, "
                f"found {arm.shape}; fix: axes are (frame, coordinate, muscle)"
            )
        object.__setattr__(self, "length_m", length)
        object.__setattr__(self, "lengthening_speed_m_s", speed)
        object.__setattr__(self, "moment_arm_m", arm)
        object.__setattr__(self, "muscle_names", tuple(self.muscle_names))
        object.__setattr__(self, "coordinate_names", tuple(self.coordinate_names))
        freeze_array_fields(self)

    @property
    def n_frames(self) -> int:
        """Number of frames n."""
        return int(self.length_m.shape[0])

    def moment_n_m(self, muscle_force_n: np.ndarray) -> np.ndarray:
        """Joint moments of given muscle forces, :math:`M_j = \\sum_i r_{ji} F_i`.

        Parameters
        ----------
        muscle_force_n : numpy.ndarray, shape (n, m)
            Tendon force of each muscle, N.

        Returns
        -------
        numpy.ndarray, shape (n, k)
            Generalized force at each coordinate, N m.
        """
        force = np.asarray(muscle_force_n, dtype=float)
        if force.shape != self.length_m.shape:
            raise InputError(
                f"expected muscle_force_n of shape {self.length_m.shape}, found {force.shape}; "
                "fix: one force per frame and muscle"
            )
        return np.einsum("nkm,nm->nk", self.moment_arm_m, force)


@runtime_checkable
class MuscleGeometry(Protocol):
    """Anything that turns joint angles and speeds into a :class:`GeometryState`.

    Attributes
    ----------
    muscle_names : tuple of str
        The m muscles, in column order of every output.
    coordinate_names : tuple of str
        The k coordinates, in column order of ``q_rad``; ``COORDINATE_NAMES`` here.
    """

    muscle_names: tuple[str, ...]
    coordinate_names: tuple[str, ...]

    def evaluate(self, q_rad: np.ndarray, qd_rad_s: np.ndarray) -> GeometryState:
        """Lengths, speeds and moment arms at each frame.

        Parameters
        ----------
        q_rad : numpy.ndarray, shape (n, k)
            Coordinate values, rad, columns in ``coordinate_names`` order.
        qd_rad_s : numpy.ndarray, shape (n, k)
            Coordinate speeds, rad/s.

        Returns
        -------
        GeometryState
        """
        ...


def check_joint_arrays(
    q_rad: np.ndarray, qd_rad_s: np.ndarray, n_coordinates: int
) -> tuple[np.ndarray, np.ndarray]:
    """Validate and convert joint angle and speed arrays for a geometry.

    Parameters
    ----------
    q_rad, qd_rad_s : array_like, shape (n, k)
        Angles (rad) and speeds (rad/s); time on axis 0.
    n_coordinates : int
        The expected k.

    Returns
    -------
    tuple of numpy.ndarray
        Float copies of both arrays.

    Raises
    ------
    InputError
        If the shapes differ, are not (n, k) or hold non-finite values.
    """
    q = np.asarray(q_rad, dtype=float)
    qd = np.asarray(qd_rad_s, dtype=float)
    if q.ndim != 2 or q.shape[1] != n_coordinates:
        raise InputError(
            f"expected q_rad of shape (n, {n_coordinates}), found {q.shape}; "
            f"fix: columns {COORDINATE_NAMES[:n_coordinates]}, time on axis 0"
        )
    if qd.shape != q.shape:
        raise InputError(
            f"expected qd_rad_s of shape {q.shape} like q_rad, found {qd.shape}; "
            "fix: give one speed per angle"
        )
    if not (np.all(np.isfinite(q)) and np.all(np.isfinite(qd))):
        raise InputError(
            "expected finite joint angles and speeds, found NaN or inf; "
            "fix: filter or trim the trajectory"
        )
    return q, qd


def geometry_from_spec(
    geometry_table: Mapping[str, Any], muscle_names: Sequence[str]
) -> MuscleGeometry:
    """Build the geometry named by a model file's ``[geometry]`` table.

    Parameters
    ----------
    geometry_table : Mapping
        The ``[geometry]`` table. ``kind`` selects the implementation:

        - ``"pigeon1996"``: :class:`armrecruit.muscles.pigeon.PigeonGeometry`, with the
          optional settings it documents (see
          :meth:`~armrecruit.muscles.pigeon.PigeonGeometry.from_table`);
        - ``"arm26_surrogate"``:
          ``armrecruit.muscles.arm26_surrogate.Arm26SurrogateGeometry.from_package_data()``.
    muscle_names : sequence of str
        The model's muscles, in the order of its ``[[muscles]]`` tables; the geometry must
        provide exactly these, and is reordered to them where it supports that.

    Returns
    -------
    MuscleGeometry

    Raises
    ------
    ModelError
        If ``kind`` is missing or unknown, or the geometry's muscles differ from
        ``muscle_names``.
    """
    names = tuple(muscle_names)
    kind = geometry_table.get("kind")
    if kind == "pigeon1996":
        from armrecruit.muscles.pigeon import PigeonGeometry

        geometry: MuscleGeometry = PigeonGeometry.from_table(geometry_table, names)
    elif kind == "arm26_surrogate":
        # Imported lazily: the surrogate reads package data and is written separately.
        module = import_module("armrecruit.muscles.arm26_surrogate")
        geometry = module.Arm26SurrogateGeometry.from_package_data()
    else:
        raise ModelError(
            f"expected [geometry] kind 'pigeon1996' or 'arm26_surrogate', found {kind!r}; "
            "fix: set kind in the model file's [geometry] table"
        )
    if tuple(geometry.muscle_names) != names:
        raise ModelError(
            f"expected geometry {kind!r} to provide muscles {names}, found "
            f"{tuple(geometry.muscle_names)}; fix: list the [[muscles]] tables in this order "
            "with these names"
        )
    return geometry
