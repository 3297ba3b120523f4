"""The checks every table and state list of a chain graph goes through."""

from __future__ import annotations

from collections.abc import Hashable, Iterable
from typing import Any

import numpy as np

from chainsearch.exceptions import ModelError

__all__ = ["as_table", "check_states"]


#: The largest entry a table may have: a product of a few hundred factors of at most this stays finite.
TABLE_MAX = 1e100


def as_table(table: Any, what: str) -> np.ndarray:
    try:
        arr = np.array(table, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ModelError(f"{what}: expected a numeric table, got {type(table).__name__} ({exc})") from None
    if arr.dtype == object:  # pragma: no cover - np.array with float dtype never returns object
        raise ModelError(f"{what}: expected a numeric table, got a ragged sequence")
    bad = ~np.isfinite(arr)
    if bad.any():
        idx = tuple(int(i) for i in np.argwhere(bad)[0])
        raise ModelError(f"{what}: expected finite entries, got {arr[idx]} at index {idx}")
    if (arr < 0).any():
        idx = tuple(int(i) for i in np.argwhere(arr < 0)[0])
        raise ModelError(f"{what}: expected non-negative entries, got {arr[idx]} at index {idx}")
    if arr.size and arr.max() > TABLE_MAX:
        idx = tuple(int(i) for i in np.unravel_index(int(np.argmax(arr)), arr.shape))
        raise ModelError(f"{what}: expected entries of at most {TABLE_MAX:g} (products of larger ones overflow), got "
                         f"{arr[idx]:g} at index {idx}; divide the table by its largest entry (a potential's scale "
                         "does not change the model)")
    arr.setflags(write=False)
    return arr


def check_states(name: str, states: Any) -> tuple[Hashable, ...]:
    """The state labels of variable ``name`` as a tuple: at least one, hashable, distinct."""
    if isinstance(states, (str, bytes)) or not isinstance(states, Iterable):
        raise ModelError(f"variable {name!r}: expected a sequence of state labels, got {states!r}")
    states = tuple(states)
    if not states:
        raise ModelError(f"variable {name!r}: expected at least one state, got an empty list")
    try:
        unique = len(set(states))
    except TypeError:
        raise ModelError(f"variable {name!r}: expected hashable state labels, got {list(states)!r}") from None
    if unique != len(states):
        seen: set = set()
        dup = [s for s in states if s in seen or seen.add(s)]  # type: ignore[func-returns-value]
        raise ModelError(f"variable {name!r}: expected distinct states, got {list(states)!r} (repeated: {dup!r})")
    return states
