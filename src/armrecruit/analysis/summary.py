"""Per-case summaries of muscle forces: the form of the study's Table 2."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from armrecruit.analysis.recruitment import time_average

if TYPE_CHECKING:  # pragma: no cover
    from armrecruit.pipeline import CaseResult

__all__ = ["SUMMARY_COLUMNS", "summarize_cases"]

#: Columns of :func:`summarize_cases` (the first columns of ``reproduce``'s summary.csv).
SUMMARY_COLUMNS = (
    "muscle",
    "load_kg",
    "passive",
    "avg_force_n",
    "max_force_n",
    "max_activation",
    "avg_activation",
    "infeasible_frames",
)


def summarize_cases(cases: Sequence[CaseResult]) -> list[dict[str, Any]]:
    """One row per case and muscle.

    Parameters
    ----------
    cases : sequence of CaseResult
        Each with ``time_s``, ``load_kg``, ``passive`` and ``optimization``.

    Returns
    -------
    list of dict
        Keys :data:`SUMMARY_COLUMNS`, case by case, muscle by muscle. ``avg_force_n`` and
        ``avg_activation`` are :func:`armrecruit.analysis.recruitment.time_average`: the
        mean over the frames for uniformly spaced frames (the study's "Avg", a mean over
        its 121 frames at 120 Hz), the time average otherwise. ``max_force_n`` and
        ``max_activation`` are maxima over the frames; ``infeasible_frames`` counts the
        frames of the case that the muscles cannot hold (same for every muscle of the case).
    """
    rows: list[dict[str, Any]] = []
    for case in cases:
        result = case.optimization
        avg_force = time_average(result.muscle_force_n, case.time_s)
        max_force = result.muscle_force_n.max(axis=0)
        max_activation = result.activation.max(axis=0)
        avg_activation = time_average(result.activation, case.time_s)
        infeasible = int(np.count_nonzero(~result.feasible))
        for i, muscle in enumerate(result.muscle_names):
            rows.append(
                {
                    "muscle": muscle,
                    "load_kg": case.load_kg,
                    "passive": case.passive,
                    "avg_force_n": float(avg_force[i]),
                    "max_force_n": float(max_force[i]),
                    "max_activation": float(max_activation[i]),
                    "avg_activation": float(avg_activation[i]),
                    "infeasible_frames": infeasible,
                }
            )
    return rows
