"""Pigeon, Yahia & Feldman (1996) moment arms for the study's seven elbow muscles.

::

        shoulder (q0 = r_shoulder_elev)            positive q = flexion (forward)
           o
           |   biceps (+) in front, triceps (-) behind
           |   upper arm
           |
           o  elbow (q1 = r_elbow_flex, 0 = full extension)
            \\
             \\  forearm

Elbow moment arms (mm) are Pigeon's polynomials in the elbow angle theta in **degrees**:

.. math:: r(\\theta) = c_0 + c_1 10^{-1}\\theta + c_2 10^{-3}\\theta^2 + c_3 10^{-5}\\theta^3
          + c_4 10^{-7}\\theta^4 + c_5 10^{-9}\\theta^5,

positive = flexor (OpenSim's sign: positive moment at ``r_elbow_flex``).

Two variants are data (``[geometry]`` keys, ``docs/muscles.md`` "Geometry variants"):

- ``shoulder_moment_arms = "pigeon"``: Pigeon's constants, biceps (both heads) +29.21 mm,
  triceps long head -25.40 mm, the others do not cross the shoulder; ``"arm26"``: each head's
  own moment arm in OpenSim's arm26 at the pose (the shipped arm26 fit).
- ``lengths = "integrated"``: the closed-form integral below; ``"arm26"``: arm26's
  muscle-tendon length and lengthening speed at the pose for the six arm26 muscles, the
  integral for the brachioradialis only.

The ``paper`` preset is ``arm26`` / ``arm26`` (BRD anchored at full extension);
``paper-pigeon`` is ``pigeon`` / ``integrated`` (anchored at elbow 90 deg).

Integrated muscle-tendon length follows from :math:`r = -\\partial L/\\partial q` (q in rad):

.. math:: L(q) = L_{ref} - r_s (q_0 - q_{0,ref})
          - \\frac{\\pi}{180} 10^{-3} \\left[R(\\theta) - R(\\theta_{ref})\\right],
          \\qquad R(\\theta) = \\sum_k a_k \\theta^{k+1}/(k+1),

with :math:`a_k` the scaled coefficients (mm per degree power) and :math:`\\theta` in degrees;
the lengthening speed is :math:`\\dot L = -\\sum_j r_j \\dot q_j`.

Default reference pose and lengths (``paper-pigeon``): shoulder 0, elbow 90 deg. For the six
arm26 muscles :math:`L_{ref}` is the muscle-tendon length of OpenSim's arm26 model at that
pose (``Muscle.getLength`` in OpenSim 4.6, arm26.osim); for the brachioradialis, which arm26
lacks, :math:`L_{ref} = l_{opt} + l_{ts}` (Holzbaur et al. 2005 values), i.e. the fiber is at
its optimal length at the reference pose.

Valid range: Pigeon fitted 0..130 deg (the arm26 elbow range). Outside it the polynomials
are extrapolated unchanged, and a :class:`~armrecruit.errors.RangeWarning` is issued when an
elbow angle lies more than 1 deg outside (the tutorial motion starts at -0.05 deg).

References
----------
Pigeon P, Yahia L, Feldman AG (1996). Moment arms and lengths of human upper limb muscles as
functions of joint angles. J Biomech 29:1365-1370.
Holzbaur KRS, Murray WM, Delp SL (2005). A model of the upper extremity for simulating
musculoskeletal surgery and analyzing neuromuscular control. Ann Biomed Eng 33:829-840
(brachioradialis optimal fibre length and tendon slack length, Table 2).
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any, Literal

import numpy as np

from armrecruit.errors import ModelError, RangeWarning
from armrecruit.muscles.geometry import (
    COORDINATE_NAMES,
    GeometryState,
    MuscleGeometry,
    check_joint_arrays,
)

__all__ = [
    "ELBOW_RANGE_RAD",
    "LENGTH_SOURCES",
    "PAPER_MUSCLES",
    "PIGEON_ELBOW_COEFFICIENTS",
    "PIGEON_SHOULDER_MOMENT_ARM_M",
    "REFERENCE_LENGTH_M",
    "SHOULDER_MOMENT_ARM_SOURCES",
    "PigeonGeometry",
    "pigeon_elbow_moment_arm_m",
]

#: Where the shoulder moment arms come from: Pigeon's constants, or arm26's path geometry at
#: the pose (the muscles arm26 has; the others do not cross the shoulder).
SHOULDER_MOMENT_ARM_SOURCES: tuple[str, ...] = ("pigeon", "arm26")
#: Where the muscle-tendon lengths come from: Pigeon's elbow polynomials integrated from a
#: reference pose, or arm26's path lengths (and lengthening speeds) at the pose for the
#: muscles arm26 has (the others integrated).
LENGTH_SOURCES: tuple[str, ...] = ("integrated", "arm26")
#: Where the elbow moment arms come from: Pigeon's polynomials, or arm26's path geometry at
#: the pose for the muscles arm26 has (the others, BRD, Pigeon's): with arm26's shoulder
#: arms and lengths too, "full arm26 paths plus Pigeon's brachioradialis".
ELBOW_MOMENT_ARM_SOURCES: tuple[str, ...] = ("pigeon", "arm26")

#: The study's seven muscles, in its order.
PAPER_MUSCLES: tuple[str, ...] = (
    "BIClong",
    "BICshort",
    "BRA",
    "BRD",
    "TRIlong",
    "TRIlat",
    "TRImed",
)

#: Pigeon et al. (1996) elbow polynomial coefficients c0..c5 (mm, theta in degrees).
PIGEON_ELBOW_COEFFICIENTS: dict[str, tuple[float, ...]] = {
    "biceps": (14.660, 4.5322, 1.8047, -2.9883, 0.0, 0.0),
    "triceps": (-23.287, -3.0284, 12.886, -19.092, 13.277, -3.5171),
    "brachialis": (5.5492, 2.3080, 2.3425, -2.0530, 0.0, 0.0),
    "brachioradialis": (19.490, 1.6681, 10.084, -6.5171, 0.0, 0.0),
}
#: Powers of ten scaling c_k in the polynomial (c1*1e-1*theta, c2*1e-3*theta^2, ...).
_SCALE = np.array([1.0, 1e-1, 1e-3, 1e-5, 1e-7, 1e-9])

#: Which Pigeon polynomial each muscle uses.
MUSCLE_POLYNOMIAL: dict[str, str] = {
    "BIClong": "biceps",
    "BICshort": "biceps",
    "BRA": "brachialis",
    "BRD": "brachioradialis",
    "TRIlong": "triceps",
    "TRIlat": "triceps",
    "TRImed": "triceps",
}

#: Pigeon et al. (1996) constant shoulder moment arms, m (0 for the others).
PIGEON_SHOULDER_MOMENT_ARM_M: dict[str, float] = {
    "BIClong": 0.02921,
    "BICshort": 0.02921,
    "TRIlong": -0.02540,
}

#: Reference pose (shoulder, elbow), rad.
REFERENCE_Q_RAD: tuple[float, float] = (0.0, math.pi / 2)

#: Muscle-tendon length at the reference pose, m. arm26 muscles: OpenSim 4.6
#: ``Muscle.getLength`` on arm26.osim at shoulder 0, elbow 90 deg (rounded to 1 um). BRD:
#: l_opt + l_ts of Holzbaur et al. (2005), 0.173 + 0.133 m.
REFERENCE_LENGTH_M: dict[str, float] = {
    "BIClong": 0.373656,
    "BICshort": 0.290769,
    "BRA": 0.122367,
    "BRD": 0.306,
    "TRIlong": 0.312263,
    "TRIlat": 0.201265,
    "TRImed": 0.188892,
}

#: Range of elbow angles Pigeon's polynomials were fitted on, rad.
ELBOW_RANGE_RAD: tuple[float, float] = (0.0, math.radians(130.0))
_RANGE_TOLERANCE_RAD = math.radians(1.0)


def _scaled_coefficients(polynomial: str) -> np.ndarray:
    return np.asarray(PIGEON_ELBOW_COEFFICIENTS[polynomial]) * _SCALE


def pigeon_elbow_moment_arm_m(polynomial: str, elbow_rad: np.ndarray) -> np.ndarray:
    """Pigeon (1996) elbow moment arm of one muscle group.

    Parameters
    ----------
    polynomial : {"biceps", "triceps", "brachialis", "brachioradialis"}
    elbow_rad : array_like
        Elbow flexion, rad (0 = full extension).

    Returns
    -------
    numpy.ndarray
        Moment arm, m, positive = flexor; same shape as ``elbow_rad``.

    Examples
    --------
    >>> round(float(pigeon_elbow_moment_arm_m("biceps", np.pi / 2)) * 1000, 1)
    48.3
    """
    theta_deg = np.degrees(np.asarray(elbow_rad, dtype=float))
    return 1e-3 * np.polynomial.polynomial.polyval(theta_deg, _scaled_coefficients(polynomial))


#: Rows per block of :func:`_row_blocks_matmul`: 4096 x 6 x 7 multiply-adds stay below
#: OpenBLAS's threshold for threading a matrix product (65536 x 4).
_MATMUL_ROWS = 4096


def _row_blocks_matmul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``a @ b`` for a tall ``a`` (n, K) and a small ``b`` (K, m), in blocks of rows.

    The same BLAS product per block, so every row gets the values of the one product (each
    element is one row-times-column sum, whatever the rows around it), but a block is too
    small for OpenBLAS to hand it to its threads: on a busy machine, or beside numba's
    threads, waking them cost ~40 ms for 100,000 rows against ~1 ms for the blocks. A last
    block of one row joins the one before (a one-row product is a different BLAS routine).
    """
    n = a.shape[0]
    if n <= _MATMUL_ROWS + 1:
        return a @ b
    out = np.empty((n, b.shape[1]))
    starts = list(range(0, n, _MATMUL_ROWS))
    if n - starts[-1] == 1:
        starts.pop()
    for start, stop in zip(starts, [*starts[1:], n], strict=True):
        np.matmul(a[start:stop], b, out=out[start:stop])
    return out


