import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

import chainsearch as cs
from chainsearch.inference import suwa_todo
from chainsearch.inference.compile import compile_model
from tests.strategies import brute_force_marginals, chain_graphs, evidence_for


def two_views() -> cs.ChainGraph:
    from chainsearch._datasets import dataset_path

    return cs.load_model(dataset_path("models", "two-viewpoints.yaml"))


@pytest.mark.parametrize("sampler", cs.samplers())
@settings(max_examples=15, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_every_sampler_agrees_with_exact_inference(sampler, data):
    g = data.draw(chain_graphs(max_variables=6, max_states=3))
    ev = data.draw(evidence_for(g, max_size=2))
    exact = cs.exact_marginals(g, evidence=ev)
    r = cs.sample(g, evidence=ev, sampler=sampler, n_samples=10000, n_chains=4, burn_in=500, seed=0)
    got = r.marginals()
    se = r.mcse()
    for v in g.variables:
        err = np.abs(got[v] - exact[v])
        assert err.max() <= 0.02, (v, got[v], exact[v])
        tol = 4 * np.nan_to_num(se[v], nan=0.0) + 1e-9
        assert (err <= np.maximum(tol, 2e-3)).all(), (v, err, se[v])
        assert got[v].sum() == pytest.approx(1.0, abs=1e-6)


@pytest.mark.parametrize("sampler", cs.samplers())
def test_same_seed_gives_identical_draws(sampler):
    g = two_views()
    ev = {"O[toothbrush,1]": "yes"}
    a = cs.sample(g, evidence=ev, sampler=sampler, n_samples=200, seed=7)
    b = cs.sample(g, evidence=ev, sampler=sampler, n_samples=200, seed=7)
    c = cs.sample(g, evidence=ev, sampler=sampler, n_samples=200, seed=8)
    np.testing.assert_array_equal(a.draws, b.draws)
    assert a.draws.shape == (4, 200, len(g.variables))
    assert not np.array_equal(a.kept_draws, c.kept_draws)


def test_draws_hold_evidence_and_are_joint_draws():
    g = two_views()
    ev = {"O[toothbrush,1]": "yes", "O[mug,1]": "no"}
    r = cs.sample(g, evidence=ev, n_samples=4000, seed=1)
    d = r.draws
    names = list(g.variables)
    assert (d[:, :, names.index("O[toothbrush,1]")] == 1).all()
    exact = cs.exact_marginals(g, evidence=ev)
    # frequencies of the ancestrally drawn absorbed variables match too
    for v in ("E[mug,2]", "O[toothbrush,2]"):
        freq = np.bincount(d[:, :, names.index(v)].ravel(), minlength=2) / d[:, :, 0].size
        np.testing.assert_allclose(freq, exact[v], atol=0.02)


def test_leaves_with_observed_children_are_summed_out():
    g = two_views()
    m = compile_model(g, {"O[mug,1]": "yes"})
    kept = {g.variables[i] for i in m.kept}
    assert kept == {"V1", "V2"}  # E and O are absorbed into unary factors on V


def test_evidence_on_a_sampled_variable_is_applied_by_reduction():
    g = two_views()
    r = cs.sample(g, evidence={"V1": "kitchen"}, n_samples=3000, seed=0)
    assert r.kept_variables == ("V2",)
    exact = cs.exact_marginals(g, evidence={"V1": "kitchen"})
    np.testing.assert_allclose(r.marginals()["E[mug,2]"], exact["E[mug,2]"], atol=0.01)


def test_diagnostics_table():
    r = cs.sample(two_views(), evidence={"O[mug,1]": "yes"}, sampler="gibbs", n_samples=1000, seed=0)
    d = r.diagnostics(["V1", "V2", "E[mug,1]", "O[mug,1]"])
    assert list(d.columns) == ["ess_bulk", "rhat", "tau_int", "mcse"]
    assert d.loc["V1", "rhat"] < 1.05 and d.loc["V1", "ess_bulk"] > 100
    assert np.isnan(d.loc["O[mug,1]", "tau_int"])  # observed: never varies
    assert 0 < r.flip_rate < 1 and r.n_updates == 4 * 2 * 1200


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"sampler": "hamiltonian"}, "expected one of"),
        ({"n_samples": 0}, "n_samples: expected an integer >= 1, got 0"),
        ({"burn_in": -1}, "burn_in"),
        ({"thin": 1.5}, "thin"),
    ],
)
def test_bad_arguments(kwargs, match):
    with pytest.raises(cs.OptionError, match=match):
        cs.sample(two_views(), **kwargs)
    with pytest.raises(cs.EvidenceError):
        cs.sample(two_views(), evidence={"V9": "x"})


