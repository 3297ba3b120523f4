import pandas as pd
import pytest

from chainsearch.exceptions import ChainsearchError
from chainsearch.search import default_parameters
from chainsearch.search.calibrate import fit_link_strength, link_strength_scores
from chainsearch.world import generate_house


@pytest.fixture(scope="module")
def scores():
    house = generate_house(0, seed=21)
    return link_strength_scores([house], default_parameters(), [0.1, 1.0], n_patterns=2, seed=3)


def test_scores_cover_every_pattern_strength_and_region(scores):
    assert set(scores["strength"]) == {0.1, 1.0}
    assert set(scores["region"]) <= {"near", "all"} and "all" in set(scores["region"])
    assert scores.groupby(["pattern", "strength"]).size().max() <= 2
    assert (scores["object_score"] < 0).all() and (scores["room_score"] <= 0).all()
    assert (scores["n_viewpoints"] > 0).all()


def test_full_strength_predicts_unobserved_rooms_worse_than_a_weak_link(scores):
    # at strength 1 the rooms of the whole map fall into one room together
    room = scores[scores["region"] == "all"].groupby("strength")["room_score"].mean()
    assert room[1.0] < room[0.1]


def test_the_same_seed_gives_the_same_scores():
    house = generate_house(0, seed=21)
    a, b = (link_strength_scores([house], default_parameters(), [0.5], n_patterns=1, seed=7) for _ in range(2))
    pd.testing.assert_frame_equal(a, b)


def test_fit_picks_the_best_mean_object_score_over_both_regions():
    table = pd.DataFrame({"strength": [0.1, 0.1, 1.0, 1.0], "region": ["near", "all"] * 2,
                          "object_score": [-6.0, -7.0, -5.0, -9.0]})
    assert fit_link_strength(table) == 0.1
    with pytest.raises(ChainsearchError, match="scores"):
        fit_link_strength(table.drop(columns="region"))


@pytest.mark.parametrize("kwargs, match", [
    (dict(strengths=[-1.0]), "strengths"),
    (dict(strengths=["x"]), "strengths"),
    (dict(strengths=[]), "strengths"),
    (dict(n_patterns=0), "n_patterns"),
    (dict(n_chains=0), "n_chains"),
    (dict(n_samples=1.5), "n_samples"),
    (dict(radius=3.0, ring=2.0), "radius"),
])
def test_bad_inputs_are_named(kwargs, match):
    house = generate_house(0, seed=21)
    with pytest.raises(ChainsearchError, match=match):
        link_strength_scores([house], default_parameters(), **kwargs)
    with pytest.raises(ChainsearchError, match="houses"):
        link_strength_scores([], default_parameters())


def test_learned_links_are_scored_on_the_same_looks_beside_the_counted_ones():
    from chainsearch.datasets import path
    from chainsearch.learning import LinkPotentials

    house = generate_house(0, seed=21)
    lp = LinkPotentials.load(path("params", "links.json"))
    plain = link_strength_scores([house], default_parameters(), [0.1], n_patterns=1, seed=5)
    both = link_strength_scores([house], default_parameters(), [0.1], n_patterns=1, seed=5, potentials=lp)
    assert set(both["links"]) == {"counted", "learned"} and set(plain["links"]) == {"counted"}
    counted = both[both["links"] == "counted"].reset_index(drop=True)
    pd.testing.assert_frame_equal(counted, plain)  # the counted rows do not change
    assert fit_link_strength(both) == 0.1
