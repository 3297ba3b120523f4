"""Conversion to and from pgmpy's discrete models, and BIF files through pgmpy's reader."""

from __future__ import annotations

import os
import re
from pathlib import Path
from typing import Any

import numpy as np

from chainsearch.exceptions import FormatError, ModelError
from chainsearch.model.chain_graph import ChainGraph
from chainsearch.model.rounding import renormalise_rows, warn_renormalised

__all__ = ["from_pgmpy", "to_pgmpy", "read_bif"]


def _states_of(factor: Any, var: str, card: int) -> list:
    names = getattr(factor, "state_names", None) or {}
    return list(names.get(var, range(card)))


def from_pgmpy(model: Any, *, source: str = "from_pgmpy") -> ChainGraph:
    """Build a [`ChainGraph`][chainsearch.ChainGraph] from a pgmpy ``DiscreteBayesianNetwork`` or
    ``DiscreteMarkovNetwork``.

    State names survive; variables without state names get ``0 .. card-1``. A Markov network's
    factors become potentials (its connected parts become chain components). A CPD row that sums to
    1 within the rounding of the field's files (``READ_TOLERANCE``, 1e-5) is divided by its sum, and a
    ``RenormalisedWarning`` naming ``source`` counts such rows; a row further off is refused.

    Parameters
    ----------
    model : pgmpy.models.DiscreteBayesianNetwork or DiscreteMarkovNetwork
        The model, with its tables.
    source : str
        What the warning of renormalised rows names (``read_bif`` passes the file).

    Returns
    -------
    ChainGraph
        CPDs for a Bayesian network, potentials for a Markov network.

    Raises
    ------
    ModelError
        If the model is of another type, has no tables, or a table is invalid.

    Examples
    --------
    >>> from pgmpy.factors.discrete import TabularCPD
    >>> from pgmpy.models import DiscreteBayesianNetwork
    >>> import chainsearch as cs
    >>> bn = DiscreteBayesianNetwork([("rain", "wet")])
    >>> bn.add_cpds(TabularCPD("rain", 2, [[0.8], [0.2]], state_names={"rain": ["no", "yes"]}),
    ...             TabularCPD("wet", 2, [[0.9, 0.2], [0.1, 0.8]], evidence=["rain"], evidence_card=[2],
    ...                        state_names={"wet": ["no", "yes"], "rain": ["no", "yes"]}))
    >>> g = cs.from_pgmpy(bn)
    >>> g.cpd("wet").table.tolist(), cs.exact_marginals(g, {"wet": "yes"})["rain"].round(3)
    ([[0.9, 0.1], [0.2, 0.8]], array([0.333, 0.667]))
    """
    from pgmpy.models import DiscreteBayesianNetwork, DiscreteMarkovNetwork

    g = ChainGraph()
    if isinstance(model, DiscreteBayesianNetwork):
        cpds = {c.variable: c for c in model.get_cpds()}
        missing = [n for n in model.nodes() if n not in cpds]
        if missing:
            raise ModelError(f"from_pgmpy: the Bayesian network has no CPD for {sorted(map(str, missing))}")
        import networkx as nx

        order = list(nx.lexicographical_topological_sort(model, key=str))
        for v in order:
            c = cpds[v]
            g.add_variable(str(v), _states_of(c, v, int(c.cardinality[0])))
        fixed = 0
        for v in order:
            c = cpds[v]
            parents = [str(p) for p in c.variables[1:]]
            # pgmpy: values has shape (card, *evidence_cards); ours puts the child last.
            table, n = renormalise_rows(np.moveaxis(np.asarray(c.values, dtype=float), 0, -1))
            fixed += n
            g.add_cpd(str(v), parents, table)
        warn_renormalised(fixed, len(order), source)
        return g
    if isinstance(model, DiscreteMarkovNetwork):
        factors = model.get_factors()
        if not factors:
            raise ModelError("from_pgmpy: the Markov network has no factors")
        seen: dict[str, list] = {}
        for f in factors:
            for v, card in zip(f.variables, f.cardinality):
                states = _states_of(f, v, int(card))
                if v in seen and seen[v] != states:
                    raise ModelError(f"from_pgmpy: variable {v!r} has states {seen[v]} in one factor and {states} in another")
                seen.setdefault(v, states)
        for n in model.nodes():
            if n not in seen:
                raise ModelError(f"from_pgmpy: variable {n!r} is in no factor, so its states are unknown")
        for v, states in seen.items():
            g.add_variable(str(v), states)
        for f in factors:
            g.add_potential([str(v) for v in f.variables], np.asarray(f.values, dtype=float))
        return g
    raise ModelError(
        f"from_pgmpy: expected a pgmpy DiscreteBayesianNetwork or DiscreteMarkovNetwork, got {type(model).__name__}"
    )


