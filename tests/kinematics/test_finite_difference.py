"""The study's finite differences: exact on quadratics, second-order accurate."""

from __future__ import annotations

import numpy as np
import pytest

from armrecruit.errors import InputError
from armrecruit.kinematics.finite_difference import (
    MIN_DIFFERENCE_FRAMES,
    first_derivative,
    second_derivative_central,
    second_derivative_of_gradient,
)


@pytest.fixture()
def uneven_time_s() -> np.ndarray:
    return np.cumsum(np.random.default_rng(11).uniform(0.004, 0.02, 30))


def test_exact_on_quadratics_with_uneven_steps(uneven_time_s: np.ndarray) -> None:
    t = uneven_time_s
    q = np.column_stack([1.0 - 2.0 * t + 4.0 * t**2, 0.5 * t**2])
    np.testing.assert_allclose(first_derivative(t, q), np.column_stack([-2 + 8 * t, t]), atol=1e-9)
    expected = np.broadcast_to([8.0, 1.0], q.shape)
    np.testing.assert_allclose(second_derivative_central(t, q), expected, atol=1e-6)
    np.testing.assert_allclose(second_derivative_of_gradient(t, q), expected, atol=1e-6)
    np.testing.assert_allclose(second_derivative_central(t, q[:, 0]), 8.0, atol=1e-6)


def test_not_exact_on_cubics(uneven_time_s: np.ndarray) -> None:
    t = uneven_time_s
    assert np.max(np.abs(first_derivative(t, t**3) - 3 * t**2)) > 1e-6


@pytest.mark.parametrize("fs_hz", [120.0, 240.0])
def test_interior_error_is_the_leading_taylor_term(fs_hz: float) -> None:
    h = 1.0 / fs_hz
    omega = 2.0 * np.pi * 1.5
    t = np.arange(round(fs_hz) + 1) * h
    x = np.sin(omega * t)
    error_1 = np.abs(first_derivative(t, x) - omega * np.cos(omega * t))[1:-1]
    error_2 = np.abs(second_derivative_central(t, x) + omega**2 * np.sin(omega * t))[1:-1]
    # central differences: h^2/6 |x'''| and h^2/12 |x''''| (second-order Taylor remainder)
    assert error_1.max() <= 1.001 * h**2 / 6 * omega**3
    assert error_1.max() >= 0.99 * h**2 / 6 * omega**3
    assert error_2.max() <= 1.001 * h**2 / 12 * omega**4
    assert error_2.max() >= 0.99 * h**2 / 12 * omega**4
    # ends: second-order one-sided first derivative (h^2/3 |x'''|)
    end_error = abs(first_derivative(t, x)[0] - omega)
    assert end_error <= 1.01 * h**2 / 3 * omega**3


def test_too_few_frames_and_bad_time() -> None:
    with pytest.raises(InputError, match=f"at least {MIN_DIFFERENCE_FRAMES} frames"):
        first_derivative(np.array([0.0, 1.0]), np.array([0.0, 1.0]))
    with pytest.raises(InputError, match="strictly increasing"):
        second_derivative_central(np.array([0.0, 1.0, 1.0]), np.zeros(3))
    with pytest.raises(InputError, match="time on axis 0"):
        second_derivative_of_gradient(np.arange(3.0), np.zeros((4, 1)))
