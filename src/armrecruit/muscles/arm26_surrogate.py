"""A fast surrogate of OpenSim's arm26 muscle geometry (lengths and moment arms).

The coefficients in ``muscles/data/arm26_geometry.npz`` were fitted by
``armrecruit fit-geometry arm26.osim`` (:mod:`armrecruit.opensim_tools.fit_geometry`; method,
residuals and provenance in ``docs/geometry_fit.md`` and ``arm26_geometry_fit.json``). Each
muscle's length and each of its two moment arms is a separate fit of OpenSim's values
(``Muscle.getLength`` and ``Muscle.computeMomentArm``, not ``-dL/dq``: for the wrapping
TRIlong and BIClong they differ by up to several mm), stored as

.. math:: f(q_1, q_2) = \\sum_c u_c(q_1)\\, v_c(q_2),

with every :math:`u_c`, :math:`v_c` a piecewise cubic; :math:`u_c` may jump where OpenSim's
wrapping jumps. The lengthening speed is, by default, :math:`\\dot L = -\\sum_j r_j \\dot q_j`
from the moment-arm fits: that is what OpenSim 4.6's ``getLengtheningSpeed`` returns (checked
against it in ``tests/validation/test_arm26_geometry_opensim.py``; for TRIlong and BIClong it
differs from :math:`(\\partial L/\\partial q) \\cdot \\dot q`). ``speed_from="length_gradient"``
gives the chain rule on the length fit instead (the exact time derivative of ``length_m``).

Coordinates: ``("r_shoulder_elev", "r_elbow_flex")``; muscles in arm26's order
``("TRIlong", "TRIlat", "TRImed", "BIClong", "BICshort", "BRA")``. Poses outside the
fitted ranges (shoulder -90..180 deg, elbow 0..130 deg) are clipped to the range, with a
:class:`~armrecruit.errors.RangeWarning` naming the frames.
"""

from __future__ import annotations

import math
import threading
import warnings
from dataclasses import dataclass, field
from functools import cached_property
from importlib import resources
from pathlib import Path
from typing import Literal

import numpy as np
from scipy.interpolate import PPoly

from armrecruit._blocks import run_in_frame_blocks
from armrecruit.errors import ModelError, RangeWarning
from armrecruit.muscles.geometry import GeometryState, check_joint_arrays, check_muscle_names

__all__ = ["ARM26_MUSCLE_NAMES", "Arm26SurrogateGeometry"]

#: arm26's muscles in the model file's order.
ARM26_MUSCLE_NAMES: tuple[str, ...] = (
    "TRIlong",
    "TRIlat",
    "TRImed",
    "BIClong",
    "BICshort",
    "BRA",
)
_DATA_FILE = "arm26_geometry.npz"
_FORMAT_VERSION = 1
# Angles this close outside the fitted range (rad) are clipped without a warning: within
# 0.1 deg of the elbow range ends the clipped pose's lengths and moment arms differ by at
# most 0.07 mm (measured over the whole shoulder range), and OpenSim's own tutorial motion
# dips to -0.054 deg at the elbow (the model's range check still reports that frame; this
# only avoids saying it twice).
_RANGE_SLACK_RAD = math.radians(0.1)
_N_FRAMES_NAMED = 5


