"""The compiler's layout: merged pairwise factors and the greedy colouring."""

from __future__ import annotations

import networkx as nx
import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

import chainsearch as cs
from chainsearch.inference.compile import compile_model
from chainsearch.inference.layout import _greedy_colouring


@settings(max_examples=60, deadline=None)
@given(n=st.integers(3, 30), data=st.data())
def test_the_colouring_is_networkx_largest_first_greedy_colouring(n, data):
    pairs = data.draw(st.lists(st.tuples(st.integers(0, n - 1), st.integers(0, n - 1)).filter(lambda p: p[0] != p[1]),
                               max_size=3 * n))
    triples = data.draw(st.lists(st.lists(st.integers(0, n - 1), min_size=3, max_size=3, unique=True), max_size=3))
    scopes = [tuple(sorted(t)) for t in triples]
    ours = _greedy_colouring(n, np.array(pairs, dtype=np.int64).reshape(-1, 2), scopes)
    graph = nx.Graph()
    graph.add_nodes_from(range(n))
    graph.add_edges_from(pairs)
    for t in scopes:
        graph.add_edges_from((a, b) for i, a in enumerate(t) for b in t[i + 1:])
    theirs = nx.greedy_color(graph, strategy="largest_first")
    assert [c.tolist() for c in ours] == [sorted(k for k, c in theirs.items() if c == col)
                                          for col in range(max(theirs.values()) + 1)]
    for members in ours:  # each colour class is an independent set
        assert not any(graph.has_edge(a, b) for a in members for b in members if a < b)


def test_potentials_on_one_pair_merge_into_their_product_whatever_their_order():
    rng = np.random.default_rng(0)
    t1, t2, u = rng.gamma(1.0, size=(3, 2)) + 0.1, rng.gamma(1.0, size=(2, 3)) + 0.1, rng.gamma(1.0, size=3) + 0.1
    split, merged = cs.ChainGraph(), cs.ChainGraph()
    for g in (split, merged):
        g.add_variable("a", [0, 1, 2])
        g.add_variable("b", [0, 1])
        g.add_variable("c", [0, 1])
        g.add_potential(["b", "c"], [[1.0, 2.0], [3.0, 1.0]])
    split.add_potential(["a", "b"], t1)
    split.add_potential(["b", "a"], t2)  # the same scope, the other way round
    split.add_potential(["a"], u)
    merged.add_potential(["a", "b"], t1 * t2.T)
    merged.add_potential(["a"], u)
    x, y = compile_model(split), compile_model(merged)
    for name in ("unary", "pair_log_tables", "pair_tables"):
        np.testing.assert_allclose(getattr(x, name), getattr(y, name), rtol=1e-12)
    for name in ("pair_ptr", "pair_var", "pair_off"):
        np.testing.assert_array_equal(getattr(x, name), getattr(y, name))
    assert [c.tolist() for c in x.colours] == [c.tolist() for c in y.colours]
