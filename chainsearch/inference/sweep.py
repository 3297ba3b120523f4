"""The compiled sweep shared by the single-site kernels.

A sweep visits every kept variable once, colour by colour, in every chain, computes its full
conditional from the flat tables of `chainsearch.inference.compile`, and hands the weights
to a *selection rule* (a numba function ``select(w, card, current, u) -> new``) that picks the
next state from one uniform number. Gibbs, Suwa-Todo and Metropolis differ only in that rule, so
each is one small function in its own module, listed in ``RULES``. The rule is chosen by an
integer inside the compiled loop (rather than passed as a function) so that numba's on-disk
cache holds the compiled sweep and a new process pays no compilation.
"""

from __future__ import annotations

from typing import NamedTuple

import numba as nb
import numpy as np

from chainsearch.exceptions import OptionError
from chainsearch.inference import gibbs, metropolis, suwa_todo
from chainsearch.inference.compile import CompiledModel

#: Below this total weight a full conditional has underflowed in linear space and is recomputed
#: from the log tables.
UNDERFLOW = 1e-280

__all__ = ["SweepState", "SweepInfo", "SweepKernel", "sweep", "RULES"]

#: Selection rules known to the compiled sweep, by kernel name.
RULES = {"gibbs": 0, "suwa-todo": 1, "metropolis": 2}


@nb.njit(cache=True)
def _select(rule, w, card, cur, u):
    if rule == 0:
        return gibbs.select(w, card, cur, u)
    if rule == 1:
        return suwa_todo.select(w, card, cur, u)
    return metropolis.select(w, card, cur, u)


class SweepState(NamedTuple):
    """Current states of the kept variables: int64 array (n_chains, n_kept)."""

    x: np.ndarray


class SweepInfo(NamedTuple):
    """What one or more sweeps did: site updates made and how many changed the state."""

    n_updates: int
    n_changes: int


@nb.njit(cache=True)
def _log_conditional(x, c, i, card, log_unary, pair_ptr, pair_var, pair_off, pair_log, inc_ptr, inc_off,
                     oth_ptr, oth_var, oth_stride, log_tables, w):
    # The slow, safe path: used when the product of linear weights underflows to zero.
    kp = log_unary.shape[1]
    for s in range(card):
        w[s] = log_unary[i, s]
    for k in range(pair_ptr[i], pair_ptr[i + 1]):
        base = pair_off[k] + x[c, pair_var[k]] * kp
        for s in range(card):
            w[s] += pair_log[base + s]
    for k in range(inc_ptr[i], inc_ptr[i + 1]):
        base = inc_off[k]
        for j in range(oth_ptr[k], oth_ptr[k + 1]):
            base += x[c, oth_var[j]] * oth_stride[j]
        for s in range(card):
            w[s] += log_tables[base + s]
    peak = w[0]
    for s in range(1, card):
        if w[s] > peak:
            peak = w[s]
    if peak == -np.inf:  # outside the support: move uniformly until the chain reaches it
        for s in range(card):
            w[s] = 1.0
        return
    for s in range(card):
        w[s] = np.exp(w[s] - peak)


#: Row widths the sweep is compiled for as constants (its state loops then unroll into vector
#: operations, about twice as fast on 7-state models); other widths run the same code with the
#: width read at run time.
FIXED_WIDTHS = (2, 4, 8)


def row_width(model: CompiledModel) -> tuple:
    """The ``width`` argument of `sweep` for ``model``: a tuple as long as its padded rows
    if the sweep is compiled for that width (a tuple's length is part of its type, so the compiled
    code has it as a constant), else the empty tuple (the width is read at run time)."""
    kp = int(model.unary.shape[1])
    return (0,) * kp if kp in FIXED_WIDTHS else ()


