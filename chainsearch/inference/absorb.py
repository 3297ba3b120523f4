"""Exact summing-out before sampling: which variables are absorbed, and their posteriors.

A variable is *absorbed* when it has a CPD with at most one parent, is in no potential (so it is
a chain component of its own), and has only absorbed children, each with it as their only parent.
Absorbed variables form trees hanging below sampled ("kept") variables: the leaves ``E`` and
``O`` of the search model are the typical case. `chainsearch.inference.compile` sums each
tree out into a unary factor on its kept parent; `Absorbed` recovers the posteriors after
sampling by Rao-Blackwellisation.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from chainsearch.inference._cache import ModelCache
from chainsearch.model.chain_graph import ChainGraph

__all__ = ["AbsorbedGroup", "Absorbed", "absorbable"]

_ABSORBABLE: ModelCache = ModelCache()   # the variables summed out exactly

@dataclass(frozen=True)
class AbsorbedGroup:
    """Absorbed variables of one level with the same (parent card, card), stacked."""

    members: np.ndarray  # (N,) indices into CompiledModel.absorbed
    cpd: np.ndarray  # (N, parent_card, card); parent_card is 1 for a root
    parent_slot: np.ndarray  # (N,) absorbed index of the parent, or kept index, or -1
    parent_kept: np.ndarray  # (N,) bool: the parent is a kept variable
    card: int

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

def absorbable(g: ChainGraph) -> tuple[list[str], frozenset[str]]:
    def make():
        out = _absorbable(g)
        return out, frozenset(out)

    return _ABSORBABLE.get(g, None, make)

class Absorbed:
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

    def joint(self, grp: AbsorbedGroup, sel: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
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