def sticky_pair():
    """Two binary variables that almost never disagree: a chain stays in the mode it starts in."""
    g = cs.ChainGraph()
    for v in "ab":
        g.add_variable(v, [0, 1])
    g.add_potential(["a", "b"], [[1e6, 1.0], [1.0, 1e6]])
    return g


@pytest.mark.parametrize("sampler", ["gibbs", "suwa-todo"])
def test_chains_start_where_initial_says_and_continue_from_last_states(sampler):
    g = sticky_pair()
    for mode in (0, 1):
        r = cs.sample(g, sampler=sampler, n_samples=50, n_chains=3, burn_in=0, seed=0,
                      initial={"a": mode, "b": mode, "not in the model": 1})
        assert (r.kept_draws == mode).all()
        assert r.last_states() == [{"a": mode, "b": mode}] * 3
        again = cs.sample(g, sampler=sampler, n_samples=50, n_chains=3, burn_in=0, seed=1, initial=r.last_states())
        assert (again.kept_draws == mode).all()
    # one mapping per chain
    r = cs.sample(g, sampler=sampler, n_samples=20, n_chains=2, burn_in=0, seed=0,
                  initial=[{"a": 0, "b": 0}, {"a": 1, "b": 1}])
    assert (r.kept_draws[0] == 0).all() and (r.kept_draws[1] == 1).all()


@pytest.mark.parametrize("initial, match", [
    ({"a": 2}, "'a' has states 0..1, got 2"),
    ({"a": "yes"}, "'a' has states"),
    ([{"a": 0}], "2 mappings"),
])
def test_bad_initial_states_are_named(initial, match):
    with pytest.raises(cs.OptionError, match=match):
        cs.sample(sticky_pair(), n_samples=5, n_chains=2, initial=initial)


def test_register_a_third_party_kernel():
    class Independent:
        """Draws every kept variable from its unary term, ignoring neighbours (wrong on purpose)."""

        def __init__(self, model):
            self.model = model

        def init(self, rng, n_chains):
            from chainsearch.inference.sweep import SweepState

            return SweepState(np.zeros((n_chains, self.model.n_kept), dtype=np.int64))

        def step(self, rng, state):
            from chainsearch.inference.sweep import SweepInfo, SweepState

            x = (rng.random(state.x.shape) < 0.5).astype(np.int64)
            return SweepState(x), SweepInfo(x.size, int((x != state.x).sum()))

    cs.register_sampler("coin", Independent)
    try:
        assert "coin" in cs.samplers()
        with pytest.raises(cs.OptionError, match="already registered"):
            cs.register_sampler("coin", Independent)
        g = cs.ChainGraph()
        g.add_variable("a", [0, 1])
        r = cs.sample(g, sampler="coin", n_samples=2000, seed=0)
        assert r.kept_conditionals is None
        np.testing.assert_allclose(r.marginals()["a"], [0.5, 0.5], atol=0.03)
    finally:
        from chainsearch.inference.sampling import _REGISTRY

        _REGISTRY.pop("coin", None)


weights = st.lists(st.floats(0.01, 10.0), min_size=1, max_size=8).map(np.array)


@settings(max_examples=200, deadline=None)
@given(w=weights)
def test_suwa_todo_transition_matrix_balance_and_rejection(w):
    P = suwa_todo.transition_matrix(w)
    S = w.sum()
    np.testing.assert_allclose(P.sum(axis=1), 1.0, atol=1e-12)
    assert (P >= -1e-15).all()
    np.testing.assert_allclose(w @ P, w, atol=1e-12 * S)  # global balance
    stay = (w * np.diag(P)).sum() / S
    assert stay == pytest.approx(max(0.0, 2 * w.max() - S) / S, abs=1e-12)


