"""The checks every table and state list of a chain graph goes through."""

from __future__ import annotations

from collections import Counter
from collections.abc import Hashable, Iterable, Sequence
from typing import Any

import numpy as np

from chainsearch.exceptions import ModelError

__all__ = ["as_table", "check_states", "validate_factors", "potential_counts", "describe_model"]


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


def validate_factors(factors, states, tolerance: float) -> None:
    """Each factor's variables known, its table of the right shape and entries, a CPD's rows
    summing to 1 within ``tolerance``, a potential not all zero; else a ModelError naming it."""
    for f in factors:
        what = repr(f)
        for v in f.variables:
            if v not in states:
                raise ModelError(f"{what}: unknown variable {v!r}")
        arr = as_table(f.table, what)
        shape = tuple(len(states[v]) for v in f.variables)
        if arr.shape != shape:
            axes = ", ".join(f"{v}: {len(states[v])}" for v in f.variables)
            raise ModelError(f"{what}: expected a table of shape {shape} ({axes}), got shape {arr.shape}")
        if f.kind == "cpd":
            sums = f.table.sum(axis=-1)
            if np.abs(sums - 1.0).max(initial=0.0) > tolerance:
                raise ModelError(f"{what}: expected rows summing to 1, got sums {np.unique(sums)[:5]!r}")
        elif not f.table.any():
            raise ModelError(f"{what}: expected at least one positive entry, got an all-zero table")


def potential_counts(potentials: Sequence) -> Counter:
    """Each potential as (sorted variables, its table's shape and bytes laid out in that order),
    counted: what ``ChainGraph.equivalent`` compares."""
    out: Counter = Counter()
    for f in potentials:
        order = sorted(range(len(f.variables)), key=f.variables.__getitem__)
        t = np.ascontiguousarray(np.transpose(f.table, order))
        out[(tuple(f.variables[i] for i in order), t.shape, t.tobytes())] += 1
    return out


def describe_model(g) -> str:
    """``ChainGraph.describe``'s text: the variables, the factors, the components and their parents."""
    lines = [repr(g), "variables:"]
    for v, s in g.state_map.items():
        lines.append(f"  {v}: {list(s)}")
    lines.append("factors:")
    lines.extend(f"  {f!r}" for f in g.factors())
    lines.append("chain components (parents first):")
    for c in g.chain_components():
        members = [v for v in g.state_map if v in c]
        pa = g.component_parents(c)
        lines.append(f"  {{{', '.join(members)}}}" + (f" <- {{{', '.join(pa)}}}" if pa else ""))
    return "\n".join(lines)
