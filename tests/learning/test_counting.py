import warnings
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import chainsearch as cs

BIF_DIR = Path(__file__).resolve().parents[2] / ".." / "shared" / "data" / "real" / "bif"
BIF_FILES = sorted(BIF_DIR.glob("*.bif")) if BIF_DIR.is_dir() else []


def forward_sample(bn, n, seed):
    from pgmpy.sampling import BayesianModelSampling

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return BayesianModelSampling(bn).forward_sample(size=n, seed=seed, show_progress=False)


@pytest.mark.skipif(not BIF_FILES, reason="../shared/data/real/bif is not available")
@pytest.mark.parametrize("path", BIF_FILES, ids=lambda p: p.stem)
@pytest.mark.parametrize("pseudocount", [0.0, 1.0])
def test_counting_agrees_with_pgmpy_estimators(path, pseudocount):
    from pgmpy.parameter_estimator import DiscreteBayesianEstimator, DiscreteMLE
    from pgmpy.readwrite import BIFReader

    bn = BIFReader(str(path)).get_model()
    data = forward_sample(bn, 1500, seed=1)
    g = cs.from_pgmpy(bn)
    fitted = cs.fit_counts(g, data, pseudocount=pseudocount)
    state_names = {v: list(g.states(v)) for v in g.variables}
    if pseudocount == 0:
        est = DiscreteMLE(state_names=state_names).fit(bn, data)
    else:
        est = DiscreteBayesianEstimator(state_names=state_names, prior_type="dirichlet", pseudo_counts=pseudocount).fit(bn, data)
    theirs = cs.from_pgmpy(_with_cpds(bn, est.parameters_))
    for v in g.variables:
        ours, other = fitted.cpd(v), theirs.cpd(v)
        # pgmpy may order the parents differently: align the axes by name
        perm = [other.variables.index(u) for u in ours.variables]
        np.testing.assert_allclose(ours.table, np.transpose(other.table, perm), atol=1e-12, err_msg=v)


def _with_cpds(bn, cpds):
    from pgmpy.models import DiscreteBayesianNetwork

    new = DiscreteBayesianNetwork()
    new.add_nodes_from(bn.nodes())
    new.add_edges_from(bn.edges())
    new.add_cpds(*cpds)
    return new


def chain():
    g = cs.ChainGraph()
    g.add_variable("p", ["x", "y"])
    g.add_variable("a", ["0", "1", "2"])
    g.add_variable("b", ["0", "1"])
    g.add_cpd("p", table=[0.5, 0.5])
    g.add_potential(["a", "b"], np.ones((3, 2)))
    g.add_cpd("a", parents=["p"], table=np.full((2, 3), 1 / 3))
    return g


def test_potentials_become_empirical_joints_and_aggregated_rows_match_repeated_rows():
    rows = pd.DataFrame({"p": ["x", "y", "y", "x"], "a": ["0", "2", "2", "1"], "b": ["1", "0", "0", "1"], "n": [3, 1, 2, 4]})
    repeated = rows.loc[rows.index.repeat(rows["n"])].drop(columns="n")
    f1 = cs.fit_counts(chain(), rows, weights="n")
    f2 = cs.fit_counts(chain(), repeated)
    assert f1 == f2
    joint = f1.potentials[0].table
    np.testing.assert_allclose(joint, [[0, 3 / 10], [0, 4 / 10], [3 / 10, 0]])
    np.testing.assert_allclose(f1.cpd("a").table, [[3 / 7, 4 / 7, 0], [0, 0, 1]])


def test_unseen_parent_configurations_are_uniform_and_the_input_model_is_untouched():
    g = chain()
    before = cs.to_document(g)
    fitted = cs.fit_counts(g, pd.DataFrame({"p": ["x"], "a": ["1"], "b": ["0"]}))
    np.testing.assert_allclose(fitted.cpd("a").table[1], [1 / 3] * 3)
    assert cs.to_document(g) == before


@pytest.mark.parametrize(
    "data, kw, match",
    [
        (pd.DataFrame({"p": ["x"], "a": ["0"]}), {}, "no column for variable 'b'"),
        (pd.DataFrame({"p": ["x", "z"], "a": ["0", "0"], "b": ["0", "0"]}), {}, r"row 2, column 'p': state 'z' is not one of \['x', 'y'\]"),
        (pd.DataFrame({"p": ["x"], "a": [None], "b": ["0"]}), {}, "row 1, column 'a'"),
        (pd.DataFrame({"p": [], "a": [], "b": []}), {}, "empty"),
        (pd.DataFrame({"p": ["x"], "a": ["0"], "b": ["0"]}), {"weights": [-1.0]}, "weights must be finite and non-negative"),
        (pd.DataFrame({"p": ["x"], "a": ["0"], "b": ["0"]}), {"weights": "count"}, "weights column 'count' not in the data"),
    ],
)
def test_bad_data_raises_data_error(data, kw, match):
    with pytest.raises(cs.DataError, match=match):
        cs.fit_counts(chain(), data, **kw)
