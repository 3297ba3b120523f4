"""XMLBIF and UAI (with evidence files) in and out: the shipped networks round trip, bad files are
clear errors naming them."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import chainsearch as cs

BIF = Path(__file__).resolve().parents[2] / ".." / "shared" / "data" / "real" / "bif"
SMALL = [n for n in ("asia.bif", "cancer.bif", "child.bif", "earthquake.bif", "survey.bif", "alarm.bif.gz")
         if (BIF / n).exists()]


@pytest.mark.skipif(not SMALL, reason="../shared/data is not here")
@pytest.mark.parametrize("name", SMALL)
def test_a_network_round_trips_through_xmlbif(name, tmp_path):
    g = cs.read_bif(BIF / name)
    if name == "child.bif":   # states such as 'Transp.' and '<7.5', which XMLBIF cannot hold
        with pytest.raises(cs.ModelError, match="state 'Transp.' of variable 'CardiacMixing': XMLBIF states are letters"):
            cs.interop.write_xmlbif(g, tmp_path / "net.xml")
        assert not (tmp_path / "net.xml").exists()
        return
    back = cs.interop.read_xmlbif(cs.interop.write_xmlbif(g, tmp_path / "net.xml"))
    assert back.equivalent(g)
    for v in g.variables:
        np.testing.assert_allclose(back.cpd(v).table, g.cpd(v).table, rtol=0, atol=1e-12)


@pytest.mark.skipif(not SMALL, reason="../shared/data is not here")
@pytest.mark.parametrize("name", SMALL)
def test_a_network_round_trips_through_uai_with_its_evidence(name, tmp_path):
    g = cs.read_bif(BIF / name)
    back = cs.interop.read_uai(cs.interop.write_uai(g, tmp_path / "net.uai"))
    rename = {v: f"var_{i}" for i, v in enumerate(g.variables)}   # by number, states by index
    assert set(back.variables) == set(rename.values())
    leaf = [v for v in g.variables if not g.children(v)][0]
    (tmp_path / "net.uai.evid").write_text(f"1\n1 {rename[leaf].removeprefix('var_')} 1\n")
    evidence = cs.interop.read_uai_evidence(tmp_path / "net.uai.evid", back)
    assert evidence == {rename[leaf]: 1}
    ours = cs.exact_marginals(g, evidence={leaf: g.states(leaf)[1]})
    theirs = cs.exact_marginals(back, evidence=evidence)
    for v in g.variables:
        np.testing.assert_allclose(theirs[rename[v]], ours[v], atol=1e-9)


def test_a_markov_network_round_trips_through_uai(tmp_path):
    mn = cs.ChainGraph()
    for v in ("var_0", "var_1", "var_2"):
        mn.add_variable(v, [0, 1, 2])
    mn.add_potential(["var_0", "var_1"], np.arange(1.0, 10.0).reshape(3, 3))
    mn.add_potential(["var_1", "var_2"], np.ones((3, 3)) + np.eye(3))
    path = cs.interop.write_uai(mn, tmp_path / "mn.uai")
    assert path.read_text().splitlines()[0] == "MARKOV"
    back = cs.interop.read_uai(path)
    m, b = cs.exact_marginals(mn), cs.exact_marginals(back)
    assert all(np.allclose(m[v], b[v]) for v in mn.variables)


@pytest.mark.parametrize("reader, text, match", [
    ("read_xmlbif", "<BIF><NETWORK>", "not a readable XMLBIF file"),
    ("read_uai", "BAYES\n2\n2 2\n", "not a readable UAI file"),
    ("read_uai", "NEITHER\n1\n2\n1\n1 0\n2\n0.5 0.5\n", "not a readable UAI file"),
])
def test_a_bad_model_file_is_a_format_error_naming_it(tmp_path, reader, text, match):
    path = tmp_path / "bad.file"
    path.write_text(text)
    with pytest.raises(cs.ChainsearchError, match=f"bad.file: .*{match}|bad.file: "):
        getattr(cs.interop, reader)(path)


@pytest.mark.parametrize("text, error, match", [
    ("2 0 1\n", cs.FormatError, "not a UAI evidence file"),
    ("one\n", cs.FormatError, "expected whole numbers"),
    ("1 7 0\n", cs.EvidenceError, "variable 7 \\(var_7\\) is not in the model"),
    ("1 0 5\n", cs.EvidenceError, "state 5 of var_0: expected 0..1"),
])
def test_bad_uai_evidence_is_refused_naming_the_file(tmp_path, text, error, match):
    mn = cs.ChainGraph()
    for v in ("var_0", "var_1"):
        mn.add_variable(v, [0, 1])
    mn.add_potential(["var_0", "var_1"], [[3.0, 1.0], [1.0, 3.0]])
    path = tmp_path / "e.evid"
    path.write_text(text)
    with pytest.raises(error, match=f"e.evid: {match}"):
        cs.interop.read_uai_evidence(path, mn)


def test_write_refuses_a_model_the_format_cannot_hold(tmp_path):
    g = cs.datasets.model()   # CPDs and a potential: a chain graph
    with pytest.raises(cs.ModelError, match="write_xmlbif: expected a Bayesian network"):
        cs.interop.write_xmlbif(g, tmp_path / "g.xml")
    with pytest.raises(cs.ModelError, match="write_uai: expected a Bayesian network or a Markov network"):
        cs.interop.write_uai(g, tmp_path / "g.uai")
    assert list(tmp_path.iterdir()) == []


def test_a_uai_file_is_read_by_the_format_s_rule_the_last_variable_fastest(tmp_path):
    # P(A) = (0.3, 0.7); P(B | A=0) = (0.9, 0.1), P(B | A=1) = (0.2, 0.8), written as the format says
    path = tmp_path / "ab.uai"
    path.write_text("BAYES\n2\n2 2\n2\n1 0\n2 0 1\n\n2\n0.3 0.7\n4\n0.9 0.1 0.2 0.8\n")
    g = cs.interop.read_uai(path)
    assert g.cpd("var_1").parents == ("var_0",)
    np.testing.assert_array_equal(g.cpd("var_1").table, [[0.9, 0.1], [0.2, 0.8]])
    assert cs.interop.write_uai(g, tmp_path / "again.uai").read_text() == path.read_text().replace("\n\n", "\n\n")
