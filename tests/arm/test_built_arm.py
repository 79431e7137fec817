"""build_arm: the muscle set, the affine-in-load chain coefficients and the ranges."""

from __future__ import annotations

from dataclasses import fields, replace

import numpy as np
import pytest

from armrecruit.arm import PRESET_ARMS, build_arm, resolve_arm
from armrecruit.dynamics import inverse
from armrecruit.errors import InputError, ModelError
from armrecruit.model.model import load_model


@pytest.mark.parametrize("name", ["arm26", "paper"])
@pytest.mark.parametrize("load_kg", [0.0, 0.5, 2.5, 8.0, 37.0])
def test_chain_of_any_load_equals_a_fresh_computation(name: str, load_kg: float) -> None:
    arm = build_arm(name)
    combined = arm.chain(load_kg)
    fresh = inverse.chain_coefficients(arm.model, load_kg=load_kg)
    for field in fields(fresh):
        np.testing.assert_allclose(
            getattr(combined, field.name), getattr(fresh, field.name), rtol=1e-13, atol=1e-13
        )


def test_chain_refuses_a_negative_or_nan_load() -> None:
    arm = build_arm("arm26")
    for bad in (-1.0, float("nan"), float("inf")):
        with pytest.raises(InputError, match="hand load"):
            arm.chain(bad)


def test_built_arm_is_read_only_and_holds_typed_muscles() -> None:
    arm = build_arm("paper")
    assert arm.muscle_names == arm.require_muscles().names
    assert len(arm.muscle_names) == 7
    with pytest.raises(ValueError, match="read-only"):
        arm.chain_no_load.m11[0] = 0.0
    with pytest.raises(ValueError, match="read-only"):
        arm.range_low_rad[0] = 0.0
    np.testing.assert_array_equal(
        arm.range_high_rad, [joint.range_rad[1] for joint in arm.model.joints]
    )


def test_presets_are_built_once_and_models_never_cached() -> None:
    assert resolve_arm("arm26") is PRESET_ARMS.get("arm26")
    model = load_model("arm26")
    heavier = replace(model, segments=(model.segments[0], replace(model.segments[1], mass_kg=3.0)))
    assert resolve_arm(heavier) is not resolve_arm(heavier)
    assert resolve_arm(heavier).chain(0.0).m22 != resolve_arm(model).chain(0.0).m22


def test_the_preset_model_object_resolves_to_the_built_preset() -> None:
    # load_model returns one object per preset: passing it builds the preset once, even
    # when no call named the preset before
    PRESET_ARMS.clear()
    model = load_model("paper")
    assert resolve_arm(model) is resolve_arm(model) is PRESET_ARMS.get("paper")


def test_a_model_without_muscles_names_itself() -> None:
    model = replace(load_model("arm26"), muscle_table=(), geometry_table=None)
    arm = build_arm(model)
    assert arm.muscles is None
    with pytest.raises(ModelError, match="arm26"):
        arm.require_muscles()
