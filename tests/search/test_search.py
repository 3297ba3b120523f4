import math

import numpy as np
import pytest

import chainsearch as cs
from chainsearch.search import default_parameters, environment_model, run_trial, viewpoint_values
from chainsearch.search.model import detection_evidence
from chainsearch.search.baselines import OraclePolicy
from chainsearch.world import Camera, generate_house


@pytest.fixture(scope="module")
def house():
    return generate_house(0, seed=21)


def start_seeing(house, category):
    """A free pose from which the noiseless camera sees an object of ``category``."""
    from chainsearch.world.poses import sample_free_pose

    rng = np.random.default_rng(0)
    truth = Camera(false_negative=0.0, false_positive=0.0)
    for _ in range(3000):
        pose = sample_free_pose(house, rng)
        if category in truth.detect(house.world, pose, seed=0).visible_categories:
            return pose
    pytest.skip(f"no pose sees a {category}")


def test_methods_are_listed():
    assert set(cs.search.methods()) >= {"chain-graph", "coverage", "random", "oracle", "probability-only", "greedy"}


@pytest.mark.parametrize("method", ["chain-graph", "coverage", "random", "oracle", "greedy", "probability-only"])
def test_each_method_finds_a_target_in_view_of_the_start(house, method):
    cat = "bed"
    start = start_seeing(house, cat)
    r = run_trial(house, target=cat, start=start, method=method, seed=1, time_limit=120)
    assert r.found and r.reported and r.time_s < 120
    assert r.area_m2 > 0


def test_an_absent_category_ends_not_found_at_the_time_limit(house):
    absent = sorted(set(default_parameters().categories) - set(house.categories))
    assert absent
    r = run_trial(house, target=absent[0], method="coverage", seed=0, time_limit=30)
    assert not r.found and r.time_s == pytest.approx(30, abs=8)


def test_the_same_seed_reproduces_a_trial(house):
    a = run_trial(house, target="toothbrush", method="random", seed=5, time_limit=60)
    b = run_trial(house, target="toothbrush", method="random", seed=5, time_limit=60)
    assert a.path == b.path and a.time_s == b.time_s and a.found == b.found


def test_a_detection_raises_the_target_probability_nearby():
    params = default_parameters()
    ids = [f"n{i}#{k}" for i in range(3) for k in range(2)]
    links = [(0, 1), (2, 3), (4, 5), (0, 2), (1, 3), (2, 4), (3, 5)]
    before = environment_model(ids, links, params, target="toothbrush")
    after = environment_model(ids, links, params, target="toothbrush", observed=["n0#0"])
    seen = {"n0#0": frozenset({"toothpaste", "towel", "toilet"})}
    ev = detection_evidence(seen, params.categories)
    p0 = cs.exact_marginals(before, variables=["E[toothbrush,n1#0]"])["E[toothbrush,n1#0]"][1]
    p1 = cs.exact_marginals(after, evidence=ev, variables=["E[toothbrush,n1#0]"])["E[toothbrush,n1#0]"][1]
    assert p1 > 2 * p0  # bathroom things next door make a toothbrush likelier here
    r = cs.sample(after, ev, n_samples=2000, seed=0)
    value, p_target, mi = viewpoint_values(r, ids, links, params, "toothbrush", observed=["n0#0"])
    assert value[0] == 0.0 and value[ids.index("n0#1")] > value[ids.index("n2#1")]
    assert (mi >= 0).all()
    np.testing.assert_allclose(p_target[1], p1, atol=0.03)


def test_unknown_method_and_target():
    h = generate_house(1, seed=0)
    with pytest.raises(cs.ChainsearchError, match="method"):
        run_trial(h, target="mug", method="teleport")
    with pytest.raises(cs.ChainsearchError, match="not a category"):
        run_trial(h, target="unicorn", method="chain-graph", time_limit=5)


def start_in_room_of(house, category, seed=0):
    """A free pose in the room of the (only) object of ``category``."""
    from chainsearch.world.poses import is_free

    (obj,) = house.objects_of(category)
    room = house.rooms[house.room_at((obj.x, obj.y))]
    rng = np.random.default_rng(seed)
    xmin, ymin, xmax, ymax = room.shape.bounds
    for _ in range(2000):
        x, y = rng.uniform(xmin, xmax), rng.uniform(ymin, ymax)
        if house.room_at((x, y)) == house.room_at((obj.x, obj.y)) and is_free(house, x, y, 0.3):
            return (float(x), float(y), float(rng.integers(8)) * math.pi / 4)
    pytest.skip(f"no free pose in the room of the {category}")


