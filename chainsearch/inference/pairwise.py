"""Compile a pairwise model given as arrays, without building a chain graph.

A model of discrete variables with unary and pairwise potentials, and leaves with one CPD each
below them, is the common large model (the search's environment model is one: a room variable
per viewpoint, links between them, the target's presence below each). Written as a
[`ChainGraph`][chainsearch.ChainGraph], its compilation walks every factor in Python;
given as arrays, [`compile_pairwise`][chainsearch.inference.compile_pairwise] lays out the same
[`CompiledModel`][chainsearch.inference.CompiledModel], array for
array, in vectorised steps. ``cs.sample`` takes the result in place of a model.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from chainsearch.exceptions import ModelError
from chainsearch.inference.absorb import Absorbed, AbsorbedGroup
from chainsearch.inference.compile import CompiledModel, _Structure
from chainsearch.inference.layout import Flat, _padded_card, lay_out

__all__ = ["compile_pairwise"]


def _positive_tables(what: str, tables, shape: tuple[int, ...]) -> np.ndarray:
    t = np.asarray(tables, dtype=np.float64)
    if t.shape[-len(shape):] != shape or t.ndim > len(shape) + 1:
        raise ModelError(f"{what}: expected tables of shape {shape} (or a stack of them), got shape {t.shape}")
    if not (np.isfinite(t).all() and (t >= 0).all()):
        raise ModelError(f"{what}: expected finite non-negative entries")
    return t


def _indices(what: str, idx, n: int) -> np.ndarray:
    a = np.asarray(idx)
    if a.size and (not np.issubdtype(a.dtype, np.integer) or a.min() < 0 or a.max() >= n):
        raise ModelError(f"{what}: expected variable indices in 0..{n - 1}, got {a.ravel()[:5].tolist()}...")
    return a.astype(np.int64).reshape(-1)


def compile_pairwise(
    variables: Sequence[str],
    cards: Sequence[int],
    *,
    unary: Sequence[tuple[Sequence[int], np.ndarray]] = (),
    pairs: np.ndarray | Sequence[tuple[int, int]] = (),
    pair_tables: Sequence[np.ndarray] = (),
    pair_table: Sequence[int] | None = None,
    leaves: Sequence[str] = (),
    leaf_parents: Sequence[int] = (),
    leaf_cpds: np.ndarray | None = None,
) -> CompiledModel:
    """The compiled form of a pairwise model, built from arrays.

    The result equals, array for array, ``compile_model(g)`` of the chain graph ``g`` with the
    ``variables`` and then the ``leaves`` as variables, the ``unary`` potentials in the order
    given, one potential per row of ``pairs``, and one CPD per leaf; it is made without ``g``, in
    vectorised steps (some 20x faster on a model of a thousand variables). Evidence enters as
    unary potentials (an indicator table fixes a state).

    Parameters
    ----------
    variables : sequence of str
        The sampled variables, in model order.
    cards : sequence of int
        Their numbers of states.
    unary : sequence of (indices, tables)
        Unary potentials, applied in order: each gives variable indices of one number of states
        ``c`` and a table ``(c,)`` shared by all of them, or one row per index ``(n, c)``.
    pairs : (P, 2) int
        The pairwise potentials' variables (two different indices each).
    pair_tables : sequence of ndarray
        The tables, ``(cards[a], cards[b])`` for a pair ``(a, b)``.
    pair_table : sequence of int, optional
        For each pair, the index of its table in ``pair_tables`` (default: all use the first).
    leaves : sequence of str
        Leaf variables, each with one CPD whose one parent is among ``variables``; they are
        summed out exactly, and their posteriors come from the sampled parents.
    leaf_parents : sequence of int
        Each leaf's parent (an index into ``variables``).
    leaf_cpds : ndarray, shape (L, card_parent, c) or (card_parent, c)
        The leaves' CPDs (rows sum to one), one per leaf or one shared.

    Returns
    -------
    CompiledModel

    Raises
    ------
    ModelError
        For a repeated name, a number of states below one, a pair of one variable, an index out of
        range, or a table of the wrong shape or with negative or non-finite entries.

    Examples
    --------
    >>> import numpy as np
    >>> import chainsearch as cs
    >>> from chainsearch.inference.pairwise import compile_pairwise
    >>> m = compile_pairwise(["a", "b"], [2, 2], unary=[([0], np.array([1.0, 3.0]))],
    ...                      pairs=[(0, 1)], pair_tables=[np.array([[3.0, 1.0], [1.0, 3.0]])],
    ...                      leaves=["c"], leaf_parents=[1], leaf_cpds=np.array([[0.9, 0.1], [0.2, 0.8]]))
    >>> r = cs.sample(m, n_samples=4000, seed=0)
    >>> r.marginals()["a"].round(2)          # exact: [0.25, 0.75]
    array([0.25, 0.75])
    >>> g = cs.ChainGraph()
    >>> for v in "abc":
    ...     g.add_variable(v, [0, 1])
    >>> _ = g.add_potential(["a"], [1.0, 3.0]); _ = g.add_potential(["a", "b"], [[3.0, 1.0], [1.0, 3.0]])
    >>> g.add_cpd("c", parents=["b"], table=[[0.9, 0.1], [0.2, 0.8]])
    <CPD P(c | b) shape=(2, 2)>
    >>> bool(np.array_equal(cs.inference.compile_model(g).pair_tables, m.pair_tables))
    True
    """
    names = tuple(variables) + tuple(leaves)
    if len(set(names)) != len(names) or not all(isinstance(v, str) and v for v in names):
        raise ModelError("variables and leaves: expected distinct non-empty names")
    cards = np.asarray(cards)
    K = len(variables)
    if cards.shape != (K,) or (K and (not np.issubdtype(cards.dtype, np.integer) or cards.min() < 1)):
        raise ModelError(f"cards: expected {K} integers >= 1, one per variable, got {cards.tolist()!r:.80}")
    cards = cards.astype(np.int64)
    kp = _padded_card(int(cards.max(initial=1)))
    u = np.where(np.arange(kp)[None, :] < cards[:, None], 0.0, -np.inf)
    with np.errstate(divide="ignore"):
        for k, (idx, tables) in enumerate(unary):
            at = _indices(f"unary[{k}]", idx, K)
            if not at.size:
                continue
            c = {int(x) for x in cards[at]}
            if len(c) > 1:
                raise ModelError(f"unary[{k}]: expected variables of one number of states, got {sorted(c)}")
            c = c.pop()
            t = _positive_tables(f"unary[{k}]", tables, (c,))
            if t.ndim == 2 and len(t) != at.size:
                raise ModelError(f"unary[{k}]: expected one table or one row per index ({at.size}), got {len(t)} rows")
            log_t = np.broadcast_to(np.log(t), (at.size, c))
            np.add.at(u, (at[:, None], np.arange(c)[None, :]), log_t)
    pairs = np.asarray(pairs, dtype=np.int64).reshape(-1, 2) if len(pairs) else np.zeros((0, 2), np.int64)
    pairs = np.stack([_indices("pairs", pairs[:, 0], K), _indices("pairs", pairs[:, 1], K)], axis=1)
    if (pairs[:, 0] == pairs[:, 1]).any():
        j = int(np.flatnonzero(pairs[:, 0] == pairs[:, 1])[0])
        raise ModelError(f"pairs: row {j} is {pairs[j].tolist()}, a potential over one variable twice")
    which = np.zeros(len(pairs), np.int64) if pair_table is None else _indices("pair_table", pair_table, len(pair_tables))
    if which.size != len(pairs):
        raise ModelError(f"pair_table: expected one table index per pair ({len(pairs)}), got {which.size}")
    logs: list[np.ndarray] = []
    with np.errstate(divide="ignore"):
        for j, t in enumerate(pair_tables):
            t = np.asarray(t, dtype=np.float64)
            used = pairs[which == j]
            rows, cols = cards[used[:, 0]], cards[used[:, 1]]
            if t.ndim != 2 or (rows != t.shape[0]).any() or (cols != t.shape[1]).any():
                shapes = np.unique(np.stack([rows, cols], axis=1), axis=0)  # (only to say what was expected)
                raise ModelError(f"pair_tables[{j}]: expected shape {shapes.tolist()}, got {t.shape}")
            _positive_tables(f"pair_tables[{j}]", t, t.shape)
            logs += [np.log(t), np.log(t.T)]
    lo, hi = pairs.min(axis=1), pairs.max(axis=1)
    tab = 2 * which + (pairs[:, 0] > pairs[:, 1])
    if len(pairs):
        # a chain graph's factors come component by component (each after the one of lower first
        # variable), in the order they were added within one
        from scipy.sparse import coo_matrix
        from scipy.sparse.csgraph import connected_components

        adj = coo_matrix((np.ones(len(pairs), np.int8), (lo, hi)), shape=(K, K))
        label = connected_components(adj, directed=False)[1]
        first = np.full(label.max() + 1, K)
        np.minimum.at(first, label, np.arange(K))
        by = np.argsort(first[label[pairs[:, 0]]], kind="stable")
        lo, hi, tab = lo[by], hi[by], tab[by]
    arrays = lay_out(cards, u, lo, hi, tab, logs, {}, "")

    # the leaves, summed out: one group per (parent card, card), in leaf order
    L = len(leaves)
    parent = _indices("leaf_parents", leaf_parents, K)
    if parent.size != L:
        raise ModelError(f"leaf_parents: expected one parent per leaf ({L}), got {parent.size}")
    cpds = np.zeros((0, 1, 1)) if leaf_cpds is None else np.asarray(leaf_cpds, dtype=np.float64)
    if L and cpds.ndim == 2:
        cpds = np.broadcast_to(cpds, (L, *cpds.shape))
    if L and (cpds.ndim != 3 or len(cpds) != L or not (cpds.shape[1] == cards[parent]).all()):
        raise ModelError(f"leaf_cpds: expected (L, card of the parent, c) or one (card of the parent, c), "
                         f"got shape {np.shape(leaf_cpds)}")
    if L and not (np.isfinite(cpds).all() and (cpds >= 0).all() and np.allclose(cpds.sum(axis=2), 1.0)):
        raise ModelError("leaf_cpds: expected rows of non-negative entries summing to one")
    ab_cards = np.full(L, cpds.shape[2] if L else 1, dtype=np.int64)
    ab_parent_kept = np.ones(L, dtype=bool)
    groups = [AbsorbedGroup(np.arange(L, dtype=np.int64), np.ascontiguousarray(cpds), parent, ab_parent_kept,
                            int(ab_cards[0]))] if L else []
    index = {v: i for i, v in enumerate(names)}
    kept = list(range(K))
    absorbed = list(range(K, K + L))
    all_cards = np.concatenate([cards, ab_cards])
    ab_of_var = np.concatenate([np.full(K, -1, dtype=np.int64), np.arange(L, dtype=np.int64)])
    st = _Structure(absorbed, kept, groups, parent, ab_parent_kept, ab_cards, Flat(kept, cards, [], index),
                    {vi: a for a, vi in enumerate(absorbed)}, all_cards, names, index,
                    {vi: k for k, vi in enumerate(kept)}, ab_of_var)
    unary_arr = arrays.pop("unary")
    arrays.pop("impossible")
    impossible = ""
    if K:
        dead = np.flatnonzero(~np.isfinite(unary_arr).any(axis=1))
        if dead.size:
            impossible = f"no state of {names[int(dead[0])]!r} is possible under its unary potentials"
    posteriors = Absorbed(st, np.zeros((L, int(ab_cards.max(initial=1)))), np.full(len(names), -1, dtype=np.int64),
                          int(cards.max(initial=1)))
    return CompiledModel(
        variables=names, kept=np.array(kept, dtype=np.int64), cards=cards, unary=unary_arr, evidence={},
        absorbed=np.array(absorbed, dtype=np.int64), all_cards=all_cards, ab_parent=parent,
        ab_parent_kept=ab_parent_kept, posteriors=posteriors, index=index, kept_pos=st.kept_pos,
        ab_pos=st.ab_pos, impossible=impossible, **arrays)
