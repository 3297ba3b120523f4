from pathlib import Path

import numpy as np
import pytest

import chainsearch as cs

BIF_DIR = Path(__file__).resolve().parents[2] / ".." / "shared" / "data" / "real" / "bif"
BIF_FILES = sorted(BIF_DIR.glob("*.bif")) if BIF_DIR.is_dir() else []
needs_bif = pytest.mark.skipif(not BIF_FILES, reason="../shared/data/real/bif is not available")


def pgmpy_marginal(ve, var, evidence):
    q = ve.query([var], evidence=evidence or None, show_progress=False)
    return q


@needs_bif
@pytest.mark.parametrize("path", BIF_FILES, ids=lambda p: p.stem)
def test_bif_networks_agree_with_pgmpy_variable_elimination(path):
    from pgmpy.inference import VariableElimination
    from pgmpy.readwrite import BIFReader

    bn = BIFReader(str(path)).get_model()
    g = cs.from_pgmpy(bn)
    ve = VariableElimination(bn)
    rng = np.random.default_rng(len(path.stem))
    leaves = [v for v in g.variables if not g.children(v)]
    evidence_sets = [{}]
    chosen = rng.choice(leaves, size=min(2, len(leaves)), replace=False)
    evidence_sets.append({str(v): g.states(str(v))[0] for v in chosen})
    for evidence in evidence_sets:
        ours = cs.exact_marginals(g, evidence=evidence)
        for v in g.variables:
            if v in evidence:
                continue
            q = ve.query([v], evidence=evidence or None, show_progress=False)
            # align pgmpy's state order with ours by name
            theirs = np.array([q.values[q.state_names[v].index(s)] for s in g.states(v)])
            np.testing.assert_allclose(ours[v], theirs, atol=1e-9, rtol=0)


@needs_bif
@pytest.mark.parametrize("path", BIF_FILES, ids=lambda p: p.stem)
def test_round_trip_through_pgmpy_preserves_every_cpd(path):
    from pgmpy.readwrite import BIFReader

    bn = BIFReader(str(path)).get_model()
    back = cs.to_pgmpy(cs.from_pgmpy(bn))
    for cpd in bn.get_cpds():
        other = back.get_cpds(cpd.variable)
        assert other.variables == cpd.variables
        assert other.state_names == cpd.state_names
        np.testing.assert_array_equal(other.values, cpd.values)
    assert cs.from_pgmpy(back) == cs.from_pgmpy(bn)
    assert cs.read_bif(path) == cs.from_pgmpy(bn)


def test_markov_network_both_ways_keeps_state_names_and_marginals():
    g = cs.ChainGraph()
    g.add_variable("a", ["lo", "hi"])
    g.add_variable("b", ["r", "g", "b"])
    g.add_potential(["a", "b"], [[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]])
    g.add_potential(["b"], [1.0, 1.0, 0.5])
    mn = cs.to_pgmpy(g)
    assert type(mn).__name__ == "DiscreteMarkovNetwork"
    back = cs.from_pgmpy(mn)
    assert back.states("b") == ("r", "g", "b")
    for v in g.variables:
        np.testing.assert_allclose(cs.exact_marginals(back)[v], cs.exact_marginals(g)[v], atol=1e-12)


def test_to_pgmpy_refuses_an_inexact_markov_network_unless_asked_to_normalise():
    g = cs.ChainGraph()
    for v in ("p", "a", "b"):
        g.add_variable(v, [0, 1])
    g.add_cpd("p", table=[0.3, 0.7])
    g.add_potential(["a", "b"], [[5.0, 1.0], [1.0, 1.0]])
    g.add_cpd("a", parents=["p"], table=[[0.9, 0.1], [0.3, 0.7]])
    with pytest.raises(cs.ModelError, match="would not be exact"):
        cs.to_pgmpy(g)
    from pgmpy.inference import VariableElimination

    mn = cs.to_pgmpy(g, normalise=True)
    ve = VariableElimination(mn)
    ours = cs.exact_marginals(g)
    for v in g.variables:
        q = ve.query([v], show_progress=False)
        np.testing.assert_allclose(q.values / q.values.sum(), ours[v], atol=1e-12)


def test_from_pgmpy_rejects_other_objects_and_bad_bif(tmp_path):
    with pytest.raises(cs.ModelError, match="expected a pgmpy DiscreteBayesianNetwork"):
        cs.from_pgmpy(object())
    bad = tmp_path / "bad.bif"
    bad.write_text("network x { this is not bif")
    with pytest.raises(cs.FormatError, match="bad.bif: not a readable BIF file"):
        cs.read_bif(bad)
    with pytest.raises(cs.FormatError, match="no such BIF file"):
        cs.read_bif(tmp_path / "none.bif")


BIF_ASIA = Path(__file__).resolve().parents[2] / ".." / "shared" / "data" / "real" / "bif" / "asia.bif"


def _asia_text():
    if not BIF_ASIA.exists():
        pytest.skip("../shared/data is not here")
    return BIF_ASIA.read_text()


def test_a_bif_variable_with_fewer_states_than_declared_is_refused(tmp_path):
    path = tmp_path / "asia.bif"
    path.write_text(_asia_text().replace("type discrete [ 2 ] { yes, no }", "type discrete [ 3 ] { yes, no }", 1))
    with pytest.raises(cs.FormatError, match=r"asia.bif: variable 'asia' is declared with 3 states and lists 2"):
        cs.read_bif(path)


@pytest.mark.parametrize("share", [0.3, 0.5, 0.8, 0.95])
def test_a_bif_file_cut_short_is_refused_naming_it(tmp_path, share):
    text = _asia_text()
    path = tmp_path / "cut.bif"
    path.write_text(text[: int(len(text) * share)])
    with pytest.raises(cs.ChainsearchError, match=r"cut.bif: "):
        cs.read_bif(path)


def test_a_gzipped_bif_file_reads_as_the_plain_one(tmp_path):
    import gzip

    path = tmp_path / "asia.bif.gz"
    path.write_bytes(gzip.compress(_asia_text().encode()))
    assert cs.read_bif(path) == cs.read_bif(BIF_ASIA)