@pytest.mark.parametrize("target", ["refrigerator", "toilet"])
@pytest.mark.parametrize("method", ["chain-graph", "coverage", "random", "oracle", "greedy", "probability-only"])
def test_each_method_finds_a_target_placed_in_the_start_room(house, method, target):
    start = start_in_room_of(house, target)
    r = run_trial(house, target=target, start=start, method=method, seed=2, time_limit=300)
    assert r.found and r.time_s < 300
    assert r.path[0][:2] == pytest.approx(start[:2])


def test_the_oracle_is_never_slower_than_another_method_on_the_same_trial(house):
    for k, target in enumerate(["soap", "hair dryer", "teddy bear"]):
        start = start_in_room_of(house, "kettle", seed=k)
        oracle = run_trial(house, target=target, start=start, method="oracle", seed=k, time_limit=300)
        assert oracle.found
        for method in ["chain-graph", "coverage", "random"]:
            other = run_trial(house, target=target, start=start, method=method, seed=k, time_limit=300)
            assert oracle.time_s <= other.time_s + 1e-9, (target, method, oracle.time_s, other.time_s)


def test_the_oracle_gets_out_of_a_pocket_narrower_than_the_robot():
    # eval-floor-07 trial 14 starts between furniture: at the robot's radius the true map's node
    # map leaves the start in a pocket of four nodes; the chain-graph method found the book in
    # 42.8 s, and the oracle, before it took the simulator's clearance, never moved (with the
    # robot stopping at contact it squeezes out in 56.7 s, bumping the furniture on the way)
    house = cs.datasets.house("eval-floor-07")
    r = cs.experiments.rerun(house, 14, method="oracle", time_limit=120, params=cs.datasets.floor_parameters())
    assert r.found and r.time_s < 60.0
    assert OraclePolicy.SQUEEZE < cs.search.RobotModel().radius


def test_view_novelty_counts_the_unseen_floor_in_front_of_each_pose():
    from chainsearch.maps import OccupancyGrid
    from chainsearch.search.value import view_novelty

    data = np.zeros((100, 100), dtype=np.int8)
    data[:, 60] = 100  # a wall at x = 3 m
    grid = OccupancyGrid(data, 0.05, (0.0, 0.0, 0.0))
    seen = np.zeros(grid.shape, dtype=bool)
    poses = np.array([[1.0, 2.5, 0.0], [1.0, 2.5, math.pi], [2.9, 2.5, 0.0]])
    fresh = view_novelty(poses, grid, seen, fov=math.radians(45), range_m=4.0)
    np.testing.assert_allclose(fresh, 1.0)
    seen[:, :60] = True  # everything left of the wall
    after = view_novelty(poses, grid, seen, fov=math.radians(45), range_m=4.0)
    assert after[0] == 0.0  # the wall hides what lies behind it
    assert after[1] == 0.0
    assert after[2] == 0.0  # facing the wall from close: nothing new, nothing counted
    seen[:, :30] = False
    assert view_novelty(poses[1:2], grid, seen, fov=math.radians(45), range_m=4.0)[0] > 0.9


def test_a_search_in_a_house_made_from_a_real_ros_map():
    # the user's object list, its model names mapped to the parameters' categories
    house = cs.datasets.aws_small_house()
    # (objects inside what the map marks occupied are hidden by the extruded walls; the kitchen
    # table stands free)
    start = start_in_room_of(house, "dining table")
    r = run_trial(house, target="dining table", start=start, method="chain-graph", seed=0, time_limit=300)
    assert r.found and r.replans > 0 and r.area_m2 > 0


def test_keep_to_plan_switches_only_for_a_clearly_better_plan():
    from chainsearch.search.model_based import keep_to_plan

    times = np.array([[0, 1, 2, 1], [1, 0, 1, 2], [2, 1, 0, 1], [1, 2, 1, 0]], float)
    values = np.array([0.0, 0.3, 0.3, 0.36])
    rest, new = [0, 1, 2], np.array([0, 3, 2])
    # the new plan is better, but by less than the margin: keep to the old one
    kept = keep_to_plan(rest, new, values, times, commit=0.5)
    assert kept.tolist() == rest
    # no hysteresis, a much better plan, a rest too short or from elsewhere: take the new one
    assert keep_to_plan(rest, new, values, times, commit=0.0).tolist() == new.tolist()
    assert keep_to_plan(rest, new, values * [1, 1, 1, 10], times, commit=0.5).tolist() == new.tolist()
    assert keep_to_plan([0], new, values, times, commit=0.5).tolist() == new.tolist()
    assert keep_to_plan([1, 2], new, values, times, commit=0.5).tolist() == new.tolist()


