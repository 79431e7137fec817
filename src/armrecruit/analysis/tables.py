"""Results as pandas tables, for notebooks (pandas is imported only here, on use)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # pragma: no cover
    import pandas as pd

    from armrecruit.pipeline import CaseResult

__all__ = ["cases_to_dataframe"]


def cases_to_dataframe(cases: Sequence[CaseResult]) -> pd.DataFrame:
    """Long table: one row per case, frame and muscle.

    Columns ``load_kg, passive, frame, time_s, muscle, force_n, activation,
    passive_force_n, feasible``.
    """
    import pandas as pd

    frames = []
    for case in cases:
        result = case.optimization
        n, m = result.activation.shape
        frames.append(
            pd.DataFrame(
                {
                    "load_kg": np.full(n * m, case.load_kg),
                    "passive": np.full(n * m, case.passive),
                    "frame": np.repeat(np.arange(n), m),
                    "time_s": np.repeat(case.time_s, m),
                    "muscle": np.tile(np.array(result.muscle_names, dtype=object), n),
                    "force_n": result.muscle_force_n.ravel(),
                    "activation": result.activation.ravel(),
                    "passive_force_n": case.capacity.passive_force_n.ravel(),
                    "feasible": np.repeat(result.feasible, m),
                }
            )
        )
    return pd.concat(frames, ignore_index=True)
