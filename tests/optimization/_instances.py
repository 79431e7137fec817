"""Random problem instances shared by the optimization tests (deterministic by seed)."""

from __future__ import annotations

import numpy as np


def random_problem(
    seed: int, n: int, m: int = 7, *, moment_scale: float = 40.0
) -> tuple[np.ndarray, np.ndarray]:
    """``A`` (n, 2, m) with arm-like magnitudes and ``b`` (n, 2), about half infeasible."""
    rng = np.random.default_rng(seed)
    a_matrix = rng.normal(size=(n, 2, m)) * 30.0
    b = rng.normal(size=(n, 2)) * moment_scale
    return a_matrix, b


def feasible_problem(
    seed: int, n: int, m: int = 7, *, lo: float = 0.0, hi: float = 1.0
) -> tuple[np.ndarray, np.ndarray]:
    """Instances with ``b = A a0``, ``a0`` in the box (some at the bounds): always feasible."""
    rng = np.random.default_rng(seed)
    a_matrix = rng.normal(size=(n, 2, m)) * 30.0
    a0 = rng.uniform(lo - 0.3 * (hi - lo), hi + 0.3 * (hi - lo), size=(n, m)).clip(lo, hi)
    return a_matrix, np.einsum("nkm,nm->nk", a_matrix, a0)
