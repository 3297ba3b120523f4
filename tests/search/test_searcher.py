"""The online searcher: its loop equals run_trial, its confirmation rule, its end states, and bad
frames refused with the searcher left as it was."""

import dataclasses
import math

import numpy as np
import pytest

import chainsearch as cs
from chainsearch.search import Searcher, run_trial


@pytest.fixture(scope="module")
def house():
    return cs.datasets.house("eval-s1-00")


def room(width=3.0, height=2.0, res=0.05):
    """A walled empty room, fully mapped."""
    d = np.zeros((int(round(height / res)), int(round(width / res))), dtype=np.int8)
    d[[0, -1], :] = d[:, [0, -1]] = 100
    return cs.OccupancyGrid(d, res)


def own_loop(house, *, target, method, seed, time_limit):
    """A user's loop over the public world sensors (the tutorial's)."""
    rng = np.random.default_rng(seed)
    robot = cs.world.Robot(cs.world.sample_free_pose(house, rng), odometry_noise=0.05, seed=rng)
    lidar, camera, grid = cs.world.Lidar(), cs.world.Camera(), cs.world.empty_grid(house)
    bumper, solid = cs.world.Bumper(grid.shape), cs.world.obstacles(house)
    searcher = Searcher(target=target, method=method, camera=camera, seed=rng, time_limit=time_limit,
                        truth=house if method == "oracle" else None)
    while True:
        pose = robot.pose
        lidar.update(grid, pose, lidar.scan(house.world, pose))
        bumper.clear_under(grid, pose, 0.15)
        bumper.update(grid)
        floor = cs.world.seen_floor(house.world, pose, camera, grid, np.zeros(grid.shape, dtype=bool))
        frame = camera.detect(house.world, pose, seed=rng, categories=sorted(house.categories))
        decision = searcher.update(grid, pose, frame.categories, time_s=robot.time_s, floor=floor)
        if decision.status != "searching":
            return decision, robot, searcher
        for leg in decision.legs:
            robot.move(leg.waypoints, leg.yaw, is_free=lambda x, y: cs.world.is_free(house, x, y, 0.15),
                       contact=lambda pts: cs.world.first_contact(solid, pts, 0.15))
            if robot.stopped:
                bumper.touch(grid, robot.contact, reach=0.15)
                break


@pytest.mark.parametrize("method", cs.search.methods())
def test_a_hand_written_loop_reproduces_run_trial(house, method):
    for seed in (1, 2):
        r = run_trial(house, target="toothbrush", method=method, seed=seed, time_limit=60)
        decision, robot, searcher = own_loop(house, target="toothbrush", method=method, seed=seed, time_limit=60)
        assert r.path == robot.trajectory
        assert r.reported == (decision.status == "found")
        assert r.replans == searcher.replans
        assert r.detections == searcher.looks
        if r.found:
            assert r.time_s == robot.time_s


@pytest.mark.parametrize(("frames", "status", "taken"), [
    ([True, True], "found", 2), ([False, True, True], "found", 3), ([True, False, True], "found", 3),
    ([False, False], "searching", 2), ([True, False, False], "searching", 3), ([False, True, False], "searching", 3)])
def test_a_sighting_is_confirmed_by_two_more_frames_with_one_miss_allowed(frames, status, taken):
    s = Searcher(target="bed", method="coverage", seed=0)
    grid = room()
    first = s.update(grid, (1.5, 1.0, 0.0), {"bed"}, time_s=0.0)
    assert (first.status, first.reason, first.goal) == ("searching", "confirm", (1.5, 1.0, 0.0))
    for k, named in enumerate(frames[:taken]):
        d = s.update(grid, (1.5, 1.0, 0.0), {"bed"} if named else set(), time_s=0.0)
        if k < taken - 1:
            assert d.reason == "confirm" and d.sighting == k + 2
    assert d.status == status
    if status == "searching":  # not confirmed: the search goes on from the look
        assert d.reason == "turn" and d.sighting == 0
    assert len(s.looks) == 1  # the confirming frames are not looks of their own


def test_a_false_report_needs_three_false_sightings_within_four_frames():
    # every frame names the absent target with probability 0.3: a look ends in a report at a rate
    # of 0.3 * (0.3 ** 2 + 2 * 0.3 ** 2 * 0.7) = 0.065 (0.09 if one confirming frame were enough)
    rng = np.random.default_rng(0)
    grid = room()
    reports, looks = 0, 0
    s = Searcher(target="bed", method="random", seed=0)
    while looks < 3000:
        before = len(s.looks)
        d = s.update(grid, (1.5, 1.0, 0.0), {"bed"} if rng.random() < 0.3 else set(), time_s=0.0)
        looks += len(s.looks) - before
        if d.status == "found":
            reports += 1
            s = Searcher(target="bed", method="random", seed=0)
    assert 0.05 < reports / looks < 0.08


