"""fit_potentials: pseudo-likelihood and likelihood, checked where the truth is known."""

from __future__ import annotations

import itertools

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import chainsearch as cs


def joint_data(g, n: int, seed: int) -> pd.DataFrame:
    """``n`` rows drawn exactly from ``g`` (small enough to enumerate), as a weighted table."""
    names = list(g.variables)
    p = cs.exact_joint(g, names)
    rng = np.random.default_rng(seed)
    counts = rng.multinomial(n, p.ravel())
    states = [g.states(v) for v in names]
    rows = list(itertools.product(*states))
    df = pd.DataFrame(rows, columns=names)
    df["n"] = counts
    return df[df["n"] > 0].reset_index(drop=True)


def grid_model(side: int, card: int, seed: int, *, tied: bool = False) -> cs.ChainGraph:
    """A side x side lattice of card-state variables: loops everywhere; random potentials."""
    rng = np.random.default_rng(seed)
    g = cs.ChainGraph()
    names = [f"x{r}{c}" for r in range(side) for c in range(side)]
    for v in names:
        g.add_variable(v, list(range(card)))
    shared = np.exp(0.8 * rng.standard_normal((card, card)))
    for r in range(side):
        for c in range(side):
            g.add_potential([f"x{r}{c}"], np.exp(0.5 * rng.standard_normal(card)))
            for dr, dc in ((0, 1), (1, 0)):
                if r + dr < side and c + dc < side:
                    table = shared if tied else np.exp(0.8 * rng.standard_normal((card, card)))
                    g.add_potential([f"x{r}{c}", f"x{r + dr}{c + dc}"], table)
    return g


def contrasts(g) -> np.ndarray:
    """The pairwise potentials' interaction contrasts log t[a,b] - log t[a,0] - log t[0,b] + log t[0,0],
    which do not depend on how a model splits its factors between overlapping potentials."""
    out = []
    for f in g.potentials:
        if len(f.variables) == 2:
            lt = np.log(f.table)
            out.append((lt - lt[:, :1] - lt[:1, :] + lt[0, 0])[1:, 1:].ravel())
    return np.concatenate(out)


def expected_counts(fitted, data, weights="n"):
    """The data's and the fitted model's counts of every potential's configurations."""
    w = data[weights].to_numpy(float)
    out = []
    for f in fitted.potentials:
        shape = f.table.shape
        codes = tuple(data[v].map({s: i for i, s in enumerate(fitted.states(v))}).to_numpy() for v in f.variables)
        observed = np.bincount(np.ravel_multi_index(codes, shape), weights=w, minlength=f.table.size).reshape(shape)
        model = w.sum() * cs.exact_joint(fitted, list(f.variables))
        out.append((observed, model))
    return out


def test_at_the_likelihood_fit_the_gradient_is_zero_exactly():
    """Moment matching: every potential's expected counts under the fit equal the data's."""
    truth = grid_model(3, 3, seed=1)
    data = joint_data(truth, 3000, seed=2)
    fitted = cs.fit_potentials(truth, data, method="likelihood", weights="n", tol=1e-12)
    for observed, model in expected_counts(fitted, data):
        np.testing.assert_allclose(model, observed, atol=1e-4 * data["n"].sum())


