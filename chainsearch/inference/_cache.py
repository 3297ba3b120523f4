"""Results derived from a model, kept by the module that derives them, keyed by the model.

A cache entry lives as long as its model and holds for one model version: a model that changes
(``ChainGraph.version`` moves on) misses, and a model that is garbage-collected takes its entries
with it. Nothing is written onto the model.
"""

from __future__ import annotations

import weakref
from collections.abc import Callable, Hashable
from typing import Any, Generic, TypeVar

T = TypeVar("T")

__all__ = ["ModelCache"]


class ModelCache(Generic[T]):
    """One derived value per model, for the model's current version and a key.

    >>> import chainsearch as cs
    >>> cache = ModelCache()
    >>> g = cs.ChainGraph(); g.add_variable("a", [0, 1])
    >>> cache.get(g, "k", lambda: "first"), cache.get(g, "k", lambda: "second")
    ('first', 'first')
    >>> g.add_variable("b", [0, 1])          # a new version: derived again
    >>> cache.get(g, "k", lambda: "third")
    'third'
    """

    def __init__(self) -> None:
        self._entries: dict[int, tuple[weakref.ref, int, Hashable, Any]] = {}

    def _forget(self, ident: int) -> None:
        self._entries.pop(ident, None)

    def lookup(self, g, key: Hashable = None):
        """The value stored for ``g`` at its version and ``key``, or None."""
        entry = self._entries.get(id(g))
        if entry is not None and entry[0]() is g and entry[1] == g.version and entry[2] == key:
            return entry[3]
        return None

    def store(self, g, value: T, key: Hashable = None) -> T:
        """Keep ``value`` for ``g`` at its version and ``key`` (one entry per model)."""
        ident = id(g)
        if ident not in self._entries or self._entries[ident][0]() is not g:
            ref = weakref.ref(g, lambda _, ident=ident: self._forget(ident))
        else:
            ref = self._entries[ident][0]
        self._entries[ident] = (ref, g.version, key, value)
        return value

    def get(self, g, key: Hashable, make: Callable[[], T]) -> T:
        """The stored value, or ``make()`` stored."""
        found = self.lookup(g, key)
        return found if found is not None else self.store(g, make(), key)
