import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import chainsearch as cs
from tests.strategies import brute_force_joint, brute_force_marginals, chain_graphs, evidence_for


def sprinkler() -> cs.ChainGraph:
    g = cs.ChainGraph()
    g.add_variable("rain", ["no", "yes"])
    g.add_variable("wet", ["no", "yes"])
    g.add_cpd("rain", table=[0.8, 0.2])
    g.add_cpd("wet", parents=["rain"], table=[[0.9, 0.1], [0.2, 0.8]])
    return g


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_marginals_equal_brute_force(data):
    g = data.draw(chain_graphs(max_variables=8))
    ev = data.draw(evidence_for(g))
    expected, p_e = brute_force_marginals(g, ev)
    got = cs.exact_marginals(g, evidence=ev)
    assert set(got) == set(g.variables)
    for v in g.variables:
        np.testing.assert_allclose(got[v], expected[v], atol=1e-10, rtol=0)
        assert got[v].sum() == pytest.approx(1.0, abs=1e-12)
    assert cs.probability_of_evidence(g, ev) == pytest.approx(p_e, rel=1e-9, abs=1e-300)


@settings(max_examples=80, deadline=None)
@given(data=st.data())
def test_zero_probability_evidence_is_an_evidence_error(data):
    g = data.draw(chain_graphs(max_variables=6, zeros=True))
    ev = data.draw(evidence_for(g, max_size=4))
    with np.errstate(invalid="ignore", divide="ignore"):
        joint = brute_force_joint(g)
        expected, p_e = brute_force_marginals(g, ev)
    if np.isnan(joint).any():  # a component with zero total weight: no distribution at all
        with pytest.raises(cs.ModelError, match="total weight zero"):
            cs.exact_marginals(g, evidence=ev)
        return
    if p_e > 1e-300:
        got = cs.exact_marginals(g, evidence=ev)
        for v in g.variables:
            np.testing.assert_allclose(got[v], expected[v], atol=1e-10, rtol=0)
    else:
        with pytest.raises(cs.EvidenceError, match="probability zero"):
            cs.exact_marginals(g, evidence=ev)
        assert cs.log_probability_of_evidence(g, ev) == -np.inf


@settings(max_examples=60, deadline=None)
@given(data=st.data())
def test_joint_of_query_variables_equals_brute_force(data):
    g = data.draw(chain_graphs(max_variables=6))
    query = data.draw(st.lists(st.sampled_from(g.variables), min_size=1, max_size=3, unique=True))
    joint = brute_force_joint(g)
    names = list(g.variables)
    other = tuple(i for i, v in enumerate(names) if v not in query)
    expected = joint.sum(axis=other)
    # brute-force axes follow model order; reorder to the query's order
    kept = [v for v in names if v in query]
    expected = np.transpose(expected, [kept.index(v) for v in query])
    np.testing.assert_allclose(cs.exact_joint(g, query), expected, atol=1e-10)


def test_lwf_normalises_a_component_with_parents_per_parent_configuration():
    # A CPD into a variable with undirected neighbours is one more factor of that component.
    g = cs.ChainGraph()
    for v in ("p", "a", "b"):
        g.add_variable(v, [0, 1])
    g.add_cpd("p", table=[0.3, 0.7])
    g.add_potential(["a", "b"], [[5.0, 1.0], [1.0, 5.0]])
    g.add_cpd("a", parents=["p"], table=[[0.9, 0.1], [0.1, 0.9]])
    m = cs.exact_marginals(g)
    np.testing.assert_allclose(m["p"], [0.3, 0.7], atol=1e-12)  # children do not change the root
    expected, _ = brute_force_marginals(g, {})
    for v in g.variables:
        np.testing.assert_allclose(m[v], expected[v], atol=1e-12)


