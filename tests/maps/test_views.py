"""Room segments and the kinds of link between viewpoints."""

from __future__ import annotations

import numpy as np
import pytest

import chainsearch as cs
from chainsearch.maps import LINK_KINDS, OccupancyGrid, build_node_map, room_segments, viewpoints


def two_rooms(door_cells: int, *, unknown_beyond: int | None = None) -> OccupancyGrid:
    """Two 3 m x 2.5 m rooms side by side at 5 cm cells, joined by an opening of ``door_cells``."""
    d = np.full((60, 140), 100, dtype=np.int8)
    d[5:55, 5:65] = 0
    d[5:55, 75:135] = 0
    d[33 - door_cells // 2: 33 + (door_cells + 1) // 2, 65:75] = 0
    if unknown_beyond is not None:
        d[:, unknown_beyond:] = -1
    return OccupancyGrid(d, 0.05)


def test_a_door_splits_the_rooms_and_a_wide_opening_does_not():
    door = room_segments(two_rooms(16))  # 0.8 m
    assert door[30, 30] != door[30, 100] and door[30, 30] > 0 and door[30, 100] > 0
    assert door[0, 0] == 0  # a wall
    wide = room_segments(two_rooms(40))  # 2 m
    assert wide[30, 30] == wide[30, 100] > 0


def test_every_free_cell_of_a_room_is_in_its_segment():
    grid = two_rooms(16)
    seg = room_segments(grid)
    free = grid.free()
    assert set(np.unique(seg[free]).tolist()) == {1, 2}
    assert (seg[~grid.free() & grid.occupied()] == 0).all()


def test_unknown_space_is_not_a_wall():
    # the right room unknown: the left one stays one segment, reaching into the unknown
    seg = room_segments(two_rooms(16, unknown_beyond=90))
    assert seg[30, 30] > 0 and seg[30, 120] > 0


def test_link_kinds_follow_the_links_and_their_nodes():
    grid = two_rooms(16)
    vp = viewpoints(build_node_map(grid, robot_radius=0.2, waypoint_spacing=1.0), n=4)
    for mode in ("aligned", "all"):
        links = vp.links(mode)
        kinds = vp.link_kinds(grid, mode)
        assert len(kinds) == len(links) and set(kinds.tolist()) <= set(LINK_KINDS)
        same = np.array([vp.nodes[i] == vp.nodes[j] for i, j in links])
        assert ((kinds == "heading") == same).all()
        seg = room_segments(grid)
        room = {n: seg[tuple(vp.node_map.nodes[n]["cell"])] for n in vp.node_map.nodes}
        across = np.array([room[vp.nodes[i]] != room[vp.nodes[j]] for i, j in links])
        assert ((kinds == "door") == across).all() and across.any()


@pytest.mark.parametrize("kwargs, match", [
    (dict(passage_width=0.0), "passage_width: expected metres > 0"),
    (dict(passage_width=float("nan")), "passage_width"),
    (dict(min_area=-1.0), "min_area: expected square metres >= 0"),
])
def test_bad_settings_are_named(kwargs, match):
    with pytest.raises(cs.MapError, match=match):
        room_segments(two_rooms(16), **kwargs)


def test_something_other_than_a_grid_and_an_unknown_link_mode_are_named():
    with pytest.raises(cs.MapError, match="room_segments: expected an OccupancyGrid, got ndarray"):
        room_segments(np.zeros((10, 10)))
    grid = two_rooms(16)
    vp = viewpoints(build_node_map(grid, robot_radius=0.2, waypoint_spacing=1.0), n=4)
    with pytest.raises(cs.MapError, match="links mode"):
        vp.link_kinds(grid, "near")
