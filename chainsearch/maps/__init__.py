"""Occupancy grids with ROS map_server files, skeleton node maps, viewpoints, room segments and
the kinds of link between viewpoints."""

from chainsearch.maps.grid import FREE, OCCUPIED, UNKNOWN, OccupancyGrid
from chainsearch.maps.nodemap import build_node_map, node_id, safe_space
from chainsearch.maps.plot import plot_grid, plot_node_map
from chainsearch.maps.ros import pose_from_msg, pose_to_msg, quaternion_from_yaw, yaw_from_quaternion
from chainsearch.maps.views import (HEADINGS, LINK_KINDS, PASSAGE_WIDTH, Viewpoints, heading_index, room_segments,
                                    viewpoint_id, viewpoints)

__all__ = [
    "OccupancyGrid",
    "FREE",
    "OCCUPIED",
    "UNKNOWN",
    "build_node_map",
    "node_id",
    "safe_space",
    "plot_grid",
    "plot_node_map",
    "Viewpoints",
    "viewpoints",
    "viewpoint_id",
    "heading_index",
    "HEADINGS",
    "LINK_KINDS",
    "PASSAGE_WIDTH",
    "room_segments",
    "pose_from_msg",
    "pose_to_msg",
    "yaw_from_quaternion",
    "quaternion_from_yaw",
]
