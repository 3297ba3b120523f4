import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import chainsearch as cs
from tests.strategies import chain_graphs


def base() -> cs.ChainGraph:
    g = cs.ChainGraph()
    g.add_variable("a", ["x", "y"])
    g.add_variable("b", ["x", "y", "z"])
    g.add_variable("c", ["x", "y"])
    g.add_cpd("b", parents=["a"], table=[[0.2, 0.3, 0.5], [0.1, 0.1, 0.8]])
    g.add_potential(["b", "c"], np.ones((3, 2)))
    return g


def snapshot(g: cs.ChainGraph) -> str:
    return json.dumps(cs.to_document(g)) + repr(sorted(g.graph.edges(data=True)))


def test_inspection():
    g = base()
    assert g.variables == ("a", "b", "c")
    assert g.states("b") == ("x", "y", "z") and g.cardinality("b") == 3
    assert g.parents("b") == ("a",) and g.children("a") == ("b",)
    assert g.neighbours("b") == ("c",) and g.neighbours("a") == ()
    assert [f.kind for f in g.factors()] == ["cpd", "potential"]
    assert g.cpd("b").variables == ("a", "b") and g.cpd("a") is None
    assert g.chain_components() == [frozenset({"a"}), frozenset({"b", "c"})]
    assert g.component_parents({"b", "c"}) == ("a",)
    assert repr(g) == "<ChainGraph: 3 variables, 1 CPD, 1 potential, 2 chain components>"
    assert "{b, c} <- {a}" in g.describe()
    assert "a" in g and len(g) == 3


def test_graph_marks_directed_and_undirected_edges_and_is_read_only():
    G = base().graph
    assert G.edges["a", "b"]["undirected"] is False
    assert G.edges["b", "c"]["undirected"] is True and G.edges["c", "b"]["undirected"] is True
    assert not G.has_edge("b", "a")
    assert G.nodes["b"]["states"] == ("x", "y", "z")
    with pytest.raises(Exception):
        G.add_edge("a", "c")


def test_tables_are_read_only_copies():
    g = base()
    t = np.array([[0.5, 0.5], [0.5, 0.5]])
    g.add_variable("d", [0, 1])
    g.add_cpd("d", parents=["c"], table=t)
    t[0, 0] = 7.0
    assert g.cpd("d").table[0, 0] == 0.5
    with pytest.raises(ValueError):
        g.cpd("d").table[0, 0] = 1.0


CASES = [
    ("add_variable", ("a", ["x"]), "variable 'a': the name is already used"),
    ("add_variable", ("", ["x"]), "expected a non-empty string"),
    ("add_variable", (3, ["x"]), "expected a non-empty string, got 3"),
    ("add_variable", ("d", []), "variable 'd': expected at least one state, got an empty list"),
    ("add_variable", ("d", ["x", "y", "x"]), r"expected distinct states.*repeated: \['x'\]"),
    ("add_variable", ("d", "xy"), "expected a sequence of state labels"),
    ("add_variable", ("d", [["unhashable"]]), "expected hashable state labels"),
    ("add_cpd", ("q", ["a"], [0.5, 0.5]), r"unknown variable\(s\) \['q'\]"),
    ("add_cpd", ("c", ["zz"], [0.5, 0.5]), r"unknown variable\(s\) \['zz'\]"),
    ("add_cpd", ("b", ["a"], [[1, 0, 0], [1, 0, 0]]), "already has a CPD"),
    ("add_cpd", ("a", ["a"], [[1, 0], [0, 1]]), "cannot be its own parent"),
    ("add_cpd", ("a", ["c", "c"], np.ones((2, 2, 2)) / 2), "expected distinct variables"),
    ("add_cpd", ("a", [], [0.3, 0.3, 0.4]), r"expected a table of shape \(2,\) \(a: 2\), got shape \(3,\)"),
    ("add_cpd", ("a", [], [0.3, 0.3]), r"expected every row \(last axis\) to sum to 1, got 0.6"),
    ("add_cpd", ("a", [], [1.5, -0.5]), "expected non-negative entries, got -0.5"),
    ("add_cpd", ("a", [], [np.nan, 1.0]), "expected finite entries, got nan"),
    ("add_cpd", ("a", [], [np.inf, 1.0]), "expected finite entries, got inf"),
    ("add_cpd", ("a", [], "abc"), "expected a numeric table"),
    ("add_cpd", ("a", ["c"], [[0.5, 0.5], [0.5, 0.5]]), r"would close the cycle c ~ b ~ a -> a|would close the cycle"),
    ("add_potential", (["a", "c"], np.ones((2, 2))), "joined by the directed path"),
    ("add_potential", (["a", "b"], np.ones((2, 3))), "joined by the directed path"),
    ("add_potential", (["c", "c"], np.ones((2, 2))), "expected distinct variables"),
    ("add_potential", ([], 1.0), "expected at least one variable"),
    ("add_potential", (["c"], [0.0, 0.0]), "all-zero table"),
    ("add_potential", (["c"], [1.0, -1.0]), "non-negative"),
    ("add_potential", (["b", "c"], np.ones((2, 3))), r"expected a table of shape \(3, 2\)"),
    ("add_potential", ("bc", np.ones(3)), "expected a sequence of variable names"),
]


