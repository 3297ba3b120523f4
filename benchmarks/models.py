"""Synthetic models shared by the benchmark scripts (and their tests)."""

from __future__ import annotations

import numpy as np

import chainsearch as cs


def _viewpoint_variables(n_nodes: int, per_node: int, k: int) -> tuple[cs.ChainGraph, list[list[str]]]:
    """A model with ``k``-state variables ``V<node>_<heading>``, and their names by node."""
    g = cs.ChainGraph()
    names = [[f"V{n}_{j}" for j in range(per_node)] for n in range(n_nodes)]
    for row in names:
        for v in row:
            g.add_variable(v, list(range(k)))
    return g, names


def viewpoint_chain(n_nodes: int = 10, per_node: int = 8, k: int = 7, coupling: float = 0.3, seed: int = 0) -> cs.ChainGraph:
    """``n_nodes * per_node`` room variables of ``k`` states along a chain of nodes.

    Every viewpoint is linked to every other viewpoint of its own node and of the neighbouring
    nodes, by random positive potentials ``exp(coupling * N(0, 1))``.
    """
    rng = np.random.default_rng(seed)
    g, names = _viewpoint_variables(n_nodes, per_node, k)
    for n in range(n_nodes):
        for a in range(per_node):
            for b in range(a + 1, per_node):
                g.add_potential([names[n][a], names[n][b]], np.exp(coupling * rng.normal(size=(k, k))))
        if n + 1 < n_nodes:
            for a in range(per_node):
                for b in range(per_node):
                    g.add_potential([names[n][a], names[n + 1][b]], np.exp(coupling * rng.normal(size=(k, k))))
    return g