@dataclass(frozen=True)
class Arm26SurrogateGeometry:
    """Muscle geometry of OpenSim's arm26 from fitted separable piecewise cubics.

    Build it with :meth:`from_package_data` (the shipped fit) or :meth:`from_npz`.

    Attributes
    ----------
    muscle_names : tuple of str
        The m muscles (arm26's order).
    coordinate_names : tuple of str
        ``("r_shoulder_elev", "r_elbow_flex")``.
    q_min_rad, q_max_rad : numpy.ndarray, shape (2,)
        The fitted coordinate ranges, rad.
    speed_from : {"moment_arm", "length_gradient"}
        Lengthening speed as ``-r . qd`` (OpenSim's, default) or ``(dL/dq) . qd``.
    """

    muscle_names: tuple[str, ...]
    coordinate_names: tuple[str, ...]
    q_min_rad: np.ndarray
    q_max_rad: np.ndarray
    _u: PPoly = field(repr=False, compare=False)
    _du: PPoly = field(repr=False, compare=False)
    _v: PPoly = field(repr=False, compare=False)
    _dv: PPoly = field(repr=False, compare=False)
    # Columns are sorted by output key (quantity * m + muscle, quantity 0 = length, 1, 2 =
    # moment arm about q1, q2); column products are summed per key (``_summation``).
    _starts: np.ndarray = field(repr=False, compare=False)
    _keys: np.ndarray = field(repr=False, compare=False)
    speed_from: Literal["moment_arm", "length_gradient"] = "moment_arm"

    @classmethod
    def from_package_data(cls) -> Arm26SurrogateGeometry:
        """The fit shipped with armrecruit (read once per process, see ``_PACKAGE_DATA``).

        Returns
        -------
        Arm26SurrogateGeometry
        """
        return _PACKAGE_DATA.get()

    @classmethod
    def from_npz(
        cls,
        path: str | Path,
        *,
        speed_from: Literal["moment_arm", "length_gradient"] = "moment_arm",
    ) -> Arm26SurrogateGeometry:
        """Load a fit written by :func:`armrecruit.opensim_tools.fit_geometry.fit_geometry`.

        Parameters
        ----------
        path : str or pathlib.Path
            The ``.npz`` file.
        speed_from : {"moment_arm", "length_gradient"}, optional
            How the lengthening speed is computed (see the class).

        Returns
        -------
        Arm26SurrogateGeometry

        Raises
        ------
        ModelError
            If the file is not a geometry fit of a known format.
        """
        try:
            with np.load(path, allow_pickle=False) as data:
                arrays = {key: data[key] for key in data.files}
        except (OSError, ValueError) as exc:
            raise ModelError(
                f"expected a geometry fit .npz, found an unreadable file {path} ({exc}); "
                "fix: regenerate it with 'armrecruit fit-geometry arm26.osim'"
            ) from exc
        version = int(arrays.get("format_version", -1))
        if speed_from not in ("moment_arm", "length_gradient"):
            raise ModelError(
                f"expected speed_from 'moment_arm' or 'length_gradient', found {speed_from!r}; "
                "fix: pass one of those"
            )
        if version != _FORMAT_VERSION:
            raise ModelError(
                f"expected geometry fit format {_FORMAT_VERSION}, found {version} in {path}; "
                "fix: regenerate it with 'armrecruit fit-geometry arm26.osim'"
            )
        muscles = tuple(str(name) for name in arrays["muscle_names"])
        coordinates = tuple(str(name) for name in arrays["coordinate_names"])
        column = arrays["column_quantity"] * len(muscles) + arrays["column_muscle"]
        order = np.argsort(column, kind="stable")
        keys, starts = np.unique(column[order], return_index=True)
        u = PPoly(arrays["q1_coefficients"][:, :, order], arrays["q1_breakpoints_rad"])
        v = PPoly(arrays["q2_coefficients"][:, :, order], arrays["q2_breakpoints_rad"])
        return cls(
            muscle_names=muscles,
            coordinate_names=coordinates,
            q_min_rad=np.asarray(arrays["q_min_rad"], dtype=float),
            q_max_rad=np.asarray(arrays["q_max_rad"], dtype=float),
            speed_from=speed_from,
            _u=u,
            _du=u.derivative(),
            _v=v,
            _dv=v.derivative(),
            _starts=starts,
            _keys=keys,
        )

    @cached_property
    def _range_with_slack(self) -> tuple[np.ndarray, np.ndarray]:
        return self.q_min_rad - _RANGE_SLACK_RAD, self.q_max_rad + _RANGE_SLACK_RAD

    @cached_property
    def _ranges_deg(self) -> tuple[list[float], list[float]]:
        """The fitted ranges in degrees, rounded to 0.1, for the clipping warning."""
        return (
            np.degrees(self.q_min_rad).round(1).tolist(),
            np.degrees(self.q_max_rad).round(1).tolist(),
        )

    def _warn_outside(self, q: np.ndarray) -> None:
        """Warn about the frames outside the fitted ranges (beyond the slack)."""
        low, high = self._range_with_slack
        outside = ((q < low) | (q > high)).any(axis=1)
        if outside.any():
            frames = np.flatnonzero(outside)
            named = ", ".join(str(i) for i in frames[:_N_FRAMES_NAMED])
            more = ", ..." if frames.size > _N_FRAMES_NAMED else ""
            low, high = self._ranges_deg
            warnings.warn(
                f"expected angles within the fitted ranges {low}..{high} deg, found "
                f"{frames.size} frames outside (frames {named}{more}); they are clipped to "
                "the range",
                RangeWarning,
                stacklevel=4,
            )

    def _clip(self, q: np.ndarray) -> np.ndarray:
        self._warn_outside(q)
        # np.clip(q, q_min, q_max), at half its overhead
        return np.minimum(np.maximum(q, self.q_min_rad), self.q_max_rad)

    def evaluate(self, q_rad: np.ndarray, qd_rad_s: np.ndarray) -> GeometryState:
        """Lengths, lengthening speeds and moment arms at each frame.

        Parameters
        ----------
        q_rad : numpy.ndarray, shape (n, 2)
            Shoulder elevation and elbow flexion, rad.
        qd_rad_s : numpy.ndarray, shape (n, 2)
            Their speeds, rad/s.

        Returns
        -------
        GeometryState
            ``moment_arm_m`` of shape (n, 2, 6), OpenSim's ``computeMomentArm`` sign.

        Raises
        ------
        InputError
            If the arrays are not (n, 2), differ in shape or hold non-finite values.

        Warns
        -----
        RangeWarning
            If some frames lie outside the fitted ranges; they are clipped to the range
            (moment arms and ``dL/dq`` of the nearest pose inside, speeds ``qd`` kept).
        """
        q, qd = check_joint_arrays(q_rad, qd_rad_s, len(self.coordinate_names))
        if self.speed_from == "moment_arm" and self._kernel_columns is not None:
            return self._evaluate_compiled(q, qd, *self._kernel_columns)
        q = self._clip(q)
        m = len(self.muscle_names)
        u = self._u(q[:, 0])
        v = self._v(q[:, 1])
        values = self._sum_columns(u * v)
        arm = values[:, m:].reshape(-1, 2, m)
        if self.speed_from == "length_gradient":
            gradient = self._length_gradient(q, u, v)
            speed = gradient[:, 0] * qd[:, :1] + gradient[:, 1] * qd[:, 1:]
        else:
            speed = -(arm[:, 0] * qd[:, :1] + arm[:, 1] * qd[:, 1:])
        return GeometryState(
            length_m=values[:, :m],
            lengthening_speed_m_s=speed,
            moment_arm_m=arm,
            muscle_names=self.muscle_names,
            coordinate_names=self.coordinate_names,
        )

    def _evaluate_compiled(
        self,
        q: np.ndarray,
        qd: np.ndarray,
        first: np.ndarray,
        second: np.ndarray,
        u_coefficients: np.ndarray,
        v_coefficients: np.ndarray,
    ) -> GeometryState:
        """:meth:`evaluate` (``speed_from="moment_arm"``) in one compiled pass, bitwise the
        array operations' values (:mod:`armrecruit.muscles._surrogate_kernel`); long
        motions in frame blocks on threads (:func:`armrecruit._blocks.run_in_frame_blocks`)."""
        from armrecruit.muscles._surrogate_kernel import separable_geometry  # numba

        self._warn_outside(q)
        n, m = q.shape[0], len(self.muscle_names)
        # one block in the layout of the array path: lengths, arms about q1, about q2
        values = np.empty((n, 3 * m))
        length = values[:, :m]
        arm = values[:, m:].reshape(n, 2, m)
        speed = np.empty((n, m))
        q = np.ascontiguousarray(q)
        qd = np.ascontiguousarray(qd)

        def run(rows: slice) -> None:  # frames are independent: blocks on threads
            separable_geometry(q[rows], qd[rows], self.q_min_rad, self.q_max_rad, self._u.x,
                               u_coefficients, self._v.x, v_coefficients, first, second,
                               length[rows], arm[rows], speed[rows])  # fmt: skip

        run_in_frame_blocks(run, n)
        return GeometryState(
            length_m=length,
            lengthening_speed_m_s=speed,
            moment_arm_m=arm,
            muscle_names=self.muscle_names,
            coordinate_names=self.coordinate_names,
        )

    @cached_property
    def _kernel_columns(self) -> tuple[np.ndarray, ...] | None:
        """The compiled pass's constants: (3 m,) first and second column of each output key
        (-1: none) and both factors' coefficients as (intervals, columns, order); None when
        a key sums more than two columns (the array path then runs)."""
        first, further, empty = self._gather
        if len(further) > 1:
            return None
        first = first.copy()
        first[empty] = -1
        second = np.full(first.size, -1, dtype=np.intp)
        for keys, columns in further:
            second[keys] = columns
        u_coefficients, v_coefficients = (
            np.ascontiguousarray(factor.c.transpose(1, 2, 0), dtype=np.float64)
            for factor in (self._u, self._v)
        )
        return first, second, u_coefficients, v_coefficients

    def _length_gradient(self, q: np.ndarray, u: np.ndarray, v: np.ndarray) -> np.ndarray:
        m = len(self.muscle_names)
        d1 = self._sum_columns(self._du(q[:, 0]) * v)[:, :m]
        d2 = self._sum_columns(u * self._dv(q[:, 1]))[:, :m]
        return np.stack([d1, d2], axis=1)

    @cached_property
    def _gather(self) -> tuple[np.ndarray, tuple[tuple[np.ndarray, np.ndarray], ...], np.ndarray]:
        """Column indices that sum the column products of each output key.

        The (3 m,) first column of each key (0 for a key without columns); for each further
        term j = 1, 2, ..., the keys with a (j+1)-th column and that column; the keys
        without columns. The shipped fit has at most two columns per key, so its sums are
        one gather plus one add, exactly ``a + b`` (a matrix product with a 0/1 matrix cost
        several times more, ``np.add.reduceat`` along axis 1 more still).
        """
        n_columns = self._u.c.shape[2]
        counts = np.append(self._starts[1:], n_columns) - self._starts
        first = np.zeros(3 * len(self.muscle_names), dtype=np.intp)
        first[self._keys] = self._starts
        further = tuple(
            (self._keys[counts > j], self._starts[counts > j] + j)
            for j in range(1, int(counts.max(initial=1)))
        )
        empty = np.setdiff1d(np.arange(first.size), self._keys)
        return first, further, empty

    def _sum_columns(self, products: np.ndarray) -> np.ndarray:
        """(n, 3 m) outputs: lengths, then moment arms about q1, then about q2."""
        first, further, empty = self._gather
        values = np.take(products, first, axis=1)  # C order, as a matrix product gives
        for keys, columns in further:
            values[:, keys] += products[:, columns]
        values[:, empty] = 0.0
        return values

    def length_gradient(self, q_rad: np.ndarray) -> np.ndarray:
        """Derivative of the length fit, ``dL/dq``, at each frame.

        Parameters
        ----------
        q_rad : numpy.ndarray, shape (n, 2)
            Coordinates, rad (clipped to the fitted ranges like :meth:`evaluate`).

        Returns
        -------
        numpy.ndarray, shape (n, 2, m)
            ``dL_i/dq_j`` at ``[:, j, i]``, m/rad. For non-wrapping muscles it equals minus
            the moment arm; for TRIlong and BIClong it differs (see the module docstring).
        """
        q, _ = check_joint_arrays(q_rad, np.zeros_like(q_rad), len(self.coordinate_names))
        q = self._clip(q)
        return self._length_gradient(q, self._u(q[:, 0]), self._v(q[:, 1]))