@pytest.mark.parametrize("method, args, match", CASES)
def test_rejected_calls_raise_model_error_and_change_nothing(method, args, match):
    g = base()
    before = snapshot(g)
    with pytest.raises(cs.ModelError, match=match):
        getattr(g, method)(*args)
    assert snapshot(g) == before
    g.validate()
    assert isinstance(cs.ModelError("x"), ValueError) and isinstance(cs.ModelError("x"), cs.ChainsearchError)


def test_directed_cycle_and_partially_directed_cycle():
    g = cs.ChainGraph()
    for v in "pqrs":
        g.add_variable(v, [0, 1])
    g.add_cpd("q", ["p"], [[1, 0], [0, 1]])
    g.add_cpd("r", ["q"], [[1, 0], [0, 1]])
    with pytest.raises(cs.ModelError, match=r"r -> p would close the cycle p ~ q ~ r -> p"):
        g.add_cpd("p", ["r"], [[1, 0], [0, 1]])
    # s - p undirected, then s <- r closes p -> q -> r -> s - p
    g.add_potential(["s", "p"], np.ones((2, 2)))
    with pytest.raises(cs.ModelError, match="would close the cycle"):
        g.add_cpd("s", ["r"], [[1, 0], [0, 1]])
    g.validate()


@settings(max_examples=100, deadline=None)
@given(ops=st.lists(st.tuples(st.integers(0, 2), st.integers(0, 10**6)), min_size=1, max_size=25))
def test_random_operations_raise_only_model_error_and_keep_the_model_valid(ops):
    g = cs.ChainGraph()
    for kind, seed in ops:
        rng = np.random.default_rng(seed)
        names = list(g.variables) + ["ghost"]
        before = snapshot(g)
        try:
            if kind == 0:
                n = int(rng.integers(0, 3))
                states = [str(s) for s in rng.integers(0, 3, size=n)]
                g.add_variable(str(rng.choice(["a", "b", "c", "d", "e", ""])), states)
            else:
                k = int(rng.integers(1, 4))
                vs = [str(v) for v in rng.choice(names, size=k)]
                shape = tuple(g.cardinality(v) if v in g else 2 for v in vs)
                shape = shape if rng.random() < 0.8 else shape + (2,)
                t = rng.random(shape)
                if rng.random() < 0.3:
                    t.flat[0] = rng.choice([-1.0, np.nan, np.inf])
                if kind == 1:
                    with np.errstate(invalid="ignore"):
                        t = t / t.sum(axis=-1, keepdims=True) if rng.random() < 0.8 else t
                    g.add_cpd(vs[-1], vs[:-1], t)
                else:
                    g.add_potential(vs, t)
        except cs.ModelError:
            assert snapshot(g) == before
        g.validate()


