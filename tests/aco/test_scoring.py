"""The compiled path scores against their array form: equal to the bit, so plans are unchanged."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from chainsearch import aco
from chainsearch.aco import _scoring
from chainsearch.aco._path_kernels import pairwise_sum
from chainsearch.aco._scoring import _array_scores, score_paths


@settings(max_examples=300, deadline=None)
@given(st.integers(1, 128), st.integers(0, 2**32 - 1))
def test_the_pairwise_sum_is_numpys(n, seed):
    rng = np.random.default_rng(seed)
    a = rng.standard_normal(n + 5) * 10.0 ** rng.uniform(-8, 8, n + 5)
    assert pairwise_sum(a, 3, n) == a[3:3 + n].sum()


@settings(max_examples=300, deadline=None)
@given(st.integers(1, 40), st.integers(1, 24), st.integers(1, 140), st.booleans(),
       st.sampled_from(["ratio", "expected-time"]), st.floats(0, 100), st.integers(0, 2**32 - 1))
def test_compiled_scores_equal_the_array_form(n, ants, steps, include_start, objective, leftover, seed):
    rng = np.random.default_rng(seed)
    values = rng.random(n) * rng.choice([0.0, 1.0, 1e-9], n)  # zeros and tiny values too
    times = rng.random((n, n)) * 60
    times[rng.random((n, n)) < 0.1] = 0.0  # moves that take no time
    paths = rng.integers(0, n, (ants, steps + 1))
    cut = rng.integers(0, steps + 2, ants)  # -1 padding after each path's end, some of it empty
    paths[np.arange(steps + 1)[None, :] >= cut[:, None]] = -1
    if rng.random() < 0.2:
        paths[rng.random(paths.shape) < 0.2] = -1  # holes too: the rules are the same
    lo = 0.0 if objective == "ratio" else leftover
    q, k = score_paths(paths, values, times, include_start, objective, lo)
    with np.errstate(over="ignore"):  # the array form's 1 / a tiny expected time
        q0, k0 = _array_scores(paths, values, times, include_start, objective, lo)
    np.testing.assert_array_equal(k, k0)
    np.testing.assert_array_equal(q, q0)
    assert q.dtype == q0.dtype and k.dtype == k0.dtype


@pytest.mark.parametrize("objective", ["ratio", "expected-time", "best-prefix"])
def test_a_plan_is_the_same_with_the_array_scores(monkeypatch, objective):
    rng = np.random.default_rng(7)
    xy = rng.random((60, 2)) * 20
    times = np.sqrt(((xy[:, None] - xy[None]) ** 2).sum(-1)) / 0.5
    values = rng.random(60) ** 4
    kw = dict(start=0, max_steps=12, seed=3, iterations=30, objective=objective,
              leftover_time=30.0 if objective == "expected-time" else 0.0)
    ours = aco.plan_search_path(values, times, **kw)
    monkeypatch.setattr(_scoring, "score_paths", lambda *a, **k: _array_scores(*a, **k)
                        if a[4] != "best-prefix" else _scoring._best_prefixes(*a[:4]))
    import chainsearch.aco._plan as plan

    monkeypatch.setattr(plan, "score_paths", _scoring.score_paths)
    theirs = aco.plan_search_path(values, times, **kw)
    assert ours.path.tolist() == theirs.path.tolist() and ours.quality == theirs.quality
    np.testing.assert_array_equal(ours.pheromone, theirs.pheromone)
