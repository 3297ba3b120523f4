from pathlib import Path

import networkx as nx
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import chainsearch as cs
from chainsearch.maps import OccupancyGrid, build_node_map, safe_space, viewpoints
from chainsearch.maps.nodemap import _anchored

HOUSE = cs.datasets.path("real", "aws-small-house", "map.yaml")   # a copy of ../shared/data/real/aws_small_house


def walls(h, w):
    return np.full((h, w), 100, dtype=np.int8)


def test_corridor_is_a_path_with_waypoints_at_the_spacing():
    d = walls(30, 220)
    d[10:20, 5:215] = 0  # 10.5 m x 0.5 m corridor, 5 cm cells
    nm = build_node_map(OccupancyGrid(d, 0.05), robot_radius=0.15, waypoint_spacing=1.5)
    assert nx.is_connected(nm) and all(deg <= 2 for _, deg in nm.degree)
    ends = [n for n, k in nm.nodes(data="kind") if k == "end"]
    assert len(ends) == 2
    lengths = [d["length"] for *_, d in nm.edges(data=True)]
    assert max(lengths) <= 1.5 + 1e-9 and min(lengths) > 1.0  # evenly spaced
    total = nx.shortest_path_length(nm, *ends, weight="length")
    assert total == pytest.approx(sum(lengths))
    assert nm.number_of_nodes() == len(lengths) + 1


def test_room_with_two_doors_to_a_corridor_gives_a_loop():
    d = walls(120, 120)
    d[10:70, 10:110] = 0  # room
    d[90:110, 10:110] = 0  # corridor
    d[70:90, 25:40] = 0  # door 1
    d[70:90, 80:95] = 0  # door 2
    nm = build_node_map(OccupancyGrid(d, 0.05), robot_radius=0.2, waypoint_spacing=1.0)
    assert nx.is_connected(nm)
    assert len(nx.cycle_basis(nm)) >= 1


def test_a_gap_narrower_than_the_robot_does_not_connect():
    d = walls(60, 130)
    d[10:50, 5:60] = 0
    d[10:50, 70:125] = 0
    d[28:32, 60:70] = 0  # a 0.2 m gap, robot diameter 0.4 m
    grid = OccupancyGrid(d, 0.05)
    nm = build_node_map(grid, robot_radius=0.2, waypoint_spacing=1.0)
    assert nx.number_connected_components(nm) == 2
    wide = d.copy()
    wide[20:40, 60:70] = 0  # a 1.0 m door
    assert nx.is_connected(build_node_map(OccupancyGrid(wide, 0.05), robot_radius=0.2, waypoint_spacing=1.0))


@pytest.mark.parametrize("data, match", [
    (np.full((20, 20), 100, np.int8), "no free cell"),
    (np.full((20, 20), -1, np.int8), "no free cell"),
])
def test_empty_or_fully_occupied_grids_raise(data, match):
    with pytest.raises(cs.MapError, match=match):
        build_node_map(OccupancyGrid(data, 0.05), robot_radius=0.2, waypoint_spacing=1.0)


def test_too_narrow_space_raises_and_bad_arguments_raise():
    d = walls(20, 20)
    d[9:11, 2:18] = 0
    with pytest.raises(cs.MapError, match="no free region"):
        build_node_map(OccupancyGrid(d, 0.05), robot_radius=0.3, waypoint_spacing=1.0)
    with pytest.raises(cs.MapError, match="waypoint_spacing"):
        build_node_map(OccupancyGrid(d, 0.05), robot_radius=0.1, waypoint_spacing=0)


def test_unknown_is_not_free_and_frontiers_are_marked():
    d = walls(40, 200)
    d[10:30, 5:120] = 0
    d[10:30, 120:195] = -1  # the corridor goes on into unknown space
    nm = build_node_map(OccupancyGrid(d, 0.05), robot_radius=0.15, waypoint_spacing=1.0)
    xs = [d["xy"][0] for _, d in nm.nodes(data=True)]
    assert max(xs) < 120 * 0.05
    frontier = [n for n, f in nm.nodes(data="frontier") if f]
    assert frontier and all(nm.nodes[n]["xy"][0] > 4.0 for n in frontier)