@settings(max_examples=50, deadline=None)
@given(g=chain_graphs())
def test_random_valid_graphs_validate_and_components_are_topological(g):
    g.validate()
    comps = g.chain_components()
    assert sorted(v for c in comps for v in c) == sorted(g.variables)
    seen: set = set()
    for c in comps:
        assert set(g.component_parents(c)) <= seen
        seen |= c


def test_with_tables_and_copy():
    g = base()
    new = g.with_tables([[[0.5, 0.25, 0.25], [1 / 3, 1 / 3, 1 / 3]], np.full((3, 2), 2.0)])
    assert new.cpd("b").table[0, 0] == 0.5 and g.cpd("b").table[0, 0] == 0.2
    with pytest.raises(cs.ModelError, match="expected 2 tables, got 1"):
        g.with_tables([np.ones(2)])
    c = g.copy()
    c.add_variable("z", [0])
    assert "z" not in g and c != g and g.copy() == g


def rebuilt_without(g: cs.ChainGraph, gone: set) -> cs.ChainGraph:
    """The model ``g`` built again from nothing without the variables ``gone`` and their factors."""
    new = cs.ChainGraph()
    for v in g.variables:
        if v not in gone:
            new.add_variable(v, g.states(v))
    for f in g.factors():
        if gone.isdisjoint(f.variables):
            if f.kind == "cpd":
                new.add_cpd(f.child, f.parents, f.table)
            else:
                new.add_potential(f.variables, f.table)
    return new


@settings(max_examples=60, deadline=None)
@given(g=chain_graphs(), data=st.data())
def test_removing_variables_gives_the_model_built_without_them(g, data):
    gone = set(data.draw(st.lists(st.sampled_from(g.variables), unique=True)))
    expected = rebuilt_without(g, gone)
    g.remove_variables(sorted(gone))
    assert g == expected and g.variables == expected.variables
    assert g.chain_components() == expected.chain_components()
    assert dict(g.positions) == {v: i for i, v in enumerate(g.variables)}
    assert sorted(g.graph.edges(data=True)) == sorted(expected.graph.edges(data=True))
    g.validate()
    # and it goes on as a model: a new variable joins like any other
    g.add_variable("new", [0, 1])
    if len(g.variables) > 1:
        g.add_potential([g.variables[0], "new"], np.ones((g.cardinality(g.variables[0]), 2)))
    g.validate()


@settings(max_examples=40, deadline=None)
@given(g=chain_graphs(), data=st.data())
def test_removing_factors_and_adding_them_back_in_another_order_is_the_same_model(g, data):
    factors = g.factors()
    gone = data.draw(st.lists(st.sampled_from(factors), unique_by=id)) if factors else []
    before = g.copy()
    g.remove_factors(gone)
    assert len(g.factors()) == len(factors) - len(gone)
    for f in reversed(gone):  # back, in the reverse order, potentials with their axes reversed
        if f.kind == "cpd":
            g.add_cpd(f.child, f.parents, f.table)
        else:
            g.add_potential(f.variables[::-1], np.transpose(f.table))
    assert g.equivalent(before) and before.equivalent(g)
    g.validate()


def test_bad_removals_are_named_and_change_nothing():
    g = base()
    before = snapshot(g)
    with pytest.raises(cs.ModelError, match="unknown variable"):
        g.remove_variables(["a", "ghost"])
    with pytest.raises(cs.ModelError, match="distinct"):
        g.remove_variables(["a", "a"])
    with pytest.raises(cs.ModelError, match="sequence of variable names"):
        g.remove_variables("a")
    other = base()
    with pytest.raises(cs.ModelError, match="not a factor of this model"):
        g.remove_factors([other.potentials[0]])
    with pytest.raises(cs.ModelError, match="expected a ChainGraph"):
        g.equivalent("a")
    assert snapshot(g) == before


def test_equivalent_tells_different_models_apart():
    g = base()
    other = base()
    assert g.equivalent(other)
    other.add_potential(["c"], [1.0, 1.0])  # a repeat counts, even of ones
    assert not g.equivalent(other)
    third = base()
    third.remove_factors([third.potentials[0]])
    third.add_potential(["b", "c"], np.full((3, 2), 2.0))
    assert not g.equivalent(third)
