"""Honest motion: legs that follow the node map's geometry and stay where the robot fits on its
own map, and a simulated robot that stops at contact instead of passing through furniture."""

import math

import numpy as np
import pytest
import shapely

import chainsearch as cs
from chainsearch.maps.nodemap import safe_space
from chainsearch.search.loop import MOVE_CLEARANCE
from chainsearch.world.robot import STOP_S, _samples

HOUSES = ["eval-s4-02", "eval-s1-00", "eval-s2-03"]


def leg_points(pose, decision) -> np.ndarray:
    pts = [pose[:2], *(w for leg in decision.legs for w in leg.waypoints)]
    return np.asarray(pts, dtype=float)


def off_safe_space(grid, pose, decision, radius: float) -> int:
    """Samples (every half cell) of a decision's legs outside the cells where the robot fits, not
    counting those before the route first enters the part of them where it ends (a robot in its
    map's margin, or in a pocket of them that its bumps cut off, backs out through free cells);
    and every sample in a cell that is not free."""
    from skimage.measure import label

    pts = leg_points(pose, decision)
    if len(pts) < 2:
        return 0
    safe = safe_space(grid, radius)
    s, _ = _samples(pts, grid.resolution / 2)
    rc = grid.world_to_cell(s)
    ok = grid.contains(rc)
    part = np.zeros(len(s), dtype=np.int64)
    part[ok] = label(safe, connectivity=2)[rc[ok, 0], rc[ok, 1]]
    inside = part > 0
    if part[-1]:
        inside = part == part[-1]
    if not inside[0]:
        inside[: int(np.argmax(inside)) if inside.any() else len(inside)] = True
    free = np.zeros(len(s), dtype=bool)
    free[ok] = grid.free()[rc[ok, 0], rc[ok, 1]]
    return int((~inside).sum() + (~free[1:]).sum())


@pytest.mark.parametrize("method", ["chain-graph", "coverage", "random"])
def test_every_leg_of_a_simulated_search_stays_where_the_robot_fits_on_its_own_map(method):
    bad, legs = [], 0
    for name in HOUSES:
        def check(t, grid, pose, detections, decision):
            nonlocal legs
            legs += len(decision.legs)
            n = off_safe_space(grid, pose, decision, 0.2)
            if n:
                bad.append((name, round(t, 1), decision.reason, n))
        cs.search.run_trial(cs.datasets.house(name), target="toothbrush", method=method, seed=1, time_limit=150,
                            on_frame=check)
    assert legs > 30 and not bad


def test_on_the_real_map_every_route_stays_where_the_robot_fits():
    grid = cs.datasets.aws_small_house_map()
    safe = safe_space(grid, 0.2)
    cells = np.argwhere(safe)
    rng = np.random.default_rng(0)
    routes = bad = 0
    for r, c in cells[rng.choice(len(cells), size=12, replace=False)]:
        x, y = grid.cell_to_world(np.array([[r, c]]))[0]
        for method in ("chain-graph", "coverage"):
            s = cs.search.Searcher(target="refrigerator", method=method, seed=0)
            for k in range(9 if method == "coverage" else 1):   # coverage turns its looks first
                d = s.update(grid, (float(x), float(y), 0.0), set(), time_s=float(k))
            if any(leg.waypoints for leg in d.legs):
                routes += 1
                bad += off_safe_space(grid, (x, y, 0.0), d, 0.2) > 0
    assert routes >= 12 and bad == 0


@pytest.mark.parametrize("method", ["chain-graph", "coverage", "random"])
@pytest.mark.parametrize(("real", "target"), [("aws-small-house", "vase"), ("aws-bookstore", "laptop")])
def test_searches_of_the_real_maps_keep_every_leg_where_the_robot_fits_and_out_of_obstacles(real, target, method):
    # frame by frame on the searcher's own map, and every driven path against the true house
    house = cs.datasets.real_house(real)
    bad, legs = [], 0

    def check(t, grid, pose, detections, decision):
        nonlocal legs
        legs += len(decision.legs)
        n = off_safe_space(grid, pose, decision, 0.2)
        if n:
            bad.append((round(t, 1), decision.reason, n))

    r = cs.search.run_trial(house, target=target, method=method, seed=3, time_limit=120, on_frame=check)
    assert legs > 5 and not bad
    pts, _ = _samples(np.array([p[:2] for p in r.path], dtype=float), 0.05)
    solid = cs.world.obstacles(house)
    assert len(pts) > 20 and not shapely.contains_xy(solid, pts[:, 0], pts[:, 1]).any()


