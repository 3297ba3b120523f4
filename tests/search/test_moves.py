import math

import networkx as nx
import numpy as np
import pytest

from chainsearch.search.moves import cross, retrace, robot_component, route, wander
from chainsearch.world import generate_house
from chainsearch.world.poses import sample_free_pose
from chainsearch.world.sensors import empty_grid


@pytest.fixture(scope="module")
def house():
    return generate_house(0, seed=21)


def test_the_robots_part_of_the_node_map_keeps_the_node_order():
    # a small part near the robot and a larger one elsewhere: networkx's subgraph copy would
    # order the small part by its set of names, which changes with the hash seed
    nm = nx.Graph()
    names = [f"{i * 37 % 101}:{i}" for i in range(120)]
    nm.add_nodes_from((n, {"xy": (float(i), 0.0 if i < 30 else 50.0)}) for i, n in enumerate(names))
    nm.add_edges_from(zip(names[:29], names[1:30]))
    nm.add_edges_from(zip(names[30:-1], names[31:]))
    part, near = robot_component(nm, (3.1, 0.0))
    assert near == names[3]
    assert list(part) == names[:30]
    assert list(part.edges) == list(zip(names[:29], names[1:30]))


def test_a_robot_in_a_pocket_drives_back_the_way_it_came(house):
    rng = np.random.default_rng(3)
    a, b = (np.array(sample_free_pose(house, rng)[:2]) for _ in range(2))
    track = [tuple(a + (b - a) * f) for f in np.linspace(0, 1, 11)]
    track.append(track[-1])  # turning in place adds the same place again
    pocket = nx.Graph()
    pocket.add_node("p", xy=tuple(b))
    # the rest of the map lies around the track's first three points
    pocket.graph["elsewhere"] = np.array(track[:3]) + 0.01
    leg = retrace(track, pocket)
    # back to the last point of the track nearer the rest than the pocket, facing the way back
    np.testing.assert_allclose(leg.waypoints[-1], track[5], atol=1e-9)
    assert len(leg.waypoints) == 5
    back = np.subtract(track[4], track[5])
    assert math.cos(leg.yaw - math.atan2(back[1], back[0])) > 0.999
    # no other part, or a track that never comes nearer it: nowhere to go
    pocket.graph["elsewhere"] = np.zeros((0, 2))
    assert retrace(track, pocket) is None
    pocket.graph["elsewhere"] = np.array([b + 100.0])
    assert retrace(track, pocket) is None
    # the node map's cut itself says where the rest lies
    whole = nx.Graph([("p", "q"), ("r", "s")])
    nx.set_node_attributes(whole, {"p": tuple(b), "q": tuple(b + 0.1), "r": track[0], "s": track[1]}, "xy")
    part, near = robot_component(whole, b)
    assert list(part) == ["p", "q"] and near == "p"
    np.testing.assert_allclose(part.graph["elsewhere"], [track[0], track[1]])
    assert retrace(track, part) is not None


def test_two_pockets_side_by_side_lead_out_to_the_larger_part_not_to_each_other():
    # the robot came from the main part (x 0..9) through pocket B (x 14..15) into pocket A
    # (x 19..20): retracing from A must not stop in B and then go from B back to A
    main = [(f"m{i}", (float(i), 0.0)) for i in range(10)]
    b = [("b0", (14.0, 0.0)), ("b1", (15.0, 0.0))]
    a = [("a0", (19.0, 0.0)), ("a1", (20.0, 0.0)), ("a2", (20.0, 1.0))]
    track = [(float(x), 0.0) for x in range(0, 21)]

    def node_map():
        nm = nx.Graph()
        for part in (main, b, a):
            nm.add_nodes_from((n, {"xy": xy}) for n, xy in part)
            nm.add_edges_from(zip([n for n, _ in part], [n for n, _ in part][1:]))
        return nm

    part, _ = robot_component(node_map(), (20.0, 0.0))
    assert part.number_of_nodes() == 3 and sorted(part.graph["elsewhere_size"].tolist()) == [2, 2] + [10] * 10
    leg = retrace(track, part)
    # past B, to the first place of the track nearest a node of the main part
    assert leg.waypoints[-1] == (11.0, 0.0)
    assert robot_component(node_map(), leg.waypoints[-1])[0].number_of_nodes() == 10
    # from B the way out is the same (not back to A, larger than B but nearer)
    part, _ = robot_component(node_map(), (14.0, 0.0))
    assert retrace(track[:15] + track[14::-1][:1], part).waypoints[-1] == (11.0, 0.0)
    # with no larger part, any other part will do, as before
    alone = node_map()
    alone.remove_nodes_from([n for n, _ in main])
    part, _ = robot_component(alone, (20.0, 0.0))
    assert retrace(track, part).waypoints[-1] == (16.0, 0.0)


def test_a_robot_with_nothing_left_crosses_to_another_part_along_free_cells(house):
    rng = np.random.default_rng(5)
    a = np.array(sample_free_pose(house, rng)[:2])
    grid = empty_grid(house)
    part = nx.Graph()
    part.add_node("p", xy=tuple(a))
    b = a + np.array([1.2, 0.0])
    part.graph["elsewhere"] = np.array([b + [9.0, 9.0], b])
    # the robot's map shows no free line to it yet: it stays
    assert cross(part, "p", grid) is None
    line = grid.world_to_cell(a + np.linspace(0, 1, 50)[:, None] * (b - a))
    grid.data[line[:, 0], line[:, 1]] = 0
    assert cross(part, "p", grid, reach=1.0) is None  # too far
    to_node, over = cross(part, "p", grid)
    np.testing.assert_allclose(to_node.waypoints[-1], a, atol=1e-9)
    np.testing.assert_allclose(over.waypoints[-1], b, atol=1e-9)
    assert math.isclose(over.yaw, 0.0, abs_tol=1e-9)
    # an occupied cell on the line blocks it
    grid.data[line[25, 0], line[25, 1]] = 100
    assert cross(part, "p", grid) is None


def test_a_robot_with_nothing_left_looks_from_the_place_farthest_from_its_looks(house):
    rng = np.random.default_rng(6)
    a = np.array(sample_free_pose(house, rng)[:2])
    part = nx.Graph([("p", "q"), ("q", "r")])
    nx.set_node_attributes(part, {"p": tuple(a), "q": tuple(a + [0.3, 0.0]), "r": tuple(a + [0.6, 0.0])}, "xy")
    assert wander(part, "p", []) is None  # no look yet
    leg = wander(part, "p", [(*a, 0.0)])
    np.testing.assert_allclose(leg.waypoints[-1], a + [0.6, 0.0], atol=1e-9)
    assert wander(part, "r", [(*a, 0.0), (*(a + [0.6, 0.0]), 0.0)]) is None  # every place within 0.5 m of a look


def test_a_route_follows_the_node_maps_shortest_path():
    nm = nx.Graph()
    nm.add_edge("a", "b", length=1.0)
    nm.add_edge("b", "c", length=1.0)
    nm.add_edge("a", "c", length=5.0)
    nx.set_node_attributes(nm, {"a": (0.0, 0.0), "b": (1.0, 1.0), "c": (2.0, 0.0)}, "xy")
    assert route(nm, "a", "c", 1.0).waypoints == ((1.0, 1.0), (2.0, 0.0))
    assert route(nm, "a", "a", 1.0).waypoints == ((0.0, 0.0),)