@nb.njit(cache=True)
def sweep(x, u, order, cards, unary, log_unary, pair_ptr, pair_var, pair_off, pair_tables, pair_log,
          inc_ptr, inc_off, oth_ptr, oth_var, oth_stride, tables, log_tables, rule, cond, record, width):
    """One sweep of all chains in place; ``u[c, t]`` is the uniform of chain c's t-th update.

    With ``record``, the normalised full conditional of every update is written to
    ``cond[c, i, :card]`` (for Rao-Blackwellised marginals).

    Variables are visited in ``order``; each one is updated in all chains before the next, with
    each (variable, factor) incidence's metadata read once for all chains. Weights are products
    of linear tables scaled to a maximum of 1 (pairwise rows padded to a fixed length so the
    state loop vectorises); where a product underflows, the log tables are used instead.
    ``width`` gives the padded row length as a compile-time constant (`row_width`).
    Returns the number of updates that changed a state.
    """
    n_chains = x.shape[0]
    kp = len(width) if len(width) > 0 else unary.shape[1]
    w = np.empty((n_chains, kp))
    changes = 0
    for t in range(order.shape[0]):
        i = order[t]
        card = cards[i]
        for c in range(n_chains):
            for s in range(kp):
                w[c, s] = unary[i, s]
        for k in range(pair_ptr[i], pair_ptr[i + 1]):
            ov = pair_var[k]
            off = pair_off[k]
            for c in range(n_chains):
                base = off + x[c, ov] * kp
                for s in range(kp):
                    w[c, s] *= pair_tables[base + s]
        for k in range(inc_ptr[i], inc_ptr[i + 1]):
            for c in range(n_chains):
                base = inc_off[k]
                for j in range(oth_ptr[k], oth_ptr[k + 1]):
                    base += x[c, oth_var[j]] * oth_stride[j]
                for s in range(card):
                    w[c, s] *= tables[base + s]
        for c in range(n_chains):
            row = w[c]
            total = 0.0
            for s in range(card):
                total += row[s]
            if not total > UNDERFLOW:
                _log_conditional(x, c, i, card, log_unary, pair_ptr, pair_var, pair_off, pair_log, inc_ptr,
                                 inc_off, oth_ptr, oth_var, oth_stride, log_tables, row)
                total = 0.0
                for s in range(card):
                    total += row[s]
            if record:
                inv = 1.0 / total
                for s in range(card):
                    cond[c, i, s] = row[s] * inv
            cur = x[c, i]
            new = _select(rule, row, card, cur, u[c, t])
            if new != cur:
                changes += 1
                x[c, i] = new
    return changes


@nb.njit(cache=True)
def _initial_sweep(x, u, order, cards, unary, log_unary, pair_ptr, pair_var, pair_off, pair_tables, pair_log,
                   inc_ptr, inc_off, oth_ptr, oth_var, oth_stride, tables, log_tables, rule, scratch):
    """Draw each variable in ``order`` given only the variables drawn before it (heat bath).

    Factors that touch a variable not yet drawn are left out, so the draw is a sequential
    approximation of the joint: a start close to the posterior's bulk.
    """
    n_chains, n = x.shape
    seen = np.zeros(n, dtype=np.bool_)
    kp = unary.shape[1]
    w = np.empty(kp)
    for t in range(order.shape[0]):
        i = order[t]
        card = cards[i]
        for c in range(n_chains):
            for s in range(card):
                w[s] = log_unary[i, s]
            for k in range(pair_ptr[i], pair_ptr[i + 1]):
                if seen[pair_var[k]]:
                    base = pair_off[k] + x[c, pair_var[k]] * kp
                    for s in range(card):
                        w[s] += pair_log[base + s]
            for k in range(inc_ptr[i], inc_ptr[i + 1]):
                ok = True
                base = inc_off[k]
                for j in range(oth_ptr[k], oth_ptr[k + 1]):
                    if not seen[oth_var[j]]:
                        ok = False
                    base += x[c, oth_var[j]] * oth_stride[j]
                if ok:
                    for s in range(card):
                        w[s] += log_tables[base + s]
            peak = w[0]
            for s in range(1, card):
                if w[s] > peak:
                    peak = w[s]
            for s in range(card):
                w[s] = np.exp(w[s] - peak) if peak > -np.inf else 1.0
            x[c, i] = gibbs.select(w, card, x[c, i], u[c, t])
        seen[i] = True


@nb.njit(cache=True)
def _run(x, u, order, cards, unary, log_unary, pair_ptr, pair_var, pair_off, pair_tables, pair_log,
         inc_ptr, inc_off, oth_ptr, oth_var, oth_stride, tables, log_tables, rule, thin, out, cond_out, d0,
         record, width):
    """``u.shape[0]`` sweeps, recording every ``thin``-th state into ``out[:, d0 + d]`` and, with
    ``record``, the full conditionals of that sweep into ``cond_out[:, d0 + d]``."""
    changes = 0
    n_draws = u.shape[0] // thin
    scratch = np.zeros((x.shape[0], x.shape[1], unary.shape[1]), dtype=cond_out.dtype)
    for d in range(n_draws):
        for r in range(thin):
            last = record and r == thin - 1
            target = cond_out[:, d0 + d] if last else scratch
            changes += sweep(x, u[d * thin + r], order, cards, unary, log_unary, pair_ptr, pair_var, pair_off,
                             pair_tables, pair_log, inc_ptr, inc_off, oth_ptr, oth_var, oth_stride, tables,
                             log_tables, rule, target, last, width)
        for c in range(x.shape[0]):
            for i in range(x.shape[1]):
                out[c, d0 + d, i] = x[c, i]
    return changes


