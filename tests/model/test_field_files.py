"""The field's files as they are written: every Bayesian network of ../shared/data read (rows that sum
to 1 within the files' rounding renormalised, and said so), answered as pgmpy answers it; a row
further off refused naming the file, the CPD and the row."""

from __future__ import annotations

import gzip
import warnings
import zlib
from pathlib import Path

import numpy as np
import pytest

import chainsearch as cs
from chainsearch.model.rounding import READ_TOLERANCE, RenormalisedWarning

BIF = Path(__file__).resolve().parents[2] / ".." / "shared" / "data" / "real" / "bif"
NETWORKS = sorted(p.name for p in BIF.iterdir()) if BIF.is_dir() else []
#: the rows each network's file rounds (measured: the files carry 2 to 8 decimals)
ROUNDED = {"alarm.bif.gz": 6, "hepar2.bif.gz": 62}


def _text(path: Path) -> str:
    return gzip.decompress(path.read_bytes()).decode() if path.suffix == ".gz" else path.read_text()


@pytest.mark.skipif(not NETWORKS, reason="../shared/data is not here")
@pytest.mark.parametrize("name", NETWORKS)
def test_every_network_is_read_and_answered_as_pgmpy_answers_it(name):
    from pgmpy.inference import VariableElimination
    from pgmpy.readwrite import BIFReader

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        g = cs.read_bif(BIF / name)
    said = [w for w in caught if issubclass(w.category, RenormalisedWarning)]
    if name in ROUNDED:
        assert len(said) == 1 and f"{name}: {ROUNDED[name]} rows of " in str(said[0].message)
    else:
        assert said == []
    bn = BIFReader(string=_text(BIF / name)).get_model()
    # evidence: 4 leaves at the states of one forward sample, seeded by the network's name
    rng = np.random.default_rng(zlib.crc32(name.encode()))
    sample = cs.sample(g, sampler="gibbs", n_samples=1, n_chains=1, burn_in=50, seed=rng)
    leaves = [v for v in g.variables if not g.children(v)]
    observed = [leaves[i] for i in sorted(rng.choice(len(leaves), size=min(4, len(leaves)), replace=False))]
    draw = sample.draws[0, -1]
    evidence = {v: g.states(v)[int(draw[g.variables.index(v)])] for v in observed}
    ours = cs.exact_marginals(g, evidence=evidence)
    ve = VariableElimination(bn)
    asked = [v for v in g.variables if v not in evidence]
    for v in [asked[i] for i in sorted(rng.choice(len(asked), size=min(6, len(asked)), replace=False))]:
        theirs = ve.query([v], evidence=evidence, show_progress=False)
        expected = np.array([theirs.get_value(**{v: s}) for s in g.states(v)])
        # pgmpy keeps the rounded rows as they are: the answers agree within the files' rounding
        np.testing.assert_allclose(ours[v], expected, atol=10 * READ_TOLERANCE, err_msg=v)


@pytest.mark.skipif(not NETWORKS, reason="../shared/data is not here")
def test_a_row_off_by_a_tenth_is_refused_naming_the_file_the_cpd_and_the_row(tmp_path):
    text = _text(BIF / "asia.bif")
    bad = text.replace("table 0.01, 0.99;", "table 0.11, 0.99;", 1)
    assert bad != text
    path = tmp_path / "asia.bif"
    path.write_text(bad)
    with pytest.raises(cs.ModelError, match=r"asia.bif: CPD P\(asia\): expected every row \(last axis\) to sum to "
                                            r"1, got 1.1"):
        cs.read_bif(path)


def test_a_document_s_rows_within_rounding_are_renormalised_and_said_so():
    doc = {"variables": [{"name": "rain", "states": ["no", "yes"]}],
           "cpds": [{"child": "rain", "parents": [], "table": [0.8, 0.2000001]}]}
    with pytest.warns(RenormalisedWarning, match="weather.yaml: 1 rows of 1 conditional tables"):
        g = cs.build_model(doc, source="weather.yaml")
    assert g.cpd("rain").table.sum() == pytest.approx(1.0, abs=1e-15)
    doc["cpds"][0]["table"] = [0.8, 0.3]
    with pytest.raises(cs.ModelError, match=r"CPD P\(rain\): expected every row .* to sum to 1, got 1.1"):
        cs.build_model(doc)