_TABLE_KEYS = (
    "kind",
    "shoulder_moment_arms",
    "elbow_moment_arms",
    "lengths",
    "reference_shoulder_elev_deg",
    "reference_elbow_flex_deg",
    "reference_length_m",
)


@dataclass(frozen=True)
class PigeonGeometry:
    """Moment arms and lengths of elbow muscles from Pigeon et al. (1996).

    Elbow moment arms are always Pigeon's polynomials. Two variants are data
    (``docs/muscles.md``, "Geometry variants"):

    - ``shoulder_moment_arms``: ``"pigeon"`` (the constants +29.21 / -25.40 mm) or
      ``"arm26"`` (each head's moment arm of OpenSim's arm26 at the pose, from ``arm26``);
    - ``lengths``: ``"integrated"`` (the closed-form integral from the reference pose, the
      module docstring) or ``"arm26"`` (arm26's path length and lengthening speed at the pose
      for the muscles arm26 has; the others, BRD, integrated from their reference length).

    Parameters
    ----------
    muscle_names : tuple of str
        Muscles to provide, any of :data:`PAPER_MUSCLES` (default: all seven, study order).
    reference_length_m : mapping of str to float, optional
        Muscle-tendon length at the reference pose, m, of the integrated muscles; defaults to
        :data:`REFERENCE_LENGTH_M` for each one not given.
    reference_q_rad : tuple of float
        Reference pose (shoulder, elbow), rad; default (0, pi/2).
    shoulder_moment_arms : {"pigeon", "arm26"}
    lengths : {"integrated", "arm26"}
    arm26 : MuscleGeometry, optional
        arm26's path geometry (``Arm26SurrogateGeometry``), needed when a variant is
        ``"arm26"``.
    elbow_moment_arms : {"pigeon", "arm26"}
        ``"arm26"`` (with both other variants ``"arm26"``): the arm26 muscles' elbow moment
        arms from arm26's paths too, so only BRD keeps Pigeon's polynomial (the ablation
        "full arm26 paths plus Pigeon's brachioradialis").

    Raises
    ------
    ModelError
        For a muscle without a Pigeon polynomial, an invalid reference length, an unknown
        variant, or integrated lengths with arm26's (pose-dependent) shoulder moment arms.
    """

    muscle_names: tuple[str, ...] = PAPER_MUSCLES
    reference_length_m: Mapping[str, float] = field(default_factory=dict)
    reference_q_rad: tuple[float, float] = REFERENCE_Q_RAD
    shoulder_moment_arms: Literal["pigeon", "arm26"] = "pigeon"
    lengths: Literal["integrated", "arm26"] = "integrated"
    arm26: MuscleGeometry | None = field(default=None, repr=False, compare=False)
    elbow_moment_arms: Literal["pigeon", "arm26"] = "pigeon"
    coordinate_names: tuple[str, ...] = field(default=COORDINATE_NAMES, init=False)

    def __post_init__(self) -> None:
        names = tuple(self.muscle_names)
        unknown = [n for n in names if n not in MUSCLE_POLYNOMIAL]
        if unknown or not names:
            raise ModelError(
                f"expected muscles among {PAPER_MUSCLES}, found {unknown or 'none'}; "
                "fix: the pigeon1996 geometry covers only the study's seven muscles"
            )
        object.__setattr__(self, "muscle_names", names)
        self._check_variants()
        integrated = self.integrated_muscles
        extra = sorted(set(self.reference_length_m) - set(integrated))
        if extra:
            raise ModelError(
                f"expected reference lengths only for the integrated muscles {integrated}, "
                f"found {extra}; fix: remove them (lengths = 'arm26' takes arm26's)"
            )
        lengths = {
            n: float(self.reference_length_m.get(n, REFERENCE_LENGTH_M[n])) for n in integrated
        }
        bad = {n: v for n, v in lengths.items() if not (math.isfinite(v) and v > 0.0)}
        if bad:
            raise ModelError(
                f"expected positive reference lengths in m, found {bad}; fix: correct them"
            )
        q_ref = tuple(float(v) for v in self.reference_q_rad)
        if len(q_ref) != 2 or not all(math.isfinite(v) for v in q_ref):
            raise ModelError(
                f"expected a finite reference pose (shoulder, elbow) in rad, found "
                f"{self.reference_q_rad!r}; fix: give two angles"
            )
        object.__setattr__(self, "reference_length_m", lengths)
        object.__setattr__(self, "reference_q_rad", q_ref)

    def _check_variants(self) -> None:
        if self.shoulder_moment_arms not in SHOULDER_MOMENT_ARM_SOURCES:
            raise ModelError(
                f"expected [geometry] shoulder_moment_arms among {SHOULDER_MOMENT_ARM_SOURCES}, "
                f"found {self.shoulder_moment_arms!r}; fix: use one of those"
            )
        if self.lengths not in LENGTH_SOURCES:
            raise ModelError(
                f"expected [geometry] lengths among {LENGTH_SOURCES}, found {self.lengths!r}; "
                "fix: use one of those"
            )
        if self.shoulder_moment_arms == "arm26" and self.lengths == "integrated":
            raise ModelError(
                "expected lengths = 'arm26' with shoulder_moment_arms = 'arm26', found "
                "'integrated' (a pose-dependent shoulder moment arm has no closed-form "
                "length); fix: set lengths = 'arm26'"
            )
        if self.elbow_moment_arms not in ELBOW_MOMENT_ARM_SOURCES:
            raise ModelError(
                f"expected [geometry] elbow_moment_arms among {ELBOW_MOMENT_ARM_SOURCES}, "
                f"found {self.elbow_moment_arms!r}; fix: use one of those"
            )
        if self.elbow_moment_arms == "arm26" and self.lengths == "integrated":
            raise ModelError(
                "expected lengths = 'arm26' with elbow_moment_arms = 'arm26', found "
                "'integrated'; fix: set lengths = 'arm26' and shoulder_moment_arms = 'arm26'"
            )
        uses_arm26 = "arm26" in (self.shoulder_moment_arms, self.lengths)
        if uses_arm26 and self.arm26 is None:
            raise ModelError(
                "expected arm26's geometry for the 'arm26' variants, found none; fix: pass "
                "arm26=Arm26SurrogateGeometry.from_package_data()"
            )

    @property
    def integrated_muscles(self) -> tuple[str, ...]:
        """The muscles whose lengths are integrated from a reference length."""
        if self.lengths == "integrated":
            return self.muscle_names
        return tuple(n for n in self.muscle_names if n not in self._arm26_names)

    @property
    def _arm26_names(self) -> tuple[str, ...]:
        return () if self.arm26 is None else tuple(self.arm26.muscle_names)

    @classmethod
    def from_table(
        cls,
        table: Mapping[str, Any],
        muscle_names: Sequence[str],
        *,
        arm26: MuscleGeometry | None = None,
    ) -> PigeonGeometry:
        """Build from a model file's ``[geometry]`` table (``kind = "pigeon1996"``).

        Parameters
        ----------
        table : Mapping
            Optional keys: ``shoulder_moment_arms`` (default ``"pigeon"``), ``lengths``
            (default ``"integrated"``), ``reference_shoulder_elev_deg`` (default 0),
            ``reference_elbow_flex_deg`` (default 90), ``reference_length_m`` (a table of
            muscle name -> length in m; defaults :data:`REFERENCE_LENGTH_M`).
        muscle_names : sequence of str
            The model's muscles, in order.
        arm26 : MuscleGeometry, keyword-only, optional
            arm26's geometry, for the ``"arm26"`` variants.

        Returns
        -------
        PigeonGeometry

        Raises
        ------
        ModelError
            For unknown keys or values that are not numbers.
        """
        unknown = sorted(set(table) - set(_TABLE_KEYS))
        if unknown:
            raise ModelError(
                f"expected [geometry] keys among {sorted(_TABLE_KEYS)}, found {unknown}; "
                "fix: check the spelling"
            )
        try:
            q_ref = (
                math.radians(float(table.get("reference_shoulder_elev_deg", 0.0))),
                math.radians(float(table.get("reference_elbow_flex_deg", 90.0))),
            )
        except (TypeError, ValueError):
            raise ModelError(
                "expected numbers for [geometry] reference_*_deg, found "
                f"{table.get('reference_shoulder_elev_deg')!r}, "
                f"{table.get('reference_elbow_flex_deg')!r}; fix: give angles in degrees"
            ) from None
        lengths = table.get("reference_length_m", {})
        if not isinstance(lengths, Mapping):
            raise ModelError(
                f"expected [geometry.reference_length_m] to be a table, found {lengths!r}; "
                "fix: write name = length_m pairs"
            )
        return cls(
            muscle_names=tuple(muscle_names),
            reference_length_m=dict(lengths),
            reference_q_rad=q_ref,
            shoulder_moment_arms=table.get("shoulder_moment_arms", "pigeon"),
            lengths=table.get("lengths", "integrated"),
            arm26=arm26,
            elbow_moment_arms=table.get("elbow_moment_arms", "pigeon"),
        )

    @cached_property
    def _constants(self) -> tuple[np.ndarray, ...]:
        """Per-muscle constants of :meth:`evaluate` (the geometry is immutable).

        (6, m) scaled coefficients (mm per degree^k), (6, m) antiderivative coefficients,
        (m,) reference antiderivative, (m,) Pigeon shoulder arms, (m,) reference lengths.
        """
        coefficients = np.stack(
            [_scaled_coefficients(MUSCLE_POLYNOMIAL[n]) for n in self.muscle_names], axis=1
        )
        degree = np.arange(coefficients.shape[0])
        integral = coefficients / (degree + 1.0)[:, None]
        theta_ref_deg = math.degrees(self.reference_q_rad[1])
        antiderivative_ref = (theta_ref_deg ** (degree + 1)) @ integral
        shoulder_arm = np.array(
            [PIGEON_SHOULDER_MOMENT_ARM_M.get(n, 0.0) for n in self.muscle_names]
        )
        reference = np.array([self.reference_length_m.get(n, 0.0) for n in self.muscle_names])
        return coefficients, integral, antiderivative_ref, shoulder_arm, reference

    def _warn_outside_range(self, elbow: np.ndarray) -> None:
        low, high = ELBOW_RANGE_RAD
        outside = (elbow < low - _RANGE_TOLERANCE_RAD) | (elbow > high + _RANGE_TOLERANCE_RAD)
        if np.any(outside):
            warnings.warn(
                f"expected elbow angles within 0..130 deg (Pigeon 1996), found "
                f"{np.degrees(elbow.min()):.1f}..{np.degrees(elbow.max()):.1f} deg in "
                f"{int(outside.sum())} frames; the polynomials are extrapolated there",
                RangeWarning,
                stacklevel=3,
            )

    @cached_property
    def _arm26_columns(self) -> tuple[np.ndarray, np.ndarray]:
        """Columns of the muscles arm26 has: (ours, arm26's)."""
        names = self._arm26_names
        ours = [i for i, n in enumerate(self.muscle_names) if n in names]
        return np.array(ours, dtype=int), np.array(
            [names.index(self.muscle_names[i]) for i in ours], dtype=int
        )

    @cached_property
    def _integrated_columns(self) -> np.ndarray:
        """Columns of :attr:`integrated_muscles` (the others' lengths are arm26's)."""
        integrated = self.integrated_muscles
        return np.array([i for i, n in enumerate(self.muscle_names) if n in integrated], int)

    @cached_property
    def _arm26_runs(self) -> tuple[tuple[slice, slice], ...]:
        """:attr:`_arm26_columns` as runs of consecutive columns on both sides, as slices."""
        ours, theirs = self._arm26_columns
        runs: list[tuple[slice, slice]] = []
        start = 0
        for i in range(1, ours.size + 1):
            if i == ours.size or ours[i] != ours[i - 1] + 1 or theirs[i] != theirs[i - 1] + 1:
                our_first, their_first = int(ours[start]), int(theirs[start])
                length = i - start
                runs.append(
                    (
                        slice(our_first, our_first + length),
                        slice(their_first, their_first + length),
                    )
                )
                start = i
        return tuple(runs)

    def evaluate(self, q_rad: np.ndarray, qd_rad_s: np.ndarray) -> GeometryState:
        """Lengths, lengthening speeds and moment arms at each frame.

        Parameters
        ----------
        q_rad : numpy.ndarray, shape (n, 2)
            (r_shoulder_elev, r_elbow_flex), rad.
        qd_rad_s : numpy.ndarray, shape (n, 2)
            Their speeds, rad/s.

        Returns
        -------
        GeometryState
            With ``lengths = "arm26"`` the arm26 muscles' lengths and speeds are arm26's, so
            their elbow moment arm (Pigeon's) is not ``-dL/dq`` there (as for OpenSim's
            wrapping muscles, the moment arm is a quantity of its own).

        Warns
        -----
        RangeWarning
            When an elbow angle lies more than 1 deg outside 0..130 deg.
        """
        q, qd = check_joint_arrays(q_rad, qd_rad_s, len(self.coordinate_names))
        elbow = q[:, 1]
        self._warn_outside_range(elbow)
        coefficients, integral, antiderivative_ref, shoulder_arm, reference = self._constants
        theta_deg = np.degrees(elbow)
        powers = theta_deg[:, None] ** np.arange(coefficients.shape[0] + 1)  # (n, 7)
        # (1e-3 * powers) @ coefficients, as ``1e-3 * powers @ coefficients`` groups
        elbow_arm_m = _row_blocks_matmul(1e-3 * powers[:, :-1], coefficients)  # (n, m)
        moment_arm_m = np.empty((elbow.size, 2, shoulder_arm.size))  # (n, 2, m)
        # with arm26's shoulder arms, BRD (the only muscle arm26 lacks) does not cross it
        moment_arm_m[:, 0] = 0.0 if self.shoulder_moment_arms == "arm26" else shoulder_arm
        moment_arm_m[:, 1] = elbow_arm_m
        # the integrated muscles' columns (all, or those arm26 lacks: arm26 writes the others)
        kept = slice(None) if self.lengths == "integrated" else self._integrated_columns
        # mm * degree -> m * rad
        antiderivative = (
            math.radians(1.0)
            * 1e-3
            * (_row_blocks_matmul(powers[:, 1:], integral)[:, kept] - antiderivative_ref[kept])
        )
        length_m = reference[kept] - shoulder_arm[kept] * (q[:, :1] - self.reference_q_rad[0])
        length_m -= antiderivative
        speed_m_s = moment_arm_m[:, 0, kept] * qd[:, :1]
        speed_m_s += elbow_arm_m[:, kept] * qd[:, 1:]
        np.negative(speed_m_s, out=speed_m_s)
        if self.lengths == "arm26":  # arm26's lengths and speeds for its muscles
            length_m, speed_m_s = self._with_arm26(q, qd, moment_arm_m, length_m, speed_m_s)
        return GeometryState(
            length_m=length_m,
            lengthening_speed_m_s=speed_m_s,
            moment_arm_m=moment_arm_m,
            muscle_names=self.muscle_names,
            coordinate_names=self.coordinate_names,
        )

    def _with_arm26(
        self,
        q: np.ndarray,
        qd: np.ndarray,
        moment_arm_m: np.ndarray,
        integrated_length_m: np.ndarray,
        integrated_speed_m_s: np.ndarray,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Full (n, m) lengths and speeds: the integrated muscles' columns given, the others
        arm26's (:meth:`_take_arm26`, which also writes arm26's moment arms if selected)."""
        shape = (q.shape[0], moment_arm_m.shape[2])
        length_m, speed_m_s = np.empty(shape), np.empty(shape)
        length_m[:, self._integrated_columns] = integrated_length_m
        speed_m_s[:, self._integrated_columns] = integrated_speed_m_s
        self._take_arm26(q, qd, moment_arm_m, length_m, speed_m_s)
        return length_m, speed_m_s

    def _take_arm26(
        self,
        q: np.ndarray,
        qd: np.ndarray,
        moment_arm_m: np.ndarray,
        length_m: np.ndarray,
        speed_m_s: np.ndarray,
    ) -> None:
        """Write arm26's lengths, speeds and (if selected) shoulder moment arms, in place.

        Called for ``lengths = "arm26"`` (the only variant with arm26's shoulder arms too).
        """
        if self.arm26 is None:  # checked in __post_init__; narrows the type
            raise ModelError("expected arm26's geometry, found none; fix: pass arm26=...")
        state = self.arm26.evaluate(q, qd)
        # column runs copied as slices (a copy either way; slices cost less than fancy indexing)
        for ours, theirs in self._arm26_runs:
            if self.shoulder_moment_arms == "arm26":
                moment_arm_m[:, 0, ours] = state.moment_arm_m[:, 0, theirs]
            if self.elbow_moment_arms == "arm26":
                moment_arm_m[:, 1, ours] = state.moment_arm_m[:, 1, theirs]
            length_m[:, ours] = state.length_m[:, theirs]
            speed_m_s[:, ours] = state.lengthening_speed_m_s[:, theirs]