def _crossing_before_and_after():
    d = walls(200, 240)
    d[90:110, 5:235] = 0  # a corridor along x
    d[5:195, 95:115] = 0  # crossing one along y at x = 5.25 m
    d[90:110, 160:235] = -1  # the east arm is not mapped yet
    d2 = d.copy()
    d2[90:110, 160:235] = 0
    d2[60:140, 200:235] = 0  # a room at the end of the east arm
    return OccupancyGrid(d, 0.05), OccupancyGrid(d2, 0.05)


def test_node_ids_are_stable_when_the_map_grows():
    before, after = _crossing_before_and_after()
    a = build_node_map(before, robot_radius=0.15, waypoint_spacing=1.0)
    b = build_node_map(after, robot_radius=0.15, waypoint_spacing=1.0)
    west = [n for n in a if a.nodes[n]["xy"][0] < 4.5]  # on the west arm, untouched by the change
    assert len(west) >= 4 and all(n in b for n in west)
    assert any(n not in a for n in b)  # the new room brought new nodes
    assert build_node_map(after, robot_radius=0.15, waypoint_spacing=1.0).nodes == b.nodes


def test_anchored_waypoints_keep_their_keys_when_their_edge_grows():
    before, after = _crossing_before_and_after()
    kept = {}
    for layout in ("even", "anchored"):
        a, b = (build_node_map(g, robot_radius=0.15, waypoint_spacing=1.0, waypoints=layout) for g in (before, after))
        # the east arm's waypoints, between the crossing and the arm's end in the first map
        east = [n for n, d in a.nodes(data=True) if d["kind"] == "waypoint" and abs(d["xy"][1] - 5.0) < 0.3
                and 5.3 < d["xy"][0]]
        assert len(east) >= 2
        kept[layout] = [n in b for n in east]
        assert nx.is_connected(b) and max(d["length"] for *_, d in b.edges(data=True)) <= 1.5 + 1e-9
    # spaced evenly, the arm's waypoints all move when it grows; anchored at the crossing, none do
    assert not any(kept["even"]) and all(kept["anchored"])


def test_anchored_waypoints_count_from_the_end_away_from_the_frontier():
    d = walls(20, 400)
    d[5:15, 5:200] = 0
    d[5:15, 200:395] = -1  # a corridor mapped up to x = 10 m
    grown = d.copy()
    grown[5:15, 200:300] = 0  # and then 5 m more
    maps = {layout: [build_node_map(OccupancyGrid(g, 0.05), robot_radius=0.15, waypoint_spacing=1.0, waypoints=layout)
                     for g in (d, grown)] for layout in ("even", "anchored")}
    a, b = maps["anchored"]
    tip = [n for n, d in a.nodes(data=True) if d["frontier"] and d["kind"] == "end"]
    assert len(tip) == 1
    # every node but the frontier tip stays; spaced evenly, only the far (west) end does
    assert [n for n in a if n not in b] == tip
    assert sum(n in maps["even"][1] for n in maps["even"][0]) == 1

def test_anchored_waypoints_are_whole_spacings_from_a_branch_point():
    before, _ = _crossing_before_and_after()
    nm = build_node_map(before, robot_radius=0.15, waypoint_spacing=1.0, waypoints="anchored")
    branch = next(n for n, k in nm.nodes(data="kind") if k == "branch")
    end = max((n for n, k in nm.nodes(data="kind") if k == "end"), key=lambda n: nm.nodes[n]["xy"][0])
    path = nx.shortest_path(nm, branch, end, weight="length")
    steps = [nm.edges[u, v]["length"] for u, v in zip(path, path[1:])]
    assert steps[:-1] == pytest.approx([1.0] * (len(steps) - 1), abs=0.08)  # a cell is 5 cm
    assert 0.25 - 0.08 <= steps[-1] <= 1.25 + 0.08


@given(st.floats(0.01, 60.0), st.floats(0.2, 5.0), st.sampled_from(["start", "end", "both"]))
def test_anchored_arc_lengths(length, spacing, anchor):
    at = _anchored(length, spacing, anchor)
    pieces = np.diff(np.concatenate([[0.0], at, [length]]))
    assert (pieces > 0).all() and pieces.max() <= 1.5 * spacing + 1e-9
    if anchor == "start":
        assert at == pytest.approx(spacing * np.arange(1, len(at) + 1))
    elif anchor == "end":
        assert (length - at)[::-1] == pytest.approx(spacing * np.arange(1, len(at) + 1))
    else:  # symmetric: the same from either end
        assert (length - at)[::-1] == pytest.approx(at)


