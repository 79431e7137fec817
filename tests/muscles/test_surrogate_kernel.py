"""The compiled arm26 surrogate pass against scipy's PPoly and the array path.

The reference is the geometry written with the library calls it replaced: scipy's
``PPoly.__call__`` for every column's factor, numpy for the clipping, the per-key sums and
the speeds. The compiled pass must give the same values to the last bit, including at the
breakpoints (PPoly's half-open intervals), at and beyond the fitted ranges (clipped), and
for a pose sequence that jumps (the interval search from the previous frame's interval).
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from armrecruit.errors import RangeWarning
from armrecruit.muscles.arm26_surrogate import Arm26SurrogateGeometry


def _library_geometry(geometry: Arm26SurrogateGeometry, q: np.ndarray, qd: np.ndarray):
    """Lengths, moment arms and speeds from PPoly and numpy alone."""
    clipped = np.clip(q, geometry.q_min_rad, geometry.q_max_rad)
    products = geometry._u(clipped[:, 0]) * geometry._v(clipped[:, 1])
    m = len(geometry.muscle_names)
    values = np.zeros((q.shape[0], 3 * m))
    starts = geometry._starts
    stops = np.append(starts[1:], products.shape[1])
    for key, start, stop in zip(geometry._keys, starts, stops, strict=True):
        total = products[:, start]
        for column in range(start + 1, stop):
            total = total + products[:, column]
        values[:, key] = total
    arm = values[:, m:].reshape(-1, 2, m)
    speed = -(arm[:, 0] * qd[:, :1] + arm[:, 1] * qd[:, 1:])
    return values[:, :m], arm, speed


def _poses(geometry: Arm26SurrogateGeometry) -> np.ndarray:
    rng = np.random.default_rng(8)
    low, high = geometry.q_min_rad, geometry.q_max_rad
    smooth = np.column_stack(
        [np.linspace(low[0], high[0], 4001), 1.1 + 1.2 * np.sin(np.linspace(0.0, 9.0, 4001))]
    )
    jumps = rng.uniform(low - 0.3, high + 0.3, size=(3000, 2))  # outside too: clipped
    u_knots, v_knots = geometry._u.x, geometry._v.x
    k = min(u_knots.size, v_knots.size)
    knots = np.column_stack([u_knots[:k], v_knots[:k]])  # exactly at breakpoints
    below = np.column_stack([np.nextafter(u_knots[:k], -9.0), np.nextafter(v_knots[:k], -9.0)])
    ends = np.array([low, high, [low[0], high[1]], [high[0], low[1]]])
    return np.concatenate([smooth, jumps, knots, below, ends, smooth[::-1]])


def test_compiled_pass_equals_ppoly_to_the_last_bit() -> None:
    geometry = Arm26SurrogateGeometry.from_package_data()
    assert geometry._kernel_columns is not None  # the shipped fit takes the compiled pass
    q = _poses(geometry)
    qd = np.random.default_rng(9).standard_normal(q.shape) * 3.0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RangeWarning)
        state = geometry.evaluate(q, qd)
    length, arm, speed = _library_geometry(geometry, q, qd)
    np.testing.assert_array_equal(state.length_m, length)
    np.testing.assert_array_equal(state.moment_arm_m, arm)
    np.testing.assert_array_equal(state.lengthening_speed_m_s, speed)


def test_compiled_pass_warns_like_the_array_path() -> None:
    geometry = Arm26SurrogateGeometry.from_package_data()
    q = np.array([[0.0, 1.0], [0.0, -0.5], [4.0, 1.0]])
    with pytest.warns(RangeWarning, match=r"found 2 frames outside \(frames 1, 2\)") as record:
        geometry.evaluate(q, np.zeros_like(q))
    assert record[0].filename == __file__  # attributed to the caller of evaluate
