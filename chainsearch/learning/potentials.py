"""Potentials learned from complete data, for any chain graph: maximum pseudo-likelihood and
maximum likelihood.

Counting ([`fit_counts`][chainsearch.fit_counts]) is the maximum-likelihood estimate
of a CPD, and of a potential only when the potential is the whole of its chain component. Where a
component holds several potentials that share variables (a loopy undirected part, like the
search model's room variables), the counted joints multiply along every path and the fitted
model is not the data's. [`fit_potentials`][chainsearch.fit_potentials] fits them properly.

The model is the LWF chain graph ``p(x) = prod_tau p(x_tau | x_pa(tau))``, each component's
conditional the normalised product of its potentials and of the CPDs that point into it. With
log-potentials ``theta``:

- **Pseudo-likelihood** maximises ``sum_rows sum_tau sum_{v in tau} log p(x_v | x_tau\\v,
  x_pa(tau))``: each variable given the rest of its component and the component's parents. No
  normaliser is needed, so it is fast on any graph, and consistent: as the data grow it finds the
  potentials that generated them.
- **Likelihood** maximises ``sum_rows sum_tau log p(x_tau | x_pa(tau))``. Its gradient for a
  potential's entry is the data's count of that configuration minus the model's expected count;
  the expectation is exact (enumerating the component) where the component is small enough, and
  estimated by the package's samplers on persistent chains where it is not (stochastic gradient,
  averaged over the later iterations).

Both take per-row weights, L2 regularisation ``l2 / 2 * ||theta||^2`` (on the objective per unit
of weight), and *tying*: potentials in one tie group share one table (a templated family, such as
one potential for every link of one kind). CPDs keep the counting estimator. Entries that are
zero in the given tables are structural zeros and stay zero.

Potentials are identified only up to a scale each (and, where scopes overlap, up to moving a
factor between them): the fitted tables are the optimiser's, each scaled to a largest entry of
1; the distribution they define is what the fit determines.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Hashable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd
from scipy.optimize import minimize
from scipy.special import logsumexp

from chainsearch._utils import check_number, check_random_state
from chainsearch.exceptions import DataError, ModelError, OptionError
from chainsearch.learning.counting import _codes, _weights, fit_counts
from chainsearch.model.chain_graph import ChainGraph

__all__ = ["fit_potentials", "METHODS", "INFERENCE"]

#: The objectives ``fit_potentials`` maximises.
METHODS = ("pseudo-likelihood", "likelihood")
#: How the likelihood's expectations are computed: by enumeration where a component has at most
#: ``max_states`` joint states (``"auto"``), always exactly, or always by sampling.
INFERENCE = ("auto", "exact", "sampling")


@dataclass
class _Group:
    """One shared table: the potentials (factor indices) tied to it, its shape and place in theta."""

    key: Hashable
    members: list[int]
    shape: tuple[int, ...]
    offset: int
    free: np.ndarray  # bool, the group's shape: entries not structurally zero

    @property
    def size(self) -> int:
        return int(np.prod(self.shape, dtype=np.int64))


@dataclass
class _Component:
    variables: tuple[str, ...]
    parents: tuple[str, ...]
    potentials: list[int]
    cpds: list[int] = field(default_factory=list)  # CPDs whose child lies in the component


def _groups(g: ChainGraph, tie) -> tuple[list[_Group], dict[int, _Group]]:
    factors = g.factors()
    keyed: dict[Hashable, list[int]] = {}
    for i, f in enumerate(factors):
        if f.kind != "potential":
            continue
        if tie is None:
            key: Hashable = ("potential", i)
        elif tie == "tables":
            key = ("table", f.table.shape, f.table.tobytes())
        elif callable(tie):
            try:
                key = tie(f)
            except Exception as exc:  # the user's function: say whose error it is
                raise OptionError(f"tie: the function raised {type(exc).__name__}: {exc} on {f!r}") from exc
            key = ("potential", i) if key is None else ("tie", key)
        else:
            raise OptionError(f'tie: expected None, "tables" or a function of a potential, got {tie!r}')
        keyed.setdefault(key, []).append(i)
    groups, of = [], {}
    offset = 0
    for key, members in keyed.items():
        first = factors[members[0]]
        cards = [tuple(g.cardinality(v) for v in factors[m].variables) for m in members]
        if len(set(cards)) > 1:
            raise ModelError(f"tie group {key[-1]!r}: its potentials have tables of different shapes "
                             f"{sorted(set(cards))}; tied potentials must have the same numbers of states, axis by axis")
        pattern = [factors[m].table > 0 for m in members]
        if any(not np.array_equal(p, pattern[0]) for p in pattern[1:]):
            raise ModelError(f"tie group {key[-1]!r}: its potentials have zeros in different places; tied "
                             "potentials share one table, structural zeros included")
        grp = _Group(key, members, first.table.shape, offset, pattern[0])
        offset += grp.size
        groups.append(grp)
        for m in members:
            of[m] = grp
    return groups, of


def _components(g: ChainGraph) -> list[_Component]:
    factors = g.factors()
    comp_of = {}
    comps = []
    pos = g.positions
    for k, c in enumerate(g.chain_components()):
        order = tuple(sorted(c, key=pos.__getitem__))
        comps.append(_Component(order, g.component_parents(c), []))
        for v in c:
            comp_of[v] = k
    for i, f in enumerate(factors):
        if f.kind == "potential":
            comps[comp_of[f.variables[0]]].potentials.append(i)
        else:
            comps[comp_of[f.child]].cpds.append(i)
    return [c for c in comps if c.potentials]


class _Problem:
    """The data, the parameter groups and the objectives, for one model."""

    def __init__(self, g: ChainGraph, data: pd.DataFrame, w: np.ndarray, tie, counted: ChainGraph) -> None:
        self.g = g
        self.factors = g.factors()
        self.groups, self.group_of = _groups(g, tie)
        self.comps = _components(g)
        self.n_theta = sum(grp.size for grp in self.groups)
        self.cards = {v: g.cardinality(v) for v in g.variables}
        self.col = {v: j for j, v in enumerate(g.variables)}
        used = sorted({v for c in self.comps for v in (*c.variables, *c.parents)}, key=self.col.__getitem__)
        codes = _codes(g, data, used, "fit_potentials")
        X = np.stack([codes[v] for v in used], axis=1) if used else np.zeros((len(data), 0), np.int64)
        keep = w > 0
        rows, inverse = np.unique(X[keep], axis=0, return_inverse=True)
        self.w = np.bincount(inverse.reshape(-1), weights=w[keep], minlength=len(rows))
        self.W = float(self.w.sum())
        self.x = {v: rows[:, j] for j, v in enumerate(used)}
        # the CPDs pointing into a component with potentials, counted (fixed), as log tables
        cf = counted.factors()
        with np.errstate(divide="ignore"):
            self.cpd_log = {i: np.log(cf[i].table) for c in self.comps for i in c.cpds}
        self.free = np.concatenate([grp.free.ravel() for grp in self.groups]) if self.groups else np.zeros(0, bool)

    # --- parameters

    def full(self, x: np.ndarray) -> np.ndarray:
        theta = np.full(self.n_theta, -np.inf)
        theta[self.free] = x
        return theta

    def table(self, theta: np.ndarray, i: int) -> np.ndarray:
        grp = self.group_of[i]
        return theta[grp.offset: grp.offset + grp.size].reshape(grp.shape)

    def flat_index(self, i: int, override: dict[str, Any] | None = None) -> np.ndarray:
        """Each row's flat index into factor ``i``'s group table (a variable's codes replaced by
        ``override``'s where given)."""
        f = self.factors[i]
        idx = tuple((override or {}).get(v, self.x[v]) for v in f.variables)
        return self.group_of[i].offset + np.ravel_multi_index(idx, self.group_of[i].shape)

    def data_counts(self) -> np.ndarray:
        """The weighted count of every configuration of every group (tied members added up)."""
        counts = np.zeros(self.n_theta)
        for c in self.comps:
            for i in c.potentials:
                counts += np.bincount(self.flat_index(i), weights=self.w, minlength=self.n_theta)
        return counts

    # --- pseudo-likelihood

    def _pseudo_blocks(self) -> list[dict[str, Any]]:
        """What the pseudo-likelihood needs that does not depend on theta, made once: for the
        variables of each number of states, every (variable, potential) incidence's indices into
        theta for each row and state (padded with the index of a zero past theta's end), the
        counted CPD's log terms, the data's states, and the data's part of the gradient."""
        if hasattr(self, "_blocks"):
            return self._blocks
        n = len(self.w)
        by_card: dict[int, list[tuple[str, list[np.ndarray], np.ndarray]]] = {}
        for c in self.comps:
            for v in c.variables:
                card = self.cards[v]
                s = np.arange(card)
                terms = []
                for i in c.potentials:
                    f = self.factors[i]
                    if v in f.variables:
                        base = self.flat_index(i, {v: np.zeros(n, np.int64)})
                        stride = int(np.prod(self.group_of[i].shape[f.variables.index(v) + 1:], dtype=np.int64))
                        terms.append(base[:, None] + s[None, :] * stride)
                if not terms:
                    continue
                fixed = np.zeros((n, card))
                for i in c.cpds:
                    f = self.factors[i]
                    if f.child == v:
                        idx = tuple(self.x[p] for p in f.parents)
                        fixed = fixed + (self.cpd_log[i][idx] if idx else self.cpd_log[i][None, :])
                by_card.setdefault(card, []).append((v, terms, fixed))
        blocks = []
        data_grad = np.zeros(self.n_theta + 1)
        for card, items in by_card.items():
            width = max(len(t) for _, t, _ in items)
            at = np.full((len(items), width, n, card), self.n_theta, dtype=np.int64)
            for k, (_, terms, _) in enumerate(items):
                at[k, : len(terms)] = terms
            x = np.stack([self.x[v] for v, _, _ in items])  # (V, n)
            mine = np.take_along_axis(at, x[:, None, :, None], axis=3)[..., 0]  # (V, T, n)
            data_grad += np.bincount(mine.ravel(), weights=np.broadcast_to(self.w, mine.shape).ravel(),
                                     minlength=self.n_theta + 1)
            blocks.append({"names": [v for v, _, _ in items], "at": at, "x": x,
                           "fixed": np.stack([f for _, _, f in items])})
        self._blocks = blocks
        self._data_grad = data_grad[: self.n_theta]
        return blocks

    def pseudo(self, theta: np.ndarray) -> tuple[float, np.ndarray]:
        """Minus the pseudo-log-likelihood per unit weight, and its gradient."""
        blocks = self._pseudo_blocks()
        ext = np.append(theta, 0.0)  # the padding's index reads a zero
        nll = 0.0
        grad = np.zeros(self.n_theta + 1)
        for b in blocks:
            score = b["fixed"] + ext[b["at"]].sum(axis=1)  # (V, n, card)
            norm = logsumexp(score, axis=2)
            mine = np.take_along_axis(score, b["x"][..., None], axis=2)[..., 0]
            if not np.isfinite(mine).all():
                k, j = (int(a[0]) for a in np.nonzero(~np.isfinite(mine)))
                v = b["names"][k]
                raise DataError(f"fit_potentials: a data row has probability zero under the model's structural "
                                f"zeros (variable {v!r} in state {self.g.states(v)[b['x'][k, j]]!r})")
            nll -= float(((mine - norm) * self.w).sum())
            p = np.exp(score - norm[..., None]) * self.w[None, :, None]
            grad += np.bincount(b["at"].ravel(), weights=np.broadcast_to(p[:, None], b["at"].shape).ravel(),
                                minlength=self.n_theta + 1)
        return nll / self.W, (grad[: self.n_theta] - self._data_grad) / self.W

    # --- likelihood, exact part

    def exact_part(self, theta: np.ndarray, comps: Sequence[_Component]) -> tuple[float, np.ndarray]:
        """Minus the log-likelihood per unit weight of ``comps`` (by enumeration), and its gradient."""
        nll = 0.0
        grad = np.zeros(self.n_theta)
        for c in comps:
            shape = tuple(self.cards[v] for v in c.variables)
            pos = {v: k for k, v in enumerate(c.variables)}
            base = np.zeros(shape)
            for i in c.potentials:
                base = base + _spread(self.table(theta, i), [pos[v] for v in self.factors[i].variables], len(shape))
            # rows by parent configuration (one group when the component has no parents)
            if c.parents:
                pa = np.stack([self.x[p] for p in c.parents], axis=1)
                configs, which = np.unique(pa, axis=0, return_inverse=True)
                which = which.reshape(-1)
            else:
                configs, which = np.zeros((1, 0), np.int64), np.zeros(len(self.w), np.int64)
            at_row = np.ravel_multi_index(tuple(self.x[v] for v in c.variables), shape)
            for k, conf in enumerate(configs):
                rows = which == k
                logj = base
                fixed = dict(zip(c.parents, conf))
                for i in c.cpds:
                    f = self.factors[i]
                    sl = tuple(fixed[p] if p in fixed else slice(None) for p in f.parents) + (slice(None),)
                    inside = [v for v in f.variables if v not in fixed]
                    logj = logj + _spread(self.cpd_log[i][sl], [pos[v] for v in inside], len(shape))
                logz = float(logsumexp(logj))
                if not np.isfinite(logz):
                    raise DataError(f"fit_potentials: the component {list(c.variables)} has no state of positive "
                                    "probability for one of the parents' configurations in the data")
                wk = self.w[rows]
                mine = logj.reshape(-1)[at_row[rows]]
                if not np.isfinite(mine).all():
                    raise DataError(f"fit_potentials: a data row has probability zero under the model's structural "
                                    f"zeros (component {list(c.variables)})")
                nll -= float(wk @ (mine - logz))
                p = np.exp(logj - logz) * wk.sum()
                for i in c.potentials:
                    f = self.factors[i]
                    axes = [pos[v] for v in f.variables]
                    marg = p.sum(axis=tuple(a for a in range(len(shape)) if a not in axes))
                    marg = np.transpose(marg, np.argsort(np.argsort(axes, kind="stable"), kind="stable"))  # to the factor's axis order
                    grp = self.group_of[i]
                    grad[grp.offset: grp.offset + grp.size] += marg.ravel()
        for c in comps:
            for i in c.potentials:
                grad -= np.bincount(self.flat_index(i), weights=self.w, minlength=self.n_theta)
        return nll / self.W, grad / self.W

    def joint_states(self, c: _Component) -> int:
        return int(np.prod([self.cards[v] for v in c.variables], dtype=np.float64))


def _spread(table: np.ndarray, axes: Sequence[int], ndim: int) -> np.ndarray:
    """``table`` (over ``axes`` of an ``ndim``-array, in that order) broadcast to ``ndim`` axes."""
    order = np.argsort(axes, kind="stable")
    t = np.transpose(table, order)
    shape = [1] * ndim
    for a, n in zip(sorted(axes), t.shape):
        shape[a] = n
    return t.reshape(shape)


def _check_identifiable(pr: _Problem, l2: float) -> None:
    if l2 > 0:
        return
    factors = pr.factors
    untied: dict[frozenset[str], int] = {}  # the scope of each potential that is a group of its own
    for grp in pr.groups:
        if len(grp.members) == 1:
            (m,) = grp.members
            scope = frozenset(factors[m].variables)
            if scope in untied:
                raise ModelError(
                    f"potentials {factors[untied[scope]]!r} and {factors[m]!r} have the same variables and are not "
                    "tied: only their product is identified; tie them, merge them, or give l2 > 0")
            untied[scope] = m
    counts = pr.data_counts()
    for grp in pr.groups:
        c = counts[grp.offset: grp.offset + grp.size].reshape(grp.shape)
        zero = np.argwhere((c == 0) & grp.free)
        if len(zero):
            f = factors[grp.members[0]]
            conf = {v: pr.g.states(v)[int(s)] for v, s in zip(f.variables, zero[0])}
            raise DataError(
                f"fit_potentials: the data never show {conf} (potential {f!r}"
                f"{f' and {len(grp.members) - 1} tied to it' if len(grp.members) > 1 else ''}): its log-potential has no "
                "finite maximum; give l2 > 0, more data, or a structural zero in the table")


def fit_potentials(
    g: ChainGraph,
    data: pd.DataFrame,
    *,
    method: str = "pseudo-likelihood",
    weights: str | Sequence[float] | np.ndarray | None = None,
    tie: None | str | Callable[[Any], Hashable] = None,
    l2: float = 0.0,
    pseudocount: float = 0.0,
    inference: str = "auto",
    max_states: int = 2**16,
    max_iter: int = 1000,
    tol: float = 1e-9,
    n_iter: int = 300,
    n_chains: int = 16,
    sweeps: int = 2,
    learning_rate: float = 0.1,
    sampler: str = "gibbs",
    seed: int | np.random.Generator | None = 0,
    progress: bool = False,
) -> ChainGraph:
    """A new model of ``g``'s structure with its potentials fitted to complete data.

    See the module docstring for the objectives. CPDs are counted as by
    [`fit_counts`][chainsearch.fit_counts] (with ``pseudocount``); every potential
    is fitted, its zero entries kept as structural zeros.

    Parameters
    ----------
    g : ChainGraph
        The structure; its potentials' values are ignored, their zeros are kept.
    data : DataFrame
        One column per variable, values are state labels; every row complete.
    method : {"pseudo-likelihood", "likelihood"}
    weights : str or array, optional
        A column name or per-row weights (an aggregated row with a count counts that often).
    tie : None, "tables" or callable
        Which potentials share one table: none (None); those whose tables in ``g`` are equal
        entry for entry, as the potentials of a family built from one named table are
        (``"tables"``); or a function of a potential (a
        [`Factor`][chainsearch.Factor]) returning a group key (None: its own).
    l2 : float
        Weight of the L2 penalty ``l2 / 2 * ||theta||^2`` on the objective per unit weight.
        With 0, a configuration the data never show has no finite estimate (an error).
    pseudocount : float
        For the counted CPDs.
    inference : {"auto", "exact", "sampling"}
        For ``"likelihood"``: how the model's expected counts are computed (see
        `INFERENCE`). Sampling needs components without parents.
    max_states : int
        With ``"auto"``, components of at most this many joint states are enumerated.
    max_iter, tol
        The quasi-Newton optimiser's (L-BFGS) limits, for pseudo-likelihood and exact likelihood.
    n_iter, n_chains, sweeps, learning_rate, sampler, seed
        The stochastic gradient's: iterations (Adam steps), persistent chains, sweeps of
        ``sampler`` per step, step size, and the seed (the same seed gives the same fit).
    progress : bool
        A progress bar over the stochastic gradient's iterations.

    Returns
    -------
    ChainGraph
        A new model; ``g`` is left as it was.

    Raises
    ------
    DataError
        On a missing column, an unknown or missing state (the data must be complete), bad
        weights, a row of probability zero under the structural zeros, and, with ``l2 = 0``, a
        configuration the data never show.
    ModelError
        On tied potentials of different shapes or zeros, and, with ``l2 = 0``, two untied
        potentials over the same variables (only their product is identified).
    OptionError
        On an unknown method, inference or tie, or bad optimiser settings.

    Examples
    --------
    Three variables in a loop, data from known potentials: the fit finds them again.

    >>> import numpy as np, pandas as pd
    >>> import chainsearch as cs
    >>> g = cs.ChainGraph()
    >>> for v in "abc":
    ...     g.add_variable(v, [0, 1])
    >>> same = np.array([[3.0, 1.0], [1.0, 3.0]])
    >>> for a, b in ["ab", "bc", "ac"]:
    ...     _ = g.add_potential([a, b], same)
    >>> rows = cs.exact_joint(g, ["a", "b", "c"])          # the exact joint, as weights
    >>> grid = pd.MultiIndex.from_product([[0, 1]] * 3, names=list("abc")).to_frame(index=False)
    >>> grid["n"] = 10000 * rows.ravel()
    >>> fitted = cs.fit_potentials(g, grid, weights="n", tie="tables")
    >>> t = fitted.potentials[0].table
    >>> round(float(t[0, 0] / t[0, 1]), 3)                  # 3, as the potentials that made the data
    3.0
    """
    if not isinstance(g, ChainGraph):
        raise OptionError(f"fit_potentials: expected a ChainGraph, got {type(g).__name__}")
    if method not in METHODS:
        raise OptionError(f"method: expected one of {METHODS}, got {method!r}")
    if inference not in INFERENCE:
        raise OptionError(f"inference: expected one of {INFERENCE}, got {inference!r}")
    if not isinstance(data, pd.DataFrame):
        raise DataError(f"fit_potentials: expected a pandas DataFrame, got {type(data).__name__}")
    if len(data) == 0:
        raise DataError("fit_potentials: the data table is empty")
    l2 = check_number(l2, "l2")
    for name, value in (("max_states", max_states), ("max_iter", max_iter), ("n_iter", n_iter),
                        ("n_chains", n_chains), ("sweeps", sweeps)):
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
            raise OptionError(f"{name}: expected an integer >= 1, got {value!r}")
    check_number(learning_rate, "learning_rate", strict=True)
    check_number(tol, "tol", strict=True)
    w = _weights(data, weights, "fit_potentials")
    if not (w > 0).any():
        raise DataError("fit_potentials: every row has weight 0")
    counted = fit_counts(g, data, pseudocount=pseudocount, weights=w)
    if not g.potentials:
        return counted  # no potential: counting is the whole fit
    pr = _Problem(g, data, w, tie, counted)
    tables = [f.table for f in counted.factors()]
    _check_identifiable(pr, l2)
    free = pr.free
    x0 = np.zeros(int(free.sum()))

    def penalised(obj, grad, x):
        return obj + 0.5 * l2 * float(x @ x), grad[free] + l2 * x

    if method == "pseudo-likelihood":
        res = minimize(lambda x: penalised(*pr.pseudo(pr.full(x)), x), x0, jac=True, method="L-BFGS-B",
                       options={"maxiter": max_iter, "gtol": tol, "ftol": tol * 1e-3})
        x = res.x
    else:
        exact = [c for c in pr.comps if inference == "exact" or (inference == "auto" and pr.joint_states(c) <= max_states)]
        sampled = [c for c in pr.comps if c not in exact]
        for c in sampled:
            if c.parents or c.cpds:
                raise OptionError(f"inference: the component {list(c.variables)[:6]} is too large to enumerate "
                                  f"({pr.joint_states(c):.3g} states) and has parents or CPDs; sampling handles "
                                  "components without parents only: use method='pseudo-likelihood'")
        if not sampled:
            res = minimize(lambda x: penalised(*pr.exact_part(pr.full(x), exact), x), x0, jac=True,
                           method="L-BFGS-B", options={"maxiter": max_iter, "gtol": tol, "ftol": tol * 1e-3})
            x = res.x
        else:
            from chainsearch.learning._stochastic import stochastic_fit

            x = stochastic_fit(pr, exact, sampled, x0, l2=l2, n_iter=n_iter, n_chains=n_chains, sweeps=sweeps,
                            learning_rate=learning_rate, sampler=sampler, seed=seed, progress=progress)
    theta = pr.full(x)
    for grp in pr.groups:
        t = theta[grp.offset: grp.offset + grp.size].reshape(grp.shape)
        peak = t[grp.free].max() if grp.free.any() else 0.0
        table = np.where(grp.free, np.exp(t - peak), 0.0)
        for m in grp.members:
            tables[m] = table
    return counted.with_tables(tables)
