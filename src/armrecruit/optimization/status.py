"""Solver status codes, one definition shared by the solver and its compiled kernels.

The kernels (``_kernels.py``) cannot use an enum inside numba code, so they bind the int
values of :class:`SolveStatus` (and of the kernel-only codes below) to module
constants at import.
"""

from __future__ import annotations

from enum import IntEnum

__all__ = ["KERNEL_CHECK", "KERNEL_PENDING", "KERNEL_STRIP", "SolveStatus"]


class SolveStatus(IntEnum):
    """How a frame was solved (``ActivationSolution.status``, an int8 array of these values).

    Members
    -------
    NEWTON
        Dual Newton converged (the target is the requested moment).
    FACE
        Target outside the achievable set: projected on its boundary, face solution.
    FALLBACK
        Dual Newton stopped short on the boundary; face solution on the nearest edge.
    PRIMAL
        Dual Newton stalled; solved by the primal fallback, KKT residual checked <= 1e-9.
    UNCONVERGED
        No method met the KKT tolerance: the best point found (``converged`` false).
    """

    NEWTON = 0
    FACE = 1
    FALLBACK = 2
    PRIMAL = 3
    UNCONVERGED = 4


KERNEL_CHECK = 5
"""Kernel-only: Newton stalled within 100 tol; the solver verifies every KKT condition."""
KERNEL_STRIP = 6
"""Kernel-only: reserve at one coordinate, the other's moment out of reach; settled by the
solver (muscles at that extreme). The kernel codes sort after FALLBACK and never reach a
result."""
KERNEL_PENDING = 7
"""Kernel-only: the p = 2 fast kernel did not solve the frame; the general kernel solves it."""
