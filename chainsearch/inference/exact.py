"""Exact inference for chain graphs under LWF semantics, by variable elimination.

Each chain component tau contributes its factors (potentials inside it and CPDs pointing into
it) and, where the component has parents and its normaliser ``Z(x_pa)`` is not constant, the
factor ``1 / Z(x_pa)``. The product of all these is the LWF joint. Queries then prune the
components that are neither queried, observed nor ancestors of either (their conditionals sum to
one) and eliminate the rest with a greedy min-weight order.
"""

from __future__ import annotations

from collections.abc import Hashable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from chainsearch._utils import name_list
from chainsearch.exceptions import EvidenceError, ModelError
from chainsearch.inference._cache import ModelCache
from chainsearch.inference.elimination import DEFAULT_MAX_FACTOR_SIZE, WorkFactor, all_marginals, eliminate
from chainsearch.model.chain_graph import ChainGraph

__all__ = [
    "lwf_factorisation",
    "LWFFactorisation",
    "exact_marginals",
    "exact_joint",
    "probability_of_evidence",
    "log_probability_of_evidence",
    "check_evidence",
]


@dataclass(frozen=True)
class LWFFactorisation:
    """The LWF joint of a chain graph as a product of factors, one list per chain component.

    Parameters
    ----------
    factors : tuple of (int, (variables, table))
        Each factor with the index of the chain component it belongs to: the component's
        potentials, the CPDs into it, and its normaliser ``1 / Z(x_pa)`` where that is not constant.
    component_of : dict
        ``{variable: component index}`` into ``g.chain_components()``.
    component_parents : tuple of frozenset of int
        Each component's parent components.
    normalisers : tuple of (variables, table)
        The ``1 / Z(x_pa)`` factors (also inside ``factors``).

    Examples
    --------
    >>> import chainsearch as cs
    >>> g = cs.ChainGraph()
    >>> for v in "pab":
    ...     g.add_variable(v, [0, 1])
    >>> g.add_cpd("p", table=[0.5, 0.5])
    <CPD P(p) shape=(2,)>
    >>> g.add_potential(["a", "b"], [[4.0, 1.0], [1.0, 1.0]])
    <Potential phi(a, b) shape=(2, 2)>
    >>> g.add_cpd("a", parents=["p"], table=[[0.9, 0.1], [0.2, 0.8]])   # into {a, b}: Z(p) varies
    <CPD P(a | p) shape=(2, 2)>
    >>> lwf = cs.inference.lwf_factorisation(g)
    >>> len(lwf.factors), [f[0] for f in lwf.normalisers], lwf.component_parents
    (4, [('p',)], (frozenset(), frozenset({0})))
    """

    factors: tuple[tuple[int, WorkFactor], ...]
    component_of: dict[str, int]
    component_parents: tuple[frozenset[int], ...]
    normalisers: tuple[WorkFactor, ...]


_LWF_CACHE: ModelCache[LWFFactorisation] = ModelCache()


def lwf_factorisation(g: ChainGraph, *, max_factor_size: int = DEFAULT_MAX_FACTOR_SIZE) -> LWFFactorisation:
    """The LWF factorisation of ``g``: every factor of its joint, by chain component.

    Computed once per model version (kept here, not on the model).

    Parameters
    ----------
    g : ChainGraph
        The model.
    max_factor_size : int
        Largest intermediate factor (entries) allowed while computing the normalisers.

    Returns
    -------
    LWFFactorisation
        The factors and the component structure.

    Raises
    ------
    ModelError
        If a component's factors have total weight zero for some parent configuration.
    InferenceError
        If a normaliser would need a factor larger than ``max_factor_size``.

    Examples
    --------
    >>> import chainsearch as cs
    >>> g = cs.ChainGraph()
    >>> g.add_variable("rain", ["no", "yes"]); g.add_variable("wet", ["no", "yes"])
    >>> g.add_cpd("rain", table=[0.8, 0.2])
    <CPD P(rain) shape=(2,)>
    >>> g.add_cpd("wet", parents=["rain"], table=[[0.9, 0.1], [0.2, 0.8]])
    <CPD P(wet | rain) shape=(2, 2)>
    >>> [(i, f[0]) for i, f in cs.inference.lwf_factorisation(g).factors]
    [(0, ('rain',)), (1, ('rain', 'wet'))]
    """
    return _LWF_CACHE.get(g, max_factor_size, lambda: _factorise(g, max_factor_size))