@settings(max_examples=100, deadline=None)
@given(w=weights)
def test_suwa_todo_kernel_realises_the_transition_matrix(w):
    P = suwa_todo.transition_matrix(w)
    n = 4000
    u = (np.arange(n) + 0.5) / n  # a fine grid: frequencies are exact up to 1/n
    for cur in range(w.size):
        picks = [suwa_todo.select(w, w.size, cur, x) for x in u]
        freq = np.bincount(picks, minlength=w.size) / n
        np.testing.assert_allclose(freq, P[cur], atol=2.0 / n + 1e-12)


def test_suwa_todo_never_repeats_a_free_variable_when_no_weight_dominates():
    g = cs.ChainGraph()
    g.add_variable("x", list(range(5)))
    g.add_potential(["x"], [1.0, 2.0, 3.0, 2.5, 1.5])  # w_max = 3 <= S/2 = 5
    r = cs.sample(g, sampler="suwa-todo", n_samples=2000, n_chains=2, burn_in=0, seed=0)
    d = r.kept_draws[:, :, 0]
    assert (d[:, 1:] != d[:, :-1]).all()
    np.testing.assert_allclose(r.marginals()["x"], np.array([1.0, 2.0, 3.0, 2.5, 1.5]) / 10, atol=1e-6)


@settings(max_examples=40, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.filter_too_much, HealthCheck.too_slow])
@given(data=st.data())
def test_every_sampler_refuses_evidence_of_probability_zero(data):
    # as exact inference does: never marginals made up from impossible evidence; the model is
    # left as it was
    g = data.draw(chain_graphs(max_variables=5, max_states=3, zeros=True))
    evidence = data.draw(evidence_for(g, max_size=3))
    _, p_e = brute_force_marginals(g, evidence)
    assume(np.isfinite(p_e) and p_e == 0.0)
    before = g.copy()
    with pytest.raises(cs.EvidenceError):
        cs.exact_marginals(g, evidence=evidence)
    for name in cs.samplers():
        with pytest.raises(cs.EvidenceError, match="probability zero") as info:
            cs.sample(g, evidence=evidence, sampler=name, n_samples=30, burn_in=10, n_chains=2, seed=0)
        assert repr(evidence)[:40] in str(info.value)
    assert g == before
    g.validate()


def test_impossible_evidence_names_what_makes_it_impossible():
    g = cs.ChainGraph()
    g.add_variable("rain", ["no", "yes"])
    g.add_variable("wet", ["no", "yes"])
    g.add_variable("a", ["0", "1"])
    g.add_variable("b", ["0", "1"])
    g.add_cpd("rain", table=[0.8, 0.2])
    g.add_cpd("wet", parents=["rain"], table=[[1.0, 0.0], [0.2, 0.8]])
    g.add_potential(["a", "b"], [[1.0, 0.0], [0.0, 1.0]])
    for ev, match in (({"rain": "no", "wet": "yes"}, "the evidence on 'rain' and the variables below it"),
                      ({"a": "0", "b": "1"}, r"the factor over \['a', 'b'\] is zero")):
        with pytest.raises(cs.EvidenceError, match=match):
            cs.sample(g, evidence=ev, n_samples=10, seed=0)
    assert cs.sample(g, evidence={"a": "1"}, n_samples=50, seed=0).marginals(["b"])["b"][1] == 1.0


