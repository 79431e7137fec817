"""The per-model cache of the chain coefficients gives the coefficients of a fresh call."""

from __future__ import annotations

from dataclasses import fields, replace

import numpy as np
import pytest

from armrecruit.dynamics import inverse
from armrecruit.errors import InputError
from armrecruit.model.model import load_model


@pytest.mark.parametrize("load_kg", [0.0, 2.5])
def test_cached_coefficients_equal_fresh_ones(load_kg: float) -> None:
    model = load_model("arm26")
    cached = inverse._cached_chain_coefficients(model, load_kg)
    assert inverse._cached_chain_coefficients(model, load_kg) is cached
    fresh = inverse.chain_coefficients(model, load_kg=load_kg)
    for field in fields(fresh):
        np.testing.assert_array_equal(getattr(cached, field.name), getattr(fresh, field.name))
    assert not cached.m11.flags.writeable and fresh.m11.flags.writeable


def test_each_model_object_and_load_has_its_own_entry() -> None:
    model = load_model("arm26")
    heavier = replace(model, segments=(model.segments[0], replace(model.segments[1], mass_kg=3.0)))
    a = inverse._cached_chain_coefficients(model, 0.0)
    b = inverse._cached_chain_coefficients(heavier, 0.0)
    c = inverse._cached_chain_coefficients(model, 1.0)
    assert a.m22 != b.m22 and a.m22 != c.m22
    with pytest.raises(InputError, match="hand load"):
        inverse._cached_chain_coefficients(model, -1.0)