def _factorise(g: ChainGraph, max_factor_size: int) -> LWFFactorisation:
    comps = g.chain_components()
    comp_of = {v: i for i, c in enumerate(comps) for v in c}
    cards = {v: len(s) for v, s in g.state_map.items()}
    by_comp: list[list[WorkFactor]] = [[] for _ in comps]
    n_cpds = [0] * len(comps)
    for f in g.factors():
        home = comp_of[f.child] if f.kind == "cpd" else comp_of[f.variables[0]]
        by_comp[home].append((f.variables, f.table))
        n_cpds[home] += f.kind == "cpd"
    out: list[tuple[int, WorkFactor]] = []
    parents_of: list[frozenset[int]] = []
    normalisers: list[WorkFactor] = []
    for i, comp in enumerate(comps):
        fs = by_comp[i]
        if len(comp) == 1 and len(fs) == 1 and n_cpds[i] == 1:
            # a lone CPD: its parents are the component's, and it is normalised already
            out.append((i, fs[0]))
            parents_of.append(frozenset(comp_of[p] for p in fs[0][0][:-1]))
            continue
        pa = g.component_parents(comp)
        parents_of.append(frozenset(comp_of[p] for p in pa))
        if not fs:  # a variable with no factor at all is uniform
            (v,) = comp
            fs = [((v,), np.ones(cards[v]))]
        out.extend((i, f) for f in fs)
        if not pa:
            continue  # a constant normaliser only rescales the joint; results are renormalised
        z, log_scale = eliminate(fs, pa, cards, max_factor_size=max_factor_size)
        if (z <= 0).any():
            idx = tuple(int(j) for j in np.argwhere(z <= 0)[0])
            config = {p: g.states(p)[j] for p, j in zip(pa, idx)}
            raise ModelError(
                f"chain component {sorted(comp)}: its factors have total weight zero for parent "
                f"configuration {config}, so p(x_tau | x_pa) is undefined"
            )
        if pa and not np.allclose(z, z.flat[0], rtol=1e-13, atol=0.0):
            out.append((i, (pa, 1.0 / z)))
            normalisers.append((pa, 1.0 / z))
        # A constant normaliser only rescales the joint; results are normalised at the end.
    return LWFFactorisation(tuple(out), comp_of, tuple(parents_of), tuple(normalisers))


def check_evidence(g: ChainGraph, evidence: Mapping[str, Hashable] | None) -> dict[str, int]:
    """Map ``{name: state label}`` to ``{name: state index}``, raising [`EvidenceError`][chainsearch.EvidenceError]."""
    if evidence is None:
        return {}
    if not isinstance(evidence, Mapping):
        raise EvidenceError(f"evidence: expected a mapping {{variable: state}}, got {type(evidence).__name__}")
    out = {}
    all_states = g.state_map  # no copy: evidence can name thousands of variables
    for name, state in evidence.items():
        states = all_states.get(name) if isinstance(name, str) else None
        if states is None:
            raise EvidenceError(f"evidence names unknown variable {name!r}")
        try:
            out[name] = states.index(state)
        except ValueError:
            raise EvidenceError(
                f"evidence {name}={state!r}: unknown state; {name!r} has states {list(states)}"
            ) from None
    return out


def _reduce(factor: WorkFactor, ev: Mapping[str, int]) -> WorkFactor:
    scope, table = factor
    if not any(v in ev for v in scope):
        return factor
    index = tuple(ev[v] if v in ev else slice(None) for v in scope)
    return tuple(v for v in scope if v not in ev), table[index]


def _relevant_factors(
    g: ChainGraph, lwf: _LWF, targets: Sequence[str], ev: Mapping[str, int]
) -> list[WorkFactor]:
    # Components that are neither queried, observed, nor ancestors of those sum to one: drop them.
    stack = [lwf.component_of[v] for v in (*targets, *ev)]
    needed: set[int] = set()
    while stack:
        c = stack.pop()
        if c in needed:
            continue
        needed.add(c)
        stack.extend(lwf.component_parents[c])
    return [_reduce(f, ev) for c, f in lwf.factors if c in needed]


def _joint(g, variables, ev, max_factor_size) -> tuple[np.ndarray, float]:
    lwf = lwf_factorisation(g, max_factor_size=max_factor_size)
    cards = {v: len(s) for v, s in g.state_map.items()}
    factors = _relevant_factors(g, lwf, variables, ev)
    free = [v for v in variables if v not in ev]
    table, log_scale = eliminate(factors, free, cards, max_factor_size=max_factor_size)
    total = table.sum()
    if not total > 0:
        if ev:
            prior, _ = eliminate(_relevant_factors(g, lwf, list(ev), {}), [], cards, max_factor_size=max_factor_size)
        if not ev or not float(prior) > 0:
            raise ModelError(
                "the model's factors have total weight zero (the potentials of a chain component "
                "multiply to zero for every configuration), so it defines no distribution"
            )
        raise EvidenceError(f"evidence {_labels(g, ev)} has probability zero under the model")
    return table / total, log_scale + float(np.log(total))


