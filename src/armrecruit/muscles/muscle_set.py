"""A model's muscles: parameters plus geometry, evaluated together over frames."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import cached_property
from typing import Any, Protocol

import numpy as np

from armrecruit.errors import InputError, ModelError
from armrecruit.model._identity_cache import IdentityCache
from armrecruit.muscles.force import ForceCapacity, _columns_capacity, _MuscleColumns
from armrecruit.muscles.geometry import GeometryState, MuscleGeometry, geometry_from_spec
from armrecruit.muscles.parameters import ThelenParameters, parameters_from_table

__all__ = ["MuscleSet", "muscle_set_from_model", "muscle_set_from_tables"]


class _HasMuscleTables(Protocol):
    muscle_table: Sequence[Mapping[str, Any]]
    geometry_table: Mapping[str, Any] | None


@dataclass(frozen=True)
class MuscleSet:
    """Muscle parameters and the geometry that moves them.

    Parameters
    ----------
    parameters : tuple of ThelenParameters
        One per muscle, in the geometry's muscle order.
    geometry : MuscleGeometry
        Lengths, speeds and moment arms from joint angles.

    Raises
    ------
    ModelError
        If the parameter names differ from the geometry's muscle names.
    """

    parameters: tuple[ThelenParameters, ...]
    geometry: MuscleGeometry

    def __post_init__(self) -> None:
        object.__setattr__(self, "parameters", tuple(self.parameters))
        names = tuple(p.name for p in self.parameters)
        if names != tuple(self.geometry.muscle_names):
            raise ModelError(
                f"expected muscle parameters for {tuple(self.geometry.muscle_names)}, found "
                f"{names}; fix: list the [[muscles]] tables in the geometry's order"
            )

    @property
    def names(self) -> tuple[str, ...]:
        """Muscle names, in column order."""
        return tuple(p.name for p in self.parameters)

    @property
    def coordinate_names(self) -> tuple[str, ...]:
        """Coordinate names of the geometry."""
        return tuple(self.geometry.coordinate_names)

    def evaluate(
        self,
        q_rad: np.ndarray,
        qd_rad_s: np.ndarray,
        *,
        passive: bool = True,
        ideal: bool = False,
    ) -> tuple[GeometryState, ForceCapacity]:
        """Geometry and force capacity at each frame.

        Parameters
        ----------
        q_rad, qd_rad_s : numpy.ndarray, shape (n, k)
            Coordinate values (rad) and speeds (rad/s), columns in ``coordinate_names`` order.
        passive : bool, keyword-only
            Include passive fiber force.
        ideal : bool, keyword-only
            Ideal force generators (active = F0, no passive force).

        Returns
        -------
        tuple of (GeometryState, ForceCapacity)
        """
        state = self.geometry.evaluate(q_rad, qd_rad_s)
        columns = self._columns
        if columns.names != state.muscle_names:  # the message of muscle_capacity
            raise InputError(
                f"expected parameters for muscles {state.muscle_names}, found "
                f"{columns.names}; fix: give the parameters in the geometry's muscle order"
            )
        # = muscle_capacity(self.parameters, state, ...), the constants stacked once per set
        return state, _columns_capacity(columns, state, passive=passive, ideal=ideal)

    @cached_property
    def _columns(self) -> _MuscleColumns:
        """The parameters as (m,) arrays (computed on first use; the set is immutable)."""
        return _MuscleColumns.from_parameters(self.parameters)


def muscle_set_from_tables(
    muscle_table: Sequence[Mapping[str, Any]], geometry_table: Mapping[str, Any] | None
) -> MuscleSet:
    """Build a :class:`MuscleSet` from ``[[muscles]]`` and ``[geometry]`` tables.

    Parameters
    ----------
    muscle_table : sequence of mappings
        See :func:`armrecruit.muscles.parameters.parameters_from_table`.
    geometry_table : mapping or None
        See :func:`armrecruit.muscles.geometry.geometry_from_spec`.

    Returns
    -------
    MuscleSet

    Raises
    ------
    ModelError
        If the tables are missing, invalid or disagree.
    """
    if geometry_table is None:
        raise ModelError(
            "expected a [geometry] table beside the [[muscles]] tables, found none; "
            "fix: add [geometry] with kind = 'pigeon1996' or 'arm26_surrogate'"
        )
    parameters = parameters_from_table(muscle_table)
    geometry = geometry_from_spec(geometry_table, [p.name for p in parameters])
    return MuscleSet(parameters=parameters, geometry=geometry)


# One MuscleSet per model object: an ArmModel is immutable, and building the set (parsing
# and validating the tables) costs more than evaluating it on a short motion.
_MUSCLE_SETS: IdentityCache[MuscleSet] = IdentityCache()


def muscle_set_from_model(model: _HasMuscleTables) -> MuscleSet:
    """Build a model's :class:`MuscleSet` from its ``muscle_table`` and ``geometry_table``.

    Parameters
    ----------
    model : ArmModel
        Any object with ``muscle_table`` and ``geometry_table`` (the raw validated TOML).

    Returns
    -------
    MuscleSet
        Built once per model object (models are immutable): later calls with the same
        object return the same set. Objects that cannot be weakly referenced (e.g. a
        ``SimpleNamespace``) get a new set each call.

    Raises
    ------
    ModelError
        If the model has no muscles or no geometry, or they are invalid.
    """
    if not model.muscle_table:
        raise ModelError(
            f"expected [[muscles]] tables in model {getattr(model, 'name', '?')!r}, found "
            "none; fix: use a preset with muscles ('paper' or 'arm26') or add them"
        )
    return _MUSCLE_SETS.get(
        model, None, lambda: muscle_set_from_tables(model.muscle_table, model.geometry_table)
    )
