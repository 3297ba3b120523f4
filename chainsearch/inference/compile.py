"""Compile a chain graph and its evidence into flat arrays for the MCMC kernels.

Two things happen before any sampling:

1. **Exact summing-out.** A variable is *absorbed* when it has a CPD with at most one parent,
   is in no potential (so it is a chain component of its own), and has only absorbed children,
   each with it as their only parent. Absorbed variables
   form trees hanging below sampled ("kept") variables: the leaves ``E`` and ``O`` of the search
   model are the typical case. Each tree is summed out exactly, bottom up, into a unary factor on
   its kept parent (an observed leaf contributes its likelihood, an unobserved one nothing), and
   its posterior is recovered after sampling by Rao-Blackwellisation: the tables ``q[x_parent,
   state]`` computed here, averaged over the sampled parent.
2. **Flattening.** The kept, unobserved variables' factors (potentials, CPDs, LWF normalisers,
   absorbed messages), reduced by the evidence on kept variables and merged by scope, become
   log-tables laid out once per (variable, factor) incidence with that variable's axis last, so a
   kernel reads a full conditional as a few contiguous slices. A greedy colouring of the
   interaction graph orders the updates (variables of one colour are conditionally independent).

The structural part is cached on the model (keyed by its version and by which variables are
observed), so repeated calls with new evidence values on the same variables only redo step 1's
messages.
"""

from __future__ import annotations

from collections.abc import Hashable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from chainsearch._utils import without_gc
from chainsearch.inference.elimination import DEFAULT_MAX_FACTOR_SIZE
from chainsearch.inference._cache import ModelCache
from chainsearch.inference.exact import check_evidence, lwf_factorisation
from chainsearch.model.chain_graph import ChainGraph

__all__ = ["CompiledModel", "compile_model"]



# derived from a model, kept here and keyed by the model and its version (see _cache)
_COMPILED: ModelCache = ModelCache()     # the structure and the last evidence's arrays
_ABSORBABLE: ModelCache = ModelCache()   # the variables summed out exactly

@dataclass(frozen=True)
class _AbsorbedGroup:
    """Absorbed variables of one level with the same (parent card, card), stacked."""

    members: np.ndarray  # (N,) indices into CompiledModel.absorbed
    cpd: np.ndarray  # (N, parent_card, card); parent_card is 1 for a root
    parent_slot: np.ndarray  # (N,) absorbed index of the parent, or kept index, or -1
    parent_kept: np.ndarray  # (N,) bool: the parent is a kept variable
    card: int


