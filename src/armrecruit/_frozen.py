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


# The field names of each dataclass frozen so far (``dataclasses.fields`` builds its tuple
# on every call; a class's fields never change).
_FIELD_NAMES: dict[type, tuple[str, ...]] = {}


def freeze_array_fields(instance: Any) -> None:
    """Replace every ndarray field of a (frozen) dataclass instance by a read-only view."""
    names = _FIELD_NAMES.get(type(instance))
    if names is None:
        names = _FIELD_NAMES.setdefault(type(instance), tuple(f.name for f in fields(instance)))
    for name in names:
        value = getattr(instance, name)
        if isinstance(value, np.ndarray) and value.flags.writeable:
            view = value.view()
            view.flags.writeable = False
            object.__setattr__(instance, name, view)
