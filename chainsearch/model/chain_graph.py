"""The chain-graph container: discrete variables, directed CPDs and undirected potentials.

A chain graph mixes directed edges (``parent -> child``, from CPDs) and undirected edges (between
the variables of one potential). Its *chain components* are the connected components of the
undirected edges; a valid chain graph has no cycle that contains a directed edge, so the
components form a DAG. The distribution is the LWF one:

    p(x) = prod over components tau of p(x_tau | x_pa(tau)),

where each ``p(x_tau | x_pa(tau))`` is the product of the component's potentials and of the CPDs
whose child lies in tau, normalised for every configuration of the component's parents.

Every ``add_*`` call is checked before anything changes: a rejected call raises
[`ModelError`][chainsearch.ModelError] and leaves the model exactly as it was.
"""

from __future__ import annotations

from collections.abc import Hashable, Iterable, Mapping, Sequence
from contextlib import contextmanager
from types import MappingProxyType
from typing import Any

import networkx as nx
import numpy as np

from chainsearch.exceptions import ModelError
from chainsearch.model.bulk import fill_many
from chainsearch.model.checks import as_table, check_states, describe_model, potential_counts, validate_factors
from chainsearch.model.factor import Factor
from chainsearch.model.structure import (Components, component_parents, components_of, cycle_through, factor_edges,
                                         merge_path, ordered_components)

__all__ = ["ChainGraph", "CPD_TOLERANCE"]

#: Largest allowed deviation from 1 of a CPD row sum.
CPD_TOLERANCE = 1e-9


