"""The shipped data by name: every entry loads, and a wrong name is a clear error."""

import pytest

import chainsearch as cs
from chainsearch.exceptions import DataError


def test_every_shipped_house_loads_under_its_name():
    for kind in ("eval", "train", "eval-floors", "train-floors"):
        names = cs.datasets.house_names(kind)
        assert names == sorted(names) and len(names) == {"eval": 60, "train": 20, "eval-floors": 10,
                                                         "train-floors": 6}[kind]
    assert [h.name for h in cs.datasets.houses("train")] == cs.datasets.house_names("train")


@pytest.mark.parametrize("call, message", [
    (lambda: cs.datasets.house("eval-s9-99"), "not a shipped house"),
    (lambda: cs.datasets.house_names("test"), "house kind"),
    (lambda: cs.datasets.pairs("validation"), "pairs: expected one of"),
    (lambda: cs.datasets.model("three-viewpoints"), "not a shipped model"),
    (lambda: cs.datasets.path("params", "other.json"), "no such file"),
    (lambda: cs.datasets.real_house("aws-big-house"), "not a shipped real map"),
])
def test_a_wrong_name_is_a_data_error_naming_it(call, message):
    with pytest.raises(DataError, match=message):
        call()


def test_the_real_map_comes_with_its_licence_and_object_list():
    folder = cs.datasets.path("real", "aws-small-house")
    assert "MIT No Attribution" in (folder / "LICENSE").read_text()
    grid = cs.datasets.aws_small_house_map()
    assert grid.data.shape == (500, 500) and grid.origin[:2] == (-12.5, -12.5)
    objects = cs.datasets.aws_small_house_objects()
    assert set(objects["category"]) - {""} == set(cs.datasets.AWS_SMALL_HOUSE_CATEGORIES.values())
    params = cs.datasets.default_parameters()
    assert set(cs.datasets.AWS_SMALL_HOUSE_CATEGORIES.values()) <= set(params.categories)


def test_the_bookstore_comes_with_its_licence_and_object_list():
    folder = cs.datasets.path("real", "aws-bookstore")
    assert "MIT No Attribution" in (folder / "LICENSE").read_text()
    grid = cs.datasets.aws_bookstore_map()
    assert grid.data.shape == (384, 384) and grid.origin[:2] == (-10.0, -10.0)
    objects = cs.datasets.aws_bookstore_objects()
    assert set(objects["category"]) - {""} == set(cs.datasets.AWS_BOOKSTORE_CATEGORIES.values())
    assert set(cs.datasets.AWS_BOOKSTORE_CATEGORIES.values()) <= set(cs.datasets.default_parameters().categories)
    # every row left out is a categorised row of the list
    left = objects.set_index("name").loc[list(cs.datasets.AWS_BOOKSTORE_LEFT_OUT)]
    assert (left["category"] != "").all()


def test_a_real_house_is_built_once_and_each_call_gets_its_own_copy():
    one, two = cs.datasets.aws_bookstore(), cs.datasets.real_house("aws-bookstore")
    assert one == two and one is not two
    one.objects.pop()
    one.walls.clear()
    three = cs.datasets.aws_bookstore()
    assert three == two and len(three.walls) > 0


def test_the_data_does_not_depend_on_the_working_directory(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert cs.datasets.default_parameters() == cs.search.default_parameters()
    assert cs.datasets.pairs("example").shape == (300, 6)


def test_the_floor_pairs_refit_to_the_shipped_floor_parameters():
    import pandas as pd

    from chainsearch.world import FLOOR_ROOMS, object_table

    houses, floors = cs.datasets.pairs("training"), cs.datasets.pairs("floors")
    assert floors["pair"].nunique() == 6000 and set(floors["room"]) <= set(FLOOR_ROOMS)
    both = pd.concat([houses.assign(pair=pd.factorize(houses["pair"])[0]),
                      floors.assign(pair=pd.factorize(floors["pair"])[0] + houses["pair"].nunique())],
                     ignore_index=True)
    params = cs.fit_search_parameters(both, rooms=list(FLOOR_ROOMS), categories=sorted(object_table()["category"]))
    shipped = cs.datasets.floor_parameters()
    assert params.rooms == shipped.rooms and params.categories == shipped.categories
    for name in ("room_prior", "room_pair", "object_given_room", "detection"):
        assert (getattr(params, name) == getattr(shipped, name)).all(), name