@dataclass
class CompiledModel:
    """A chain graph with evidence, as flat arrays for the kernels (``compile_model`` makes one).

    A kernel factory registered with ``register_sampler`` receives one of these; it is plain
    data, so a kernel written in numpy or numba reads the arrays directly.

    Parameters
    ----------
    variables : tuple of str
        All variables of the model, in model order.
    kept : ndarray of int, shape (K,)
        Indices (into ``variables``) of the sampled variables, in kernel order.
    cards : ndarray of int, shape (K,)
        Their numbers of states.
    unary : ndarray of float, shape (K, P)
        Log unary terms of the kept variables; ``P`` is the padded row length (padding ``-inf``).
    pair_ptr, pair_var, pair_off, pair_tables, pair_log_tables
        Pairwise incidences: for kept variable ``i`` and ``k`` in ``pair_ptr[i]:pair_ptr[i+1]``,
        the weights of ``i``'s states are the row ``pair_tables[pair_off[k] + x[pair_var[k]] * P :][:P]``
        (linear, each block scaled to a maximum of 1; ``pair_log_tables`` holds the logs).
    inc_ptr, inc_off, oth_ptr, oth_var, oth_stride, tables, log_tables
        Incidences of factors over three or more variables: the weight of state ``s`` is
        ``tables[inc_off[k] + sum(x[oth_var[j]] * oth_stride[j] for j in oth_ptr[k]:oth_ptr[k+1]) + s]``.
    colours : list of ndarray
        Kept indices grouped by colour, in update order.
    evidence : dict
        ``{variable index: state index}`` of all observed variables.
    absorbed : ndarray of int
        Indices (into ``variables``) of the absorbed variables.
    all_cards : ndarray of int
        The number of states of every variable, in model order.
    ab_parent, ab_parent_kept : ndarray
        Each absorbed variable's parent: an absorbed index, or a kept index where
        ``ab_parent_kept``; negative for none or an observed parent.
    posteriors : object
        The absorbed variables' posteriors: ``posteriors.rao_blackwell(a)``,
        ``posteriors.conditional(a)``.
    index, kept_pos, ab_pos : dict
        Variable name -> index into ``variables``; variable index -> kept index; variable
        index -> absorbed index.
    impossible : str
        Why the evidence has probability zero, found while compiling, or "" if nothing was.

    Examples
    --------
    >>> import chainsearch as cs
    >>> g = cs.ChainGraph()
    >>> for v in "abc":
    ...     g.add_variable(v, ["off", "on"])
    >>> g.add_potential(["a", "b"], [[3.0, 1.0], [1.0, 3.0]])
    >>> g.add_cpd("c", parents=["b"], table=[[0.9, 0.1], [0.2, 0.8]])
    >>> m = cs.inference.compile_model(g, {"c": "on"})
    >>> [m.variables[i] for i in m.kept], [m.variables[i] for i in m.absorbed]   # c is summed out
    (['a', 'b'], ['c'])
    >>> m.n_kept, m.cards.tolist(), len(m.colours)
    (2, [2, 2], 2)
    """

    variables: tuple[str, ...]
    kept: np.ndarray
    cards: np.ndarray
    unary: np.ndarray
    pair_ptr: np.ndarray
    pair_var: np.ndarray
    pair_off: np.ndarray
    pair_tables: np.ndarray
    pair_log_tables: np.ndarray
    inc_ptr: np.ndarray
    inc_off: np.ndarray
    oth_ptr: np.ndarray
    oth_var: np.ndarray
    oth_stride: np.ndarray
    tables: np.ndarray
    log_tables: np.ndarray
    colours: list[np.ndarray]
    evidence: dict[int, int]
    absorbed: np.ndarray
    all_cards: np.ndarray
    # Absorbed variable a's parent: an absorbed index, a kept index (``ab_parent_kept``), or
    # negative for none or an observed parent.
    ab_parent: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    ab_parent_kept: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=bool))
    #: posteriors of absorbed variables: ``posteriors.rao_blackwell(a)``, ``posteriors.conditional(a)``
    posteriors: Any = None
    index: dict[str, int] = field(default_factory=dict)  # variable name -> index into ``variables``
    kept_pos: dict[int, int] = field(default_factory=dict)  # variable index -> kept index
    ab_pos: dict[int, int] = field(default_factory=dict)  # variable index -> absorbed index
    #: why the evidence has probability zero, found while compiling (a factor over observed
    #: variables only, or an observed leaf, that is zero for every state), or "" if nothing was
    impossible: str = ""

    def supported(self, x: np.ndarray) -> np.ndarray:
        """Whether each state of the kept variables has positive probability.

        ``x`` is ``(n, K)`` state indices in kernel order; returns ``(n,)`` bool: False where
        some unary, pairwise or higher factor of the compiled model is zero at the state.
        """
        x = np.asarray(x, dtype=np.int64).reshape(-1, self.n_kept)
        ok = np.isfinite(np.take_along_axis(self.unary, x.T, axis=1)).all(axis=0) if self.n_kept else \
            np.ones(len(x), dtype=bool)
        if self.pair_var.size:
            kp = self.unary.shape[1]
            owner = np.repeat(np.arange(self.n_kept), np.diff(self.pair_ptr))
            at = self.pair_off[None, :] + x[:, self.pair_var] * kp + x[:, owner]
            ok &= np.isfinite(self.pair_log_tables[at]).all(axis=1)
        for i in np.flatnonzero(np.diff(self.inc_ptr)):  # variables in factors over three or more
            for k in range(self.inc_ptr[i], self.inc_ptr[i + 1]):
                j = slice(self.oth_ptr[k], self.oth_ptr[k + 1])
                at = self.inc_off[k] + (x[:, self.oth_var[j]] * self.oth_stride[j]).sum(axis=1) + x[:, i]
                ok &= np.isfinite(self.log_tables[at])
        return ok

    @property
    def lin_unary(self) -> np.ndarray:
        """``exp(unary)``, each row scaled to a maximum of 1 (zero where the row is all -inf)."""
        return _scaled_exp(self.unary)

    @property
    def n_kept(self) -> int:
        return int(self.kept.size)

    @property
    def order(self) -> np.ndarray:
        """Kept indices in update order (colour by colour)."""
        return np.concatenate(self.colours) if self.colours else np.zeros(0, dtype=np.int64)