def test_a_target_seen_in_enough_frames_ends_found_and_the_search_stays_ended():
    s = Searcher(target=["mug", "bowl"], method="chain-graph", seed=0)
    grid = room()
    assert s.update(grid, (1.0, 1.0, 0.0), {"sofa"}, time_s=0.0).reason == "plan"
    assert s.update(grid, (1.0, 1.0, 0.5), {"bowl"}, time_s=2.0).reason == "confirm"
    assert s.update(grid, (1.0, 1.0, 0.5), {"bowl": 0.9}, time_s=2.0).status == "searching"
    d = s.update(grid, (1.0, 1.0, 0.5), {"mug": 0.8, "bowl": 0.1}, time_s=2.0)
    assert d.status == "found" and d.goal is None
    assert s.update(grid, (1.0, 1.0, 0.5), set(), time_s=3.0) is d


def test_a_low_confidence_detection_does_not_count():
    s = Searcher(target="bed", method="coverage", seed=0, min_confidence=0.6)
    d = s.update(room(), (1.5, 1.0, 0.0), {"bed": 0.5, "sofa": 0.9}, time_s=0.0)
    assert d.reason == "turn" and s.looks[0][1] == frozenset({"sofa"})


def test_a_room_seen_completely_ends_exhausted():
    # a fully mapped empty room: once every view has been seen, nothing is worth a move
    s = Searcher(target="mug", method="chain-graph", seed=0, options={"n_samples": 20})
    grid, pose, t = room(), (0.5, 1.0, 0.0), 0.0
    for _ in range(200):
        d = s.update(grid, pose, set(), time_s=t)
        if d.status != "searching":
            break
        for leg in d.legs:
            t += 1.0
        pose = d.goal
    # the default looks at it all twice (explored="again"), then ends
    assert d.status == "exhausted" and d.reason == "explored twice"
    assert s.seen_area_m2 > 0.8 * float((grid.data == 0).sum()) * grid.resolution ** 2


def test_a_searcher_told_to_stop_ends_once_the_map_is_explored():
    # the same room with explored="stop": no frontier and every known floor cell seen ends it
    # (a house, where furniture hides unknown cells from the lidar, takes the same rule)
    ends = {}
    for rule in ("again", "continue", "stop"):
        s = Searcher(target="mug", method="chain-graph", seed=0, options={"n_samples": 20, "explored": rule})
        grid, pose = room(), (0.5, 1.0, 0.0)
        for k in range(200):
            d = s.update(grid, pose, set(), time_s=float(k))
            if d.status != "searching":
                break
            pose = d.goal
        ends[rule] = (d.status, d.reason, k)
    assert ends["stop"][:2] == ("exhausted", "explored")
    # the default looks at it all once more first (two passes: the camera misses 5%)
    assert ends["again"][0] == "exhausted" and ends["again"][2] > ends["stop"][2]
    assert cs.search.ChainGraphOptions().explored == "again"
    assert ends["continue"][:2] == ("exhausted", "nothing left to look at")
    assert ends["stop"][2] <= ends["continue"][2]
    with pytest.raises(cs.OptionError, match="option explored: expected one of"):
        cs.search.ChainGraphOptions(explored="halt")


def test_the_time_limit_ends_the_search_after_a_sighting_is_settled():
    s = Searcher(target="bed", method="random", seed=0, time_limit=10)
    grid = room()
    assert s.update(grid, (1.5, 1.0, 0.0), set(), time_s=5.0).status == "searching"
    assert s.update(grid, (1.5, 1.0, 0.0), {"bed"}, time_s=11.0).reason == "confirm"
    assert s.update(grid, (1.5, 1.0, 0.0), set(), time_s=11.0).reason == "confirm"
    assert s.update(grid, (1.5, 1.0, 0.0), set(), time_s=11.0).status == "timed out"


def fresh_and_fed(bad):
    """A searcher fed one good frame, then ``bad`` (refused), then a second good frame; and one
    fed the two good frames only."""
    grid = room()
    runs = []
    for with_bad in (True, False):
        s = Searcher(target="mug", method="chain-graph", seed=3, options={"n_samples": 20})
        s.update(grid, (1.0, 1.0, 0.0), {"sofa"}, time_s=1.0)
        if with_bad:
            with pytest.raises(cs.ChainsearchError) as info:
                bad(s, grid)
        runs.append(s.update(grid, (1.2, 1.0, 0.5), set(), time_s=2.0))
    return info.value, runs


