"""The multigraph the node map traces its skeleton into, merges and prunes: the part of
`networkx.MultiGraph` those steps use, on the same dictionaries.

Tracing a floor's skeleton makes a few thousand edges and the pruning walks them again and again,
asking each end's degree; networkx answers through its views, some 15 microseconds a question.
`Multigraph` keeps networkx's own layout (an adjacency dict of neighbour dicts of key dicts
of data dicts, filled and emptied by the same operations in the same order), so every iteration
visits nodes, neighbours and keys in networkx's order and the node map is the same node for node,
edge for edge; it only answers without the views. ``tests/maps/test_multigraph.py`` runs random
sequences of these operations on both and compares every answer.
"""

from __future__ import annotations

from collections.abc import Hashable, Iterator

__all__ = ["Multigraph"]


class Multigraph:
    """An undirected multigraph with networkx's ``MultiGraph`` semantics for the calls it has.

    Nodes exist while they have an edge or until removed (there is no ``add_node``); each edge
    has an integer key (the first unused from the number of edges between its ends, as
    networkx's ``new_edge_key``) and a data dict. A self-loop counts twice in `degree`.

    Examples
    --------
    >>> g = Multigraph()
    >>> g.add_edge(1, 2, length=3.0), g.add_edge(1, 2, length=4.0), g.add_edge(2, 2, length=1.0)
    (0, 1, 0)
    >>> g.degree(1), g.degree(2), g.number_of_edges(1, 2)
    (2, 4, 2)
    >>> [(u, v, k, d["length"]) for u, v, k, d in g.edges(keys=True, data=True)]
    [(1, 2, 0, 3.0), (1, 2, 1, 4.0), (2, 2, 0, 1.0)]
    >>> g.remove_node(1); list(g.nodes), g.degree(2)
    ([2], 2)
    """

    __slots__ = ("_adj",)

    def __init__(self) -> None:
        self._adj: dict[Hashable, dict[Hashable, dict[int, dict]]] = {}

    @property
    def nodes(self) -> dict:
        """The nodes, in the order they came (iterate it; do not change it)."""
        return self._adj

    def has_node(self, n) -> bool:
        return n in self._adj

    def add_edge(self, u, v, **attr) -> int:
        """A new edge ``u``-``v`` with data ``attr``; returns its key."""
        adj = self._adj
        if u not in adj:
            adj[u] = {}
        if v not in adj:
            adj[v] = {}
        keydict = adj[u].get(v)
        if keydict is None:
            keydict = {0: dict(attr)}
            adj[u][v] = keydict
            adj[v][u] = keydict
            return 0
        key = len(keydict)
        while key in keydict:
            key += 1
        keydict[key] = dict(attr)
        return key

    def remove_edge(self, u, v, key: int) -> None:
        """Remove the edge ``u``-``v`` of ``key`` (KeyError when there is none)."""
        adj = self._adj
        d = adj[u][v]
        del d[key]
        if not d:
            del adj[u][v]
            if u != v:
                del adj[v][u]

    def remove_node(self, n) -> None:
        """Remove ``n`` and its edges (KeyError when there is none)."""
        adj = self._adj
        for u in list(adj[n]):
            del adj[u][n]
        del adj[n]

    def has_edge(self, u, v, key: int) -> bool:
        nbrs = self._adj.get(u)
        return nbrs is not None and v in nbrs and key in nbrs[v]

    def number_of_edges(self, u, v) -> int:
        """The edges between ``u`` and ``v`` (0 if either is not a node)."""
        nbrs = self._adj.get(u)
        return len(nbrs[v]) if nbrs is not None and v in nbrs else 0

    def degree(self, n) -> int:
        """The edges at ``n``, a self-loop twice (KeyError when ``n`` is not a node)."""
        nbrs = self._adj[n]
        deg = 0
        for keys in nbrs.values():
            deg += len(keys)
        return deg + len(nbrs[n]) if n in nbrs else deg

    def edges(self, nbunch=None, *, keys: bool, data: bool) -> Iterator[tuple]:
        """``(u, v, key, data)`` for every edge (each once), or for the edges at node ``nbunch``,
        in networkx's order; ``keys`` and ``data`` must be True (the only form the node map uses)."""
        if not (keys and data):
            raise ValueError("Multigraph.edges: only keys=True, data=True")
        items = self._adj.items() if nbunch is None else ((nbunch, self._adj[nbunch]),)
        seen: set = set()
        for n, nbrs in items:
            for nbr, kd in nbrs.items():
                if nbr not in seen:
                    for k, dd in kd.items():
                        yield n, nbr, k, dd
            seen.add(n)
