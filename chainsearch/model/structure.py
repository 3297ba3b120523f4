"""Graph structure of a chain graph under construction: chain components kept by union-find,
and semi-directed reachability, which the cycle checks of ``ChainGraph`` use."""

from __future__ import annotations

import heapq
from collections.abc import Iterable

import networkx as nx

from chainsearch.exceptions import ModelError

__all__ = ["Components", "semi_directed_path", "components_of", "ordered_components", "cycle_through", "merge_path",
           "factor_edges", "component_parents"]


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


def components_of(names: Iterable[str], factors) -> Components:
    """The chain components of variables ``names`` under ``factors``: potentials join their
    variables, and a CPD marks its parents' components as emitting a directed edge."""
    comps = Components()
    for v in names:
        comps.add(v)
    for f in factors:
        if f.kind == "potential":
            vs = f.variables
            for b in vs[1:]:
                comps.union(vs[0], b)
    for f in factors:
        if f.kind == "cpd":
            for p in f.variables[:-1]:
                comps.emits.add(comps.find(p))
    return comps


def ordered_components(names, components: Components, factors) -> list[frozenset[str]]:
    """The chain components as frozensets, parents' components first (ties by first variable).

    Raises
    ------
    ModelError
        If the components form a directed cycle, naming them.
    """
    groups: dict[str, list[str]] = {}
    for v in names:
        groups.setdefault(components.find(v), []).append(v)
    comp_of = {v: r for r, vs in groups.items() for v in vs}
    rank = {r: k for k, r in enumerate(groups)}  # by first variable, in insertion order
    succ: dict[str, set[str]] = {r: set() for r in groups}
    indegree = dict.fromkeys(groups, 0)
    for f in factors:  # the directed edges are the CPDs' parent -> child edges
        if f.kind == "cpd":
            b = comp_of[f.child]
            for u in f.variables[:-1]:
                a = comp_of[u]
                if a != b and b not in succ[a]:
                    succ[a].add(b)
                    indegree[b] += 1
    # Kahn's algorithm, always taking the earliest ready component: deterministic order.
    ready = [rank[r] for r, k in indegree.items() if k == 0]
    heapq.heapify(ready)
    roots = list(groups)
    out: list[frozenset[str]] = []
    while ready:
        r = roots[heapq.heappop(ready)]
        out.append(frozenset(groups[r]))
        for b in succ[r]:
            indegree[b] -= 1
            if indegree[b] == 0:
                heapq.heappush(ready, rank[b])
    if len(out) < len(groups):
        dag = nx.DiGraph([(a, b) for a, bs in succ.items() for b in bs])
        cycle = nx.find_cycle(dag)
        raise ModelError(
            f"the chain components {[sorted(groups[a]) for a, _ in cycle]} form a directed cycle"
        )
    return out


def cycle_through(graph: nx.DiGraph, parent: str, child: str):
    """The semi-directed path from ``child`` back to ``parent`` that an edge ``parent -> child``
    would close into a cycle, or None."""
    if parent == child or not graph.succ[child]:
        return None  # nothing leaves the child, so no path leads back to the parent
    return semi_directed_path(graph, [child], {parent}, need_directed=False)


def merge_path(components: Components, graph: nx.DiGraph, variables):
    """The directed path between the chain components of ``variables`` that joining them by
    undirected edges would put inside one component, or None."""
    roots = {components.find(v) for v in variables}
    if len(roots) < 2 or not any(r in components.emits for r in roots):
        return None  # one component, or no directed edge leaves them: merging closes no cycle
    members: set[str] = set()
    for r in roots:
        members.update(components.members[r])
    return semi_directed_path(graph, sorted(members), members, need_directed=True)


def factor_edges(factors):
    """The graph's edges, factor by factor: a potential's pairs both ways, a CPD's parents to it."""
    for f in factors:
        vs = f.variables
        if f.kind == "cpd":
            for p in vs[:-1]:
                yield p, f.child, {"undirected": False}
        else:
            for i, a in enumerate(vs):
                for b in vs[i + 1 :]:
                    yield a, b, {"undirected": True}
                    yield b, a, {"undirected": True}


def component_parents(comp: set, positions, cpd_of, factors) -> tuple[str, ...]:
    """The tails of directed edges into the chain component ``comp`` from outside, in order."""
    out: dict[str, None] = {}
    for v in sorted(comp, key=positions.__getitem__):
        i = cpd_of.get(v)  # a variable's directed parents are its CPD's parents
        if i is not None:
            for p in factors[i].variables[:-1]:
                if p not in comp:
                    out[p] = None
    return tuple(out)