@pytest.mark.parametrize(("bad", "error", "match"), [
    (lambda s, g: s.update(cs.OccupancyGrid(g.data, 0.1), (1.0, 1.0, 0.0), set(), time_s=2.0), cs.MapError,
     "expected the frame of the earlier grids"),
    (lambda s, g: s.update(cs.OccupancyGrid(g.data, 0.05, (0.01, 0.0, 0.0)), (1.0, 1.0, 0.0), set(), time_s=2.0),
     cs.MapError, "not on the cell lattice"),
    (lambda s, g: s.update(g, (9.0, 1.0, 0.0), set(), time_s=2.0), cs.SearchError, "outside the grid"),
    (lambda s, g: s.update(g, (1.0, math.nan, 0.0), set(), time_s=2.0), cs.SearchError, "expected finite"),
    (lambda s, g: s.update(g, (1.0, 1.0, 0.0), {"unicorn"}, time_s=2.0), cs.SearchError,
     "'unicorn' is not a category"),
    (lambda s, g: s.update(g, (1.0, 1.0, 0.0), "sofa", time_s=2.0), cs.SearchError, "expected a set"),
    (lambda s, g: s.update(g, (1.0, 1.0, 0.0), {"sofa": 2.0}, time_s=2.0), cs.SearchError, "in \\[0, 1\\]"),
    (lambda s, g: s.update(g, (1.0, 1.0, 0.0), set(), time_s=0.5), cs.SearchError, "time goes forward"),
    (lambda s, g: s.update(g, (1.0, 1.0, 0.0), set(), time_s=2.0, floor=np.ones((3, 3), bool)), cs.SearchError,
     "floor: expected a bool array"),
    (lambda s, g: s.update(np.zeros((4, 4)), (1.0, 1.0, 0.0), set(), time_s=2.0), cs.MapError,
     "expected a chainsearch.OccupancyGrid"),
])
def test_a_bad_frame_is_refused_and_leaves_the_searcher_as_it_was(bad, error, match):
    exc, (after_bad, clean) = fresh_and_fed(bad)
    assert isinstance(exc, error) and exc.args and __import__("re").search(match, str(exc))
    assert after_bad.goal == clean.goal and after_bad.plan == clean.plan
    np.testing.assert_array_equal(after_bad.probability, clean.probability)


def test_a_growing_grid_keeps_the_floor_seen():
    s = Searcher(target="bed", method="coverage", seed=0)
    small = room()
    s.update(small, (1.5, 1.0, 0.0), set(), time_s=0.0)
    area = s.seen_area_m2
    # the map grows by 1 m to the left and 0.5 m below: the same cells, a new origin
    big = np.full((small.shape[0] + 10, small.shape[1] + 20), -1, dtype=np.int8)
    big[10:, 20:] = small.data
    grown = cs.OccupancyGrid(big, 0.05, (-1.0, -0.5, 0.0))
    d = s.update(grown, (1.5, 1.0, 0.0), set(), time_s=1.0, floor=np.zeros(big.shape, bool))
    assert d.status == "searching" and s.seen_area_m2 == area
    assert s.seen[10:, 20:].sum() * 0.05 ** 2 == area


def test_every_method_is_a_searcher_class_and_the_oracle_needs_the_truth(house):
    for name in cs.search.methods():
        kwargs = {"truth": house} if name == "oracle" else {}
        s = Searcher(target="bed", method=name, **kwargs)
        assert isinstance(s, Searcher) and s.method == name
    with pytest.raises(cs.OptionError, match="pass it as truth="):
        Searcher(target="bed", method="oracle")
    with pytest.raises(cs.OptionError, match="does not take the house"):
        Searcher(target="bed", method="chain-graph", truth=house)
    with pytest.raises(cs.OptionError, match="method: expected one of"):
        Searcher(target="bed", method="teleport")
    with pytest.raises(cs.OptionError, match="not a category of the parameters"):
        Searcher(target="unicorn", method="chain-graph")
    with pytest.raises(cs.OptionError, match="option horizon_s: not an option"):
        Searcher(target="bed", options={"horizon_s": 3})


def test_options_are_a_frozen_dataclass_checked_once():
    o = cs.search.ChainGraphOptions(horizon=6)
    with pytest.raises(dataclasses.FrozenInstanceError):
        o.horizon = 3
    with pytest.raises(cs.OptionError, match="option sampler: expected one of"):
        cs.search.ChainGraphOptions(sampler="hmc")
    with pytest.raises(cs.OptionError, match='applies to objective "expected-time" only'):
        cs.search.ChainGraphOptions(objective="ratio", leftover=3.0)
    s = Searcher(target="bed", options=o)
    assert s.options is o


