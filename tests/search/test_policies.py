"""The searcher as composed policies: each method's own options, each argument checked once with one
error class for one kind of mistake at every entry point, ``observe`` beside ``update``, goal ids,
and one trial set-up for ``run_trial`` and ``record``."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import chainsearch as cs
from chainsearch.cli import main
from chainsearch.search.policy import method_policy

HOUSE = cs.datasets.house("eval-s1-00")
START = (2.0, 2.0, 0.0)
METHODS = ["chain-graph", "probability-only", "greedy", "coverage", "random", "oracle"]
#: an option of some method, with a good value for it
SOME_VALUE = {"step": 0.4, "horizon": 6, "sampler": "gibbs", "aco_iterations": 5, "n_chains": 3, "region": 8.0}


def truth_for(method):
    return HOUSE if method_policy(method).takes_truth else None


@pytest.mark.parametrize("method", METHODS)
def test_each_method_refuses_the_options_it_does_not_read_by_name(method):
    reads = set(method_policy(method).Options.names())
    others = [name for name in SOME_VALUE if name not in reads]
    assert others, method
    for name in others:
        message = f"option {name}: not an option of method '{method}'"
        with pytest.raises(cs.OptionError, match=message):
            cs.search.Searcher(target="bed", method=method, options={name: SOME_VALUE[name]}, truth=truth_for(method))
        with pytest.raises(cs.OptionError, match=message):
            cs.search.run_trial(HOUSE, target="bed", method=method, start=START, time_limit=5, **{name: SOME_VALUE[name]})
    for name in sorted(reads & set(SOME_VALUE)):   # and takes those it reads
        s = cs.search.Searcher(target="bed", method=method, options={name: SOME_VALUE[name]}, truth=truth_for(method))
        assert getattr(s.options, name) == SOME_VALUE[name]


def test_options_of_another_method_s_type_are_refused():
    with pytest.raises(cs.OptionError, match="expected NoOptions .*got a ChainGraphOptions"):
        cs.search.Searcher(target="bed", method="coverage", options=cs.search.ChainGraphOptions())
    assert cs.search.Searcher(target="bed", method=None).method == "chain-graph"   # None: the default method


def test_the_default_method_s_options_are_the_paper_s():
    assert method_policy("chain-graph").Options is cs.search.ChainGraphOptions
    assert set(cs.search.ModelOptions.names()) < set(cs.search.ChainGraphOptions.names())
    assert "n_chains" in cs.search.ChainGraphOptions.names() and "chains" not in cs.search.ChainGraphOptions.names()


@pytest.fixture(scope="module")
def bag(tmp_path_factory):
    path = tmp_path_factory.mktemp("bag") / "search"
    cs.search.record(HOUSE, path, target="bed", method="coverage", start=START, time_limit=20, seed=1)
    return path


#: Kinds of mistake, each with the one error class every entry point raises for it and the start of its message.
MISTAKES = {
    "empty target": (dict(target=""), cs.OptionError, "target: "),
    "target not a str": (dict(target=None), cs.OptionError, "target: "),
    "unknown method": (dict(method="dijkstra"), cs.OptionError, "methods?: "),
    "negative time limit": (dict(time_limit=-1.0), cs.OptionError, "time_limit: expected"),
    "time limit not a number": (dict(time_limit="soon"), cs.OptionError, "time_limit: expected"),
    "unknown option": (dict(options={"horizon_s": 30}), cs.OptionError, "option horizon_s: "),
    "bad option value": (dict(options={"n_samples": 0}), cs.OptionError, "option n_samples: "),
    "negative seed": (dict(seed=-3), cs.OptionError, "seed: "),
}


def _searcher(target="bed", method="chain-graph", time_limit=30.0, options=None, seed=0, **_):
    return cs.search.Searcher(target=target, method=method, time_limit=time_limit, options=options, seed=seed)


def _run_trial(target="bed", method="chain-graph", time_limit=30.0, options=None, seed=0, **_):
    return cs.search.run_trial(HOUSE, target=target, method=method, time_limit=time_limit, options=options,
                               seed=seed, start=START)


def _experiment(target="bed", method="chain-graph", time_limit=30.0, options=None, seed=0, **_):
    if target != "bed":
        pytest.skip("an experiment draws its targets from the houses")
    return cs.experiments.run([HOUSE], methods=[method], n_trials=1, time_limit=time_limit, seed=seed,
                              progress=False, **(options or {}))


def _record(target="bed", method="chain-graph", time_limit=30.0, options=None, seed=0, tmp=None, **_):
    return cs.search.record(HOUSE, tmp / "bag", target=target, method=method, time_limit=time_limit,
                            options=options, seed=seed, start=START)


def _replay(target="bed", method="chain-graph", time_limit=30.0, options=None, seed=0, bag=None, **_):
    return cs.search.replay(bag, target=target, method=method, time_limit=time_limit, options=options, seed=seed)


ENTRY_POINTS = {"Searcher": _searcher, "run_trial": _run_trial, "experiments.run": _experiment,
                "record": _record, "replay": _replay}


@pytest.mark.parametrize("mistake", MISTAKES)
@pytest.mark.parametrize("entry", ENTRY_POINTS)
def test_one_kind_of_mistake_is_one_error_class_at_every_entry_point(entry, mistake, tmp_path, bag):
    given, error, message = MISTAKES[mistake]
    if entry == "replay" and mistake == "target not a str":
        pytest.skip("replay takes target=None for the recorded target")
    with pytest.raises(error, match=f"^{message}"):
        ENTRY_POINTS[entry](**given, tmp=tmp_path, bag=bag)
    assert not (tmp_path / "bag").exists()   # nothing written before the refusal


@pytest.mark.parametrize("mistake, argv", [
    ("unknown method", ["--method", "dijkstra"]),
    ("negative time limit", ["--time-limit", "-1"]),
    ("unknown option", ["--option", "horizon_s=30"]),
    ("bad option value", ["--option", "n_samples=0"]),
    ("negative seed", ["--seed", "-3"]),
])
def test_the_command_line_refuses_them_too_in_one_line(mistake, argv, capsys):
    try:
        code = main(["search", "--house", "eval-s1-00", "--target", "bed", *argv])
    except SystemExit as exc:   # the arguments argparse checks itself
        code = exc.code
    last = capsys.readouterr().err.strip().splitlines()[-1]   # after argparse's usage lines, if any
    assert code == 2 and "error: " in last and "Traceback" not in last
    assert argv[0] in last or MISTAKES[mistake][2].rstrip("?: ") in last, last


def _frames(method):
    d = np.zeros((80, 120), dtype=np.int8)
    d[[0, -1], :] = d[:, [0, -1]] = 100
    grid = cs.OccupancyGrid(d, 0.05)
    return [(grid, (1.0, 2.0, 0.0), {"sofa"} if k % 2 else {"plate"}, float(k)) for k in range(5)]


@pytest.mark.parametrize("method", [m for m in METHODS if m != "oracle"])
def test_observe_then_update_decides_as_update_when_nothing_moved(method):
    a = cs.search.Searcher(target="bed", method=method, seed=4)
    b = cs.search.Searcher(target="bed", method=method, seed=4)
    for grid, pose, seen, t in _frames(method):
        da = a.update(grid, pose, seen, time_s=t)
        assert b.observe(grid, pose, seen, time_s=t) is None   # a frame that settles nothing
        db = b.update(grid, pose, seen, time_s=t)
        assert (da.status, da.reason, da.goal, da.legs, da.goal_id) == (db.status, db.reason, db.goal, db.legs,
                                                                        db.goal_id)
        np.testing.assert_array_equal(da.value, db.value)
    assert len(b.looks) == 2 * len(a.looks) and b.replans == a.replans


def test_observe_while_driving_starts_a_sighting_and_takes_each_look():
    grid, pose, _, _ = _frames("coverage")[0]
    s = cs.search.Searcher(target="bed", method="coverage", seed=0)
    first = s.update(grid, pose, set(), time_s=0.0)
    assert s.observe(grid, pose, {"sofa"}, time_s=0.5) is None and len(s.looks) == 2
    confirm = s.observe(grid, pose, {"bed"}, time_s=1.0)
    assert confirm.reason == "confirm" and confirm.goal == pose and confirm.goal_id != first.goal_id
    assert [s.update(grid, pose, {"bed"}, time_s=t).status for t in (1.5, 2.0)] == ["searching", "found"]
    assert s.observe(grid, pose, set(), time_s=3.0).status == "found"   # an ended search stays ended
    with pytest.raises(cs.SearchError, match="time goes forward"):
        s.observe(grid, pose, set(), time_s=0.0)


@pytest.mark.parametrize("method", ["chain-graph", "coverage", "random"])
def test_the_goal_id_changes_exactly_when_the_goal_does(method):
    decisions = []
    searcher = cs.search.Searcher(target="toothbrush", method=method, seed=2, time_limit=60)

    def update(grid, pose, detections, time_s, floor):
        decisions.append(searcher.update(grid, pose, detections, time_s=time_s, floor=floor))
        return decisions[-1]

    robot = cs.world.Robot(START, seed=2)
    cs.search.simulate(HOUSE, searcher, robot, seed=2, update=update)
    assert len(decisions) > 5
    for before, after in zip(decisions, decisions[1:]):
        assert (after.goal_id != before.goal_id) == (after.goal != before.goal)
    assert len({d.goal_id for d in decisions}) > 1


@pytest.mark.parametrize("method", METHODS)
def test_record_runs_the_trial_run_trial_runs(method, tmp_path):
    trial = dict(target="bed", method=method, seed=7, time_limit=25.0, start=START)
    recorded = cs.search.record(HOUSE, tmp_path / "bag", **trial)
    run = cs.search.run_trial(HOUSE, replayable=True, **trial)
    for name in ("found", "time_s", "area_m2", "path_length_m", "replans", "stopped", "frames", "path", "detections"):
        assert getattr(recorded, name) == getattr(run, name), name
    bag = cs.interop.read_search_bag(tmp_path / "bag")
    assert len(bag.frames) == recorded.frames and bag.metadata["options"] == dataclasses.asdict(
        cs.search.Searcher(target="bed", method=method, truth=truth_for(method)).options)


def test_a_replayable_trial_replays_to_its_decisions(tmp_path):
    trial = dict(target="bed", method="chain-graph", seed=3, time_limit=25.0, start=START)
    cs.search.record(HOUSE, tmp_path / "bag", **trial)
    r = cs.search.replay(tmp_path / "bag")
    bag = cs.interop.read_search_bag(tmp_path / "bag")
    assert [d.reason for d in r.decisions] == [d["reason"] for d in bag.decisions]