def _scaled_exp(log_table: np.ndarray, axis: int = -1) -> np.ndarray:
    peak = log_table.max(axis=axis, keepdims=True, initial=-np.inf)
    safe = np.where(np.isfinite(peak), peak, 0.0)
    return np.exp(log_table - safe)


@dataclass
class _Structure:
    """Evidence-value-independent part of a compilation."""

    absorbed: list[int]
    kept: list[int]
    groups_up: list[_AbsorbedGroup]  # levels from the leaves up
    ab_parent: np.ndarray
    ab_parent_kept: np.ndarray
    ab_cards: np.ndarray
    base: "_Flat"  # the kept model's factors, before evidence
    ab_pos: dict[int, int] = field(default_factory=dict)  # variable index -> absorbed index
    all_cards: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    names: tuple[str, ...] = ()
    index: dict[str, int] = field(default_factory=dict)  # a snapshot of the model's variable order
    kept_pos: dict[int, int] = field(default_factory=dict)  # variable index -> kept index
    ab_of_var: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))  # -1 if kept


def _absorbable(g: ChainGraph) -> list[str]:
    """Variables that can be summed out exactly, children before parents.

    A variable is absorbable when it has a CPD with at most one parent, lies in no potential,
    and each of its children is absorbable with it as the only parent.
    """
    # Reads the model's internals directly: this runs over every variable of large models.
    factors = g.factors()
    cpd_of = g.cpd_map
    in_potential = {v for f in factors if f.kind == "potential" for v in f.variables}
    kids: dict[str, list[str]] = {}
    for f in factors:
        if f.kind == "cpd":
            for p in f.variables[:-1]:
                kids.setdefault(p, []).append(f.child)  # type: ignore[arg-type]

    def eligible(v: str) -> bool:
        f = cpd_of.get(v)
        return f is not None and len(f.variables) <= 2 and v not in in_potential

    verdict: dict[str, bool] = {}
    out: list[str] = []
    for root in g.state_map:
        if root in verdict:
            continue
        stack = [(root, False)]
        while stack:  # post-order over children, so children are decided first
            v, expanded = stack.pop()
            if v in verdict:
                continue
            if not eligible(v):
                verdict[v] = False
                continue
            children = kids.get(v, ())
            if not expanded:
                stack.append((v, True))
                stack.extend((w, False) for w in children if w not in verdict)
                continue
            ok = all(verdict.get(w, False) and cpd_of[w].variables[:-1] == (v,) for w in children)
            verdict[v] = ok
            if ok:
                out.append(v)
    return out


def _structure(g: ChainGraph, observed_kept_key: frozenset[str], max_factor_size: int) -> _Structure:
    names = g.variables
    index = dict(g.positions)  # a snapshot: the structure outlives later changes to the model
    absorbed_names, ab_set = _absorbable_cached(g)
    ab_index = {v: i for i, v in enumerate(absorbed_names)}
    kept = [index[v] for v in names if v not in ab_set and v not in observed_kept_key]
    kslot = {vi: k for k, vi in enumerate(kept)}
    states = g.state_map
    all_cards = np.array([len(states[v]) for v in names], dtype=np.int64)

    # --- absorbed trees: parents, levels, stacked CPDs
    n_ab = len(absorbed_names)
    ab_parent = np.full(n_ab, -1, dtype=np.int64)
    ab_parent_kept = np.zeros(n_ab, dtype=bool)
    ab_cards = np.array([all_cards[index[v]] for v in absorbed_names], dtype=np.int64)
    level = np.zeros(n_ab, dtype=np.int64)
    cpd_of = g.cpd_map
    cpd_table = {v: cpd_of[v].table for v in absorbed_names}
    for a, v in enumerate(absorbed_names):  # children come first
        pa = cpd_of[v].parents
        if pa:
            p = pa[0]
            if p in ab_set:
                ab_parent[a] = ab_index[p]
            elif p in observed_kept_key:
                ab_parent[a] = -2 - index[p]  # observed kept parent: resolved with the evidence
            else:
                ab_parent[a] = kslot[index[p]]
                ab_parent_kept[a] = True
    for a in range(n_ab):
        p = ab_parent[a]
        if p >= 0 and not ab_parent_kept[a]:
            level[p] = max(level[p], level[a] + 1)
    groups: list[_AbsorbedGroup] = []
    for lev in range(int(level.max(initial=-1)) + 1):
        at = np.flatnonzero(level == lev)
        keyed: dict[tuple[int, int], list[int]] = {}
        for a in at:
            v = absorbed_names[a]
            t = cpd_table[v]
            pc = t.shape[0] if t.ndim == 2 else 1
            keyed.setdefault((pc, int(ab_cards[a])), []).append(int(a))
        for (pc, c), members in keyed.items():
            cpd = np.stack([cpd_table[absorbed_names[a]].reshape(pc, c) for a in members])
            m = np.array(members, dtype=np.int64)
            groups.append(_AbsorbedGroup(m, cpd, ab_parent[m], ab_parent_kept[m], c))

    # The kept variables' factors (absorbed variables appear only in their own CPDs).
    lwf = lwf_factorisation(g, max_factor_size=max_factor_size)
    # A factor holds an absorbed variable only as the child of its CPD (an absorbed variable's
    # children are absorbed, it is in no potential, and no normaliser is built over it).
    factors = [(tuple(sc), t) for _, (sc, t) in lwf.factors if sc[-1] not in ab_set]
    cards = np.array([all_cards[i] for i in kept], dtype=np.int64)
    base = _Flat(kept, cards, factors, index)
    absorbed = [index[v] for v in absorbed_names]
    ab_of_var = np.full(len(names), -1, dtype=np.int64)
    ab_of_var[absorbed] = np.arange(len(absorbed))
    return _Structure(absorbed, kept, groups, ab_parent, ab_parent_kept, ab_cards, base,
                      {vi: a for a, vi in enumerate(absorbed)}, all_cards, tuple(names), dict(index),
                      {vi: k for k, vi in enumerate(kept)}, ab_of_var)


