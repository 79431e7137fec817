"""Read-only array fields for the frozen result dataclasses.

A frozen dataclass stops reassignment of its fields but not writes into its arrays, and the
pipeline shares arrays between results (all load cases share one geometry; each case's
optimization result is a slice of one stacked solve). Storing read-only *views* makes a
write raise instead of silently changing other results, and leaves the caller's own arrays
untouched (only the view's flag is cleared).
"""

from __future__ import annotations

from dataclasses import fields
from typing import Any

import numpy as np

__all__ = ["freeze_array_fields"]


def freeze_array_fields(instance: Any) -> None:
    """Replace every ndarray field of a (frozen) dataclass instance by a read-only view."""
    for field in fields(instance):
        value = getattr(instance, field.name)
        if isinstance(value, np.ndarray) and value.flags.writeable:
            view = value.view()
            view.flags.writeable = False
            object.__setattr__(instance, field.name, view)
