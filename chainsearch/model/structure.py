"""Graph structure of a chain graph under construction: chain components kept by union-find,
and semi-directed reachability, which the cycle checks of ``ChainGraph`` use."""

from __future__ import annotations

from collections.abc import Iterable

import networkx as nx

__all__ = ["Components", "semi_directed_path"]


class Components:
    """Union-find over variables for the undirected (chain) components, with member lists."""

    def __init__(self) -> None:
        self.parent: dict[str, str] = {}
        self.members: dict[str, list[str]] = {}
        self.emits: set[str] = set()  # roots of components with a directed edge leaving a member

    def copy(self) -> "Components":
        new = Components()
        new.parent = dict(self.parent)
        new.members = {k: list(v) for k, v in self.members.items()}
        new.emits = set(self.emits)
        return new

    def add(self, v: str) -> None:
        self.parent[v] = v
        self.members[v] = [v]

    def find(self, v: str) -> str:
        root = v
        while self.parent[root] != root:
            root = self.parent[root]
        while self.parent[v] != root:  # path compression
            self.parent[v], v = root, self.parent[v]
        return root

    def union(self, a: str, b: str) -> None:
        ra, rb = self.find(a), self.find(b)
        if ra == rb:
            return
        if len(self.members[ra]) < len(self.members[rb]):
            ra, rb = rb, ra
        self.parent[rb] = ra
        self.members[ra].extend(self.members.pop(rb))
        if rb in self.emits:
            self.emits.discard(rb)
            self.emits.add(ra)


def semi_directed_path(graph: nx.DiGraph, start: Iterable[str], targets: set[str], *, need_directed: bool):
    """Search ``graph`` (a chain graph's arcs: an undirected edge is two arcs marked ``undirected``)
    from ``start`` along directed edges forward and undirected edges both ways.

    Returns a path (list of names) to a target, or None. With ``need_directed`` the path must
    contain at least one directed edge.
    """
    # state: (variable, used_directed)
    start = list(start)
    prev: dict[tuple[str, bool], tuple[str, bool] | None] = {(s, False): None for s in start}
    stack = list(prev)
    while stack:
        node = stack.pop()
        v, used = node
        if v in targets and (used or not need_directed) and prev[node] is not None:
            path = []
            cur: tuple[str, bool] | None = node
            while cur is not None:
                path.append(cur[0])
                cur = prev[cur]
            return path[::-1]
        for w, data in graph.succ[v].items():
            nxt = (w, used or not data["undirected"])
            if nxt not in prev:
                prev[nxt] = node
                stack.append(nxt)
    return None
