"""The environment model: the E/O form and the likelihood form agree exactly."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import chainsearch as cs
from chainsearch.search import default_parameters, environment_model
from chainsearch.search.model import detection_evidence, look_likelihood
from chainsearch.world import generate_house

PARAMS = default_parameters()
IDS = [f"n{i}#{k}" for i in range(3) for k in range(2)]
LINKS = [(0, 1), (2, 3), (4, 5), (0, 2), (1, 3), (2, 4), (3, 5)]


@settings(max_examples=15, deadline=None)
@given(
    looked=st.sets(st.sampled_from(IDS), min_size=1, max_size=3),
    seen=st.lists(st.sets(st.sampled_from(PARAMS.categories), max_size=4), min_size=3, max_size=3),
    target=st.sampled_from(["toothbrush", "bed", "mug"]),
)
def test_detections_as_likelihoods_give_the_posterior_of_detections_as_evidence(looked, seen, target):
    detections = {v: frozenset(s) for v, s in zip(sorted(looked), seen)}
    full = environment_model(IDS, LINKS, PARAMS, target=target, observed=list(detections))
    short = environment_model(IDS, LINKS, PARAMS, target=target, detections=detections)
    names = [f"V[{v}]" for v in IDS] + [f"E[{target},{v}]" for v in IDS if v not in detections]
    a = cs.exact_marginals(full, evidence=detection_evidence(detections, PARAMS.categories), variables=names)
    b = cs.exact_marginals(short, variables=names)
    for name in names:
        np.testing.assert_allclose(a[name], b[name], rtol=1e-9, atol=1e-12)
    # every look is one potential on its room, and no E/O variable is left at it
    assert len(short.variables) == len(IDS) + len(IDS) - len(detections)
    assert len(short.potentials) == len(IDS) + len(LINKS) + len(detections)


def test_a_look_is_likeliest_in_the_room_its_detections_belong_to():
    lik = look_likelihood([{"toilet", "towel", "toothpaste"}, {"bed", "pillow"}, set()], PARAMS)
    assert lik.shape == (3, len(PARAMS.rooms))
    assert PARAMS.rooms[int(np.argmax(lik[0]))] == "bathroom"
    assert PARAMS.rooms[int(np.argmax(lik[1]))] == "bedroom"
    assert (lik > 0).all() and np.allclose(lik.max(axis=1), 1.0)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"observed": ["n0#0"], "detections": {"n0#0": set()}}, "not both"),
        ({"detections": {"elsewhere#0": set()}}, "not among the viewpoint ids"),
        ({"detections": {"n0#0": {"unicorn"}}}, "unicorn"),
    ],
)
def test_bad_detections_are_named(kwargs, match):
    with pytest.raises(cs.ModelError, match=match):
        environment_model(IDS, LINKS, PARAMS, target="mug", **kwargs)


def test_the_search_takes_the_same_course_with_either_form():
    house = generate_house(0, seed=21)
    a = cs.search.run_trial(house, target="toothbrush", method="chain-graph", seed=3, time_limit=40)
    b = cs.search.run_trial(house, target="toothbrush", method="chain-graph", seed=3, time_limit=40,
                            evidence="variables")
    assert a.replans > 3 and a.path == b.path and a.time_s == b.time_s


def test_an_unknown_evidence_form_is_named():
    with pytest.raises(cs.ChainsearchError, match="option evidence"):
        cs.search.run_trial(generate_house(0, seed=21), target="mug", method="chain-graph", evidence="pixels",
                            time_limit=5)


def test_the_searchers_compiled_model_is_compile_models_at_every_decision_of_a_search(monkeypatch):
    """The searcher compiles its model from arrays (compiled_environment); over the decisions of
    a real search, each one equals compile_model(environment_model(...)) of the same inputs."""
    from chainsearch.search import model_based
    from chainsearch.search.model import compiled_environment
    from tests.inference.test_pairwise import assert_same_compiled

    calls = []

    def spy(*args, **kwargs):
        calls.append((args, kwargs))
        return compiled_environment(*args, **kwargs)

    monkeypatch.setattr(model_based, "compiled_environment", spy)
    house = generate_house(1, seed=5)
    result = cs.search.run_trial(house, target="towel", method="chain-graph", seed=2, time_limit=120)
    assert len(calls) >= 5 and any(kw["detections"] for _, kw in calls)
    for args, kwargs in calls[:: max(1, len(calls) // 6)]:
        g = environment_model(*args, **kwargs)
        assert_same_compiled(cs.inference.compile_model(g), compiled_environment(*args, **kwargs))
    assert result.found or result.time_s >= 120


def _learned_inputs():
    from chainsearch.learning import LinkPotentials

    lp = LinkPotentials.load(cs.datasets.path("params", "links.json"))
    kinds = ["heading", "heading", "heading", "open", "door", "open", "door"]
    return lp, kinds


def test_the_learned_links_compile_from_arrays_as_from_the_chain_graph():
    from chainsearch.search.model import compiled_environment
    from tests.inference.test_pairwise import assert_same_compiled

    lp, kinds = _learned_inputs()
    looks = {IDS[0]: frozenset({"toilet"}), IDS[3]: frozenset()}
    kw = dict(target="towel", detections=looks, pairwise="learned", potentials=lp, link_kinds=kinds)
    g = environment_model(IDS, LINKS, PARAMS, **kw)
    assert_same_compiled(cs.inference.compile_model(g), compiled_environment(IDS, LINKS, PARAMS, **kw))
    # each link carries its kind's table, and the unary is the learned one
    pots = {tuple(f.variables): f.table for f in g.potentials}
    for (i, j), k in zip(LINKS, kinds):
        np.testing.assert_array_equal(pots[(f"V[{IDS[i]}]", f"V[{IDS[j]}]")], lp.for_rooms(PARAMS.rooms).table(k))
    np.testing.assert_array_equal(pots[(f"V[{IDS[1]}]",)], lp.for_rooms(PARAMS.rooms).prior)


def test_learned_links_without_their_tables_or_kinds_are_named():
    lp, kinds = _learned_inputs()
    base = dict(target="towel", detections={}, pairwise="learned")
    with pytest.raises(cs.ModelError, match="expected potentials, a LinkPotentials"):
        environment_model(IDS, LINKS, PARAMS, **base, link_kinds=kinds)
    with pytest.raises(cs.ModelError, match=r"expected one kind per link \(7\), got 2"):
        environment_model(IDS, LINKS, PARAMS, **base, potentials=lp, link_kinds=kinds[:2])
    with pytest.raises(cs.ModelError, match="'stairs' is not one of the potentials' kinds"):
        environment_model(IDS, LINKS, PARAMS, **base, potentials=lp, link_kinds=kinds[:-1] + ["stairs"])
    with pytest.raises(cs.ModelError, match='pairwise kind "learned"'):
        cs.search.pairwise_table(PARAMS, kind="learned")


def test_a_searcher_with_learned_links_searches_and_a_bad_file_is_an_option_error(tmp_path):
    house = generate_house(0, seed=21)
    r = cs.search.run_trial(house, target="toothbrush", method="chain-graph", seed=3, time_limit=40,
                            pairwise="learned")
    assert r.replans > 3
    bad = tmp_path / "links.json"
    bad.write_text("{}")
    with pytest.raises(cs.OptionError, match="option link_potentials"):
        cs.search.Searcher(target="mug", method="chain-graph", options={"pairwise": "learned",
                                                                        "link_potentials": str(bad)})
    with pytest.raises(cs.OptionError, match="option link_potentials: expected a str"):
        cs.search.ChainGraphOptions(link_potentials=3)