@pytest.mark.parametrize("card", [2, 3, 7, 9])  # padded rows of 2, 4, 8 (compiled as constants) and 12
@pytest.mark.parametrize("sampler", ["gibbs", "suwa-todo", "metropolis"])
def test_the_sweep_compiled_for_a_row_width_draws_what_the_general_sweep_draws(card, sampler):
    """The sweep is compiled with the padded row width as a constant for 2, 4 and 8 states; the
    draws are those of the same sweep reading the width at run time, bit for bit."""
    from chainsearch.inference.sweep import FIXED_WIDTHS, SweepKernel, row_width

    rng = np.random.default_rng(card)
    g = cs.ChainGraph()
    for i in range(12):
        g.add_variable(f"x{i}", list(range(card)))
        g.add_potential([f"x{i}"], np.exp(rng.normal(size=card)))
    for i in range(12):
        for j in (i + 1, i + 3):
            if j < 12:
                g.add_potential([f"x{i}", f"x{j}"], np.exp(0.5 * rng.normal(size=(card, card))))
    g.add_variable("y", [0, 1])
    g.add_potential(["x0", "x1", "y"], np.exp(rng.normal(size=(card, card, 2))))  # a factor over three
    m = compile_model(g)
    fixed = row_width(m)
    assert (len(fixed) in FIXED_WIDTHS) == (m.unary.shape[1] in FIXED_WIDTHS)
    runs = []
    for width in (fixed, ()):
        kernel = SweepKernel(m, sampler)
        kernel._width = width
        state = kernel.init(np.random.default_rng(0), 3)
        state, _, draws, cond = kernel.run(np.random.default_rng(1), state, 200, conditionals=True)
        stepped, _ = kernel.step(np.random.default_rng(2), state)
        runs.append((draws, cond, stepped.x))
    for a, b in zip(*runs):
        np.testing.assert_array_equal(a, b)


def test_draws_that_cannot_fit_in_memory_are_refused_before_allocating():
    m = cs.datasets.model()
    with pytest.raises(cs.InferenceError, match=r"^n_samples: 1000000000000 draws .* of 4 chains .* would need"):
        cs.sample(m, n_samples=10**12, n_chains=4, seed=0)
    assert cs.sample(m, n_samples=50, n_chains=2, seed=0).kept_draws.shape[:2] == (2, 50)   # still fine


def test_a_model_with_nothing_to_sample_returns_at_once_whatever_n_samples():
    g = cs.ChainGraph()
    g.add_variable("rain", ["no", "yes"])
    g.add_variable("wet", ["no", "yes"])
    g.add_cpd("rain", table=[0.8, 0.2])
    g.add_cpd("wet", parents=["rain"], table=[[0.9, 0.1], [0.2, 0.8]])
    r = cs.sample(g, evidence={"wet": "yes"}, n_samples=10**12, seed=0)   # every variable summed out exactly
    assert r.kept_variables == () and r.n_updates == 0
    np.testing.assert_allclose(r.marginals()["rain"], [1 / 3, 2 / 3])


def test_rao_blackwell_for_a_kernel_that_only_steps_is_refused():
    class StepOnly:
        def __init__(self, model):
            self.inner = cs.inference.sampling._REGISTRY["gibbs"](model)

        def init(self, rng, n_chains):
            return self.inner.init(rng, n_chains)

        def step(self, rng, state):
            return self.inner.step(rng, state)

    cs.register_sampler("step-only", StepOnly)
    try:
        m = cs.datasets.model()
        with pytest.raises(cs.OptionError, match="^rao_blackwell: sampler 'step-only' only steps"):
            cs.sample(m, sampler="step-only", n_samples=20, seed=0, rao_blackwell=True)
        assert cs.sample(m, sampler="step-only", n_samples=20, seed=0).kept_conditionals is None
    finally:
        cs.inference.sampling._REGISTRY.pop("step-only")


@pytest.mark.parametrize("sampler", cs.samplers())
@pytest.mark.parametrize("seed", [-1, -2**40])
def test_a_negative_seed_is_an_option_error_for_every_sampler(sampler, seed):
    with pytest.raises(cs.OptionError, match=f"^seed: expected None, an int of at least 0 .* got {seed}"):
        cs.sample(cs.datasets.model(), sampler=sampler, n_samples=10, seed=seed)


@pytest.mark.parametrize("kwargs", [dict(thin=10**12), dict(burn_in=10**12)])
def test_sweeps_whose_draws_cannot_fit_are_refused_before_allocating(kwargs):
    with pytest.raises(cs.InferenceError, match="would need .* GiB"):
        cs.sample(cs.datasets.model(), n_samples=1, seed=0, **kwargs)
