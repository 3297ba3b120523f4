import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from chainsearch import aco
from chainsearch.aco.search_path import _score


def instance(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(4, 10))
    xy = rng.random((n, 2)) * 10
    times = np.linalg.norm(xy[:, None] - xy[None], axis=-1) + 0.5
    np.fill_diagonal(times, 0)
    return rng.random(n) ** 2, times, int(rng.integers(2, n))


def optimum(values, times, start, steps, objective):
    others = [i for i in range(len(values)) if i != start]
    lengths = range(1, steps + 1) if objective == "best-prefix" else [steps]
    best = -np.inf
    for length in lengths:
        perms = np.array(list(itertools.permutations(others, length)), dtype=np.int64)
        paths = np.hstack([np.full((len(perms), 1), start), perms])
        score = "ratio" if objective == "best-prefix" else objective
        best = max(best, float(_score(paths, values, times, True, score)[0].max()))
    return best


@pytest.mark.parametrize("objective", ["ratio", "best-prefix", "expected-time"])
def test_planner_finds_the_enumerated_optimum_in_most_seeds(objective):
    hits = 0
    for seed in range(40):
        values, times, steps = instance(seed)
        plan = aco.plan_search_path(values, times, start=0, max_steps=steps, seed=seed, objective=objective)
        hits += plan.quality >= optimum(values, times, 0, steps, objective) - 1e-9
    assert hits >= 38  # >= 95%


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 10_000), k=st.integers(2, 5), steps=st.integers(1, 12))
def test_paths_respect_adjacency_visit_once_and_reproduce(seed, k, steps):
    rng = np.random.default_rng(seed)
    n = 15
    times = rng.random((n, n)) * 5 + 0.1
    values = rng.random(n)
    nb = [rng.choice([j for j in range(n) if j != i], size=k, replace=False) for i in range(n)]
    a = aco.plan_search_path(values, times, start=3, neighbours=nb, max_steps=steps, seed=seed, iterations=15)
    b = aco.plan_search_path(values, times, start=3, neighbours=nb, max_steps=steps, seed=seed, iterations=15)
    np.testing.assert_array_equal(a.path, b.path)
    assert a.path[0] == 3 and len(set(a.path.tolist())) == len(a.path) <= steps + 1
    for i, j in zip(a.path[:-1], a.path[1:]):
        assert j in nb[i]
    if len(a.path) > 1:
        assert a.quality == pytest.approx(aco.path_quality(a.path, values, times))
    # pheromone trails stay within the bounds implied by the best quality
    assert (a.pheromone > 0).all() and np.isfinite(a.pheromone).all()
    assert a.pheromone.max() <= a.quality / 0.1 * (1 + 1e-9)


def test_visited_viewpoints_are_skipped_and_warm_start_is_accepted():
    values, times, steps = instance(1)
    first = aco.plan_search_path(values, times, start=0, max_steps=steps, seed=0)
    again = aco.plan_search_path(values, times, start=0, max_steps=steps, seed=1, warm_start=first, iterations=5)
    assert again.quality >= first.quality - 1e-12
    skip = aco.plan_search_path(values, times, start=0, max_steps=2, seed=0, visited=[int(first.path[1])])
    assert int(first.path[1]) not in skip.path.tolist()


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(values=[1.0, np.nan], times=np.ones((2, 2))), "finite"),
        (dict(values=[1.0, 2.0], times=np.ones((2, 3))), "square"),
        (dict(values=[1.0, 2.0], times=-np.ones((2, 2))), "non-negative"),
        (dict(values=[], times=np.ones((0, 0))), "non-empty"),
        (dict(values=[1.0, 2.0], times=np.ones((2, 2)), start=5), r"start: expected an index in \[0, 2\), got 5"),
        (dict(values=[1.0, 2.0], times=np.ones((2, 2)), objective="fast"), "objective"),
    ],
)
def test_bad_inputs(kwargs, match):
    kwargs.setdefault("start", 0)
    with pytest.raises(aco.ACOError, match=match):
        aco.plan_search_path(seed=0, **kwargs)
