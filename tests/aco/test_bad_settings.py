"""Bad colony settings and degenerate problems are refused at once, naming the setting: no hang, no
infinite quality, no raw numpy or Python error (the second sweep of bad input)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from chainsearch import aco
from chainsearch.aco import _common

D = np.array([[0, 1, 2, 2], [1, 0, 1, 2], [2, 1, 0, 1], [2, 2, 1, 0]], dtype=float)
VALUES = np.array([0.0, 0.2, 0.5, 0.3])

not_a_count = st.one_of(st.integers(max_value=-1), st.floats(allow_nan=True), st.just(True), st.just("3"), st.just(2.5))
not_a_share = st.one_of(st.floats(max_value=0.0), st.floats(min_value=1.0), st.just(math.nan), st.just(math.inf))
bad = st.one_of(
    st.tuples(st.just("p_best"), not_a_share),
    st.tuples(st.just("rho"), st.one_of(st.floats(max_value=0.0), st.floats(min_value=1.0, exclude_min=True),
                                         st.just(math.nan))),
    st.tuples(st.sampled_from(["alpha", "beta"]), st.one_of(st.floats(max_value=-1e-9), st.just(math.nan),
                                                             st.just(math.inf))),
    st.tuples(st.just("time_limit"), st.one_of(st.floats(max_value=0.0), st.just(math.nan), st.just(math.inf))),
    st.tuples(st.sampled_from(["iterations", "n_ants"]), not_a_count),
    st.tuples(st.just("n_ants"), st.just(0)),
    st.tuples(st.just("seed"), st.integers(max_value=-1)),
)


@settings(max_examples=60, deadline=None, derandomize=True)
@given(setting=bad, solver=st.sampled_from(["tsp", "path"]))
def test_a_bad_setting_is_an_aco_error_naming_it(setting, solver):
    name, value = setting
    with pytest.raises(aco.ACOError, match=f"^{name}: expected"):
        if solver == "tsp":
            aco.solve_tsp(D, **{name: value})
        else:
            aco.plan_search_path(VALUES, D, start=0, **{name: value})
    # the same problem still solves (nothing kept between calls)
    assert aco.solve_tsp(D, seed=0, iterations=5).length == 5.0


def test_a_time_limit_of_nan_does_not_hang():
    for call in (lambda: aco.solve_tsp(D, time_limit=math.nan), lambda: aco.plan_search_path(
            VALUES, D, start=0, time_limit=math.nan)):
        with pytest.raises(aco.ACOError, match="^time_limit: expected a finite number of seconds > 0"):
            call()


@pytest.mark.parametrize("dist, match", [
    (np.zeros((4, 4)), "every distance is 0"),
    (D / D.max() * 1e308, "a tour's length would overflow"),
])
def test_degenerate_distances_are_refused(dist, match):
    with pytest.raises(aco.ACOError, match=f"^dist: .*{match}"):
        aco.solve_tsp(dist, seed=0)


def test_all_zero_search_times_are_refused():
    with pytest.raises(aco.ACOError, match="^times: every move takes 0 s"):
        aco.plan_search_path(VALUES, np.zeros((4, 4)), start=0, seed=0)


def test_a_problem_too_large_for_memory_is_refused_before_allocating(monkeypatch):
    monkeypatch.setattr(_common, "_available_bytes", lambda: 2 ** 30)   # 1 GiB free
    big = np.broadcast_to(np.float64(1.0), (20_000, 20_000))   # a view: no memory of its own
    with pytest.raises(aco.ACOError, match=r"^dist: a TSP of 20000 cities: would need 17\.9 GiB"):
        aco.solve_tsp(big, seed=0)
    with pytest.raises(aco.ACOError, match=r"^values: a path over 20000 viewpoints: would need"):
        aco.plan_search_path(np.zeros(20_000), big, start=0, seed=0)