def search_shape_model(
    n_nodes: int = 60, n_vp: int = 8, n_rooms: int = 7, n_cat: int = 40, *, coupling: float = 0.01, seed: int = 0
):
    """The search model's shape, written in the declarative DSL.

    A random connected node graph (a spanning tree and ``n_nodes // 6`` extra edges), ``n_vp``
    viewpoints per node linked to all viewpoints of their own and of connected nodes by the
    ratio potential ``P(Vi, Vj) / (P(Vi) P(Vj))`` of a joint ``coupling * diag(prior) + prior prior^T``,
    a room prior, ``E[c, v]`` with random ``P(E | V)`` and ``O[c, v]`` with 5% / 1% errors.

    Returns
    -------
    model : ChainGraph
    viewpoints : list of str
    evidence_for : callable
        ``evidence_for(fraction, seed)`` observes every category at that fraction of viewpoints.
    """
    rng = np.random.default_rng(seed)
    edges = [(i, int(rng.integers(0, i))) for i in range(1, n_nodes)]
    for _ in range(n_nodes // 6):
        a, b = rng.choice(n_nodes, 2, replace=False)
        edges.append((int(a), int(b)))
    vps = [f"{n}_{j}" for n in range(n_nodes) for j in range(n_vp)]
    links = [[f"{n}_{a}", f"{n}_{b}"] for n in range(n_nodes) for a in range(n_vp) for b in range(a + 1, n_vp)]
    links += [[f"{a}_{i}", f"{b}_{j}"] for a, b in edges for i in range(n_vp) for j in range(n_vp)]
    prior = rng.dirichlet(np.ones(n_rooms) * 5)
    pair = np.diag(prior) * coupling + np.outer(prior, prior)
    pair /= pair.sum()
    ratio = pair / np.outer(pair.sum(1), pair.sum(0))
    pe = rng.beta(0.3, 3.0, size=(n_rooms, n_cat))
    tables = {"prior": prior, "ratio": ratio, "detection": [[0.99, 0.01], [0.05, 0.95]]}
    for c in range(n_cat):
        tables[f"E|V[{c}]"] = np.stack([1 - pe[:, c], pe[:, c]], axis=1)
    doc = {
        "tables": tables,
        "index": {"v": vps, "c": list(range(n_cat)), "link": links, "rooms": list(range(n_rooms))},
        "variables": [
            {"name": "V[{v}]", "for": {"v": "v"}, "states": "@rooms"},
            {"name": "E[{c},{v}]", "for": {"c": "c", "v": "v"}, "states": [0, 1]},
            {"name": "O[{c},{v}]", "for": {"c": "c", "v": "v"}, "states": [0, 1]},
        ],
        "potentials": [
            {"variables": ["V[{v}]"], "for": {"v": "v"}, "table": "@prior"},
            {"variables": ["V[{a}]", "V[{b}]"], "for": {"a,b": "link"}, "table": "@ratio"},
        ],
        "cpds": [
            {"child": "E[{c},{v}]", "parents": ["V[{v}]"], "for": {"c": "c", "v": "v"}, "table": "@E|V[{c}]"},
            {"child": "O[{c},{v}]", "parents": ["E[{c},{v}]"], "for": {"c": "c", "v": "v"}, "table": "@detection"},
        ],
    }
    g = cs.build_model(doc)

    def evidence_for(fraction: float = 0.2, seed: int = 1) -> dict:
        r = np.random.default_rng(seed)
        seen = r.choice(len(vps), size=int(round(fraction * len(vps))), replace=False)
        return {f"O[{c},{vps[i]}]": int(r.random() < 0.05) for i in seen for c in range(n_cat)}

    return g, vps, evidence_for


def viewpoint_instance(seed: int = 0, n_nodes: int = 60, per_node: int = 8, k: int = 16):
    """A search-path instance: ``n_nodes * per_node`` viewpoints in a 22 m x 14.5 m house.

    Times follow the paper's motion model (1 m/s, 45 deg/s); each viewpoint's neighbours are its
    ``k`` quickest; values are small everywhere with ten valuable viewpoints.
    """
    rng = np.random.default_rng(seed)
    xy = rng.random((n_nodes, 2)) * np.array([22.0, 14.5])
    node = np.repeat(np.arange(n_nodes), per_node)
    yaw = np.tile(np.arange(per_node) * 2 * np.pi / per_node, n_nodes)
    p = xy[node]
    dist = np.linalg.norm(p[:, None] - p[None], axis=-1)
    dyaw = np.abs((yaw[:, None] - yaw[None] + np.pi) % (2 * np.pi) - np.pi)
    times = dist / 1.0 + dyaw / (np.pi / 4)
    np.fill_diagonal(times, 0)
    neighbours = [np.argsort(times[i], kind="stable")[1 : k + 1] for i in range(len(times))]
    values = rng.random(len(times)) ** 4 * 0.2
    hot = rng.choice(len(times), 10, replace=False)
    values[hot] += rng.random(10)
    return values, times, neighbours


def dense_viewpoints(n_nodes: int = 10, per_node: int = 8, k: int = 7, *, sparse: bool = False, coupling: float = 0.3,
                     seed: int = 0) -> cs.ChainGraph:
    """The dense viewpoint model of the sampler benchmark: ``n_nodes * per_node`` variables of ``k``
    states with unary potentials ``exp(N(0, 1))``; every two viewpoints of one node and every two of
    consecutive nodes linked by ``exp(coupling * N(0, 1))`` (856 links for 10 x 8), or, ``sparse``,
    only viewpoint ``j`` of node ``n`` to viewpoint ``j`` of node ``n + 1``."""
    rng = np.random.default_rng(seed)
    g, names = _viewpoint_variables(n_nodes, per_node, k)
    for row in names:
        for v in row:
            g.add_potential([v], np.exp(rng.normal(size=k)))
    for n in range(n_nodes):
        if not sparse:
            for a in range(per_node):
                for b in range(a + 1, per_node):
                    g.add_potential([names[n][a], names[n][b]], np.exp(coupling * rng.normal(size=(k, k))))
        if n + 1 < n_nodes:
            for a in range(per_node):
                for b in (range(per_node) if not sparse else (a,)):
                    g.add_potential([names[n][a], names[n + 1][b]], np.exp(coupling * rng.normal(size=(k, k))))
    return g


def lattice(rows: int = 8, cols: int = 10, k: int = 7, *, coupling: float = 0.3, seed: int = 0) -> cs.ChainGraph:
    """A ``rows x cols`` grid of ``k``-state variables, unary ``exp(N(0, 1))``, neighbours linked by
    ``exp(coupling * N(0, 1))``."""
    rng = np.random.default_rng(seed)
    g = cs.ChainGraph()
    for r in range(rows):
        for c in range(cols):
            g.add_variable(f"x{r}_{c}", list(range(k)))
    for r in range(rows):
        for c in range(cols):
            g.add_potential([f"x{r}_{c}"], np.exp(rng.normal(size=k)))
            if c + 1 < cols:
                g.add_potential([f"x{r}_{c}", f"x{r}_{c + 1}"], np.exp(coupling * rng.normal(size=(k, k))))
            if r + 1 < rows:
                g.add_potential([f"x{r}_{c}", f"x{r + 1}_{c}"], np.exp(coupling * rng.normal(size=(k, k))))
    return g