def _labels(g: ChainGraph, ev: Mapping[str, int]) -> dict:
    return {v: g.states(v)[i] for v, i in ev.items()}


def exact_marginals(
    g: ChainGraph,
    evidence: Mapping[str, Hashable] | None = None,
    *,
    variables: Sequence[str] | None = None,
    max_factor_size: int = DEFAULT_MAX_FACTOR_SIZE,
) -> dict[str, np.ndarray]:
    """Posterior marginal of every variable (or of ``variables``) given ``evidence``.

    Parameters
    ----------
    g : ChainGraph
    evidence : dict, optional
        ``{variable: state label}``.
    variables : sequence of str, optional
        The variables to return; all by default. Observed ones get a one-hot vector.
    max_factor_size : int
        Largest intermediate factor (entries) allowed before [`InferenceError`][chainsearch.InferenceError].

    Returns
    -------
    dict
        ``{name: ndarray over the variable's states}``, each summing to 1.

    Raises
    ------
    EvidenceError
        Unknown variables or states, or evidence of probability zero.
    InferenceError
        If the elimination would build a factor larger than ``max_factor_size``.

    Examples
    --------
    >>> import chainsearch as cs
    >>> g = cs.ChainGraph()
    >>> g.add_variable("rain", ["no", "yes"])
    >>> g.add_variable("wet", ["no", "yes"])
    >>> g.add_cpd("rain", table=[0.8, 0.2])
    <CPD P(rain) shape=(2,)>
    >>> g.add_cpd("wet", parents=["rain"], table=[[0.9, 0.1], [0.2, 0.8]])
    <CPD P(wet | rain) shape=(2, 2)>
    >>> cs.exact_marginals(g, evidence={"wet": "yes"})["rain"].round(4)
    array([0.3333, 0.6667])
    """
    ev = check_evidence(g, evidence)
    names = g.variables if variables is None else name_list(variables, "variables", EvidenceError,
                                                              known=dict.fromkeys(g.variables))
    _joint(g, [], ev, max_factor_size)  # raises once on impossible evidence or an empty model
    free = [v for v in names if v not in ev]
    if len(free) > 2:
        lwf = lwf_factorisation(g, max_factor_size=max_factor_size)
        cards = {v: len(s) for v, s in g.state_map.items()}
        marg = all_marginals(_relevant_factors(g, lwf, free, ev), cards, max_factor_size=max_factor_size)
    else:
        marg = {v: _joint(g, [v], ev, max_factor_size)[0] for v in free}
    out = {}
    for v in names:
        if v in ev:
            m = np.zeros(g.cardinality(v))
            m[ev[v]] = 1.0
        else:
            m = marg[v]
        out[v] = m
    return out


def exact_joint(
    g: ChainGraph,
    variables: Sequence[str],
    evidence: Mapping[str, Hashable] | None = None,
    *,
    max_factor_size: int = DEFAULT_MAX_FACTOR_SIZE,
) -> np.ndarray:
    """The posterior joint of ``variables`` given ``evidence``, axes in the order given.

    Parameters
    ----------
    g : ChainGraph
        The model.
    variables : sequence of str
        The query set; observed variables among them keep an axis, one-hot on the observed state.
    evidence : dict, optional
        ``{variable: state label}``.
    max_factor_size : int
        Largest intermediate factor (entries) allowed before [`InferenceError`][chainsearch.InferenceError].

    Returns
    -------
    ndarray
        Shape ``(card of variables[0], card of variables[1], ...)``, summing to 1.

    Raises
    ------
    EvidenceError
        Unknown or repeated variables, unknown states, or evidence of probability zero.
    InferenceError
        If the elimination would build a factor larger than ``max_factor_size``.

    Examples
    --------
    >>> import chainsearch as cs
    >>> g = cs.ChainGraph()
    >>> g.add_variable("rain", ["no", "yes"]); g.add_variable("wet", ["no", "yes"])
    >>> g.add_cpd("rain", table=[0.8, 0.2])
    <CPD P(rain) shape=(2,)>
    >>> g.add_cpd("wet", parents=["rain"], table=[[0.9, 0.1], [0.2, 0.8]])
    <CPD P(wet | rain) shape=(2, 2)>
    >>> cs.exact_joint(g, ["rain", "wet"]).round(2)
    array([[0.72, 0.08],
           [0.04, 0.16]])
    """
    ev = check_evidence(g, evidence)
    variables = name_list(variables, "variables", EvidenceError, known=dict.fromkeys(g.variables))
    free = [v for v in variables if v not in ev]
    table, _ = _joint(g, free, ev, max_factor_size)
    shape = [g.cardinality(v) for v in variables]
    full = np.zeros(shape)
    index = tuple(ev[v] if v in ev else slice(None) for v in variables)
    full[index] = table
    return full


