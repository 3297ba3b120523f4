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

The structural part is cached here, keyed by the model, its version and which variables are
observed, so repeated calls with new evidence values on the same variables only redo step 1's
messages. Step 1's pieces are in `absorb`, step 2's in
`layout`.
"""

from __future__ import annotations

from collections.abc import Hashable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from chainsearch._utils import without_gc
from chainsearch.inference._cache import ModelCache
from chainsearch.inference.absorb import Absorbed, AbsorbedGroup, absorbable
from chainsearch.inference.elimination import DEFAULT_MAX_FACTOR_SIZE
from chainsearch.inference.exact import check_evidence, lwf_factorisation
from chainsearch.inference.layout import Flat, finish, scaled_exp
from chainsearch.model.chain_graph import ChainGraph

__all__ = ["CompiledModel", "compile_model"]


# derived from a model, kept here and keyed by the model and its version (see _cache)
_COMPILED: ModelCache = ModelCache()     # the structure and the last evidence's arrays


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
    <Potential phi(a, b) shape=(2, 2)>
    >>> g.add_cpd("c", parents=["b"], table=[[0.9, 0.1], [0.2, 0.8]])
    <CPD P(c | b) shape=(2, 2)>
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
        return scaled_exp(self.unary)

    @property
    def n_kept(self) -> int:
        return int(self.kept.size)

    @property
    def order(self) -> np.ndarray:
        """Kept indices in update order (colour by colour)."""
        return np.concatenate(self.colours) if self.colours else np.zeros(0, dtype=np.int64)


@dataclass
class _Structure:
    """Evidence-value-independent part of a compilation."""

    absorbed: list[int]
    kept: list[int]
    groups_up: list[AbsorbedGroup]  # levels from the leaves up
    ab_parent: np.ndarray
    ab_parent_kept: np.ndarray
    ab_cards: np.ndarray
    base: "Flat"  # the kept model's factors, before evidence
    ab_pos: dict[int, int] = field(default_factory=dict)  # variable index -> absorbed index
    all_cards: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    names: tuple[str, ...] = ()
    index: dict[str, int] = field(default_factory=dict)  # a snapshot of the model's variable order
    kept_pos: dict[int, int] = field(default_factory=dict)  # variable index -> kept index
    ab_of_var: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))  # -1 if kept


def _structure(g: ChainGraph, observed_kept_key: frozenset[str], max_factor_size: int) -> _Structure:
    names = g.variables
    index = dict(g.positions)  # a snapshot: the structure outlives later changes to the model
    absorbed_names, ab_set = absorbable(g)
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
    groups: list[AbsorbedGroup] = []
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
            groups.append(AbsorbedGroup(m, cpd, ab_parent[m], ab_parent_kept[m], c))

    # The kept variables' factors (absorbed variables appear only in their own CPDs).
    lwf = lwf_factorisation(g, max_factor_size=max_factor_size)
    # A factor holds an absorbed variable only as the child of its CPD (an absorbed variable's
    # children are absorbed, it is in no potential, and no normaliser is built over it).
    factors = [(tuple(sc), t) for _, (sc, t) in lwf.factors if sc[-1] not in ab_set]
    cards = np.array([all_cards[i] for i in kept], dtype=np.int64)
    base = Flat(kept, cards, factors, index)
    absorbed = [index[v] for v in absorbed_names]
    ab_of_var = np.full(len(names), -1, dtype=np.int64)
    ab_of_var[absorbed] = np.arange(len(absorbed))
    return _Structure(absorbed, kept, groups, ab_parent, ab_parent_kept, ab_cards, base,
                      {vi: a for a, vi in enumerate(absorbed)}, all_cards, tuple(names), dict(index),
                      {vi: k for k, vi in enumerate(kept)}, ab_of_var)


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
    <Potential phi(a, b) shape=(2, 2)>
    >>> m = cs.inference.compile_model(g, {"a": "on"})
    >>> [m.variables[i] for i in m.kept], m.evidence
    (['b'], {0: 1})
    """
    ev_names = check_evidence(g, evidence)
    index = g.positions
    absorbed_names = absorbable(g)[1]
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
        finished = (ev_kept_key, finish(g, st.base, ev_kept))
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
    absorbed = Absorbed(st, loglam, ev_state, int(cards.max(initial=1)))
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


