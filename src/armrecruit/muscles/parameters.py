"""Thelen (2003) muscle parameters: the data class, published values, and model-file tables.

Sources of the published values:

- the six arm26 muscles: OpenSim's arm26 tutorial model (``arm26.osim``, opensim-models),
  per-muscle values (not the ``Thelen2003Muscle`` class defaults);
- the brachioradialis (not in arm26): Holzbaur, Murray & Delp (2005), Ann Biomed Eng
  33:829, Table 2 (F0 261.33 N, l_opt 0.173 m, l_ts 0.133 m, no pennation), with arm26's
  curve constants so that all seven muscles share one set of Thelen shape constants.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, fields
from typing import Any

from armrecruit.errors import ModelError
from armrecruit.muscles.curves import (
    ARM26_AF,
    ARM26_FLEN,
    ARM26_FMAX_MUSCLE_STRAIN,
    ARM26_KSHAPE_ACTIVE,
    ARM26_KSHAPE_PASSIVE,
    FV_LINEAR_EXTRAP_THRESHOLD,
    ThelenCurves,
)

__all__ = [
    "ThelenParameters",
    "arm26_parameters",
    "brachioradialis_parameters",
    "parameters_from_table",
]

#: Keys every ``[[muscles]]`` table must hold.
REQUIRED_KEYS: tuple[str, ...] = (
    "name",
    "max_isometric_force_n",
    "optimal_fiber_length_m",
    "tendon_slack_length_m",
    "pennation_at_optimal_rad",
)


@dataclass(frozen=True)
class ThelenParameters:
    """Parameters of one Thelen (2003) muscle (names and meaning as in OpenSim).

    Parameters
    ----------
    name : str
        Muscle name (OpenSim's, e.g. ``"BIClong"``).
    max_isometric_force_n : float
        :math:`F_0`, N, > 0.
    optimal_fiber_length_m : float
        :math:`l_{opt}`, m, > 0.
    tendon_slack_length_m : float
        :math:`l_{ts}`, m, >= 0 (the rigid tendon's length).
    pennation_at_optimal_rad : float
        :math:`\\alpha_0`, rad, in [0, pi/2).
    max_contraction_velocity_lopt_s : float
        :math:`v_{max}`, optimal fiber lengths per second, > 0.
    kshape_active, kshape_passive, fmax_muscle_strain, af, flen, fv_linear_extrap_threshold
        Curve constants, see :class:`armrecruit.muscles.curves.ThelenCurves`.
    fmax_tendon_strain : float
        Tendon strain at :math:`F_0`; kept for completeness, unused (rigid tendon).

    Raises
    ------
    ModelError
        If a value is not finite or outside its range.
    """

    name: str
    max_isometric_force_n: float
    optimal_fiber_length_m: float
    tendon_slack_length_m: float
    pennation_at_optimal_rad: float
    max_contraction_velocity_lopt_s: float = 10.0
    kshape_active: float = ARM26_KSHAPE_ACTIVE
    kshape_passive: float = ARM26_KSHAPE_PASSIVE
    fmax_muscle_strain: float = ARM26_FMAX_MUSCLE_STRAIN
    fmax_tendon_strain: float = 0.033
    af: float = ARM26_AF
    flen: float = ARM26_FLEN
    fv_linear_extrap_threshold: float = FV_LINEAR_EXTRAP_THRESHOLD

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise ModelError(
                f"expected a non-empty muscle name, found {self.name!r}; fix: set name"
            )
        for field in fields(self)[1:]:
            value = getattr(self, field.name)
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise ModelError(
                    f"expected a number for {self.name}.{field.name}, found {value!r}; "
                    "fix: give a plain number in SI units"
                )
            if not math.isfinite(value):
                raise ModelError(
                    f"expected a finite {self.name}.{field.name}, found {value!r}; "
                    "fix: give a finite number"
                )
            object.__setattr__(self, field.name, float(value))
        positive = (
            "max_isometric_force_n",
            "optimal_fiber_length_m",
            "max_contraction_velocity_lopt_s",
            "kshape_active",
            "kshape_passive",
            "fmax_muscle_strain",
            "fmax_tendon_strain",
            "af",
        )
        for key in positive:
            if not getattr(self, key) > 0.0:
                raise ModelError(
                    f"expected {self.name}.{key} > 0, found {getattr(self, key)!r}; "
                    "fix: give a positive value"
                )
        if self.tendon_slack_length_m < 0.0:
            raise ModelError(
                f"expected {self.name}.tendon_slack_length_m >= 0, found "
                f"{self.tendon_slack_length_m!r}; fix: give a length in m"
            )
        if not 0.0 <= self.pennation_at_optimal_rad < math.pi / 2:
            raise ModelError(
                f"expected {self.name}.pennation_at_optimal_rad in [0, pi/2), found "
                f"{self.pennation_at_optimal_rad!r}; fix: give the angle in radians"
            )
        if not self.flen > 1.0:
            raise ModelError(
                f"expected {self.name}.flen > 1, found {self.flen!r}; fix: Thelen uses 1.4-1.8"
            )
        if not 1.0 / self.flen < self.fv_linear_extrap_threshold < 1.0:
            raise ModelError(
                f"expected 1/flen < {self.name}.fv_linear_extrap_threshold < 1, found "
                f"{self.fv_linear_extrap_threshold!r}; fix: use OpenSim's 0.95"
            )

    @property
    def curves(self) -> ThelenCurves:
        """The muscle's curve constants as a :class:`ThelenCurves`."""
        return ThelenCurves(
            kshape_active=self.kshape_active,
            kshape_passive=self.kshape_passive,
            fmax_muscle_strain=self.fmax_muscle_strain,
            af=self.af,
            flen=self.flen,
            fv_linear_extrap_threshold=self.fv_linear_extrap_threshold,
        )

    @property
    def max_contraction_velocity_m_s(self) -> float:
        """:math:`v_{max} l_{opt}`, m/s."""
        return self.max_contraction_velocity_lopt_s * self.optimal_fiber_length_m


# arm26.osim (OpenSim tutorial model): name, F0 (N), l_opt (m), l_ts (m), pennation (rad).
_ARM26_TABLE: tuple[tuple[str, float, float, float, float], ...] = (
    ("TRIlong", 798.52, 0.134, 0.143, 0.20944),
    ("TRIlat", 624.3, 0.1138, 0.098, 0.15708),
    ("TRImed", 624.3, 0.1138, 0.0908, 0.15708),
    ("BIClong", 624.3, 0.1157, 0.2723, 0.0),
    ("BICshort", 435.56, 0.1321, 0.1923, 0.0),
    ("BRA", 987.26, 0.0858, 0.0535, 0.0),
)


def arm26_parameters() -> tuple[ThelenParameters, ...]:
    """The six muscles of OpenSim's arm26 model, in the model file's order.

    Returns
    -------
    tuple of ThelenParameters
        TRIlong, TRIlat, TRImed, BIClong, BICshort, BRA; curve constants KshapeActive 0.5,
        KshapePassive 4, FmaxMuscleStrain 0.6, FmaxTendonStrain 0.033, Af 0.3, Flen 1.8,
        fv_linear_extrap_threshold 0.95, v_max 10 l_opt/s.

    References
    ----------
    OpenSim arm26 tutorial model (``arm26.osim``), opensim-models repository.
    """
    return tuple(
        ThelenParameters(name, force, lopt, lts, pennation)
        for name, force, lopt, lts, pennation in _ARM26_TABLE
    )


def brachioradialis_parameters() -> ThelenParameters:
    """The brachioradialis (BRD) of Holzbaur et al. (2005), with arm26's curve constants.

    Returns
    -------
    ThelenParameters
        F0 261.33 N, l_opt 0.173 m, l_ts 0.133 m, no pennation.

    References
    ----------
    Holzbaur KRS, Murray WM, Delp SL (2005). A model of the upper extremity for simulating
    musculoskeletal surgery and analyzing neuromuscular control. Ann Biomed Eng 33:829-840.
    """
    return ThelenParameters("BRD", 261.33, 0.173, 0.133, 0.0)


def parameters_from_table(rows: Iterable[Mapping[str, Any]]) -> tuple[ThelenParameters, ...]:
    """Build muscle parameters from a model file's ``[[muscles]]`` tables.

    Parameters
    ----------
    rows : iterable of mappings
        One table per muscle with keys ``name``, ``max_isometric_force_n``,
        ``optimal_fiber_length_m``, ``tendon_slack_length_m``, ``pennation_at_optimal_rad``
        and optionally any other :class:`ThelenParameters` field name.

    Returns
    -------
    tuple of ThelenParameters
        In the order of ``rows``.

    Raises
    ------
    ModelError
        If a table misses a required key, holds an unknown key or an invalid value, or two
        muscles share a name.
    """
    known = {field.name for field in fields(ThelenParameters)}
    result: list[ThelenParameters] = []
    for index, row in enumerate(rows):
        if not isinstance(row, Mapping):
            raise ModelError(
                f"expected [[muscles]] entry {index} to be a table, found {type(row).__name__}; "
                "fix: write each muscle as a [[muscles]] table"
            )
        label = row.get("name", f"#{index}")
        missing = [key for key in REQUIRED_KEYS if key not in row]
        if missing:
            raise ModelError(
                f"expected keys {list(REQUIRED_KEYS)} in [[muscles]] {label!r}, found no "
                f"{missing}; fix: add them (SI units, radians)"
            )
        unknown = sorted(set(row) - known)
        if unknown:
            raise ModelError(
                f"expected only ThelenParameters keys in [[muscles]] {label!r}, found "
                f"{unknown}; fix: check the spelling (units are part of each name)"
            )
        parameters = ThelenParameters(**dict(row))
        if any(p.name == parameters.name for p in result):
            raise ModelError(
                f"expected unique muscle names, found {parameters.name!r} twice; "
                "fix: rename or remove one [[muscles]] table"
            )
        result.append(parameters)
    if not result:
        raise ModelError(
            "expected at least one [[muscles]] table, found none; fix: add the muscles"
        )
    return tuple(result)