def test_bad_leftover_options_are_refused():
    house = generate_house(0, seed=21)
    with pytest.raises(cs.OptionError, match="option leftover: expected a number of seconds of at least 0"):
        run_trial(house, target="bed", method="chain-graph", seed=0, time_limit=5, leftover=-1.0)
    with pytest.raises(cs.ChainsearchError, match='applies to objective "expected-time" only'):
        run_trial(house, target="bed", method="chain-graph", seed=0, time_limit=5, leftover=5.0, objective="ratio")


@pytest.mark.parametrize("option, value, message", [
    ("unknown", "ignore", "option unknown: expected one of"),
    ("persist", "yes", "option persist: expected True or False, got 'yes'"),
    ("wander", 1, "option wander: expected True or False, got 1"),
    ("recount", "no", "option recount: expected True or False, got 'no'"),
    ("recounts", True, "option recounts: not an option of method 'chain-graph'"),
])
def test_bad_novelty_and_motion_options_are_named(option, value, message):
    house = generate_house(0, seed=21)
    with pytest.raises(cs.ChainsearchError, match=message):
        run_trial(house, target="bed", method="chain-graph", seed=0, time_limit=5, **{option: value})


@pytest.mark.parametrize("recount", [True, False])
def test_the_recount_option_reaches_the_novelty(house, monkeypatch, recount):
    # a spy around the real view_novelty: the trial runs as it would, and each call's
    # recount_below is recorded
    from chainsearch.search import model_based

    shares = []
    real = model_based.view_novelty

    def spy(*args, **kwargs):
        shares.append(kwargs.get("recount_below", 0.0))
        return real(*args, **kwargs)

    monkeypatch.setattr(model_based, "view_novelty", spy)
    run_trial(house, target="toothbrush", method="chain-graph", seed=3, time_limit=15, recount=recount)
    assert shares and set(shares) == {model_based.RECOUNT_BELOW if recount else 0.0}


def test_a_registered_method_may_declare_its_own_options(house):
    import dataclasses

    from chainsearch.search import Decision, NoOptions, Policy, policy

    @dataclasses.dataclass(frozen=True)
    class Patient(NoOptions):
        patience: int = 1

    seen = {}

    class StandStill(Policy):
        Options = Patient

        def decide(self, searcher, grid, pose):
            seen["patience"] = self.options.patience
            return Decision("exhausted", None, (), "stands still")

    cs.search.register_method("stand-still", StandStill)
    try:
        r = run_trial(house, target="bed", method="stand-still", seed=0, time_limit=5, patience=3)
        assert seen["patience"] == 3 and r.method == "stand-still" and r.stopped == "exhausted"
        assert not r.found and r.time_s == 5  # a trial that gives up counts at the limit
        with pytest.raises(cs.OptionError, match="option patients: not an option of method 'stand-still', "
                                                 "which reads patience"):
            run_trial(house, target="bed", method="stand-still", seed=0, time_limit=5, patients=3)
        with pytest.raises(cs.OptionError, match="option patience: not an option of method 'coverage'"):
            run_trial(house, target="bed", method="coverage", seed=0, time_limit=5, patience=3)
        with pytest.raises(cs.OptionError, match="expected a subclass of chainsearch.search.Policy"):
            cs.search.register_method("a function", lambda sim, opts: None)
        assert "a function" not in cs.search.methods()
    finally:
        policy._METHODS.pop("stand-still")


def test_coverage_backs_out_of_a_pocket_of_the_node_map():
    # eval-s0-06 trial 8: the robot drives into a pocket that the map then closes (a part of the
    # node map of its own); coverage used to turn there until the time ran out, 17.6 m driven
    house = cs.datasets.house("eval-s0-06")
    r = cs.experiments.rerun(house, 8, method="coverage", time_limit=600)
    assert r.found and r.time_s < 600 and r.path_length_m > 17.6
