"""A house from a real SLAM map (the AWS RoboMaker small house): furniture drawn as outlines is
furniture, every listed object can be seen, the rooms' shared boundary is floor, and the oracle
finds every object."""

import numpy as np
import pytest

import chainsearch as cs
from chainsearch.world.from_map import UNLISTED, furniture_pockets


@pytest.fixture(scope="module")
def house():
    return cs.datasets.aws_small_house()


@pytest.fixture(scope="module")
def grid():
    return cs.datasets.aws_small_house_map()


def test_furniture_outlines_are_furniture_of_the_listed_height(house, grid):
    listed = {o.name: o for o in house.objects}
    table = cs.datasets.aws_small_house_objects()
    for name, category in zip(table["name"], table["category"]):
        if category in ("bed", "wardrobe", "refrigerator", "nightstand"):
            o = listed[name]
            assert o.kind == "furniture" and o.category == category
            typical = cs.world.generate.object_table().set_index("category").loc[category, "size_z"]
            assert o.size[2] == pytest.approx(typical)  # the catalogue's height, not a wall's
    # no wall box stands where a listed object is
    import shapely

    walls = shapely.union_all([shapely.Polygon(w) for w in house.walls])
    inside = [o.name for o in house.objects if o.category != UNLISTED and walls.contains(shapely.Point(o.x, o.y))]
    assert inside == []
    pockets, edge = furniture_pockets(grid)
    assert pockets.max() >= 10 and not edge.any()  # this map's free space is closed all round


def test_the_rooms_shared_boundary_is_floor(house, grid):
    # x = 0 splits the map into the two rooms; where the map is free there, so is the house
    ys = np.arange(-5.0, 5.0, 0.1)
    rc = grid.world_to_cell(np.column_stack([np.zeros_like(ys), ys]))
    clear = [y for y, (r, c) in zip(ys, rc)
             if not grid.data[max(r - 5, 0):r + 6, max(c - 5, 0):c + 6].any()]  # free 25 cm round
    assert len(clear) > 10
    assert all(cs.world.is_free(house, 0.0, float(y), 0.15) for y in clear)


def test_an_object_nobody_could_see_is_refused_by_name(grid):
    from chainsearch.world.from_map import house_from_grid

    rooms = cs.datasets.AWS_SMALL_HOUSE_ROOMS
    hidden = {"category": "mug", "name": "mug outside", "x": -11.0, "y": 0.0, "z": 0.0}
    with pytest.raises(cs.DataError, match=r"objects\[1\] \(mug\) at \(-11, 0\): no free pose"):
        house_from_grid(grid, rooms=rooms, objects=[{"category": "bed", "x": -6.15, "y": 2.03}, hidden])


@pytest.mark.parametrize("seed", [1, 4])
def test_the_oracle_finds_every_object_of_the_real_house(house, seed):
    categories = sorted({o.category for o in house.objects} - {UNLISTED})
    assert len(categories) == 11
    missed = []
    for category in categories:
        r = cs.search.run_trial(house, target=category, method="oracle", seed=seed, time_limit=300)
        if not r.found:
            missed.append((category, r.stopped))
    assert missed == []


def test_the_experiments_targets_are_the_listed_objects(house):
    from chainsearch.experiments import trial_plan
    from chainsearch.world.from_map import is_listed

    targets = {trial_plan(house, k, seed=0)["target"] for k in range(88)}
    assert targets == {o.category for o in house.objects if is_listed(o)}
    assert sum(is_listed(o) for o in house.objects) == 12  # the categorised rows of the object list