def to_pgmpy(g: ChainGraph, *, normalise: bool = False) -> Any:
    """Convert to pgmpy: a ``DiscreteBayesianNetwork`` when every edge is directed, else a ``DiscreteMarkovNetwork``.

    A Markov network of the chain graph's factors is the LWF joint (up to a constant) only when
    every chain component's normaliser ``Z(x_pa)`` is constant; otherwise this raises, unless
    ``normalise=True``, which adds the factor ``1 / Z(x_pa)`` of each such component.

    Parameters
    ----------
    g : ChainGraph
        A valid model.
    normalise : bool
        Add each non-constant normaliser as a factor instead of refusing.

    Returns
    -------
    pgmpy.models.DiscreteBayesianNetwork or pgmpy.models.DiscreteMarkovNetwork
        With the same state names and tables.

    Raises
    ------
    ModelError
        If the Markov network would not be exact and ``normalise`` is False.

    Examples
    --------
    >>> from pgmpy.inference import VariableElimination
    >>> import chainsearch as cs
    >>> g = cs.ChainGraph()
    >>> g.add_variable("rain", ["no", "yes"]); g.add_variable("wet", ["no", "yes"])
    >>> g.add_cpd("rain", table=[0.8, 0.2])
    <CPD P(rain) shape=(2,)>
    >>> g.add_cpd("wet", parents=["rain"], table=[[0.9, 0.1], [0.2, 0.8]])
    <CPD P(wet | rain) shape=(2, 2)>
    >>> bn = cs.to_pgmpy(g)
    >>> type(bn).__name__, VariableElimination(bn).query(["rain"], evidence={"wet": "yes"}).values.round(3)
    ('DiscreteBayesianNetwork', array([0.333, 0.667]))
    """
    from pgmpy.factors.discrete import DiscreteFactor, TabularCPD
    from pgmpy.models import DiscreteBayesianNetwork, DiscreteMarkovNetwork

    g.validate()
    states = {v: list(g.states(v)) for v in g.variables}
    if not g.potentials and len(g.cpds) == len(g.variables):
        bn = DiscreteBayesianNetwork()
        bn.add_nodes_from(g.variables)
        bn.add_edges_from((p, f.child) for f in g.cpds for p in f.parents)
        for f in g.cpds:
            child, parents = f.child, list(f.parents)
            values = np.moveaxis(f.table, -1, 0).reshape(len(states[child]), -1)
            bn.add_cpds(
                TabularCPD(
                    child,
                    len(states[child]),
                    values,
                    evidence=parents or None,
                    evidence_card=[len(states[p]) for p in parents] or None,
                    state_names={v: states[v] for v in (child, *parents)},
                )
            )
        bn.check_model()
        return bn

    from chainsearch.inference import lwf_factorisation

    extra = list(lwf_factorisation(g).normalisers)
    if extra and not normalise:
        raise ModelError(
            "to_pgmpy: a Markov network of this chain graph's factors would not be exact: the "
            f"normalisers of the components with parents {[list(s) for s, _ in extra]} depend on the "
            "parents' states; pass normalise=True to add the factors 1/Z(parents)"
        )
    mn = DiscreteMarkovNetwork()
    mn.add_nodes_from(g.variables)
    factors = []
    for scope, table in [(f.variables, f.table) for f in g.factors()] + (extra if normalise else []):
        for i, a in enumerate(scope):
            for b in scope[i + 1 :]:
                mn.add_edge(a, b)
        factors.append(
            DiscreteFactor(list(scope), list(table.shape), np.array(table), state_names={v: states[v] for v in scope})
        )
    for v in g.variables:  # a variable in no factor is uniform
        if not any(v in f.variables for f in g.factors()):
            factors.append(DiscreteFactor([v], [len(states[v])], np.ones(len(states[v])), state_names={v: states[v]}))
    mn.add_factors(*factors)
    mn.check_model()
    return mn


