"""Values computed once per model object.

An :class:`~armrecruit.model.model.ArmModel` is immutable (frozen, read-only arrays and
tables), so whatever depends on the model only (the muscle set, the coefficients of the
equations of motion per hand load) can be computed once per model object and reused. The
cache holds the model weakly: an entry goes when its model is garbage collected, and an
object that cannot be weakly referenced is simply not cached.
"""

from __future__ import annotations

import weakref
from collections.abc import Callable, Hashable
from typing import Generic, TypeVar

__all__ = ["IdentityCache"]

V = TypeVar("V")


class IdentityCache(Generic[V]):
    """A cache keyed on an owner's identity (plus a hashable key), holding the owner weakly.

    The cached values must not refer to their owner (that would keep it alive for ever).

    Examples
    --------
    >>> class Owner:
    ...     pass
    >>> cache: IdentityCache[int] = IdentityCache()
    >>> owner = Owner()
    >>> cache.get(owner, "answer", lambda: 42), cache.get(owner, "answer", lambda: 0)
    (42, 42)
    >>> del owner
    >>> len(cache)
    0
    """

    def __init__(self) -> None:
        self._entries: dict[tuple[int, Hashable], tuple[weakref.ref[object], V]] = {}

    def __len__(self) -> int:
        return len(self._entries)

    def get(self, owner: object, key: Hashable, build: Callable[[], V]) -> V:
        """The value for ``(owner, key)``, built by ``build()`` on the first request.

        Parameters
        ----------
        owner : object
            The object the value belongs to, compared by identity.
        key : hashable
            Distinguishes several values of one owner (e.g. a hand load).
        build : callable
            Computes the value; exceptions propagate and nothing is cached.

        Returns
        -------
        The cached or newly built value.
        """
        entry_key = (id(owner), key)
        entry = self._entries.get(entry_key)
        if entry is not None and entry[0]() is owner:
            return entry[1]
        value = build()
        try:
            reference = weakref.ref(owner, self._evict_callback(entry_key))
        except TypeError:  # not weakly referenceable (e.g. SimpleNamespace): not cached
            return value
        # single dict operations are atomic: no lock (a race at worst builds a value twice)
        self._entries[entry_key] = (reference, value)
        return value

    def _evict_callback(self, entry_key: tuple[int, Hashable]) -> Callable[[object], None]:
        def evict(reference: object) -> None:
            entry = self._entries.get(entry_key)
            if entry is not None and entry[0] is reference:
                self._entries.pop(entry_key, None)

        return evict