def test_an_unknown_waypoint_layout_is_refused():
    before, _ = _crossing_before_and_after()
    with pytest.raises(cs.MapError, match="waypoints: expected"):
        build_node_map(before, robot_radius=0.15, waypoint_spacing=1.0, waypoints="lattice")
    with pytest.raises(cs.OptionError, match="option waypoints"):
        cs.search.ChainGraphOptions(waypoints="lattice")


def test_viewpoints_links_and_the_papers_time_example():
    g = nx.Graph()
    g.add_node("a", xy=(0.0, 0.0))
    g.add_node("b", xy=(2.0, 0.0))
    g.add_node("c", xy=(2.0, 3.0))
    g.add_edge("a", "b", length=2.0)
    g.add_edge("b", "c", length=3.0)
    vp = viewpoints(g, n=8)
    assert len(vp) == 24 and vp.ids[9] == "b#1"
    times = vp.travel_times(linear_speed=1.0, angular_speed=np.radians(45))
    assert times[vp.index["a#0"], vp.index["b#1"]] == pytest.approx(3.0)  # 45 deg and 2 m
    assert times[vp.index["a#0"], vp.index["c#4"]] == pytest.approx(5.0 + 4.0)
    np.testing.assert_allclose(times, times.T)
    links = vp.links("all")
    assert len(links) == 3 * 28 + 2 * 64
    assert len(vp.links("aligned")) == 3 * 8 + 2 * 24
    nb = vp.neighbours("all")
    assert vp.index["c#0"] not in nb[vp.index["a#0"]]  # a and c are not connected


def test_real_map_node_map_properties():
    grid = OccupancyGrid.from_ros(HOUSE)
    nm = build_node_map(grid, robot_radius=0.2, waypoint_spacing=1.5)
    main = [n for n, r in nm.nodes(data="region") if r == 0]
    assert nx.is_connected(nm.subgraph(main))
    safe = safe_space(grid, 0.2)
    for _, d in nm.nodes(data=True):
        assert safe[d["cell"]], d
    from scipy.ndimage import distance_transform_edt
    from skimage.measure import label

    regions = label(safe, connectivity=2)
    biggest = np.argmax(np.bincount(regions.ravel())[1:]) + 1
    seeds = np.zeros(grid.shape, bool)
    for n in main:
        seeds[nm.nodes[n]["cell"]] = True
    dist = distance_transform_edt(~seeds) * grid.resolution
    assert dist[regions == biggest].max() <= 2.0
    again = build_node_map(grid, robot_radius=0.2, waypoint_spacing=1.5)
    assert sorted(again.nodes) == sorted(nm.nodes) and sorted(again.edges) == sorted(nm.edges)


def test_nodemap_command_writes_a_picture(tmp_path, capsys):
    from chainsearch.cli import main

    assert main(["nodemap", str(HOUSE), "-o", str(tmp_path / "m.png")]) == 0
    assert "nodes" in capsys.readouterr().out
    assert (tmp_path / "m.png").read_bytes()[:4] == b"\x89PNG"
    assert main(["nodemap", str(HOUSE), "--waypoints", "anchored", "-o", str(tmp_path / "a.png")]) == 0
    out = capsys.readouterr().out
    real = cs.OccupancyGrid.from_ros(HOUSE)
    nm = build_node_map(real, robot_radius=0.2, waypoint_spacing=1.5, waypoints="anchored")
    assert f"node map: {nm.number_of_nodes()} nodes" in out


def test_travel_times_do_not_depend_on_the_viewpoints_order():
    # viewpoints() lays them out node-major (block repeats); any other order takes the general
    # lookup, and both give the same matrix up to the permutation
    from chainsearch.maps.views import Viewpoints

    g = nx.Graph()
    for name, xy in {"a": (0.0, 0.0), "b": (2.0, 0.0), "c": (2.0, 3.0)}.items():
        g.add_node(name, xy=xy)
    g.add_edge("a", "b", length=2.0)
    g.add_edge("b", "c", length=3.0)
    vp = viewpoints(g, n=4)
    order = np.random.default_rng(0).permutation(len(vp))
    shuffled = Viewpoints(tuple(vp.ids[i] for i in order), tuple(vp.nodes[i] for i in order), vp.poses[order],
                          vp.per_node, g)
    want = vp.travel_times()[np.ix_(order, order)]
    np.testing.assert_array_equal(shuffled.travel_times(), want)
    np.testing.assert_array_equal(shuffled.travel_distances(), vp.travel_distances()[np.ix_(order, order)])
