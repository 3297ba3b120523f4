"""compile_pairwise: the compiled form of a pairwise model, made from arrays, equals
compile_model's of the same chain graph, array for array."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import chainsearch as cs
from chainsearch.inference.pairwise import compile_pairwise


def assert_same_compiled(a: cs.inference.CompiledModel, b: cs.inference.CompiledModel) -> None:
    """Every field equal (the absorbed posteriors are compared through their use)."""
    for f in dataclasses.fields(a):
        x, y = getattr(a, f.name), getattr(b, f.name)
        if f.name == "posteriors":
            continue
        if f.name == "colours":
            assert len(x) == len(y) and all(np.array_equal(p, q) for p, q in zip(x, y)), f.name
        elif isinstance(x, np.ndarray):
            assert x.dtype == y.dtype and np.array_equal(x, y), f.name
        else:
            assert x == y, f.name


def random_model(seed: int):
    """A random pairwise model, as arrays and as the chain graph they describe."""
    rng = np.random.default_rng(seed)
    K, c = int(rng.integers(1, 12)), int(rng.integers(2, 6))
    names = [f"x{i}" for i in range(K)]
    prior = rng.random(c) + 0.1
    pairs = rng.integers(0, K, size=(int(rng.integers(0, 3 * K + 1)), 2))
    pairs = pairs[pairs[:, 0] != pairs[:, 1]]  # repeated pairs stay: their logs add up
    tables = [rng.random((c, c)) + 0.1, rng.random((c, c)) + 0.1]
    which = rng.integers(0, 2, len(pairs))
    looked = np.flatnonzero(rng.random(K) < 0.4)
    look = rng.random((len(looked), c)) + 0.05
    L = int(rng.integers(0, K + 1))
    parents = rng.choice(K, L, replace=False)
    cpd = rng.random((c, 2))
    cpd /= cpd.sum(1, keepdims=True)
    leaves = [f"e{j}" for j in range(L)]
    g = cs.ChainGraph()
    for v in names:
        g.add_variable(v, list(range(c)))
    for v in leaves:
        g.add_variable(v, [0, 1])
    for v in names:
        g.add_potential([v], prior)
    for (a, b), w in zip(pairs, which):
        g.add_potential([names[a], names[b]], tables[w])
    for i, row in zip(looked, look):
        g.add_potential([names[i]], row)
    for v, p in zip(leaves, parents):
        g.add_cpd(v, parents=[names[p]], table=cpd)
    m = compile_pairwise(names, [c] * K, unary=[(np.arange(K), prior), (looked, look)], pairs=pairs,
                         pair_tables=tables, pair_table=which, leaves=leaves, leaf_parents=parents, leaf_cpds=cpd)
    return g, m, names + leaves


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1))
def test_the_arrays_give_what_compile_model_gives(seed):
    g, m, names = random_model(seed)
    assert_same_compiled(cs.inference.compile_model(g), m)
    # and so the same seed gives the same draws and marginals (the leaves' from their parents)
    a = cs.sample(g, n_samples=30, n_chains=2, burn_in=5, seed=seed)
    b = cs.sample(m, n_samples=30, n_chains=2, burn_in=5, seed=seed)
    np.testing.assert_array_equal(a.kept_draws, b.kept_draws)
    ma, mb = a.marginals(names), b.marginals(names)
    for v in names:
        np.testing.assert_array_equal(ma[v], mb[v])


def test_the_sampled_marginals_agree_with_exact_inference():
    g, m, names = random_model(11)
    exact = cs.exact_marginals(g, variables=names)
    r = cs.sample(m, n_samples=4000, n_chains=4, seed=0).marginals(names)
    for v in names:
        np.testing.assert_allclose(r[v], exact[v], atol=0.03)


@pytest.mark.parametrize("kwargs, message", [
    (dict(variables=["a", "a"], cards=[2, 2]), "distinct"),
    (dict(variables=["a", "b"], cards=[2, 0]), "cards"),
    (dict(variables=["a", "b"], cards=[2, 2], pairs=[(0, 0)], pair_tables=[np.ones((2, 2))]), "one variable twice"),
    (dict(variables=["a", "b"], cards=[2, 2], pairs=[(0, 2)], pair_tables=[np.ones((2, 2))]), "indices in 0..1"),
    (dict(variables=["a", "b"], cards=[2, 3], pairs=[(0, 1)], pair_tables=[np.ones((2, 2))]), "pair_tables"),
    (dict(variables=["a", "b"], cards=[2, 2], unary=[([0], np.array([1.0, -1.0]))]), "non-negative"),
    (dict(variables=["a", "b"], cards=[2, 2], unary=[([0, 1], np.ones((3, 2)))]), "one row per index"),
    (dict(variables=["a"], cards=[2], leaves=["e"], leaf_parents=[0], leaf_cpds=np.ones((2, 2))), "summing to one"),
    (dict(variables=["a"], cards=[2], leaves=["e"], leaf_parents=[], leaf_cpds=np.eye(2)), "one parent per leaf"),
])
def test_bad_arrays_are_refused_by_name(kwargs, message):
    with pytest.raises(cs.ModelError, match=message):
        compile_pairwise(**kwargs)


def test_a_compiled_model_takes_no_further_evidence():
    _, m, names = random_model(3)
    with pytest.raises(cs.EvidenceError, match="compiled model carries its evidence"):
        cs.sample(m, {names[0]: 0})
