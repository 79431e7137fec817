"""Static optimization of muscle activations (batched over frames).

Importing this package does no work: the public names are loaded on first use (PEP 562),
and numba is imported only by the first solve (``_kernels.py``), never at import.
"""

from __future__ import annotations

from importlib import import_module
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # pragma: no cover
    from armrecruit.optimization.solver import (
        STATUS_FACE,
        STATUS_FALLBACK,
        STATUS_NEWTON,
        STATUS_PRIMAL,
        STATUS_UNCONVERGED,
        ActivationSolution,
        KKTResiduals,
        kkt_residuals,
        solve_activations,
    )
    from armrecruit.optimization.static import (
        StaticOptimizationResult,
        select_frames,
        solve_static_optimization,
    )

# public name -> module that defines it
_LAZY: dict[str, str] = {
    "STATUS_FACE": "armrecruit.optimization.solver",
    "STATUS_FALLBACK": "armrecruit.optimization.solver",
    "STATUS_NEWTON": "armrecruit.optimization.solver",
    "STATUS_PRIMAL": "armrecruit.optimization.solver",
    "STATUS_UNCONVERGED": "armrecruit.optimization.solver",
    "ActivationSolution": "armrecruit.optimization.solver",
    "KKTResiduals": "armrecruit.optimization.solver",
    "kkt_residuals": "armrecruit.optimization.solver",
    "solve_activations": "armrecruit.optimization.solver",
    "StaticOptimizationResult": "armrecruit.optimization.static",
    "select_frames": "armrecruit.optimization.static",
    "solve_static_optimization": "armrecruit.optimization.static",
}

__all__ = [
    "STATUS_FACE",
    "STATUS_FALLBACK",
    "STATUS_NEWTON",
    "STATUS_PRIMAL",
    "STATUS_UNCONVERGED",
    "ActivationSolution",
    "KKTResiduals",
    "StaticOptimizationResult",
    "kkt_residuals",
    "select_frames",
    "solve_activations",
    "solve_static_optimization",
]


def __getattr__(name: str) -> Any:
    try:
        module = _LAZY[name]
    except KeyError:
        raise AttributeError(
            f"module 'armrecruit.optimization' has no attribute {name!r}"
        ) from None
    return getattr(import_module(module), name)


def __dir__() -> list[str]:
    return sorted(__all__)
