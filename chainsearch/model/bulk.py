"""Building a large chain graph in one pass, for the document builder."""

from __future__ import annotations

from collections.abc import Hashable
from typing import Any

import numpy as np

from chainsearch.exceptions import ModelError
from chainsearch.model.checks import check_states
from chainsearch.model.factor import Factor

__all__ = ["fill_many"]


def fill_many(g, variables, potentials, cpds) -> None:
    """Fill the empty model ``g`` in one pass (``ChainGraph._add_many``): the checks of the
    ``add_*`` calls, amortised over shared state lists and tables, then the structural checks over
    the whole graph at once. A failure names the entry's kind and variables only; the document
    builder then redoes the build one call at a time, whose messages say what is wrong."""
    states_of: dict[str, tuple[Hashable, ...]] = {}
    memo: dict[int, tuple[Any, tuple[Hashable, ...]]] = {}
    for name, states in variables:
        if not isinstance(name, str) or not name or name in states_of:
            raise ModelError(f"variable {name!r}: bad or repeated name")
        hit = memo.get(id(states))
        if hit is None or hit[0] is not states:
            hit = (states, check_states(name, states))  # once per states object
            memo[id(states)] = hit
        states_of[name] = hit[1]
    factors: list[Factor] = []
    cpd_of: dict[str, int] = {}
    cards = {v: len(st) for v, st in states_of.items()}
    position = {v: i for i, v in enumerate(states_of)}
    tie_a: list[int] = []  # the variable pairs the potentials tie into one component
    tie_b: list[int] = []
    parents_all: list[str] = []
    # each table object is validated once: (the object, its array, a flag) by id
    seen_tables: dict[tuple[int, bool], tuple[Any, np.ndarray, bool]] = {}

    def checked(table, cpd: bool) -> tuple[np.ndarray, bool]:
        hit = seen_tables.get((id(table), cpd))
        if hit is None or hit[0] is not table:
            arr, rows_ok = g._table(table, "CPD" if cpd else "potential", cpd)
            hit = (table, arr, rows_ok if cpd else bool(arr.any()))
            seen_tables[(id(table), cpd)] = hit
        return hit[1], hit[2]

    for scope, table in potentials:
        scope = tuple(scope)
        if len(scope) == 2:  # the common case, checked without building sets
            a, b = scope
            shape = (cards.get(a), cards.get(b))
            if a == b or None in shape:
                raise ModelError(f"potential {scope!r}: bad variables")
        else:
            if not scope or len(set(scope)) != len(scope) or not all(v in cards for v in scope):
                raise ModelError(f"potential {scope!r}: bad variables")
            shape = tuple([cards[v] for v in scope])
        arr, nonzero = checked(table, False)
        if not nonzero or arr.shape != shape:
            raise ModelError(f"potential {scope!r}: bad table")
        factors.append(Factor("potential", scope, arr))
        if len(scope) > 1:
            first = position[scope[0]]
            for v in scope[1:]:
                tie_a.append(first)
                tie_b.append(position[v])
    for child, parents, table in cpds:
        variables_ = (*parents, child)
        if len(variables_) == 2:
            shape = (cards.get(variables_[0]), cards.get(child))
            if variables_[0] == child or None in shape or child in cpd_of:
                raise ModelError(f"CPD of {child!r}: bad variables")
        else:
            if (len(set(variables_)) != len(variables_) or not all(v in cards for v in variables_)
                    or child in cpd_of):
                raise ModelError(f"CPD of {child!r}: bad variables")
            shape = tuple([cards[v] for v in variables_])
        arr, rows_ok = checked(table, True)
        if not rows_ok or arr.shape != shape:
            raise ModelError(f"CPD of {child!r}: bad table")
        cpd_of[child] = len(factors)
        factors.append(Factor("cpd", variables_, arr, child))
        parents_all.extend(parents)
    g._states = states_of
    g._position = position
    g._factors = factors
    g._cpd_of = cpd_of
    # chain components: the connected components of the potentials' ties, each rooted at
    # its first variable
    names = list(states_of)
    comps = g._components
    if tie_a:
        from scipy.sparse import coo_matrix
        from scipy.sparse.csgraph import connected_components

        n = len(names)
        ties = coo_matrix((np.ones(len(tie_a), dtype=np.int8), (tie_a, tie_b)), shape=(n, n))
        labels = connected_components(ties, directed=False)[1].tolist()
        root_of: dict[int, str] = {}
        comps.parent, comps.members = {}, {}
        for v, lab in zip(names, labels):
            root = root_of.setdefault(lab, v)
            comps.parent[v] = root
            comps.members.setdefault(root, []).append(v)
    else:
        comps.parent = {v: v for v in names}
        comps.members = {v: [v] for v in names}
    comps.emits = {comps.parent[p] for p in parents_all}
    g._nx, g._lazy = None, True  # type: ignore[assignment]
    g._version += 1
    # the structural checks, over the whole graph at once
    comp_index = {v: i for i, c in enumerate(g.chain_components()) for v in c}
    for f in factors[len(factors) - len(cpd_of):]:
        for u in f.variables[:-1]:
            if comp_index[u] == comp_index[f.child]:
                raise ModelError(f"directed edge {u} -> {f.child} lies inside a chain component")
