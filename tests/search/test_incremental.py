"""The incremental environment model: updated in place over the decisions of real searches, it is
the model built from scratch (the chain graph up to the order of its parts, the compiled form
array for array), and a searcher that keeps it decides as one that does not."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import chainsearch as cs
from chainsearch.search import compiled_environment, default_parameters, environment_model
from chainsearch.search.incremental import IncrementalModel, ModelChange
from chainsearch.search.simulation import simulate
from chainsearch.world.poses import sample_free_pose
from tests.inference.test_pairwise import assert_same_compiled

PARAMS = default_parameters()


def assert_from_scratch(m: IncrementalModel, params, target, **learned) -> None:
    """``m`` equals the model built from scratch on its viewpoints, links and looks."""
    ids, links, looks = list(m.viewpoint_ids), m.links.tolist(), m.detections
    kinds = {} if m.link_kinds is None else dict(link_kinds=list(m.link_kinds))
    scratch = environment_model(ids, links, params, target=target, detections=looks, **learned, **kinds)
    assert m.graph.equivalent(scratch)
    assert_same_compiled(m.compiled(), compiled_environment(ids, links, params, target=target, detections=looks,
                                                             **learned, **kinds))


def search_updates(house, params, target, seed, time_limit, **options):
    """Each decision's (viewpoints, links, looks, link kinds) of a real incremental search."""
    rng = np.random.default_rng(seed)
    robot = cs.world.Robot(sample_free_pose(house, rng), odometry_noise=0.05, seed=rng)
    searcher = cs.search.Searcher(target, params=params, method="chain-graph", seed=rng, time_limit=time_limit,
                                  options=dict(options, incremental=True))
    out = []

    def update(grid, pose, detections, time_s, floor):
        d = searcher.update(grid, pose, detections, time_s=time_s, floor=floor)
        m = searcher.policy.model
        if d.timings and m is not None:
            out.append((m.viewpoint_ids, m.links.tolist(), m.detections, m.link_kinds))
        return d

    simulate(house, searcher, robot, seed=rng, update=update)
    return out


@pytest.mark.parametrize(("house", "options"), [("eval-s0-01", {}), ("eval-s2-00", {"pairwise": "learned"})])
def test_over_a_real_search_the_updated_model_is_the_model_built_from_scratch(house, options):
    updates = search_updates(cs.datasets.house(house), PARAMS, "towel", 3, 90, **options)
    learned = {}
    if options:
        learned = dict(pairwise="learned", potentials=cs.search.model_based.load_link_potentials("", PARAMS))
    m = IncrementalModel(PARAMS, target="towel", **learned)
    changes = []
    for ids, links, looks, kinds in updates:
        changes.append(m.update(ids, links, looks, link_kinds=kinds))
        assert_from_scratch(m, PARAMS, "towel", **learned)
    # the search moved the model every way there is: viewpoints and links both ways, looks
    assert len(updates) >= 8
    assert any(c.removed for c in changes[1:]) and any(c.added for c in changes[1:])
    assert any(c.links_removed for c in changes[1:]) and any(c.looks for c in changes[1:])


def test_over_a_search_of_a_large_floor_in_squares_the_updated_model_is_the_model_built_from_scratch():
    params = cs.datasets.floor_parameters()
    updates = search_updates(cs.datasets.house("eval-floor-03"), params, "kettle", 1, 60, region=16.0)
    m = IncrementalModel(params, target="kettle")
    for ids, links, looks, _ in updates:
        m.update(ids, links, looks)
        assert_from_scratch(m, params, "kettle")
    assert len(updates) >= 20 and max(len(u[0]) for u in updates) > 300


@pytest.mark.parametrize(("house", "options"), [("eval-s1-02", {}), ("eval-s3-00", {"region": 8.0}),
                                                ("eval-s0-03", {"pairwise": "learned"})])
def test_a_searcher_that_keeps_its_model_decides_as_one_that_rebuilds_it(house, options):
    h = cs.datasets.house(house)
    for seed in (0, 1):
        a = cs.search.run_trial(h, target="bed", seed=seed, time_limit=120, **options)
        b = cs.search.run_trial(h, target="bed", seed=seed, time_limit=120, incremental=True, **options)
        assert a.path == b.path and a.replans == b.replans and a.found == b.found and a.time_s == b.time_s