def test_with_parents_the_gradient_is_zero_given_each_parent_configuration():
    """A component with a CPD pointing into it: p(a, b, c | x) normalised per parent state."""
    g = cs.ChainGraph()
    for v in "xabc":
        g.add_variable(v, [0, 1])
    g.add_cpd("x", table=[0.3, 0.7])
    g.add_cpd("a", parents=["x"], table=[[0.8, 0.2], [0.25, 0.75]])
    g.add_potential(["a", "b"], [[2.0, 1.0], [1.0, 3.0]])
    g.add_potential(["b", "c"], [[1.0, 2.0], [2.0, 1.0]])
    g.add_potential(["a", "c"], [[3.0, 1.0], [1.0, 1.0]])
    data = joint_data(g, 4000, seed=3)
    fitted = cs.fit_potentials(g, data, method="likelihood", weights="n", tol=1e-12)
    w = data["n"].to_numpy(float)
    for f in fitted.potentials:
        observed = np.zeros(f.table.shape)
        np.add.at(observed, tuple(data[v].to_numpy() for v in f.variables), w)
        model = sum(data.loc[data["x"] == x, "n"].sum() * cs.exact_joint(fitted, list(f.variables), {"x": x})
                    for x in (0, 1))
        np.testing.assert_allclose(model, observed, atol=1e-4 * w.sum())
    # the CPDs are counted
    counted = cs.fit_counts(g, data, weights="n")
    for f in fitted.cpds:
        np.testing.assert_allclose(f.table, counted.cpd(f.child).table)


@pytest.mark.parametrize("method", ["pseudo-likelihood", "likelihood"])
def test_on_a_loopy_graph_the_fit_recovers_the_potentials_as_the_data_grow(method):
    truth = grid_model(3, 3, seed=4)
    errors = []
    for n in (500, 5000, 100000):
        data = joint_data(truth, n, seed=5)  # (a little L2: the smallest sample misses some configurations)
        fitted = cs.fit_potentials(truth, data, method=method, weights="n", l2=1e-4)
        errors.append(np.abs(contrasts(fitted) - contrasts(truth)).max())
    assert errors[2] < errors[1] < errors[0]
    assert errors[2] < 0.15  # the stated tolerance at 100,000 rows (log scale)


def test_the_likelihood_by_persistent_chains_recovers_tied_potentials():
    """inference="sampling": the package's own sampler estimates the expected counts."""
    truth = grid_model(3, 2, seed=6, tied=True)
    data = joint_data(truth, 50000, seed=7)
    exact = cs.fit_potentials(truth, data, method="likelihood", weights="n", tie="tables")
    sampled = cs.fit_potentials(truth, data, method="likelihood", weights="n", tie="tables", inference="sampling",
                                n_iter=400, n_chains=32, seed=0)
    again = cs.fit_potentials(truth, data, method="likelihood", weights="n", tie="tables", inference="sampling",
                              n_iter=400, n_chains=32, seed=0)
    assert np.abs(contrasts(sampled) - contrasts(exact)).max() < 0.15
    assert np.abs(contrasts(exact) - contrasts(truth)).max() < 0.1
    assert all(np.array_equal(a.table, b.table) for a, b in zip(sampled.potentials, again.potentials))
    # one table for every tied link
    pairs = [f.table for f in sampled.potentials if len(f.variables) == 2]
    assert all(np.array_equal(t, pairs[0]) for t in pairs)


def test_on_a_tree_likelihood_is_the_ratio_of_counts_and_pseudo_likelihood_agrees():
    """On a tree with unary and pairwise potentials, counting P(i) and P(i,j) / (P(i) P(j)) is the
    maximum-likelihood model; both fits give the same distribution."""
    rng = np.random.default_rng(8)
    g = cs.ChainGraph()
    names = ["a", "b", "c", "d", "e"]
    for v in names:
        g.add_variable(v, [0, 1, 2])
    edges = [("a", "b"), ("b", "c"), ("b", "d"), ("d", "e")]
    for v in names:
        g.add_potential([v], np.exp(rng.standard_normal(3)))
    for a, b in edges:
        g.add_potential([a, b], np.exp(rng.standard_normal((3, 3))))
    data = joint_data(g, 200000, seed=9)
    w = data["n"].to_numpy(float) / data["n"].sum()

    def freq(*vs):
        t = np.zeros((3,) * len(vs))
        np.add.at(t, tuple(data[v].to_numpy() for v in vs), w)
        return t

    counted = cs.ChainGraph()
    for v in names:
        counted.add_variable(v, [0, 1, 2])
    for v in names:
        counted.add_potential([v], freq(v))
    for a, b in edges:
        counted.add_potential([a, b], freq(a, b) / np.outer(freq(a), freq(b)))
    want = cs.exact_joint(counted, names)
    ml = cs.exact_joint(cs.fit_potentials(g, data, method="likelihood", weights="n", tol=1e-12), names)
    pl = cs.exact_joint(cs.fit_potentials(g, data, method="pseudo-likelihood", weights="n"), names)
    assert np.abs(ml - want).sum() / 2 < 1e-5       # total variation: the same model
    assert np.abs(pl - want).sum() / 2 < 0.01


