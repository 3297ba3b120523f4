"""pyAgrum's Bayesian networks in and out (the ``pyagrum`` extra): a model moves between pgmpy,
pyAgrum and chainsearch in one call each way.

pyAgrum names states by labels (strings): a chain graph's states are written as ``str(state)``,
and read back as those strings.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from chainsearch._utils import optional_module
from chainsearch.exceptions import ModelError
from chainsearch.model.chain_graph import ChainGraph
from chainsearch.model.rounding import renormalise_rows, warn_renormalised

__all__ = ["from_pyagrum", "to_pyagrum"]


def _gum(what: str):
    return optional_module("pyagrum", extra="pyagrum", what=what)


def to_pyagrum(g: ChainGraph, *, name: str = "chainsearch") -> Any:
    """A ``pyagrum.BayesNet`` of a Bayesian network (a chain graph of CPDs only).

    Parameters
    ----------
    g : ChainGraph
        Every variable with a CPD, no potentials.
    name : str
        The network's name.

    Returns
    -------
    pyagrum.BayesNet
        The same variables (states as their ``str``), arcs and tables.

    Raises
    ------
    ModelError
        For a model that is not a Bayesian network, or states whose labels collide as strings.
    DependencyError
        Without pyagrum (``pip install "chainsearch[pyagrum]"``).

    Examples
    --------
    >>> import chainsearch as cs
    >>> g = cs.ChainGraph()
    >>> g.add_variable("rain", ["no", "yes"]); g.add_variable("wet", ["no", "yes"])
    >>> _ = g.add_cpd("rain", table=[0.8, 0.2]); _ = g.add_cpd("wet", ["rain"], [[0.9, 0.1], [0.2, 0.8]])
    >>> bn = cs.interop.to_pyagrum(g)
    >>> cs.interop.from_pyagrum(bn) == g
    True
    """
    gum = _gum("to_pyagrum")
    if g.potentials or len(g.cpds) != len(g.variables):
        raise ModelError(f"to_pyagrum: expected a Bayesian network (a CPD for every variable, no potentials), got {g!r}")
    bn = gum.BayesNet(name)
    for v in g.variables:
        labels = [str(s) for s in g.states(v)]
        if len(set(labels)) != len(labels):
            raise ModelError(f"to_pyagrum: variable {v!r}: its states {list(g.states(v))} collide as labels {labels}")
        bn.add(gum.LabelizedVariable(v, v, labels))
    for v in g.variables:
        for p in g.parents(v):
            bn.addArc(p, v)
    for v in g.variables:
        f = g.cpd(v)
        cpt = bn.cpt(v)
        names = list(cpt.names)                  # the child first, then the parents, in pyAgrum's order
        ours = list(f.variables)                 # the parents, then the child
        # pyAgrum's array layout is its names reversed: lay our table out so, then fill
        layout = list(reversed(names))
        cpt.fillWith(np.transpose(f.table, [ours.index(n) for n in layout]).ravel().tolist())
    return bn


def from_pyagrum(bn: Any, *, source: str = "from_pyagrum") -> ChainGraph:
    """A ChainGraph of a ``pyagrum.BayesNet``.

    Parameters
    ----------
    bn : pyagrum.BayesNet
        The network, with its tables.
    source : str
        What a warning of renormalised rows names.

    Returns
    -------
    ChainGraph
        One CPD per variable, its states the variable's labels; rows that sum to 1 within the
        rounding of the field's files are renormalised (a ``RenormalisedWarning`` counts them).

    Raises
    ------
    ModelError
        For something that is not a BayesNet, or a table the model refuses.
    DependencyError
        Without pyagrum.

    Examples
    --------
    See [`to_pyagrum`][chainsearch.interop.to_pyagrum].
    """
    gum = _gum("from_pyagrum")
    if not isinstance(bn, gum.BayesNet):
        raise ModelError(f"from_pyagrum: expected a pyagrum.BayesNet, got {type(bn).__name__}")
    ids = list(bn.topologicalOrder())
    g = ChainGraph()
    for i in ids:
        var = bn.variable(i)
        g.add_variable(var.name(), [var.label(k) for k in range(var.domainSize())])
    fixed = 0
    for i in ids:
        child = bn.variable(i).name()
        cpt = bn.cpt(i)
        names = list(cpt.names)
        parents = [n for n in names if n != child]
        arr = np.asarray(cpt.toarray(), dtype=np.float64)   # axes: the names reversed
        table = np.transpose(arr, [list(reversed(names)).index(n) for n in [*parents, child]])
        table, n = renormalise_rows(table)
        fixed += n
        g.add_cpd(child, parents, table)
    warn_renormalised(fixed, len(ids), source)
    return g
