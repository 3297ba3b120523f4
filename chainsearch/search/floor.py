"""The floor a camera sees, from the robot's map and the camera model alone (no mesh)."""

from __future__ import annotations

import math

import numpy as np

from chainsearch.maps.grid import OccupancyGrid
from chainsearch.world.sensors import Camera

__all__ = ["camera_floor"]


def camera_floor(grid: OccupancyGrid, pose, camera: Camera, *, rays: int = 46) -> np.ndarray:
    """The floor cells of ``grid`` in view from ``pose``: a fan of rays over the camera's field of
    view, each stopped at the first occupied cell, at the grid's edge or at the camera's range.

    What a searcher marks as seen when the robot gives no floor of its own: computed from the
    robot's map and the camera model alone.

    Parameters
    ----------
    grid : OccupancyGrid
        The robot's map (cells of 65% occupancy or more block the view).
    pose : (x, y, yaw)
        The camera's pose in the map frame.
    camera : Camera
        Its field of view (``fov``) and range (``range_m``).
    rays : int
        Rays in the fan.

    Returns
    -------
    (H, W) ndarray of bool
        The cells inside the fan.

    Examples
    --------
    A room 3 m x 3 m with walls, seen from its middle facing +x:

    >>> import numpy as np
    >>> import chainsearch as cs
    >>> from chainsearch.search import camera_floor
    >>> d = np.zeros((60, 60), dtype=np.int8)
    >>> d[[0, -1], :] = d[:, [0, -1]] = 100
    >>> floor = camera_floor(cs.OccupancyGrid(d, 0.05), (1.5, 1.5, 0.0), cs.world.Camera())
    >>> round(float(floor.sum()) * 0.05 ** 2, 2), bool(floor[:, :30].any())
    (0.84, False)
    """
    from skimage.draw import polygon as fill

    x, y, yaw = (float(v) for v in pose)
    step = grid.resolution / 2
    n = max(2, int(math.ceil(camera.range_m / step)) + 1)
    ang = yaw + np.linspace(-camera.fov / 2, camera.fov / 2, rays)
    d = np.linspace(0.0, camera.range_m, n)
    pts = np.stack([x + np.cos(ang)[:, None] * d, y + np.sin(ang)[:, None] * d], axis=-1)  # (rays, n, 2)
    rc = grid.world_to_cell(pts.reshape(-1, 2))
    inside = grid.contains(rc)
    blocked = np.ones(len(rc), dtype=bool)
    blocked[inside] = grid.data[rc[inside, 0], rc[inside, 1]] >= 65
    blocked = blocked.reshape(rays, n)
    blocked[:, 0] = False
    first = np.where(blocked.any(1), blocked.argmax(1), n)
    reach = d[np.clip(first - 1, 0, n - 1)]
    ring = np.vstack([[x, y], np.stack([x + np.cos(ang) * reach, y + np.sin(ang) * reach], axis=1)])
    cells = grid.world_to_cell(ring)
    mask = np.zeros(grid.shape, dtype=bool)
    rr, cc = fill(cells[:, 0], cells[:, 1], shape=grid.shape)
    mask[rr, cc] = True
    return mask