def _read_package_geometry() -> Arm26SurrogateGeometry:
    source = resources.files("armrecruit.muscles").joinpath("data", _DATA_FILE)
    with resources.as_file(source) as path:
        if not path.is_file():
            raise ModelError(
                f"expected the packaged geometry fit {_DATA_FILE}, found it missing; "
                "fix: reinstall armrecruit or run 'armrecruit fit-geometry arm26.osim'"
            )
        geometry = Arm26SurrogateGeometry.from_npz(path)
    check_muscle_names(
        ARM26_MUSCLE_NAMES,
        geometry.muscle_names,
        what="the packaged fit to hold muscles",
        fix="regenerate it from arm26.osim",
        error=ModelError,
    )
    return geometry


class _PackageData:
    """The shipped fit, read from the package on first use and then held.

    The one process-wide cache of :mod:`armrecruit.muscles`, kept on purpose: the data file
    is immutable package data (200 kB, ~1 ms to read and set up), every model of kind
    ``arm26_surrogate`` or with arm26 variants uses the same fit, and the geometry is a
    frozen object, so sharing it cannot leak state between models. Importing the module
    reads nothing.
    """

    def __init__(self) -> None:
        self._geometry: Arm26SurrogateGeometry | None = None
        self._lock = threading.Lock()

    def get(self) -> Arm26SurrogateGeometry:
        """The shipped geometry (read on the first call; thread-safe)."""
        geometry = self._geometry
        if geometry is None:
            with self._lock:
                if self._geometry is None:
                    self._geometry = _read_package_geometry()
                geometry = self._geometry
        return geometry


_PACKAGE_DATA = _PackageData()
