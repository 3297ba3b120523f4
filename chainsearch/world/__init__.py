"""A lightweight ray-cast world: generated houses and large floors, trimesh ray casting, lidar,
an occluding logical camera, robot motion."""

from chainsearch.world.geometry import World
from chainsearch.world.generate import FLOOR_ROOMS, STRUCTURES, generate_floor, generate_house, object_table
from chainsearch.world.house import ROOMS, Door, House, Room, WorldObject
from chainsearch.world.poses import first_contact, free_points, is_free, obstacles, sample_free_pose
from chainsearch.world.robot import SPEEDS, Robot
from chainsearch.world.sensors import Bumper, Camera, Detection, Lidar, empty_grid, render_labels, seen_floor

__all__ = [
    "House",
    "Room",
    "Door",
    "WorldObject",
    "generate_house",
    "generate_floor",
    "FLOOR_ROOMS",
    "object_table",
    "ROOMS",
    "STRUCTURES",
    "World",
    "Lidar",
    "Camera",
    "Detection",
    "render_labels",
    "empty_grid",
    "seen_floor",
    "Robot",
    "SPEEDS",
    "is_free",
    "free_points",
    "Bumper",
    "obstacles",
    "first_contact",
    "sample_free_pose",
]
