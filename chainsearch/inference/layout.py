"""The flat arrays the kernels read: factors reduced by the evidence, merged by scope, laid out
once per (variable, factor) incidence with that variable's axis last, and a greedy colouring of
the interaction graph that orders the updates (variables of one colour are conditionally
independent)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numba as nb
import numpy as np

from chainsearch.model.chain_graph import ChainGraph

__all__ = ["Flat", "finish", "lay_out", "scaled_exp"]

def scaled_exp(log_table: np.ndarray, axis: int = -1) -> np.ndarray:
    peak = log_table.max(axis=axis, keepdims=True, initial=-np.inf)
    safe = np.where(np.isfinite(peak), peak, 0.0)
    return np.exp(log_table - safe)

@dataclass
class Flat:
    """The kept factors before evidence on kept variables is applied (see ``finish``)."""

    kept: list[int]
    cards: np.ndarray
    factors: list[tuple[tuple[str, ...], np.ndarray]]
    index: dict[str, int]

def _padded_card(max_card: int) -> int:
    # Rows of a multiple of 4 entries let the compiler vectorise the state loop.
    return max_card if max_card <= 2 else -(-max_card // 4) * 4

def finish(g: ChainGraph, flat: Flat, ev_kept: Mapping[str, int]) -> dict[str, Any]:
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
    return lay_out(cards, unary, pair_lo, pair_hi, pair_tab, pair_logs, high_merged, impossible)


def lay_out(cards: np.ndarray, unary: np.ndarray, pair_lo, pair_hi, pair_tab, pair_logs: list[np.ndarray],
            high_merged: Mapping[tuple[int, ...], np.ndarray], impossible: str = "") -> dict[str, Any]:
    """The flat arrays and the colouring from the kept factors, sorted by kind: ``unary`` (K, P)
    log terms; the pairwise factors as kept slots ``pair_lo < pair_hi`` with ``pair_tab`` indexing
    ``pair_logs`` (log tables laid out (card_lo, card_hi)), in factor order; the factors over three
    or more variables as log tables by sorted scope (``high_merged``). ``finish`` sorts a model's
    factors into these; a model built from arrays can give them directly."""
    K = len(cards)
    kp = unary.shape[1]
    pair_logs = list(pair_logs)
    # Merge the pairwise factors by scope, keeping the order in which each scope first came.
    lo, hi, tab = (np.asarray(x, dtype=np.int64) for x in (pair_lo, pair_hi, pair_tab))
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
        n_pairs = len(keys)
        shape_code = cards[keys[:, 0]] * (int(cards.max()) + 1) + cards[keys[:, 1]]
        if (cards == cards[0]).all():
            # one number of states (the common case): every block is one of the distinct
            # tables in one of its two orientations, and the layout is one gather
            used, local = np.unique(key_tab, return_inverse=True)
            stack = np.stack([pair_logs[t] for t in used])  # (U, c, c)
            padded = np.full((2, len(used), cards[0], kp), -np.inf)
            padded[0, :, :, : cards[0]] = np.transpose(stack, (0, 2, 1))  # the lower variable's blocks
            padded[1, :, :, : cards[0]] = stack
            padded = padded.reshape(2 * len(used), -1)
            peak = padded.max(axis=1, keepdims=True)
            lin = np.exp(padded - np.where(np.isfinite(peak), peak, 0.0))
            block = np.concatenate([local.reshape(-1), local.reshape(-1) + len(used)])[order]
            pair_log = padded[block].reshape(-1)
            pair_lin = lin[block].reshape(-1)
            shape_code = shape_code[:0]
        else:
            pair_log = np.full(int(sizes.sum()), -np.inf)
            pair_lin = np.zeros(pair_log.size)
        for code in np.unique(shape_code):
            m = np.flatnonzero(shape_code == code)
            ca, cb = int(cards[keys[m[0], 0]]), int(cards[keys[m[0], 1]])
            used, local = np.unique(key_tab[m], return_inverse=True)
            stack = np.stack([pair_logs[t] for t in used])  # (U, ca, cb): each table once
            for blocks, inc, n_rows, width in ((np.transpose(stack, (0, 2, 1)), m, cb, ca), (stack, m + n_pairs, ca, cb)):
                padded = np.full((len(used), n_rows, kp), -np.inf)
                padded[:, :, :width] = blocks
                padded = padded.reshape(len(used), -1)
                # the linear block, scaled to a maximum of 1
                peak = padded.max(axis=1, keepdims=True)
                lin = np.exp(padded - np.where(np.isfinite(peak), peak, 0.0))
                flat_index = pair_off[inc][:, None] + np.arange(n_rows * kp)[None, :]
                pair_log[flat_index] = padded[local.reshape(-1)]
                pair_lin[flat_index] = lin[local.reshape(-1)]
        pair_var = other[order]
        pair_off = pair_off[order]
        pair_ptr = np.concatenate([[0], np.cumsum(np.bincount(owner, minlength=K))]).astype(np.int64)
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
        high_lin[off:end] = scaled_exp(high_log[off:end], axis=0)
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
    if len(e):  # each edge once, lower end first, in lexicographic order
        codes = np.unique(np.minimum(e[:, 0], e[:, 1]) * n + np.maximum(e[:, 0], e[:, 1]))
        e = np.stack(np.divmod(codes, n), axis=1)
    both = np.concatenate([e, e[:, ::-1]])
    both = both[np.argsort(both[:, 0] * n + both[:, 1], kind="stable")]
    ptr = np.concatenate([[0], np.cumsum(np.bincount(both[:, 0], minlength=n))]).astype(np.int64)
    degree = np.diff(ptr)
    col = _colour(ptr, np.ascontiguousarray(both[:, 1], dtype=np.int64), np.argsort(-degree, kind="stable"))
    return [np.flatnonzero(col == c) for c in range(int(col.max()) + 1)]


@nb.njit(cache=True)
def _colour(ptr, nbr, order):  # pragma: no cover - compiled
    """Each variable in ``order`` takes the least colour none of its neighbours has."""
    n = ptr.size - 1
    colour = np.full(n, -1, dtype=np.int64)
    taken = np.full(n + 1, -1, dtype=np.int64)  # taken[c] == u: colour c is a neighbour's of u
    for u in order:
        for k in range(ptr[u], ptr[u + 1]):
            c = colour[nbr[k]]
            if c >= 0:
                taken[c] = u
        c = 0
        while taken[c] == u:
            c += 1
        colour[u] = c
    return colour