class ChainGraph:
    """A discrete chain graph built from variables, CPDs and potentials.

    Examples
    --------
    >>> g = ChainGraph()
    >>> g.add_variable("rain", ["no", "yes"])
    >>> g.add_variable("wet", ["no", "yes"])
    >>> g.add_cpd("wet", parents=["rain"], table=[[0.9, 0.1], [0.2, 0.8]])
    <CPD P(wet | rain) shape=(2, 2)>
    >>> g.parents("wet")
    ('rain',)
    >>> g
    <ChainGraph: 2 variables, 1 CPD, 0 potentials, 2 chain components>
    """

    def __init__(self) -> None:
        self._states: dict[str, tuple[Hashable, ...]] = {}
        self._position: dict[str, int] = {}  # insertion index of each variable
        self._factors: list[Factor] = []
        self._cpd_of: dict[str, int] = {}
        self._nx = nx.DiGraph()
        self._lazy = False  # the graph is made from the factors on first use: see _graph
        self._components = Components()
        self._version = 0  # bumped on every change; caches key on it
        self._memo: dict[tuple[int, bool], tuple[Any, np.ndarray, bool]] | None = None  # see _bulk
        self._components_cache: tuple[int, list[frozenset[str]]] | None = None

    @property
    def _graph(self) -> nx.DiGraph:
        # A model filled in one pass (_add_many) makes its networkx graph on first use: inference
        # reads the factors, so the graph of a model built only to be sampled is never made.
        if self._lazy:
            g = nx.DiGraph()
            g.add_nodes_from((v, {"states": st}) for v, st in self._states.items())
            g.add_edges_from(factor_edges(self._factors))
            self._nx, self._lazy = g, False
        return self._nx

    @_graph.setter
    def _graph(self, g: nx.DiGraph) -> None:
        self._nx, self._lazy = g, False

    @contextmanager
    def _bulk(self):
        """Within this block, a table object passed again is not validated again.

        Builders that add thousands of factors sharing a few tables (the document builder's
        families) use it; the memo keeps the table objects alive, so their ids stay unique.
        """
        self._memo = {}
        try:
            yield self
        finally:
            self._memo = None

    def _table(self, table: Any, what: str, cpd: bool) -> tuple[np.ndarray, bool]:
        # Returns the validated array and, for a CPD, whether its last axis sums to 1.
        memo = self._memo
        if memo is not None:
            hit = memo.get((id(table), cpd))
            if hit is not None and hit[0] is table:
                return hit[1], hit[2]
        arr = as_table(table, what)
        rows_ok = cpd and arr.ndim > 0 and bool(np.all(np.abs(arr.sum(axis=-1) - 1.0) <= CPD_TOLERANCE))
        if memo is not None:
            memo[(id(table), cpd)] = (table, arr, rows_ok)
        return arr, rows_ok

    # ------------------------------------------------------------------ building
    def add_variable(self, name: str, states: Sequence[Hashable]) -> None:
        """Add a discrete variable.

        Parameters
        ----------
        name : str
            A new, non-empty variable name.
        states : sequence of hashable
            At least one state label, all distinct. The order fixes the table axes.

        Raises
        ------
        ModelError
            If the name is not a string, already used, or the states are empty or repeated.
        """
        if not isinstance(name, str) or not name:
            raise ModelError(f"variable name: expected a non-empty string, got {name!r}")
        if name in self._states:
            raise ModelError(f"variable {name!r}: the name is already used (states {list(self._states[name])})")
        states = check_states(name, states)
        self._states[name] = states
        self._position[name] = len(self._position)
        self._graph.add_node(name, states=states)
        self._components.add(name)
        self._version += 1

    def add_cpd(self, child: str, parents: Sequence[str] = (), table: Any = None) -> Factor:
        """Add the conditional table ``P(child | parents)``.

        Parameters
        ----------
        child : str
            A known variable that has no CPD yet.
        parents : sequence of str
            Known, distinct variables other than ``child``.
        table : array_like, shape ``(*parent_cards, child_card)``
            Finite, non-negative; the last axis sums to 1 (within ``CPD_TOLERANCE``).

        Returns
        -------
        Factor
            The CPD added (the model's own: ``remove_factors`` takes it).

        Raises
        ------
        ModelError
            On unknown variables, a second CPD for ``child``, a wrong shape, bad entries, rows
            that do not sum to 1, or edges that would close a (partially) directed cycle.
        """
        parents = self._check_names(parents, f"CPD of {child!r}: parents")
        self._check_names([child], "CPD child")
        if child in parents:
            raise ModelError(f"CPD of {child!r}: a variable cannot be its own parent (parents {list(parents)})")
        if child in self._cpd_of:
            raise ModelError(f"CPD of {child!r}: the variable already has a CPD {self._factors[self._cpd_of[child]]!r}")
        variables = (*parents, child)
        what = f"CPD P({child}{' | ' + ', '.join(parents) if parents else ''})"
        arr, rows_ok = self._table(table, what, True)
        arr = self._check_shape(arr, variables, what)
        if not rows_ok:  # find the first row that does not sum to 1, for the message
            sums = arr.sum(axis=-1)
            idx = tuple(int(i) for i in np.argwhere(np.abs(sums - 1.0) > CPD_TOLERANCE)[0])
            config = {p: self._states[p][i] for p, i in zip(parents, idx)}
            raise ModelError(
                f"{what}: expected every row (last axis) to sum to 1, got {float(sums[idx]):.12g}" + (f" for parents {config}" if config else "")
            )
        for p in parents:
            self._check_no_cycle_through(p, child)
        return self._commit(Factor("cpd", variables, arr, child))

    def add_potential(self, variables: Sequence[str], table: Any) -> Factor:
        """Add a non-negative undirected potential over ``variables``.

        The variables become pairwise linked by undirected edges and so join one chain
        component.

        Parameters
        ----------
        variables : sequence of str
            Known, distinct variables.
        table : array_like, shape ``(*cards)``
            Finite and non-negative, not all zero; its axes follow ``variables``.

        Returns
        -------
        Factor
            The potential added (the model's own: ``remove_factors`` takes it).

        Raises
        ------
        ModelError
            On unknown or repeated variables, a wrong shape, negative, NaN or infinite entries,
            an all-zero table, or variables tied by a directed path (which would put a
            directed edge inside a chain component).
        """
        variables = self._check_names(variables, "potential")
        if not variables:
            raise ModelError("potential: expected at least one variable, got none")
        what = f"potential phi({', '.join(variables)})"
        arr = self._check_shape(self._table(table, what, False)[0], variables, what)
        if not arr.any():
            raise ModelError(f"{what}: expected at least one positive entry, got an all-zero table")
        self._check_merge(variables, what)
        return self._commit(Factor("potential", variables, arr))

    def _add_many(
        self,
        variables: Sequence[tuple[str, Sequence[Hashable]]],
        potentials: Sequence[tuple[Sequence[str], Any]],
        cpds: Sequence[tuple[str, Sequence[str], Any]],
    ) -> None:
        """Fill an empty model in one pass: the same checks as the ``add_*`` calls, amortised.

        For builders of large models (the document builder). Tables are validated once per
        object. Raises [`ModelError`][chainsearch.ModelError] without naming the entry; callers that need the
        entry redo the build one call at a time. The model is left empty on error.
        """
        if self._states:
            raise ModelError("_add_many: the model must be empty")
        try:
            fill_many(self, variables, potentials, cpds)
        except ModelError:
            self.__init__()  # type: ignore[misc]
            raise

    def _commit(self, factor: Factor) -> Factor:
        # Only reached once every check has passed: the model changes here and nowhere else.
        self._factors.append(factor)
        if factor.kind == "cpd":
            self._cpd_of[factor.child] = len(self._factors) - 1  # type: ignore[index]
            for p in factor.parents:
                self._graph.add_edge(p, factor.child, undirected=False)
                self._components.emits.add(self._components.find(p))
        else:
            vs = factor.variables
            for i, a in enumerate(vs):
                for b in vs[i + 1 :]:
                    self._graph.add_edge(a, b, undirected=True)
                    self._graph.add_edge(b, a, undirected=True)
                    self._components.union(a, b)
        self._version += 1
        return factor

    # ------------------------------------------------------------------ removing
    def remove_variables(self, names: Iterable[str]) -> None:
        """Remove variables and every CPD and potential over any of them, in place.

        A CPD one of whose parents goes is removed too; its child stays, with no CPD. The other
        variables keep their order, the other factors theirs. Removing can break no rule of
        the model, so the only error is an unknown or repeated name, and then nothing changes.

        Parameters
        ----------
        names : iterable of str
            Known, distinct variables.

        Raises
        ------
        ModelError
            On an unknown or repeated name (the model is unchanged).

        Examples
        --------
        >>> g = ChainGraph()
        >>> for v in "abc":
        ...     g.add_variable(v, [0, 1])
        >>> g.add_potential(["a", "b"], [[2.0, 1.0], [1.0, 2.0]])
        <Potential phi(a, b) shape=(2, 2)>
        >>> g.add_cpd("c", parents=["b"], table=[[0.9, 0.1], [0.2, 0.8]])
        <CPD P(c | b) shape=(2, 2)>
        >>> g.remove_variables(["b"])
        >>> g.variables, g.cpd("c"), len(g.potentials), len(g.chain_components())
        (('a', 'c'), None, 0, 2)
        """
        doomed = set(self._check_names(list(names) if not isinstance(names, str) else names, "remove_variables"))
        if not doomed:
            return
        for v in doomed:
            del self._states[v]
        self._rebuild([f for f in self._factors if doomed.isdisjoint(f.variables)])

    def remove_factors(self, factors: Iterable[Factor]) -> None:
        """Remove these CPDs and potentials (the objects [`factors`][chainsearch.model.ChainGraph.factors],
        [`cpd`][chainsearch.model.ChainGraph.cpd] and
        [`potentials`][chainsearch.model.ChainGraph.potentials] give), in place; the variables stay.

        Parameters
        ----------
        factors : iterable of Factor
            Factors of this model, each once.

        Raises
        ------
        ModelError
            For a factor that is not one of this model's (the model is unchanged).

        Examples
        --------
        >>> g = ChainGraph()
        >>> g.add_variable("a", [0, 1]); g.add_variable("b", [0, 1])
        >>> _ = g.add_potential(["a"], [1.0, 3.0]); _ = g.add_potential(["a", "b"], [[2.0, 1.0], [1.0, 2.0]])
        >>> g.remove_factors([g.potentials[1]])
        >>> [f.variables for f in g.potentials], g.neighbours("a")
        ([('a',)], ())
        """
        doomed = {id(f): f for f in factors}
        mine = {id(f) for f in self._factors}
        stray = [f for k, f in doomed.items() if k not in mine]
        if stray:
            raise ModelError(f"remove_factors: {stray[0]!r} is not a factor of this model")
        if doomed:
            self._rebuild([f for f in self._factors if id(f) not in doomed])

    def _rebuild(self, factors: list[Factor]) -> None:
        # after a removal: the factors, positions and components from what is left (the
        # networkx graph is made again on first use)
        self._factors = factors
        self._cpd_of = {f.child: i for i, f in enumerate(factors) if f.kind == "cpd"}  # type: ignore[misc]
        self._position = {v: i for i, v in enumerate(self._states)}
        self._components = components_of(self._states, factors)
        self._lazy = True
        self._version += 1

    def equivalent(self, other: "ChainGraph") -> bool:
        """Whether ``other`` is the same model, whatever the order its parts were added in.

        The same variables with the same states, the same CPD (parents in the same order) for
        every child, and the same potentials counted with their repeats, each up to the order
        of its variables (its table transposed to match): the product of the factors is the
        same function. Tables compare exactly. ``==`` asks more: the potentials in one order.

        Examples
        --------
        >>> a, b = ChainGraph(), ChainGraph()
        >>> for g in (a, b):
        ...     g.add_variable("x", [0, 1]); g.add_variable("y", [0, 1])
        >>> _ = a.add_potential(["x"], [1.0, 2.0]); _ = a.add_potential(["x", "y"], [[1.0, 2.0], [3.0, 4.0]])
        >>> _ = b.add_potential(["y", "x"], [[1.0, 3.0], [2.0, 4.0]]); _ = b.add_potential(["x"], [1.0, 2.0])
        >>> a.equivalent(b), a == b
        (True, False)
        """
        if not isinstance(other, ChainGraph):
            raise ModelError(f"equivalent: expected a ChainGraph, got {type(other).__name__}")
        if self._states != other._states or self.cpd_map != other.cpd_map:
            return False
        return potential_counts(self.potentials) == potential_counts(other.potentials)

    # ------------------------------------------------------------------ checks
    def _check_names(self, names: Any, what: str) -> tuple[str, ...]:
        if isinstance(names, str) or not isinstance(names, Iterable):
            raise ModelError(f"{what}: expected a sequence of variable names, got {names!r}")
        names = tuple(names)
        unknown = [n for n in names if not isinstance(n, str) or n not in self._states]
        if unknown:
            raise ModelError(f"{what}: unknown variable(s) {unknown!r}; known variables are {self._short_list()}")
        if len(set(names)) != len(names):
            raise ModelError(f"{what}: expected distinct variables, got {list(names)!r}")
        return names

    def _short_list(self) -> str:
        names = list(self._states)
        if len(names) > 12:
            return f"{names[:12]!r} and {len(names) - 12} more"
        return repr(names)

    def _check_shape(self, arr: np.ndarray, variables: Sequence[str], what: str) -> np.ndarray:
        expected = tuple(len(self._states[v]) for v in variables)
        if arr.shape != expected:
            axes = ", ".join(f"{v}: {len(self._states[v])}" for v in variables)
            raise ModelError(f"{what}: expected a table of shape {expected} ({axes}), got shape {arr.shape}")
        return arr

    def _check_no_cycle_through(self, parent: str, child: str) -> None:
        path = cycle_through(self._graph, parent, child)
        if path is not None:
            raise ModelError(
                f"CPD of {child!r}: the edge {parent} -> {child} would close the cycle "
                f"{' ~ '.join(path)} -> {child}; a chain graph allows no cycle with a directed edge"
            )

    def _check_merge(self, variables: Sequence[str], what: str) -> None:
        path = merge_path(self._components, self._graph, variables)
        if path is not None:
            raise ModelError(
                f"{what}: its variables lie in different chain components joined by the directed "
                f"path {' ~ '.join(path)}; undirected edges between them would put a directed edge "
                "inside one chain component"
            )

    def validate(self) -> None:
        """Check the whole model; raise [`ModelError`][chainsearch.ModelError] naming the offending variables.

        Checks that tables have the right shapes and entries, that CPD rows sum to 1, and that
        no cycle contains a directed edge. Every ``add_*`` call already enforces these, so a
        model built through the API validates; call this on models assembled by other means.
        """
        validate_factors(self._factors, self._states, CPD_TOLERANCE)
        comps = self.chain_components()  # raises on a cycle through components
        index = {v: i for i, c in enumerate(comps) for v in c}
        for u, v, data in self._graph.edges(data=True):
            if not data["undirected"] and index[u] == index[v]:
                raise ModelError(
                    f"directed edge {u} -> {v} lies inside the chain component {sorted(comps[index[u]])}"
                )

    # ------------------------------------------------------------------ inspecting
    @property
    def variables(self) -> tuple[str, ...]:
        """Variable names in the order they were added."""
        return tuple(self._states)

    # --- the read interface for inference: no copies, no checks, for models of any size

    @property
    def version(self) -> int:
        """A counter bumped by every change to the model: what derived caches key on."""
        return self._version

    @property
    def state_map(self) -> Mapping[str, tuple[Hashable, ...]]:
        """Every variable's states, ``{name: states}``, in variable order (a read-only view)."""
        return MappingProxyType(self._states)

    @property
    def positions(self) -> Mapping[str, int]:
        """Every variable's position in [`variables`][chainsearch.model.ChainGraph.variables], ``{name: index}`` (a
        read-only view)."""
        return MappingProxyType(self._position)

    @property
    def cpd_map(self) -> Mapping[str, Factor]:
        """Each child's CPD, ``{child: factor}``, in the order the CPDs were added."""
        factors = self._factors
        return {v: factors[i] for v, i in self._cpd_of.items()}

    @property
    def graph(self) -> nx.DiGraph:
        """A read-only view of the networkx graph underneath.

        Nodes carry ``states``. A directed edge ``u -> v`` has ``undirected=False``; an
        undirected edge ``u - v`` is stored as both ``u -> v`` and ``v -> u`` with
        ``undirected=True``.
        """
        return self._graph.copy(as_view=True)

    def states(self, name: str) -> tuple[Hashable, ...]:
        """The state labels of variable ``name``."""
        self._check_names([name], "states")
        return self._states[name]

    def cardinality(self, name: str) -> int:
        """The number of states of variable ``name``."""
        return len(self.states(name))

    def parents(self, name: str) -> tuple[str, ...]:
        """Direct parents of ``name`` (tails of directed edges into it), sorted by insertion."""
        self._check_names([name], "parents")
        return tuple(u for u, d in self._graph.pred[name].items() if not d["undirected"])

    def children(self, name: str) -> tuple[str, ...]:
        """Direct children of ``name``."""
        self._check_names([name], "children")
        return tuple(w for w, d in self._graph.succ[name].items() if not d["undirected"])

    def neighbours(self, name: str) -> tuple[str, ...]:
        """Variables joined to ``name`` by an undirected edge."""
        self._check_names([name], "neighbours")
        return tuple(w for w, d in self._graph.succ[name].items() if d["undirected"])

    def factors(self) -> list[Factor]:
        """All CPDs and potentials, in the order they were added."""
        return list(self._factors)

    def cpd(self, child: str) -> Factor | None:
        """The CPD of ``child``, or None if it has none."""
        self._check_names([child], "cpd")
        i = self._cpd_of.get(child)
        return None if i is None else self._factors[i]

    @property
    def cpds(self) -> list[Factor]:
        """The CPDs, in the order they were added."""
        return [f for f in self._factors if f.kind == "cpd"]

    @property
    def potentials(self) -> list[Factor]:
        """The undirected potentials, in the order they were added."""
        return [f for f in self._factors if f.kind == "potential"]

    def chain_components(self) -> list[frozenset[str]]:
        """The chain components, each after the components of its parents.

        Ties are broken by the insertion order of the components' first variables, so the
        result is deterministic.

        Raises
        ------
        ModelError
            If the components do not form a DAG.
        """
        cached = self._components_cache
        if cached is not None and cached[0] == self._version:
            return list(cached[1])
        out = ordered_components(self._states, self._components, self._factors)
        self._components_cache = (self._version, out)
        return list(out)

    def component_parents(self, component: Iterable[str]) -> tuple[str, ...]:
        """Parents of a chain component: tails of directed edges into it from outside."""
        comp = set(self._check_names(component, "component_parents"))
        return component_parents(comp, self._position, self._cpd_of, self._factors)

    # ------------------------------------------------------------------ misc
    def copy(self) -> "ChainGraph":
        """An independent copy (tables are immutable and shared)."""
        new = ChainGraph()
        new._states = dict(self._states)
        new._position = dict(self._position)
        new._factors = list(self._factors)
        new._cpd_of = dict(self._cpd_of)
        new._graph = self._graph.copy()
        new._components = self._components.copy()
        return new

    def with_tables(self, tables: Sequence[Any]) -> "ChainGraph":
        """A new model of the same structure with every factor's table replaced, in order.

        Each table is checked as ``add_cpd`` / ``add_potential`` would check it.
        """
        if len(tables) != len(self._factors):
            raise ModelError(f"with_tables: expected {len(self._factors)} tables, got {len(tables)}")
        new = ChainGraph()
        for v, s in self._states.items():
            new.add_variable(v, s)
        for f, t in zip(self._factors, tables):
            if f.kind == "cpd":
                new.add_cpd(f.child, f.parents, t)  # type: ignore[arg-type]
            else:
                new.add_potential(f.variables, t)
        return new

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, ChainGraph):
            return NotImplemented
        # Equal variables (in order), the same CPD for every child, the same potentials in order;
        # the interleaving of CPDs and potentials does not change the model.
        mine = {f.child: f for f in self.cpds}
        theirs = {f.child: f for f in other.cpds}
        return self._states == other._states and mine == theirs and self.potentials == other.potentials

    __hash__ = None  # type: ignore[assignment]

    def __len__(self) -> int:
        return len(self._states)

    def __contains__(self, name: object) -> bool:
        return name in self._states

    def __repr__(self) -> str:
        n_cpd = len(self._cpd_of)
        n_pot = len(self._factors) - n_cpd
        n_comp = len({self._components.find(v) for v in self._states})
        return (
            f"<ChainGraph: {len(self._states)} variables, {n_cpd} CPD{'s' if n_cpd != 1 else ''}, "
            f"{n_pot} potential{'s' if n_pot != 1 else ''}, {n_comp} chain component{'s' if n_comp != 1 else ''}>"
        )

    def describe(self) -> str:
        """A multi-line, human-readable summary of variables, factors and components."""
        return describe_model(self)