@pytest.mark.parametrize("method", ["chain-graph", "coverage", "random", "oracle"])
def test_no_driven_path_enters_a_wall_or_furniture(method):
    inside = samples = 0
    for name in HOUSES[:2]:
        house = cs.datasets.house(name)
        solid = cs.world.obstacles(house)
        r = cs.search.run_trial(house, target="toothbrush", method=method, seed=2, time_limit=150)
        pts, _ = _samples(np.array([p[:2] for p in r.path], dtype=float), 0.05)
        samples += len(pts)
        inside += int(shapely.contains_xy(solid, pts[:, 0], pts[:, 1]).sum())
    assert samples > 100 and inside == 0


def test_a_robot_stops_at_contact_and_a_move_clear_of_obstacles_is_unchanged():
    house = cs.datasets.house("eval-s1-00")
    solid = cs.world.obstacles(house)

    def contact(points):
        return cs.world.first_contact(solid, points, MOVE_CLEARANCE)

    # from (2, 2) straight through the wall below y = 0 (the house's edge)
    robot = cs.world.Robot((2.0, 2.0, 0.0))
    seconds = robot.move([(2.0, -1.0)], -math.pi / 2, contact=contact)
    x, y, yaw = robot.pose
    assert robot.stopped and robot.stops == 1 and yaw == 0.0          # stopped, facing as it was
    assert MOVE_CLEARANCE <= solid.distance(shapely.Point(x, y)) < MOVE_CLEARANCE + 0.06
    # the way to the stop, and a step's time for the stop itself
    assert seconds == pytest.approx(2.0 - y + STOP_S)
    assert robot.path_length_m == pytest.approx(2.0 - y)
    free = cs.world.Robot((2.0, 2.0, 0.0))
    expected = free.move_time([(3.0, 2.0)], 0.0)[0]
    assert free.move([(3.0, 2.0)], 0.0, contact=contact) == pytest.approx(expected)
    assert not free.stopped and free.pose == (3.0, 2.0, 0.0)
    assert cs.world.first_contact(solid, [], 0.1) == -1


@pytest.mark.parametrize("trial", [27, 75])
def test_a_robot_stuck_at_contact_backs_out_and_finds_its_target(trial):
    # bookstore trials (by category, laptop) in which the robot once stood at contact for 590 s:
    # under a desk top the lidar passes below (27), between wall cells narrower than the robot (75)
    house = cs.datasets.real_house("aws-bookstore")
    bad, reasons = [], []

    def check(t, grid, pose, detections, decision):
        # every leg in free cells of the robot's own map (its bumps included), frame by frame
        reasons.append(decision.reason)
        pts, _ = _samples(leg_points(pose, decision), grid.resolution / 2)
        rc = grid.world_to_cell(pts[1:])
        if len(rc) and not (grid.contains(rc).all() and grid.free()[rc[:, 0], rc[:, 1]].all()):
            bad.append((round(t, 1), decision.reason))

    r = cs.experiments.rerun(house, trial, method="chain-graph", targets="categories", time_limit=300,
                             on_frame=check)
    assert r.target == "laptop" and r.found and not bad
    assert "back up" in reasons or trial == 27
    pts, _ = _samples(np.array([p[:2] for p in r.path], dtype=float), 0.05)
    assert not shapely.contains_xy(cs.world.obstacles(house), pts[:, 0], pts[:, 1]).any()


def test_a_path_the_robot_drove_it_can_drive_back():
    # the disc is swept along each segment, and a robot at contact may back away: the way back
    # along a driven path is never blocked (with 5 cm samples alone it could be, by 2 mm)
    house = cs.datasets.real_house("aws-bookstore")
    solid = cs.world.obstacles(house)

    def contact(points):
        return cs.world.first_contact(solid, points, MOVE_CLEARANCE)

    rng = np.random.default_rng(0)
    (x0, y0), (x1, y1) = np.asarray(house.bounds(), dtype=float).reshape(2, 2)
    cand = rng.uniform((x0, y0), (x1, y1), size=(400, 2))
    starts = cand[cs.world.free_points(house, cand, MOVE_CLEARANCE)][:40]
    stopped = 0
    for x, y in starts:
        robot = cs.world.Robot((float(x), float(y), 0.0))
        goal = np.array([x, y]) + rng.uniform(-3.0, 3.0, size=(3, 2))
        robot.move(goal, 0.0, contact=contact)
        stopped += robot.stopped
        driven = [p[:2] for p in robot.trajectory]
        back = cs.world.Robot(robot.pose)
        back.move(driven[-2::-1], 0.0, contact=contact)
        assert not back.stopped and np.allclose(back.pose[:2], (x, y))
    assert stopped >= 10
