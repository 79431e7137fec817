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


def near_boundary_problem(
    seed: int, n: int, m: int = 7, *, lo: float = 0.0, hi: float = 1.0
) -> tuple[np.ndarray, np.ndarray]:
    """Targets just inside a vertex of the zonotope: ``b = v + d (c0 - v)``, always feasible.

    ``v = A a_v`` is the vertex of a random outward direction ``n`` (``a_v = hi`` where
    ``n . A_i > 0``, else ``lo``), ``c0 = A (lo + hi) / 2`` the centre and ``d`` log-uniform
    in [1e-9, 1e-5]: ~1e-7 to 1e-3 N m inside, where p = 1.5 stalls the dual Newton method.
    """
    rng = np.random.default_rng(seed)
    a_matrix = rng.normal(size=(n, 2, m)) * 30.0
    angle = rng.uniform(0.0, 2.0 * np.pi, n)
    direction = np.stack([np.cos(angle), np.sin(angle)], axis=1)
    a_vertex = np.where(np.einsum("nk,nkm->nm", direction, a_matrix) > 0.0, hi, lo)
    vertex = np.einsum("nkm,nm->nk", a_matrix, a_vertex)
    centre = 0.5 * (lo + hi) * a_matrix.sum(axis=2)
    depth = 10.0 ** rng.uniform(-9.0, -5.0, size=(n, 1))
    return a_matrix, vertex + depth * (centre - vertex)