def test_contract_example_and_probability_of_evidence():
    g = sprinkler()
    m = cs.exact_marginals(g, evidence={"wet": "yes"})
    np.testing.assert_allclose(m["rain"], [0.08 / 0.24, 0.16 / 0.24])
    np.testing.assert_array_equal(m["wet"], [0.0, 1.0])
    assert cs.probability_of_evidence(g, {"wet": "yes"}) == pytest.approx(0.24)
    assert cs.log_probability_of_evidence(g, {}) == 0.0
    j = cs.exact_joint(g, ["wet", "rain"])
    np.testing.assert_allclose(j, [[0.72, 0.04], [0.08, 0.16]])


@pytest.mark.parametrize(
    "evidence, match",
    [
        ({"snow": "yes"}, "unknown variable 'snow'"),
        ({"wet": "maybe"}, r"unknown state; 'wet' has states \['no', 'yes'\]"),
        (["wet"], "expected a mapping"),
    ],
)
def test_bad_evidence_raises_evidence_error(evidence, match):
    with pytest.raises(cs.EvidenceError, match=match):
        cs.exact_marginals(sprinkler(), evidence=evidence)


def test_impossible_evidence_names_the_evidence():
    g = cs.ChainGraph()
    g.add_variable("a", ["x", "y"])
    g.add_variable("b", ["x", "y"])
    g.add_cpd("a", table=[1.0, 0.0])
    g.add_cpd("b", parents=["a"], table=[[1.0, 0.0], [0.5, 0.5]])
    with pytest.raises(cs.EvidenceError, match=r"\{'b': 'y'\} has probability zero"):
        cs.exact_marginals(g, evidence={"b": "y"})


def test_factor_size_limit_raises_inference_error_not_memory_error():
    g = cs.ChainGraph()
    n = 12
    for i in range(n):
        g.add_variable(f"x{i}", list(range(6)))
    rng = np.random.default_rng(0)
    for i in range(n):  # a dense clique of pairwise potentials: treewidth n - 1
        for j in range(i + 1, n):
            g.add_potential([f"x{i}", f"x{j}"], rng.random((6, 6)) + 0.1)
    with pytest.raises(cs.InferenceError, match="max_factor_size"):
        cs.exact_marginals(g, max_factor_size=10_000)


def test_isolated_variable_is_uniform_and_evidence_on_it_counts():
    g = sprinkler()
    g.add_variable("coin", ["h", "t", "edge"])
    np.testing.assert_allclose(cs.exact_marginals(g)["coin"], [1 / 3] * 3)
    assert cs.probability_of_evidence(g, {"coin": "h", "wet": "yes"}) == pytest.approx(0.24 / 3)


def test_cache_follows_model_changes():
    g = sprinkler()
    before = cs.exact_marginals(g)["wet"]
    g.add_variable("dry", ["no", "yes"])
    g.add_potential(["dry"], [1.0, 3.0])
    after = cs.exact_marginals(g)
    np.testing.assert_allclose(after["wet"], before)
    np.testing.assert_allclose(after["dry"], [0.25, 0.75])


@pytest.mark.parametrize("bad", ["rain", 3, ["rain", "rain"], ["rain", 1], {"rain": 1}])
def test_a_query_given_as_one_string_a_number_or_with_repeats_is_refused(bad):
    from chainsearch.inference.compare import compare_samplers
    from chainsearch.inference.exact import exact_joint

    g = cs.ChainGraph()
    g.add_variable("rain", ["no", "yes"])
    g.add_variable("wet", ["no", "yes"])
    g.add_cpd("rain", table=[0.8, 0.2])
    g.add_cpd("wet", parents=["rain"], table=[[0.9, 0.1], [0.2, 0.8]])
    before = g.copy()
    with pytest.raises(cs.EvidenceError, match="^variables: expected"):
        cs.exact_marginals(g, variables=bad)
    with pytest.raises(cs.EvidenceError, match="^variables: expected"):
        exact_joint(g, bad)
    with pytest.raises(cs.EvidenceError, match="^marginals: expected"):
        cs.sample(g, n_samples=20, seed=0).marginals(bad)
    if isinstance(bad, str):
        with pytest.raises(cs.OptionError, match="^samplers: expected a sequence of names, got the single string"):
            compare_samplers(g, bad, n_samples=20)
    assert g == before