def log_probability_of_evidence(
    g: ChainGraph,
    evidence: Mapping[str, Hashable],
    *,
    max_factor_size: int = DEFAULT_MAX_FACTOR_SIZE,
) -> float:
    """``log p(evidence)`` under the LWF joint (0.0 for empty evidence).

    Parameters
    ----------
    g : ChainGraph
        The model.
    evidence : dict
        ``{variable: state label}``.
    max_factor_size : int
        Largest intermediate factor (entries) allowed before [`InferenceError`][chainsearch.InferenceError].

    Returns
    -------
    float
        The log probability; ``-inf`` for impossible evidence rather than an error.

    Raises
    ------
    EvidenceError
        Unknown variables or states.
    InferenceError
        If the elimination would build a factor larger than ``max_factor_size``.

    Examples
    --------
    >>> import chainsearch as cs
    >>> g = cs.ChainGraph()
    >>> g.add_variable("rain", ["no", "yes"]); g.add_variable("wet", ["no", "yes"])
    >>> g.add_cpd("rain", table=[0.8, 0.2])
    <CPD P(rain) shape=(2,)>
    >>> g.add_cpd("wet", parents=["rain"], table=[[0.9, 0.1], [0.2, 0.8]])
    <CPD P(wet | rain) shape=(2, 2)>
    >>> round(cs.log_probability_of_evidence(g, {"wet": "yes"}), 4)
    -1.4271
    """
    ev = check_evidence(g, evidence)
    if not ev:
        return 0.0
    lwf = lwf_factorisation(g, max_factor_size=max_factor_size)
    cards = {v: len(s) for v, s in g.state_map.items()}
    # Constant normalisers were dropped from the factors: compare with the same product unobserved.
    num_f = _relevant_factors(g, lwf, [], ev)
    den_f = _relevant_factors(g, lwf, list(ev), {})
    num, ls_num = eliminate(num_f, [], cards, max_factor_size=max_factor_size)
    den, ls_den = eliminate(den_f, [], cards, max_factor_size=max_factor_size)
    if not float(num) > 0:
        return float("-inf")
    return float(np.log(num) + ls_num - np.log(den) - ls_den)


def probability_of_evidence(
    g: ChainGraph,
    evidence: Mapping[str, Hashable],
    *,
    max_factor_size: int = DEFAULT_MAX_FACTOR_SIZE,
) -> float:
    """``p(evidence)`` under the LWF joint; see
    [`log_probability_of_evidence`][chainsearch.log_probability_of_evidence].

    Parameters
    ----------
    g : ChainGraph
        The model.
    evidence : dict
        ``{variable: state label}``.
    max_factor_size : int
        Largest intermediate factor (entries) allowed before [`InferenceError`][chainsearch.InferenceError].

    Returns
    -------
    float
        The probability (0.0 for impossible evidence, 1.0 for none).

    Raises
    ------
    EvidenceError
        Unknown variables or states.
    InferenceError
        If the elimination would build a factor larger than ``max_factor_size``.

    Examples
    --------
    >>> import chainsearch as cs
    >>> g = cs.ChainGraph()
    >>> g.add_variable("rain", ["no", "yes"]); g.add_variable("wet", ["no", "yes"])
    >>> g.add_cpd("rain", table=[0.8, 0.2])
    <CPD P(rain) shape=(2,)>
    >>> g.add_cpd("wet", parents=["rain"], table=[[0.9, 0.1], [0.2, 0.8]])
    <CPD P(wet | rain) shape=(2, 2)>
    >>> round(cs.probability_of_evidence(g, {"wet": "yes"}), 3)     # 0.8 x 0.1 + 0.2 x 0.8
    0.24
    """
    return float(np.exp(log_probability_of_evidence(g, evidence, max_factor_size=max_factor_size)))
