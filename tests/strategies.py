"""Random chain graphs for property tests, and a brute-force LWF joint to check against."""

from __future__ import annotations

import itertools

import numpy as np
from hypothesis import strategies as st

import chainsearch as cs


@st.composite
def chain_graphs(draw, max_variables: int = 7, max_states: int = 4, zeros: bool = False) -> cs.ChainGraph:
    """A random valid chain graph: components in topological order, potentials inside them,
    CPDs from variables of earlier components (also into multi-variable components)."""
    n = draw(st.integers(2, max_variables))
    cards = draw(st.lists(st.integers(2, max_states), min_size=n, max_size=n))
    comp = draw(st.lists(st.integers(0, n - 1), min_size=n, max_size=n))
    # renumber components in order of first appearance so variable order is topological
    relabel = {c: i for i, c in enumerate(dict.fromkeys(comp))}
    comp = [relabel[c] for c in comp]
    order = sorted(range(n), key=lambda i: comp[i])
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    g = cs.ChainGraph()
    names = [f"x{i}" for i in range(n)]
    for i in order:
        g.add_variable(names[i], [f"s{k}" for k in range(cards[i])])

    def table(shape):
        t = rng.gamma(1.0, size=shape) + 0.05
        if zeros:
            t = t * (rng.random(shape) > 0.2)
            t.flat[rng.integers(t.size)] = 1.0
        return t

    for c in sorted(set(comp)):
        members = [i for i in order if comp[i] == c]
        for a, b in zip(members, members[1:]):  # a spanning path, then extras
            g.add_potential([names[a], names[b]], table((cards[a], cards[b])))
        if len(members) >= 3 and draw(st.booleans()):
            tri = members[:3]
            g.add_potential([names[i] for i in tri], table(tuple(cards[i] for i in tri)))
        if draw(st.booleans()):
            a = members[0]
            g.add_potential([names[a]], table((cards[a],)))
    for i in order:
        earlier = [j for j in order if comp[j] < comp[i]]
        if not earlier or not draw(st.booleans()):
            if comp.count(comp[i]) == 1 and draw(st.booleans()):
                t = rng.dirichlet(np.ones(cards[i]))
                g.add_cpd(names[i], [], t)
            continue
        k = draw(st.integers(1, min(2, len(earlier))))
        pa = [earlier[j] for j in sorted(rng.choice(len(earlier), size=k, replace=False))]
        shape = tuple(cards[j] for j in pa) + (cards[i],)
        t = rng.dirichlet(np.ones(cards[i]), size=shape[:-1])
        g.add_cpd(names[i], [names[j] for j in pa], t)
    return g


@st.composite
def evidence_for(draw, g: cs.ChainGraph, max_size: int = 3) -> dict:
    names = draw(st.lists(st.sampled_from(g.variables), max_size=max_size, unique=True))
    return {v: draw(st.sampled_from(g.states(v))) for v in names}


def brute_force_joint(g: cs.ChainGraph) -> np.ndarray:
    """The LWF joint over all variables (axes in ``g.variables`` order), by enumeration."""
    names = list(g.variables)
    axis = {v: i for i, v in enumerate(names)}
    shape = tuple(g.cardinality(v) for v in names)

    def expand(factor):
        t = factor.table
        src = [axis[v] for v in factor.variables]
        perm = np.argsort(src)
        t = np.transpose(t, perm)
        full_shape = [1] * len(names)
        for v in factor.variables:
            full_shape[axis[v]] = shape[axis[v]]
        return np.broadcast_to(t.reshape(full_shape), shape)

    joint = np.ones(shape)
    for comp in g.chain_components():
        prod = np.ones(shape)
        for f in g.factors():
            home = f.child if f.kind == "cpd" else f.variables[0]
            if home in comp:
                prod = prod * expand(f)
        comp_axes = tuple(axis[v] for v in comp)
        # Z depends only on the parents; summing the component's axes of the broadcast product
        # leaves it as a function of the other axes, constant in the non-parents.
        z = prod.sum(axis=comp_axes, keepdims=True)
        with np.errstate(invalid="ignore", divide="ignore"):  # Z = 0: a parent state the model rules out
            joint = joint * prod / z
    return joint


def brute_force_marginals(g: cs.ChainGraph, evidence: dict) -> tuple[dict, float]:
    joint = brute_force_joint(g)
    names = list(g.variables)
    index = tuple(
        g.states(v).index(evidence[v]) if v in evidence else slice(None) for v in names
    )
    mask = np.zeros_like(joint)
    mask[index] = 1.0
    cond = joint * mask
    p_e = cond.sum()
    out = {}
    for i, v in enumerate(names):
        m = cond.sum(axis=tuple(j for j in range(len(names)) if j != i))
        out[v] = m / p_e if p_e > 0 else m
    return out, float(p_e)
