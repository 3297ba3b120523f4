"""The second real map (the AWS RoboMaker bookstore): its object list maps onto the catalogue,
the rows it leaves out are the ones no camera could see, and the oracle finds every category."""

import pytest

import chainsearch as cs
from chainsearch.world.from_map import UNLISTED, is_listed


@pytest.fixture(scope="module")
def shop():
    return cs.datasets.aws_bookstore()


def test_the_shop_is_one_room_of_its_listed_objects(shop):
    assert [r.category for r in shop.rooms] == ["study"]
    listed = [o for o in shop.objects if is_listed(o)]
    table = cs.datasets.aws_bookstore_objects()
    kept = table[(table["category"] != "") & ~table["name"].isin(list(cs.datasets.AWS_BOOKSTORE_LEFT_OUT))]
    assert [o.name for o in listed] == list(kept["name"])
    assert {o.category for o in listed} == {"book", "bookshelf", "desk", "laptop"}
    # a bookshelf's pocket in the map is a bookshelf of the catalogue's height, not a wall (or,
    # where the lidar saw the floor under it, its top at that height)
    typical = cs.world.generate.object_table().set_index("category").loc["bookshelf", "size_z"]
    shelves = shop.objects_of("bookshelf")
    assert all(o.kind == "furniture" and o.top == pytest.approx(typical, abs=0.02) for o in shelves)
    assert sum(o.z < 0.1 for o in shelves) == 11  # one stands on free floor the lidar saw under it


def test_the_rows_it_leaves_out_are_refused_by_name_when_put_back():
    table = cs.datasets.aws_bookstore_objects()
    table = table[table["category"] != ""].reset_index(drop=True)
    left = cs.datasets.AWS_BOOKSTORE_LEFT_OUT
    with pytest.raises(cs.DataError, match="no free pose 0.6 to 3.5 m away sees them") as err:
        cs.world.House.from_ros_map(cs.datasets.path("real", "aws-bookstore", "map.yaml"),
                                    rooms=cs.datasets.AWS_BOOKSTORE_ROOMS, objects=table)
    named = {table.loc[int(i), "name"] for i in __import__("re").findall(r"objects\[(\d+)\]", str(err.value))}
    assert named == set(left)


@pytest.mark.parametrize("seed", [1, 4])
def test_the_oracle_finds_every_category_of_the_shop(shop, seed):
    missed = []
    for category in sorted({o.category for o in shop.objects} - {UNLISTED}):
        r = cs.search.run_trial(shop, target=category, method="oracle", seed=seed, time_limit=300)
        if not r.found:
            missed.append((category, r.stopped))
    assert missed == []


def test_experiments_can_search_for_each_category_in_turn(shop):
    from chainsearch.experiments import trial_plan

    by_category = [trial_plan(shop, k, seed=0, targets="categories") for k in range(8)]
    assert [p["target"] for p in by_category] == ["book", "bookshelf", "desk", "laptop"] * 2
    by_object = [trial_plan(shop, k, seed=0) for k in range(8)]
    assert [p["start"] for p in by_category] == [p["start"] for p in by_object]  # the same starts
    with pytest.raises(cs.OptionError, match="targets: expected one of objects, categories, got 'rooms'"):
        trial_plan(shop, 0, targets="rooms")