_BIF_VARIABLE = re.compile(r"variable\s+([^\s{]+)\s*\{\s*type\s+discrete\s*\[\s*(\d+)\s*\]\s*\{([^}]*)\}")
_BIF_PROBABILITY = re.compile(r"(?m)^\s*probability\s*\(")


def read_bif(path: str | os.PathLike) -> ChainGraph:
    """Read a BIF file through pgmpy's reader into a [`ChainGraph`][chainsearch.ChainGraph].

    Parameters
    ----------
    path : path-like
        A ``.bif`` file (the bnlearn repository's format), or one compressed with gzip (``.bif.gz``).

    Returns
    -------
    ChainGraph
        A Bayesian network: one CPD per variable, with the file's state names. Rows that sum to 1
        within the file's rounding are renormalised (a ``RenormalisedWarning`` names the file and
        counts them); a row further off is a ``ModelError`` naming the file, the CPD and the row.

    Raises
    ------
    FormatError
        If the file cannot be read or parsed, a variable lists another number of states than it
        declares, or a variable has no probability table (a file cut short); the message names the file.
    ModelError
        For a table the model refuses (a row that does not sum to 1), naming the file and the CPD.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> from pgmpy.readwrite import BIFWriter
    >>> import chainsearch as cs
    >>> g = cs.ChainGraph()
    >>> g.add_variable("rain", ["no", "yes"]); g.add_variable("wet", ["no", "yes"])
    >>> g.add_cpd("rain", table=[0.8, 0.2])
    <CPD P(rain) shape=(2,)>
    >>> g.add_cpd("wet", parents=["rain"], table=[[0.9, 0.1], [0.2, 0.8]])
    <CPD P(wet | rain) shape=(2, 2)>
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "wet.bif"
    >>> BIFWriter(cs.to_pgmpy(g)).write(str(path))
    >>> cs.read_bif(path).cpd("wet").table.tolist()
    [[0.9, 0.1], [0.2, 0.8]]
    """
    from pgmpy.readwrite import BIFReader

    try:
        if str(path).endswith(".gz"):   # the bnlearn repository's files, as pgmpy keeps them
            import gzip

            text = gzip.decompress(Path(path).read_bytes()).decode("utf-8")
        else:
            text = Path(path).read_text(encoding="utf-8")
    except FileNotFoundError:
        raise FormatError(f"{path}: no such BIF file") from None
    except (OSError, UnicodeDecodeError, EOFError) as exc:   # gzip's BadGzipFile is an OSError
        raise FormatError(f"{path}: not a readable BIF file ({exc})") from None
    try:
        model = BIFReader(string=text).get_model()
    except Exception as exc:  # pyparsing and pgmpy raise assorted errors on bad files
        raise FormatError(f"{path}: not a readable BIF file ({type(exc).__name__}: {exc})") from None
    if not model.nodes():
        raise FormatError(f"{path}: not a readable BIF file (no variable could be read)")
    # what pgmpy's reader passes over: a declared number of states that the list does not have, and
    # a file cut short (its variables declared, some of their tables gone)
    declared = _BIF_VARIABLE.findall(text)
    for name, count, states in declared:
        given = [s for s in re.split(r"[,\s]+", states.strip()) if s]
        if int(count) != len(given):
            raise FormatError(f"{path}: variable {name!r} is declared with {count} states and lists {len(given)} "
                              f"({', '.join(given)})")
    tables = len(_BIF_PROBABILITY.findall(text))
    if tables < len(declared):
        raise FormatError(f"{path}: {len(declared)} variables are declared and {tables} probability tables given "
                          "(the file is cut short?); every variable needs its table")
    try:
        return from_pgmpy(model, source=str(path))
    except (ModelError, FormatError) as exc:
        raise type(exc)(f"{path}: {exc}") from None