def test_the_grid_floor_of_a_look_is_blocked_by_walls():
    grid = room(4.0, 2.0)
    d = grid.data
    d[:, 40] = 100  # a wall across the room at x = 2 m
    floor = cs.search.camera_floor(grid, (1.0, 1.0, 0.0), cs.world.Camera())
    xs = grid.cell_to_world(np.argwhere(floor))[:, 0]
    assert xs.min() >= 1.0 - 0.05 and xs.max() < 2.0
    behind = cs.search.camera_floor(grid, (1.0, 1.0, math.pi), cs.world.Camera())
    assert not (floor & behind).any() or (floor & behind).sum() < 5


def test_the_grid_floor_agrees_with_the_worlds_ray_cast(house):
    # what a robot without floor segmentation gets from its map, against the simulator's ray cast
    # of the camera's view at camera height: most of the fan agrees (the grid's fan stops at low
    # furniture the camera sees over, so some views agree less)
    rng = np.random.default_rng(0)
    lidar, camera = cs.world.Lidar(), cs.world.Camera()
    overlap = []
    for _ in range(30):
        pose = cs.world.sample_free_pose(house, rng)
        grid = cs.world.empty_grid(house)
        lidar.update(grid, pose, lidar.scan(house.world, pose))
        world = cs.world.seen_floor(house.world, pose, camera, grid, np.zeros(grid.shape, bool))
        mine = cs.search.camera_floor(grid, pose, camera)
        overlap.append((world & mine).sum() / max((world | mine).sum(), 1))
    assert np.median(overlap) > 0.75 and np.mean(overlap) > 0.7


def corridor(length=30.0, width=2.0, res=0.05):
    """A walled corridor, fully mapped."""
    d = np.zeros((int(round(width / res)), int(round(length / res))), dtype=np.int8)
    d[[0, -1], :] = d[:, [0, -1]] = 100
    return cs.OccupancyGrid(d, res)


def test_a_bounded_decision_models_only_the_square_around_the_robot():
    grid = corridor()
    pose = (2.0, 1.0, 0.0)
    s = Searcher(target="mug", method="chain-graph", seed=0, options=dict(region=8.0))
    d = s.update(grid, pose, set(), time_s=0.0, floor=np.zeros(grid.shape, dtype=bool))
    assert d.status == "searching" and len(d.viewpoint_ids)
    x = np.asarray(d.viewpoint_poses)[:, 0]
    assert x.max() <= pose[0] + 4.0 + 1e-9 and x.min() >= 0.0
    whole = Searcher(target="mug", method="chain-graph", seed=0)
    w = whole.update(grid, pose, set(), time_s=0.0, floor=np.zeros(grid.shape, dtype=bool))
    assert np.asarray(w.viewpoint_poses)[:, 0].max() > 20.0  # the whole corridor otherwise


def test_with_nothing_worth_a_move_in_the_square_the_decision_takes_the_whole_map():
    grid = corridor()
    pose = (2.0, 1.0, 0.0)
    box = cs.search.model_based.region_box(grid, pose, 8.0)
    seen = np.zeros(grid.shape, dtype=bool)
    r0, c0, h, w = box
    seen[r0:r0 + h, c0:c0 + w] = True  # the square is seen through: nothing new to look at there
    s = Searcher(target="mug", method="chain-graph", seed=0, options=dict(region=8.0))
    d = s.update(grid, pose, set(), time_s=0.0, floor=seen)
    assert d.status == "searching" and d.reason == "plan"
    assert np.asarray(d.viewpoint_poses)[:, 0].max() > 20.0
    # what is worth a look now lies past the square (the looks toward it from inside it count too)
    assert np.asarray(d.value).max() > 0


def test_a_square_larger_than_the_map_gives_the_whole_maps_search(house):
    kw = dict(target=sorted(house.categories)[3], method="chain-graph", seed=4, time_limit=40.0)
    a = run_trial(house, **kw)
    b = run_trial(house, **kw, region=60.0)
    assert (a.found, a.time_s, a.path) == (b.found, b.time_s, b.path)


@pytest.mark.parametrize("region", [2.0, -1.0, float("nan")])
def test_a_region_under_4_m_is_refused(region):
    with pytest.raises(cs.exceptions.OptionError, match="region"):
        cs.search.ChainGraphOptions(region=region)