class SweepKernel:
    """A single-site kernel over a compiled model: ``init`` / ``step`` (and a fast ``run``).

    Parameters
    ----------
    model : CompiledModel
    name : {'gibbs', 'suwa-todo', 'metropolis'}
        The selection rule (see ``RULES``).
    """

    def __init__(self, model: CompiledModel, name: str) -> None:
        if name not in RULES:
            raise OptionError(f"SweepKernel rule: expected one of {sorted(RULES)}, got {name!r}")
        self.model = model
        self.name = name
        self.rule = RULES[name]
        self._order = model.order
        self._width = row_width(model)
        self._args = (
            model.cards, model.lin_unary, model.unary, model.pair_ptr, model.pair_var, model.pair_off,
            model.pair_tables, model.pair_log_tables, model.inc_ptr, model.inc_off, model.oth_ptr,
            model.oth_var, model.oth_stride, model.tables, model.log_tables,
        )

    def init(self, rng: np.random.Generator, n_chains: int) -> SweepState:
        """Starting states: each variable drawn from its own unary term, then one sweep in
        which every variable is drawn given only the variables drawn before it.

        The second pass starts the chains near the posterior's bulk rather than at random.
        """
        m = self.model
        w = m.lin_unary  # (K, P), zero beyond each card
        total = w.sum(axis=1, keepdims=True)
        p = np.where(total > 0, w / np.where(total > 0, total, 1.0), 0.0)
        flat = np.where((total > 0)[:, 0], 0, 1)  # rows with no mass: uniform
        cum = np.cumsum(p, axis=1)
        u = rng.random((n_chains, m.n_kept))
        x = (u[..., None] >= cum[None]).sum(axis=2).astype(np.int64)
        x = np.minimum(x, (m.cards - 1)[None, :])
        if flat.any():
            x[:, flat == 1] = (u[:, flat == 1] * m.cards[flat == 1]).astype(np.int64)
        if m.n_kept:
            u2 = rng.random((n_chains, self._order.size))
            scratch = np.zeros((1, 1, 1), dtype=np.float32)
            _initial_sweep(x, u2, self._order, *self._args, self.rule, scratch)
        return SweepState(x)

    def step(self, rng: np.random.Generator, state: SweepState) -> tuple[SweepState, SweepInfo]:
        """One sweep of every chain."""
        x = state.x.copy()
        u = rng.random((x.shape[0], self._order.size))
        scratch = np.zeros((1, 1, 1), dtype=np.float32)
        changes = sweep(x, u, self._order, *self._args, self.rule, scratch[:, :, :], False, self._width)
        return SweepState(x), SweepInfo(x.size, int(changes))

    def run(
        self,
        rng: np.random.Generator,
        state: SweepState,
        n_draws: int,
        thin: int = 1,
        *,
        conditionals: bool = False,
        block: int = 256,
    ) -> tuple[SweepState, SweepInfo, np.ndarray, np.ndarray | None]:
        """``n_draws * thin`` sweeps, keeping every ``thin``-th.

        Returns the new state, the info, the draws (chains, n_draws, kept) as int8 (or wider),
        and with ``conditionals`` the full conditionals of the recorded sweeps, float32
        (chains, n_draws, kept, P), else None.
        """
        x = state.x.copy()
        n_chains, n_kept = x.shape
        dtype = np.int8 if int(self.model.cards.max(initial=1)) <= 127 else np.int64
        out = np.empty((n_chains, n_draws, n_kept), dtype=dtype)
        width = self.model.unary.shape[1]
        shape = (n_chains, n_draws, n_kept, width) if conditionals else (n_chains, 1, 1, 1)
        cond_all = np.zeros(shape, dtype=np.float32)
        changes = 0
        for start in range(0, n_draws, block):  # bound the memory held by uniforms
            stop = min(n_draws, start + block)
            u = rng.random(((stop - start) * thin, n_chains, self._order.size))
            changes += _run(x, u, self._order, *self._args, self.rule, thin, out, cond_all, start, conditionals,
                            self._width)
        info = SweepInfo(n_chains * n_kept * n_draws * thin, int(changes))
        return SweepState(x), info, out, cond_all if conditionals else None
