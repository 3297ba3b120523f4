"""The node map's multigraph answers as networkx's MultiGraph does, in the same order."""

import networkx as nx
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import chainsearch as cs
import chainsearch.maps.nodemap as nodemap
from chainsearch.maps._multigraph import Multigraph
from chainsearch.world.sensors import true_grid

# an operation: (kind, a, b, which) on nodes 0..5; ``which`` picks one of the existing keys
ops = st.lists(st.tuples(st.sampled_from(["add", "add", "add", "remove_edge", "remove_node"]),
                         st.integers(0, 5), st.integers(0, 5), st.integers(0, 3)), max_size=60)


def _state(g):
    edges = [(u, v, k, d["w"]) for u, v, k, d in g.edges(keys=True, data=True)]
    at = {n: [(u, v, k, d["w"]) for u, v, k, d in g.edges(n, keys=True, data=True)] for n in g.nodes}
    return (list(g.nodes), edges, at, {n: g.degree(n) for n in g.nodes},
            {(a, b): g.number_of_edges(a, b) for a in range(6) for b in range(6)},
            {(a, b, k): g.has_edge(a, b, k) for a in range(6) for b in range(6) for k in range(4)},
            [g.has_node(n) for n in range(6)])


@settings(max_examples=300, deadline=None)
@given(ops)
def test_every_answer_and_its_order_is_networkxs(sequence):
    ours, theirs = Multigraph(), nx.MultiGraph()
    for i, (kind, a, b, which) in enumerate(sequence):
        if kind == "add":
            assert ours.add_edge(a, b, w=i) == theirs.add_edge(a, b, w=i)
        elif kind == "remove_edge":
            keys = sorted(theirs[a][b]) if theirs.has_edge(a, b) else []
            if keys:
                k = keys[which % len(keys)]
                ours.remove_edge(a, b, k)
                theirs.remove_edge(a, b, k)
        elif a in theirs:
            ours.remove_node(a)
            theirs.remove_node(a)
        assert _state(ours) == _state(theirs)


def test_missing_parts_raise_key_error_and_change_nothing():
    g = Multigraph()
    g.add_edge(1, 2, w=0)
    for call in (lambda: g.remove_edge(1, 2, 5), lambda: g.remove_edge(1, 3, 0), lambda: g.remove_node(7),
                 lambda: g.degree(7)):
        with pytest.raises(KeyError):
            call()
    assert [(u, v, k) for u, v, k, _ in g.edges(keys=True, data=True)] == [(1, 2, 0)]
    with pytest.raises(ValueError, match="keys=True, data=True"):
        list(g.edges(keys=False, data=True))


def _as_lists(nm):
    return (list(nm.nodes(data=True)),
            [(u, v, d["length"], d["polyline"].tobytes()) for u, v, d in nm.edges(data=True)])


@pytest.mark.parametrize("name", ["eval-s3-04", "eval-floor-02"])
def test_a_node_map_is_the_same_traced_into_networkx(monkeypatch, name):
    grid = true_grid(cs.datasets.house(name))
    ours = _as_lists(nodemap.build_node_map(grid, robot_radius=0.2, waypoint_spacing=1.5))
    monkeypatch.setattr(nodemap, "Multigraph", nx.MultiGraph)
    theirs = _as_lists(nodemap.build_node_map(grid, robot_radius=0.2, waypoint_spacing=1.5))
    assert ours == theirs


@settings(max_examples=100, deadline=None)
@given(st.lists(st.tuples(st.integers(-50, 50), st.integers(-50, 50)), min_size=1, max_size=40), st.booleans())
def test_cumulative_lengths_are_numpys_to_the_bit(points, reverse):
    pts = np.array(points, dtype=np.float64) * 0.37
    pts = pts[::-1] if reverse else pts
    ref = np.concatenate([[0.0], np.cumsum(np.sqrt((np.diff(pts, axis=0) ** 2).sum(axis=1)))])
    assert nodemap._cumulative(pts).tobytes() == ref.tobytes()