def test_a_decision_taken_again_on_the_whole_map_counts_as_one_replan():
    grid = corridor()
    pose = (2.0, 1.0, 0.0)
    r0, c0, h, w = cs.search.model_based.region_box(grid, pose, 8.0)
    seen = np.zeros(grid.shape, dtype=bool)
    seen[r0:r0 + h, c0:c0 + w] = True
    s = Searcher(target="mug", method="chain-graph", seed=0, options=dict(region=8.0))
    d = s.update(grid, pose, set(), time_s=0.0, floor=seen)
    assert d.reason == "plan" and s.replans == 1
    assert set(d.timings) == {"map", "model", "inference", "value", "plan"}  # both attempts' work charged


def test_a_viewpoint_budget_keeps_the_squares_decision_to_the_nodes_nearest_the_robot():
    grid = corridor()
    pose = (6.0, 1.0, 0.0)
    floor = np.zeros(grid.shape, dtype=bool)
    full = Searcher(target="mug", method="chain-graph", seed=0, options=dict(region=12.0))
    d = full.update(grid, pose, set(), time_s=0.0, floor=floor)
    capped = Searcher(target="mug", method="chain-graph", seed=0, options=dict(region=12.0, max_viewpoints=24))
    c = capped.update(grid, pose, set(), time_s=0.0, floor=floor)
    assert len(d.viewpoint_ids) > 24 and len(c.viewpoint_ids) == 24
    # the three nodes nearest the robot: the kept viewpoints lie closer than the dropped ones
    kept = {v.split("#")[0] for v in c.viewpoint_ids}
    xy = {v.split("#")[0]: p[:2] for v, p in zip(d.viewpoint_ids, d.viewpoint_poses)}
    dist = {n: abs(p[0] - pose[0]) for n, p in xy.items()}
    assert max(dist[n] for n in kept) <= min(dist[n] for n in set(xy) - kept)


def test_a_budget_above_the_squares_viewpoints_gives_the_squares_search(house):
    kw = dict(target=sorted(house.categories)[2], method="chain-graph", seed=5, time_limit=40.0, region=8.0)
    a = run_trial(house, **kw)
    b = run_trial(house, **kw, max_viewpoints=100_000)
    assert (a.found, a.time_s, a.path) == (b.found, b.time_s, b.path)


@pytest.mark.parametrize(("options", "match"), [(dict(max_viewpoints=40), "with option region set"),
                                                 (dict(region=8.0, max_viewpoints=4), "at least 8"),
                                                 (dict(region=8.0, max_viewpoints=-8), "at least 8")])
def test_a_bad_viewpoint_budget_is_refused(options, match):
    with pytest.raises(cs.exceptions.OptionError, match=match):
        cs.search.ChainGraphOptions(**options)


def _two_rooms():
    """A small mapped house of two rooms joined by a doorway, with a bed and a toilet."""
    from chainsearch.world.from_map import house_from_grid

    d = np.full((70, 100), -1, dtype=np.int8)
    d[5:65, 5:95] = 0
    d[5, 5:95] = d[64, 5:95] = 100
    d[5:65, 5] = d[5:65, 94] = 100
    d[5:65, 50] = 100
    d[30:42, 50] = 0  # the doorway
    rooms = [("bedroom", [(0.25, 0.25), (2.5, 0.25), (2.5, 3.25), (0.25, 3.25)]),
             ("bathroom", [(2.5, 0.25), (4.75, 0.25), (4.75, 3.25), (2.5, 3.25)])]
    objects = [{"category": "bed", "x": 1.0, "y": 1.0}, {"category": "toilet", "x": 4.2, "y": 2.8}]
    return house_from_grid(cs.OccupancyGrid(d, 0.05), rooms=rooms, objects=objects, name="two rooms")


@pytest.mark.parametrize("method", ["chain-graph", "coverage"])
def test_a_search_for_an_absent_target_ends_by_itself(method):
    # no toothbrush in the house: the search ends exhausted once the house is seen, before
    # the time limit, and a searcher without a time limit ends the same way
    house = _two_rooms()
    ends = []
    r = cs.search.run_trial(house, target="toothbrush", method=method, seed=0, time_limit=5000, start=(1.5, 2.5, 0.0),
                            on_frame=lambda t, grid, pose, det, d: ends.append((t, d.status, d.reason)))
    assert not r.found and r.stopped == "exhausted"
    t, status, reason = ends[-1]
    assert status == "exhausted" and t < 5000
    assert r.area_m2 > 0.8 * sum(room.shape.area for room in house.rooms) - 1.0
    s = Searcher(target="toothbrush", method=method, seed=0, time_limit=None)
    assert s.time_limit is None
    run = cs.search.loop.simulate(house, s, cs.world.Robot((1.5, 2.5, 0.0)), seed=0)
    assert run.decision.status == "exhausted"