def test_what_changed_is_reported():
    m = IncrementalModel(PARAMS, target="mug")
    first = m.update(["a", "b", "c"], [(0, 1), (1, 2)], {"a": {"bed"}})
    assert first == ModelChange(("a", "b", "c"), (), 2, 0, ("a",))
    assert m.update(["a", "b", "c"], [(0, 1), (1, 2)], {"a": {"bed"}}).empty
    # a look changes, one comes, a viewpoint goes with its link, another comes with a new link
    change = m.update(["a", "b", "d"], [(0, 1), (1, 2)], {"a": {"bed", "mug"}, "b": set()})
    assert change == ModelChange(("d",), ("c",), 1, 1, ("a", "b"))
    # a look that is gone gives the viewpoint its target's E back
    m.update(["a", "b", "d"], [(0, 1), (1, 2)], {"b": set()})
    assert "E[mug,a]" in m.graph and "E[mug,b]" not in m.graph
    assert_from_scratch(m, PARAMS, "mug")


@pytest.mark.parametrize(("args", "match"), [
    ((["a", "a"], [], {}), "distinct ids"),
    ((["a", "b"], [(0, 2)], {}), "links"),
    ((["a", "b"], [(0, 1), (0, 1)], {}), "each link once"),
    ((["a", "b"], [], {"z": set()}), "not among the viewpoint ids"),
    ((["a", "b"], [], {"a": {"unicorn"}}), "unicorn"),
])
def test_bad_input_is_named_and_leaves_the_model_as_it_was(args, match):
    m = IncrementalModel(PARAMS, target="mug")
    m.update(["a", "b", "c"], [(0, 1), (1, 2)], {"a": {"bed"}})
    before = m.graph.copy()
    with pytest.raises(cs.ModelError, match=match):
        m.update(*args)
    assert m.graph.equivalent(before) and m.viewpoint_ids == ("a", "b", "c")
    assert_from_scratch(m, PARAMS, "mug")
    assert m.update(["a", "b"], [(0, 1)], {}).removed == ("c",)  # and it goes on


def test_the_option_needs_looks_as_likelihoods():
    with pytest.raises(cs.OptionError, match='evidence="likelihood"'):
        cs.search.ChainGraphOptions(incremental=True, evidence="variables")
    assert cs.search.ChainGraphOptions(incremental=True).incremental


def test_a_target_outside_the_parameters_and_a_graph_not_kept_are_named():
    with pytest.raises(cs.ModelError, match="unicorn"):
        IncrementalModel(PARAMS, target="unicorn")
    m = IncrementalModel(PARAMS, target="mug", graph=False)
    m.update(["a"], [], {})
    with pytest.raises(cs.ModelError, match="graph=False"):
        m.graph


@st.composite
def model_inputs(draw):
    """A viewpoint set drawn from ten names, links among them, looks from some."""
    names = draw(st.lists(st.sampled_from([f"v{i}" for i in range(10)]), unique=True, max_size=8))
    n = len(names)
    pairs = draw(st.lists(st.tuples(st.integers(0, max(n - 1, 0)), st.integers(0, max(n - 1, 0))), max_size=12)) \
        if n > 1 else []
    links = sorted({(a, b) for a, b in pairs if a != b})
    cats = st.frozensets(st.sampled_from(["bed", "mug", "toilet", "sofa"]), max_size=2)
    looks = draw(st.dictionaries(st.sampled_from(names), cats, max_size=n)) if n else {}
    return names, links, looks


@settings(max_examples=40, deadline=None)
@given(st.lists(model_inputs(), min_size=1, max_size=6))
def test_any_sequence_of_updates_gives_the_model_built_from_scratch(steps):
    m = IncrementalModel(PARAMS, target="mug")
    for ids, links, looks in steps:
        m.update(ids, links, looks)
        assert_from_scratch(m, PARAMS, "mug")


def test_bad_link_kinds_are_named_and_leave_the_model_as_it_was():
    lp = cs.search.model_based.load_link_potentials("", PARAMS)
    m = IncrementalModel(PARAMS, target="mug", pairwise="learned", potentials=lp)
    kind = lp.kinds[0]
    m.update(["a", "b", "c"], [(0, 1), (1, 2)], {}, link_kinds=[kind, kind])
    for kinds, match in (([kind], "one kind per link"), ([kind, "sideways"], "sideways")):
        with pytest.raises(cs.ModelError, match=match):
            m.update(["a", "b", "c"], [(0, 1), (1, 2)], {}, link_kinds=kinds)
    assert m.link_kinds == (kind, kind)
    assert_from_scratch(m, PARAMS, "mug", pairwise="learned", potentials=lp)
