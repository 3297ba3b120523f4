"""pyAgrum's Bayesian networks in and out: the shipped networks round trip, and pyAgrum's exact
engine answers the exported network as chainsearch answers the original."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

import chainsearch as cs

gum = pytest.importorskip("pyagrum")
BIF = Path(__file__).resolve().parents[2] / ".." / "shared" / "data" / "real" / "bif"
NAMES = [n for n in ("asia.bif", "child.bif", "insurance.bif.gz", "alarm.bif.gz", "hepar2.bif.gz") if (BIF / n).exists()]


@pytest.mark.skipif(not NAMES, reason="../shared/data is not here")
@pytest.mark.parametrize("name", NAMES)
@pytest.mark.filterwarnings("ignore::chainsearch.model.rounding.RenormalisedWarning")
def test_a_network_round_trips_and_pyagrum_answers_it_as_we_do(name):
    g = cs.read_bif(BIF / name)
    bn = cs.interop.to_pyagrum(g)
    back = cs.interop.from_pyagrum(bn)
    for v in g.variables:
        assert back.cpd(v).parents == g.cpd(v).parents
        np.testing.assert_allclose(back.cpd(v).table, g.cpd(v).table, rtol=0, atol=1e-15)
    leaves = [v for v in g.variables if not g.children(v)][:3]
    evidence = {v: g.states(v)[0] for v in leaves}
    ours = cs.exact_marginals(g, evidence=evidence)
    ie = gum.LazyPropagation(bn)
    ie.setEvidence({v: str(s) for v, s in evidence.items()})
    ie.makeInference()
    for v in g.variables:
        np.testing.assert_allclose(ie.posterior(v).toarray(), ours[v], atol=1e-12, err_msg=v)


def test_what_pyagrum_cannot_hold_is_refused():
    with pytest.raises(cs.ModelError, match="to_pyagrum: expected a Bayesian network"):
        cs.interop.to_pyagrum(cs.datasets.model())
    g = cs.ChainGraph()
    g.add_variable("x", [1, "1"])
    g.add_cpd("x", table=[0.5, 0.5])
    with pytest.raises(cs.ModelError, match="collide as labels"):
        cs.interop.to_pyagrum(g)
    with pytest.raises(cs.ModelError, match="from_pyagrum: expected a pyagrum.BayesNet, got dict"):
        cs.interop.from_pyagrum({})


def test_without_the_pyagrum_extra_the_error_names_it(monkeypatch):
    monkeypatch.setitem(sys.modules, "pyagrum", None)
    with pytest.raises(cs.DependencyError, match=r'pyagrum, which is not installed.*"chainsearch\[pyagrum\]"'):
        cs.interop.to_pyagrum(cs.datasets.model())
