"""Search bags: a recorded search replays to the same decisions; bad bags are clear errors."""

import json

import numpy as np
import pytest

import chainsearch as cs
from chainsearch.interop import BagWriter, read_search_bag


def same_poses(a, b):
    """Poses equal, the yaws as directions (a message's quaternion gives yaw in (-pi, pi])."""
    a, b = np.array(a, dtype=float).reshape(-1, 3), np.array(b, dtype=float).reshape(-1, 3)
    assert a.shape == b.shape
    np.testing.assert_allclose(a[:, :2], b[:, :2], atol=1e-9)
    np.testing.assert_allclose(np.cos(a[:, 2] - b[:, 2]), 1.0, atol=1e-12)


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    path = tmp_path_factory.mktemp("bags") / "search"
    info = cs.search.record(cs.datasets.house("eval-s1-00"), path, target="toothbrush", method="chain-graph",
                            seed=4, time_limit=90)
    return path, info


def test_a_recorded_search_replays_to_the_same_decisions(recorded, tmp_path):
    path, info = recorded
    bag = read_search_bag(path)
    assert len(bag.frames) == info.frames == len(bag.decisions) > 10
    assert bag.metadata["target"] == "toothbrush" and isinstance(bag.metadata["searcher_seed"], int)
    out = tmp_path / "replayed"
    r = cs.search.replay(path, output=out, table=tmp_path / "t.csv", plot=tmp_path / "p.png")
    assert len(r.decisions) == len(bag.decisions)
    for d, rec in zip(r.decisions, bag.decisions):
        assert (d.status, d.reason, d.sighting) == (rec["status"], rec["reason"], rec["sighting"])
        if d.goal is None:
            assert rec["goal"] is None
        else:
            same_poses(d.goal, rec["goal"])
        same_poses(d.plan, rec["plan"])
    assert r.decisions[-1].status == {"reported": "found", "time limit": "timed out"}.get(info.stopped, "exhausted")
    # the written bag holds the same frames and decisions, the table one row per frame
    again = read_search_bag(out)
    assert [d["reason"] for d in again.decisions] == [d.reason for d in r.decisions]
    assert len(r.table()) == len(r.decisions) and (tmp_path / "p.png").stat().st_size > 10_000
    # another seed: other decisions somewhere (the decisions depend on the searcher's stream)
    other = cs.search.replay(path, seed=bag.metadata["searcher_seed"] + 1)
    assert [d.goal for d in other.decisions] != [d.goal for d in r.decisions]


def test_a_bag_from_elsewhere_needs_a_target_and_frames(tmp_path):
    grid = cs.OccupancyGrid(np.zeros((40, 40), dtype=np.int8), 0.05)
    with BagWriter(tmp_path / "robot") as bag:
        for k in range(3):
            bag.frame(float(k), grid, (1.0, 1.0, 0.0), {"sofa": 0.8})
    with pytest.raises(cs.DataError, match="pass target="):
        cs.search.replay(tmp_path / "robot")
    r = cs.search.replay(tmp_path / "robot", target="mug", method="coverage")
    assert [d.reason for d in r.decisions] == ["turn"] * 3
    with pytest.raises(cs.OptionError, match="knows the house"):
        cs.search.replay(tmp_path / "robot", target="mug", method="oracle")


def test_bad_bags_and_outputs_are_refused_and_nothing_is_left_behind(tmp_path, recorded):
    with pytest.raises(cs.FormatError, match="not a ROS 2 bag"):
        read_search_bag(tmp_path / "nothing")
    (tmp_path / "empty").mkdir()
    with pytest.raises(cs.FormatError, match="not a ROS 2 bag"):
        read_search_bag(tmp_path / "empty")
    path, _ = recorded
    with pytest.raises(cs.OutputError, match="exists already"):
        BagWriter(path)
    with pytest.raises(cs.OutputError, match="exists already"):
        cs.search.replay(path, output=path)
    # an error while writing leaves no bag and no temporary directory
    with pytest.raises(RuntimeError):
        with BagWriter(tmp_path / "half") as bag:
            bag.frame(0.0, cs.OccupancyGrid(np.zeros((4, 4), dtype=np.int8), 0.05), (0.1, 0.1, 0.0), set())
            raise RuntimeError("the robot fell over")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["empty"]


def test_a_frame_before_any_map_is_a_format_error(tmp_path):
    from chainsearch.interop.rosbag import TOPICS
    from chainsearch.maps.ros import typestore
    from rosbags.rosbag2 import Writer

    store = typestore()
    with Writer(tmp_path / "odd", version=9) as w:
        conns = {t: w.add_connection(t, k, typestore=store) for t, k in TOPICS.items()}
        w.write(conns["/detections"], 10, store.serialize_cdr(store.types["std_msgs/msg/String"](data=json.dumps(["mug"])),
                                                               "std_msgs/msg/String"))
    with pytest.raises(cs.FormatError, match="comes before any map or pose"):
        read_search_bag(tmp_path / "odd")


def test_the_command_line_records_and_replays(tmp_path):
    from chainsearch.cli import main

    bag = tmp_path / "b"
    assert main(["record", "eval-s1-00", str(bag), "--target", "bed", "--method", "coverage",
                 "--start", "2,2,0", "--time-limit", "60"]) == 0
    assert main(["replay", str(bag), "--table", str(tmp_path / "t.csv")]) == 0
    import pandas as pd

    table = pd.read_csv(tmp_path / "t.csv")
    assert list(table.columns[:5]) == ["frame", "time_s", "x", "y", "yaw"] and table["status"].iloc[-1] == "found"
    assert main(["record", "eval-s1-00", str(bag), "--target", "bed"]) == 2  # exists already


@pytest.mark.parametrize("outputs, match", [
    (dict(output="missing-folder/out"), "bag missing-folder/out: .*folder"),
    (dict(table="nowhere/decisions.csv"), "table nowhere/decisions.csv: .*folder"),
    (dict(table="same.csv", plot="same.csv"), "same.csv: given as two outputs"),
])
def test_replay_checks_every_output_before_it_replays(recorded, tmp_path, monkeypatch, outputs, match):
    path, _ = recorded
    monkeypatch.chdir(tmp_path)
    fed = []
    real = cs.search.Searcher.update
    monkeypatch.setattr(cs.search.Searcher, "update", lambda self, *a, **k: fed.append(1) or real(self, *a, **k))
    with pytest.raises(cs.OutputError, match=match):
        cs.search.replay(path, **outputs)
    assert fed == [] and list(tmp_path.iterdir()) == []   # refused before the first frame, nothing written
