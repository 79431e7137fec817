"""A built arm: the model with everything derived from it computed once.

:func:`build_arm` turns an :class:`~armrecruit.model.model.ArmModel` (the validated model
file) into a :class:`BuiltArm`: the typed muscle set, the coefficients of the equations of
motion and the coordinate ranges. Every stage downstream of the model loader takes the
built arm, so nothing re-parses the model's tables and no process-wide cache is needed.

The coefficients of the equations of motion are affine in the hand load (the load is a
point mass at the hand point: it adds ``load`` times a fixed vector to the forearm's first
moment and ``load`` times a fixed tensor to its inertia, ``docs/model.md``), so the arm
holds them for no load and per kilogram and combines them for any load, exactly.

The presets are built once per process in :data:`PRESET_ARMS`, the one explicit cache.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from armrecruit.dynamics.inverse import (
    ChainCoefficients,
    chain_with_load,
    load_chain_coefficients,
)
from armrecruit.errors import ModelError
from armrecruit.model.model import ArmModel, load_model
from armrecruit.muscles.muscle_set import MuscleSet, muscle_set_from_tables

__all__ = ["PRESET_ARMS", "BuiltArm", "PresetArms", "build_arm", "resolve_arm"]


def _read_only(array: np.ndarray) -> np.ndarray:
    array = np.array(array, dtype=float)
    array.setflags(write=False)
    return array


@dataclass(frozen=True, repr=False)
class BuiltArm:
    """An arm model with its muscle set, chain coefficients and ranges, ready to solve.

    Attributes
    ----------
    model : ArmModel
        The model it was built from.
    muscles : MuscleSet or None
        Typed muscle parameters and geometry; None for a model without muscles (inverse
        dynamics only).
    chain_no_load : ChainCoefficients
        Coefficients of the equations of motion without a hand load.
    chain_per_kg : ChainCoefficients
        Their change per kilogram in the hand (the equations are affine in the load).
    range_low_rad, range_high_rad : ndarray, shape (k,)
        Each coordinate's documented range, rad.
    """

    model: ArmModel
    muscles: MuscleSet | None
    chain_no_load: ChainCoefficients
    chain_per_kg: ChainCoefficients
    range_low_rad: np.ndarray
    range_high_rad: np.ndarray

    @property
    def coordinates(self) -> tuple[str, str]:
        """Coordinate names, (shoulder, elbow)."""
        return self.model.coordinates

    @property
    def muscle_names(self) -> tuple[str, ...]:
        """Muscle names in column order (empty without muscles)."""
        return () if self.muscles is None else self.muscles.names

    def require_muscles(self) -> MuscleSet:
        """The muscle set, or a :class:`ModelError` naming the model when it has none."""
        if self.muscles is None:
            raise ModelError(
                f"expected [[muscles]] tables in model {self.model.name!r}, found none; "
                "fix: use a preset with muscles ('paper' or 'arm26') or add them"
            )
        return self.muscles

    def chain(self, load_kg: float) -> ChainCoefficients:
        """Chain coefficients with ``load_kg`` in the hand: ``no_load + load * per_kg``.

        Raises
        ------
        InputError
            A negative or non-finite load.
        """
        return chain_with_load(self.chain_no_load, self.chain_per_kg, load_kg)

    def __repr__(self) -> str:
        return (
            f"BuiltArm(model={self.model.name!r}, coordinates={self.coordinates}, "
            f"muscles={self.muscle_names})"
        )


def build_arm(model: str | Path | ArmModel) -> BuiltArm:
    """Build ``model`` (a preset name, a model ``.toml`` path or an ArmModel).

    Returns
    -------
    BuiltArm

    Raises
    ------
    InputError, ModelError
        Unknown preset, missing file, or invalid tables.
    """
    arm_model = model if isinstance(model, ArmModel) else load_model(model)
    muscles = None
    if arm_model.muscle_table:
        muscles = muscle_set_from_tables(arm_model.muscle_table, arm_model.geometry_table)
    no_load, per_kg = load_chain_coefficients(arm_model)
    return BuiltArm(
        model=arm_model,
        muscles=muscles,
        chain_no_load=no_load,
        chain_per_kg=per_kg,
        range_low_rad=_read_only([joint.range_rad[0] for joint in arm_model.joints]),
        range_high_rad=_read_only([joint.range_rad[1] for joint in arm_model.joints]),
    )


class PresetArms:
    """The built presets, each built on its first request (thread-safe).

    Building an arm parses and validates its muscle tables, which costs more than solving a
    short motion; a preset never changes within a process, so it is built once. Arms built
    from a path or an ArmModel are never cached.
    """

    def __init__(self) -> None:
        self._arms: dict[str, BuiltArm] = {}
        self._lock = threading.Lock()

    def get(self, name: str) -> BuiltArm:
        """The built preset ``name`` (``"paper"``, ``"arm26"``, ...)."""
        arm = self._arms.get(name)
        if arm is None:
            with self._lock:
                arm = self._arms.get(name)
                if arm is None:
                    arm = self._arms[name] = build_arm(name)
        return arm

    def built(self, model: ArmModel) -> BuiltArm | None:
        """The built preset whose model is ``model`` itself (``load_model`` returns the same
        object for a preset), or None."""
        for arm in list(self._arms.values()):
            if arm.model is model:
                return arm
        return None

    def clear(self) -> None:
        """Forget every built preset."""
        with self._lock:
            self._arms.clear()


#: The process's built presets: the one cache of the package's wiring.
PRESET_ARMS = PresetArms()


def resolve_arm(model: str | Path | BuiltArm | ArmModel) -> BuiltArm:
    """``model`` as a BuiltArm: presets (by name, or the ArmModel ``load_model`` returns
    for one) from :data:`PRESET_ARMS`, anything else built."""
    if isinstance(model, BuiltArm):
        return model
    from armrecruit.model.model import PRESETS

    if isinstance(model, ArmModel):
        preset = PRESET_ARMS.built(model)
        if preset is None and model.name in PRESETS and load_model(model.name) is model:
            preset = PRESET_ARMS.get(model.name)  # the preset's own object, not yet built
        return build_arm(model) if preset is None else preset
    named = isinstance(model, str) and not (model.endswith(".toml") or "/" in model)
    if named and model in PRESETS:
        return PRESET_ARMS.get(model)
    return build_arm(model)
