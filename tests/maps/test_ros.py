"""Grids and poses to and from ROS messages, checked against rosbags' own message classes and CDR."""

import math
import sys
from types import SimpleNamespace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import chainsearch as cs
from chainsearch.maps.ros import grid_from_msg, pose_from_msg, pose_to_msg, quaternion_from_yaw, typestore, \
    yaw_from_quaternion

STORE = typestore()


@settings(max_examples=40, deadline=None)
@given(h=st.integers(1, 30), w=st.integers(1, 30), seed=st.integers(0, 2**31),
       res=st.sampled_from([0.01, 0.025, 0.05, 0.1, 0.5]),
       ox=st.floats(-100, 100), oy=st.floats(-100, 100), yaw=st.floats(-3.1, 3.1))
def test_a_grid_survives_a_cdr_round_trip(h, w, seed, res, ox, oy, yaw):
    data = np.random.default_rng(seed).choice([-1, 0, 37, 100], size=(h, w)).astype(np.int8)
    grid = cs.OccupancyGrid(data, res, (ox, oy, yaw))
    raw = STORE.serialize_cdr(grid.to_msg(time_s=2.5), "nav_msgs/msg/OccupancyGrid")
    msg = STORE.deserialize_cdr(raw, "nav_msgs/msg/OccupancyGrid")
    assert type(msg).__name__ == "nav_msgs__msg__OccupancyGrid"
    back = cs.OccupancyGrid.from_msg(msg)
    np.testing.assert_array_equal(back.data, data)
    assert back.resolution == res
    assert back.origin[:2] == (ox, oy)
    assert math.isclose(back.origin[2], yaw, abs_tol=1e-12)
    assert (msg.info.width, msg.info.height) == (w, h)


def test_the_message_rows_are_ros_rows():
    # row-major data, row 0 at the origin (the map's bottom), as nav_msgs documents
    msg = SimpleNamespace(info=SimpleNamespace(resolution=np.float32(0.05), width=3, height=2,
                                               origin=SimpleNamespace(position=SimpleNamespace(x=1.0, y=2.0, z=0.0),
                                                                      orientation=SimpleNamespace(x=0, y=0, z=0, w=1))),
                          data=[0, 100, -1, 0, 0, 100])
    grid = cs.OccupancyGrid.from_msg(msg)
    assert grid.data.tolist() == [[0, 100, -1], [0, 0, 100]] and grid.resolution == 0.05
    assert grid.cell_to_world([[0, 1]]).tolist() == [[1.075, 2.025]]


@pytest.mark.parametrize("bad, match", [
    (SimpleNamespace(data=[0]), "expected nav_msgs/msg/OccupancyGrid fields"),
    (SimpleNamespace(info=SimpleNamespace(resolution=0.05, width=2, height=2, origin=pose_to_msg((0, 0, 0))),
                     data=[0, 0, 0]), "expected 2 x 2 = 4 cells, got 3"),
])
def test_a_bad_grid_message_is_a_map_error(bad, match):
    with pytest.raises(cs.MapError, match=match):
        grid_from_msg(bad)


@given(yaw=st.floats(-math.pi + 1e-9, math.pi))
def test_yaw_and_quaternion_agree(yaw):
    q = SimpleNamespace(**dict(zip("xyzw", quaternion_from_yaw(yaw))))
    assert math.isclose(yaw_from_quaternion(q), yaw, abs_tol=1e-12)


def test_a_pose_survives_a_cdr_round_trip():
    msg = pose_to_msg((1.5, -2.0, 2.0), time_s=7.25, store=STORE)
    back = STORE.deserialize_cdr(STORE.serialize_cdr(msg, "geometry_msgs/msg/PoseStamped"),
                                 "geometry_msgs/msg/PoseStamped")
    assert back.header.stamp.sec == 7 and back.header.stamp.nanosec == 250_000_000
    x, y, yaw = pose_from_msg(back)
    assert (x, y) == (1.5, -2.0) and math.isclose(yaw, 2.0, abs_tol=1e-12)
    # a plain Pose, and an orientation that is not about z alone: its yaw
    tilted = SimpleNamespace(position=SimpleNamespace(x=0.0, y=0.0), orientation=SimpleNamespace(
        x=0.0, y=math.sin(0.1), z=0.0, w=math.cos(0.1)))
    assert pose_from_msg(tilted)[2] == pytest.approx(0.0)
    with pytest.raises(cs.MapError, match="expected a geometry_msgs/msg/Pose"):
        pose_from_msg(object())


@pytest.mark.parametrize("module, call", [
    ("rosbags.typesys", lambda: __import__("chainsearch.maps.ros", fromlist=["typestore"]).typestore()),
    ("rosbags.rosbag2", lambda: cs.interop.read_search_bag(".")),
])
def test_without_the_ros_extra_a_bag_or_message_names_the_extra(monkeypatch, module, call):
    monkeypatch.setitem(sys.modules, module, None)   # what an install without rosbags gives
    with pytest.raises(cs.DependencyError, match=r'rosbags, which is not installed.*pip install "chainsearch\[ros\]"'):
        call()
    assert issubclass(cs.DependencyError, ImportError)