@dataclass
class _Flat:
    """The kept factors before evidence on kept variables is applied (see ``_finish``)."""

    kept: list[int]
    cards: np.ndarray
    factors: list[tuple[tuple[str, ...], np.ndarray]]
    index: dict[str, int]


def _padded_card(max_card: int) -> int:
    # Rows of a multiple of 4 entries let the compiler vectorise the state loop.
    return max_card if max_card <= 2 else -(-max_card // 4) * 4


def _finish(g: ChainGraph, flat: _Flat, ev_kept: Mapping[str, int]) -> dict[str, Any]:
    """Reduce, merge and lay out the kept factors; returns the flat arrays and the colouring."""
    kept, cards, index = flat.kept, flat.cards, flat.index
    kslot = {vi: k for k, vi in enumerate(kept)}
    K = len(kept)
    kp = _padded_card(int(cards.max(initial=1)))
    unary = np.where(np.arange(kp)[None, :] < cards[:, None], 0.0, -np.inf)
    # Factors over two variables (the common case) are collected as arrays: the slots of each
    # (lower first) and its log table, laid out (card_lower, card_higher); each shared table's
    # log is taken once per orientation. Three or more variables are merged by scope in a dict.
    pair_lo: list[int] = []
    pair_hi: list[int] = []
    pair_tab: list[int] = []
    pair_logs: list[np.ndarray] = []
    logs: dict[tuple[int, tuple[int, ...]], tuple[np.ndarray, Any]] = {}  # tables are shared
    high_merged: dict[tuple[int, ...], np.ndarray] = {}
    impossible = ""
    with np.errstate(divide="ignore"):
        for scope, table in flat.factors:
            if ev_kept and any(v in ev_kept for v in scope):
                sl = tuple(ev_kept[v] if v in ev_kept else slice(None) for v in scope)
                whole = scope
                table = table[sl]
                scope = tuple(v for v in scope if v not in ev_kept)
                if not np.any(table > 0) and not impossible:
                    seen = {v: g.states(v)[ev_kept[v]] for v in whole if v in ev_kept}
                    impossible = f"the factor over {list(whole)} is zero at the observed states {seen}"
            if not scope:
                continue  # a constant
            if len(scope) == 1:
                k = kslot[index[scope[0]]]
                hit = logs.get((id(table), (0,)))
                if hit is None or hit[0] is not table:
                    hit = (table, np.log(table))
                    logs[(id(table), (0,))] = hit
                unary[k, : cards[k]] += hit[1]
                continue
            if len(scope) == 2:
                a, b = kslot[index[scope[0]]], kslot[index[scope[1]]]
                perm = (1, 0) if b < a else (0, 1)
                hit = logs.get((id(table), perm))
                if hit is None or hit[0] is not table:
                    pair_logs.append(np.log(np.transpose(table, perm)))
                    hit = (table, len(pair_logs) - 1)
                    logs[(id(table), perm)] = hit
                pair_lo.append(min(a, b))
                pair_hi.append(max(a, b))
                pair_tab.append(hit[1])
                continue
            slots = [kslot[index[v]] for v in scope]
            perm = tuple(sorted(range(len(slots)), key=slots.__getitem__))
            key = tuple(slots[p] for p in perm)
            hit = logs.get((id(table), perm))
            if hit is None or hit[0] is not table:
                hit = (table, np.log(np.transpose(table, perm)))
                logs[(id(table), perm)] = hit
            high_merged[key] = high_merged[key] + hit[1] if key in high_merged else hit[1]
    # Merge the pairwise factors by scope, keeping the order in which each scope first came.
    lo, hi, tab = (np.array(x, dtype=np.int64) for x in (pair_lo, pair_hi, pair_tab))
    codes = lo * max(K, 1) + hi
    _, first, inverse = np.unique(codes, return_index=True, return_inverse=True)
    by_first = np.argsort(first, kind="stable")
    keys = np.stack([lo[first[by_first]], hi[first[by_first]]], axis=1) if lo.size else np.zeros((0, 2), np.int64)
    key_tab = tab[first[by_first]]
    if first.size < codes.size:  # scopes with several factors: their logs add up, in order
        rank = np.empty_like(by_first)
        rank[by_first] = np.arange(by_first.size)
        at_key = rank[inverse.reshape(-1)]
        for j in np.flatnonzero(np.bincount(at_key, minlength=by_first.size) > 1):
            total = None
            for t in tab[at_key == j]:
                total = pair_logs[t] if total is None else total + pair_logs[t]
            pair_logs.append(total)
            key_tab[j] = len(pair_logs) - 1
    high: list[list[tuple[tuple[int, ...], int]]] = [[] for _ in range(K)]
    for key in high_merged:
        for pos, k in enumerate(key):
            high[k].append((key, pos))
    # Pairwise incidences: for variable i and neighbour j, a (card_j, kp) block whose row x_j
    # holds the log weights of i's states (padding -inf). Built in batches of equal shape.
    if len(keys):
        owner = np.concatenate([keys[:, 0], keys[:, 1]])  # incidence of a, then of b
        other = np.concatenate([keys[:, 1], keys[:, 0]])
        rows = cards[other]  # each block has card(other) rows of kp entries
        order = np.lexsort((np.arange(owner.size), owner))  # by variable, in insertion order
        sizes = rows[order] * kp
        starts = np.concatenate([[0], np.cumsum(sizes)[:-1]])
        pair_off = np.empty(owner.size, dtype=np.int64)
        pair_off[order] = starts
        pair_log = np.full(int(sizes.sum()), -np.inf)
        n_pairs = len(keys)
        shape_code = cards[keys[:, 0]] * (int(cards.max()) + 1) + cards[keys[:, 1]]
        for code in np.unique(shape_code):
            m = np.flatnonzero(shape_code == code)
            ca, cb = int(cards[keys[m[0], 0]]), int(cards[keys[m[0], 1]])
            used, local = np.unique(key_tab[m], return_inverse=True)
            stack = np.stack([pair_logs[t] for t in used])[local.reshape(-1)]  # (M, ca, cb)
            for blocks, inc, n_rows, width in ((np.transpose(stack, (0, 2, 1)), m, cb, ca), (stack, m + n_pairs, ca, cb)):
                padded = np.full((len(m), n_rows, kp), -np.inf)
                padded[:, :, :width] = blocks
                flat_index = pair_off[inc][:, None] + np.arange(n_rows * kp)[None, :]
                pair_log[flat_index] = padded.reshape(len(m), -1)
        pair_var = other[order]
        pair_off = pair_off[order]
        pair_ptr = np.concatenate([[0], np.cumsum(np.bincount(owner, minlength=K))]).astype(np.int64)
        # linear blocks, each scaled to a maximum of 1
        block_id = np.repeat(np.arange(owner.size), sizes)
        peak = np.full(owner.size, -np.inf)
        np.maximum.at(peak, block_id, pair_log)
        peak = np.where(np.isfinite(peak), peak, 0.0)
        pair_lin = np.exp(pair_log - peak[block_id])
    else:
        pair_ptr = np.zeros(K + 1, dtype=np.int64)
        pair_var = np.zeros(0, dtype=np.int64)
        pair_off = np.zeros(0, dtype=np.int64)
        pair_log = np.zeros(0)
        pair_lin = np.zeros(0)
    inc_ptr = np.zeros(K + 1, dtype=np.int64)
    inc_off, oth_ptr, oth_var, oth_stride, chunks = [], [0], [], [], []
    offset = 0
    for k in range(K):
        for key, pos in high[k]:
            axes = [a for a in range(len(key)) if a != pos] + [pos]
            relaid = np.ascontiguousarray(np.transpose(high_merged[key], axes))
            strides = np.cumprod((relaid.shape[1:] + (1,))[::-1])[::-1]  # element strides, C order
            for a_i, a in enumerate(axes[:-1]):
                oth_var.append(key[a])
                oth_stride.append(int(strides[a_i]))
            oth_ptr.append(len(oth_var))
            inc_off.append(offset)
            chunks.append(relaid.ravel())
            offset += relaid.size
        inc_ptr[k + 1] = len(inc_off)
    high_log = np.concatenate(chunks) if chunks else np.zeros(0)
    high_lin = np.zeros_like(high_log)
    for k, off in enumerate(inc_off):
        end = inc_off[k + 1] if k + 1 < len(inc_off) else high_log.size
        high_lin[off:end] = _scaled_exp(high_log[off:end], axis=0)
    colours = _greedy_colouring(K, keys, list(high_merged))
    return dict(
        unary=unary,
        pair_ptr=pair_ptr,
        pair_var=np.asarray(pair_var, dtype=np.int64),
        pair_off=np.asarray(pair_off, dtype=np.int64),
        pair_tables=pair_lin,
        pair_log_tables=pair_log,
        inc_ptr=inc_ptr,
        inc_off=np.array(inc_off, dtype=np.int64),
        oth_ptr=np.array(oth_ptr, dtype=np.int64),
        oth_var=np.array(oth_var, dtype=np.int64),
        oth_stride=np.array(oth_stride, dtype=np.int64),
        tables=high_lin,
        log_tables=high_log,
        colours=colours,
        impossible=impossible,
    )


def _greedy_colouring(n: int, pairs: np.ndarray, scopes: list[tuple[int, ...]]) -> list[np.ndarray]:
    """Colour classes of the interaction graph on ``n`` variables (edges: the ``pairs`` and every
    pair within each of the larger ``scopes``), greedily, the variables of largest degree first
    (ties in index order), each taking the least colour no neighbour has: networkx's
    ``greedy_color(strategy="largest_first")``, on arrays."""
    if n == 0:
        return []
    edges = [np.asarray(pairs, dtype=np.int64).reshape(-1, 2)]
    for key in scopes:
        edges.append(np.array([(a, b) for i, a in enumerate(key) for b in key[i + 1 :]], dtype=np.int64))
    e = np.concatenate(edges)
    e = np.unique(np.sort(e, axis=1), axis=0) if len(e) else e
    both = np.concatenate([e, e[:, ::-1]])
    both = both[np.lexsort((both[:, 1], both[:, 0]))]
    ptr = np.concatenate([[0], np.cumsum(np.bincount(both[:, 0], minlength=n))])
    nbr = both[:, 1].tolist()
    degree = np.diff(ptr)
    colour = [-1] * n
    ptr_l = ptr.tolist()
    for u in np.argsort(-degree, kind="stable").tolist():
        taken = {colour[v] for v in nbr[ptr_l[u] : ptr_l[u + 1]]}
        c = 0
        while c in taken:
            c += 1
        colour[u] = c
    col = np.array(colour, dtype=np.int64)
    return [np.flatnonzero(col == c) for c in range(int(col.max()) + 1)]


@without_gc
def compile_model(
    g: ChainGraph,
    evidence: Mapping[str, Hashable] | None = None,
    *,
    max_factor_size: int = DEFAULT_MAX_FACTOR_SIZE,
) -> CompiledModel:
    """Compile ``g`` with ``evidence`` for the samplers (see the module docstring).

    Leaves with CPDs of at most one parent are summed out exactly; the rest become flat arrays
    of log tables, with a colouring of the sampled variables for chromatic sweeps. A model that
    did not change compiles once: later calls with other evidence values reuse the structure.

    Parameters
    ----------
    g : ChainGraph
        The model.
    evidence : dict, optional
        ``{variable: state label}``.
    max_factor_size : int
        Largest table (entries) a factor may have.

    Returns
    -------
    CompiledModel
        The arrays the kernels read.

    Raises
    ------
    EvidenceError
        Unknown variables or states in the evidence.

    Examples
    --------
    >>> import chainsearch as cs
    >>> g = cs.ChainGraph()
    >>> g.add_variable("a", ["off", "on"]); g.add_variable("b", ["off", "on"])
    >>> g.add_potential(["a", "b"], [[3.0, 1.0], [1.0, 3.0]])
    >>> m = cs.inference.compile_model(g, {"a": "on"})
    >>> [m.variables[i] for i in m.kept], m.evidence
    (['b'], {0: 1})
    """
    ev_names = check_evidence(g, evidence)
    index = g.positions
    absorbed_names = _absorbable_cached(g)[1]
    observed_kept = frozenset(ev_names.keys() - absorbed_names)
    key = (observed_kept, max_factor_size)
    cache = _COMPILED.lookup(g, key)
    if cache is not None:
        st, finished = cache
    else:
        st = _structure(g, observed_kept, max_factor_size)
        finished = None
    names = st.names
    ev_kept = {v: ev_names[v] for v in observed_kept}
    ev_kept_key = tuple(sorted(ev_kept.items()))
    if finished is None or finished[0] != ev_kept_key:
        finished = (ev_kept_key, _finish(g, st.base, ev_kept))
    _COMPILED.store(g, (st, finished), key)
    arrays = dict(finished[1])
    unary = arrays.pop("unary").copy()
    impossible = arrays.pop("impossible")
    kept = np.array(st.kept, dtype=np.int64)
    cards = st.base.cards

    # --- absorbed messages, bottom up (log domain), only where evidence lies below
    n_ab = len(st.absorbed)
    ca = int(st.ab_cards.max(initial=1))
    loglam = np.zeros((n_ab, ca))
    informative = np.zeros(n_ab, dtype=bool)
    ev_vars = np.fromiter((index[v] for v in ev_names), dtype=np.int64, count=len(ev_names))
    ev_states = np.fromiter(ev_names.values(), dtype=np.int64, count=len(ev_names))
    ev_state = np.full(len(names), -1, dtype=np.int64)
    ev_state[ev_vars] = ev_states
    rows = st.ab_of_var[ev_vars]
    on_ab = rows >= 0
    if on_ab.any():
        loglam[rows[on_ab]] = -np.inf
        loglam[rows[on_ab], ev_states[on_ab]] = 0.0
        informative[rows[on_ab]] = True
    absorbed = _Absorbed(st, loglam, ev_state, int(cards.max(initial=1)))
    for grp in st.groups_up:
        sel = informative[grp.members]
        if not sel.any():
            continue  # no evidence below: the message is all ones (CPD rows sum to one)
        joint, safe = absorbed.joint(grp, sel)
        tot = joint.sum(axis=2)
        with np.errstate(divide="ignore"):
            msg = np.log(tot) + safe  # (n, pc)
        pc = joint.shape[1]
        slot = grp.parent_slot[sel]
        kept_p = grp.parent_kept[sel]
        if kept_p.any():
            np.add.at(unary, (slot[kept_p][:, None], np.arange(pc)[None, :]), msg[kept_p])
        ab_p = (slot >= 0) & ~kept_p
        if ab_p.any():
            np.add.at(loglam, (slot[ab_p][:, None], np.arange(pc)[None, :]), msg[ab_p])
            informative[slot[ab_p]] = True
        # roots and children of observed variables send a constant: nothing to add, unless it
        # is zero (an observed leaf that no state of its observed or absent parent explains)
        const = slot < 0
        if const.any() and not impossible:
            dead = np.flatnonzero(~np.isfinite(msg[const]).any(axis=1))
            if dead.size:
                a = st.absorbed[int(grp.members[sel][const][dead[0]])]
                impossible = f"the evidence on {names[a]!r} and the variables below it has probability zero"
    if not impossible and len(kept):
        dead = np.flatnonzero(~np.isfinite(unary).any(axis=1))
        if dead.size:
            impossible = (f"no state of {names[int(kept[dead[0]])]!r} is possible under the evidence on the "
                          "variables below it")
    return CompiledModel(
        variables=names,
        kept=kept,
        cards=cards,
        unary=unary,
        evidence=dict(zip(ev_vars.tolist(), ev_states.tolist())),
        absorbed=np.array(st.absorbed, dtype=np.int64),
        all_cards=st.all_cards,
        ab_parent=st.ab_parent,
        ab_parent_kept=st.ab_parent_kept,
        posteriors=absorbed,
        index=st.index,
        kept_pos=st.kept_pos,
        ab_pos=st.ab_pos,
        impossible=impossible,
        **arrays,
    )


class _Absorbed:
    """Posteriors of absorbed variables given the kept ones, computed on demand and memoised.

    ``rao_blackwell(a)`` gives, for absorbed indices ``a``, the kept anchor of each (or -1) and
    the table ``[x_anchor, x_a]`` of its posterior (row 0 when there is no anchor);
    ``conditional(a)`` gives ``P(x_a | x_parent, evidence below)`` as ``[x_parent, x_a]``.
    """

    def __init__(self, st: _Structure, loglam: np.ndarray, ev_state: np.ndarray, anchor_card: int) -> None:
        self.st = st
        self.loglam = loglam
        self.ev_state = ev_state
        n_ab, ca = loglam.shape
        pa = max((grp.cpd.shape[1] for grp in st.groups_up), default=1)
        self.cond = np.zeros((n_ab, pa, ca))
        self.rb = np.zeros((n_ab, anchor_card, ca))
        self.anchor = np.full(n_ab, -1, dtype=np.int64)
        self.done = np.zeros(n_ab, dtype=bool)

    def joint(self, grp: _AbsorbedGroup, sel: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Unnormalised ``P(x | parent) * lambda(x)`` for the selected members: (n, pc, c)."""
        lam = self.loglam[grp.members[sel], : grp.card]
        peak = lam.max(axis=1, keepdims=True)
        safe = np.where(np.isfinite(peak), peak, 0.0)
        cpd = grp.cpd[sel]
        slot = grp.parent_slot[sel]
        observed_parent = slot <= -2
        if observed_parent.any():  # an observed kept parent fixes the CPD's row
            j = np.flatnonzero(observed_parent)
            cpd = cpd.copy()
            cpd[j] = cpd[j, self.ev_state[-2 - slot[j]]][:, None, :]
        return cpd * np.exp(lam - safe)[:, None, :], safe

    def _fill(self, members: np.ndarray) -> None:
        st = self.st
        need = np.zeros(self.done.size, dtype=bool)
        need[members] = True
        for grp in st.groups_up:  # ancestors sit at higher levels
            sel = need[grp.members]
            p = grp.parent_slot[sel]
            up = p[(p >= 0) & ~grp.parent_kept[sel]]
            need[up] = True
        need &= ~self.done
        for grp in reversed(st.groups_up):  # parents before children
            sel = need[grp.members]
            if not sel.any():
                continue
            m, c = grp.members[sel], grp.card
            joint, _ = self.joint(grp, sel)
            tot = joint.sum(axis=2, keepdims=True)
            cn = np.where(tot > 0, joint / np.where(tot > 0, tot, 1.0), 1.0 / c)
            pc = cn.shape[1]
            self.cond[m, :pc, :c] = cn
            slot = grp.parent_slot[sel]
            kept_p = grp.parent_kept[sel]
            ab_p = (slot >= 0) & ~kept_p
            const = slot < 0
            if kept_p.any():
                self.rb[m[kept_p], :pc, :c] = cn[kept_p]
                self.anchor[m[kept_p]] = slot[kept_p]
            if ab_p.any():
                parents = slot[ab_p]
                self.rb[m[ab_p], :, :c] = np.matmul(self.rb[parents, :, :pc], cn[ab_p])
                self.anchor[m[ab_p]] = self.anchor[parents]
            if const.any():  # a root, or a child of an observed variable: every row is the same
                self.rb[m[const], 0, :c] = cn[const, 0]
            self.done[m] = True

    def rao_blackwell(self, members: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        members = np.asarray(members, dtype=np.int64)
        if not self.done[members].all():
            self._fill(members)
        return self.anchor[members], self.rb[members]

    def conditional(self, members: np.ndarray) -> np.ndarray:
        members = np.asarray(members, dtype=np.int64)
        if not self.done[members].all():
            self._fill(members)
        return self.cond[members]


def _absorbable_cached(g: ChainGraph) -> tuple[list[str], frozenset[str]]:
    def make():
        out = _absorbable(g)
        return out, frozenset(out)

    return _ABSORBABLE.get(g, None, make)