def test_weights_count_as_repeated_rows():
    truth = grid_model(2, 2, seed=10)
    data = joint_data(truth, 300, seed=11)
    repeated = data.loc[data.index.repeat(data["n"])].drop(columns="n").reset_index(drop=True)
    a = cs.fit_potentials(truth, data, weights="n")
    b = cs.fit_potentials(truth, repeated)
    for fa, fb in zip(a.potentials, b.potentials):
        np.testing.assert_allclose(fa.table, fb.table, rtol=1e-5)


@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), method=st.sampled_from(["pseudo-likelihood", "likelihood"]),
       l2=st.sampled_from([0.0, 0.01]))
def test_fitted_tables_keep_structure_zeros_and_scale(seed, method, l2):
    rng = np.random.default_rng(seed)
    g = grid_model(2, 3, seed=seed % 1000)
    zero_at = int(rng.integers(0, 9))
    tables = [f.table.copy() for f in g.factors()]
    pair = next(k for k, f in enumerate(g.factors()) if len(f.variables) == 2)
    tables[pair].flat[zero_at] = 0.0
    g = g.with_tables(tables)
    data = joint_data(g, 2000, seed=seed % 997)
    before = [f.table.copy() for f in g.factors()]
    fitted = cs.fit_potentials(g, data, method=method, weights="n", l2=l2)
    assert fitted.factors()[pair].table.flat[zero_at] == 0.0
    for f in fitted.potentials:
        assert f.table.max() == pytest.approx(1.0) and (f.table >= 0).all()
    assert all(np.array_equal(a, f.table) for a, f in zip(before, g.factors()))  # g left as it was


def test_incomplete_data_and_unidentifiable_parameters_are_named():
    g = grid_model(2, 2, seed=12)
    data = joint_data(g, 500, seed=13)
    missing = data.astype(object)
    missing.loc[0, "x00"] = None
    with pytest.raises(cs.DataError, match="row 1, column 'x00'.*complete"):
        cs.fit_potentials(g, missing, weights="n")
    with pytest.raises(cs.DataError, match="no column for variable 'x11'"):
        cs.fit_potentials(g, data.drop(columns="x11"), weights="n")
    never = data[~((data["x00"] == 1) & (data["x01"] == 1))]
    with pytest.raises(cs.DataError, match=r"never show \{'x00': 1, 'x01': 1\}.*l2 > 0"):
        cs.fit_potentials(g, never, weights="n")
    cs.fit_potentials(g, never, weights="n", l2=0.01)  # regularised, it has a finite answer
    twice = g.copy()
    twice.add_potential(["x00", "x01"], np.ones((2, 2)))
    with pytest.raises(cs.ModelError, match="only their product is identified"):
        cs.fit_potentials(twice, data, weights="n")
    with pytest.raises(cs.ModelError, match="different shapes"):
        h = cs.ChainGraph()
        h.add_variable("a", [0, 1]); h.add_variable("b", [0, 1, 2])
        h.add_potential(["a"], [1.0, 1.0]); h.add_potential(["b"], [1.0, 1.0, 1.0])
        cs.fit_potentials(h, pd.DataFrame({"a": [0, 1], "b": [0, 2]}), tie=lambda f: "one")
    with pytest.raises(cs.OptionError, match="method"):
        cs.fit_potentials(g, data, method="counting")
    with pytest.raises(cs.OptionError, match="tie"):
        cs.fit_potentials(g, data, tie="everything")
