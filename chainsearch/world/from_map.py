"""A house from a real occupancy map: walls from occupied cells, the user's rooms and objects."""

from __future__ import annotations

import numpy as np

from chainsearch.exceptions import DataError
from chainsearch.maps.grid import OccupancyGrid
from chainsearch.world.house import House, Room, WorldObject

__all__ = ["house_from_grid"]


def _wall_boxes(grid: OccupancyGrid) -> list[tuple[tuple[float, float], ...]]:
    """Occupied cells as rectangles: one per horizontal run of occupied cells in a row."""
    occ = grid.occupied()
    out = []
    res = grid.resolution
    for r in range(occ.shape[0]):
        row = occ[r]
        if not row.any():
            continue
        edges = np.flatnonzero(np.diff(np.concatenate([[0], row.astype(np.int8), [0]])))
        for c0, c1 in zip(edges[0::2], edges[1::2]):
            (x0, y0), = grid.cell_to_world([[r, c0]]) - res / 2
            x1, y1 = x0 + (c1 - c0) * res, y0 + res
            out.append(((x0, y0), (x1, y0), (x1, y1), (x0, y1)))
    return out


def house_from_grid(grid: OccupancyGrid, *, rooms, objects, name: str = "mapped house") -> House:
    """See :meth:`House.from_ros_map`.

    Raises
    ------
    DataError
        On a room without a category or polygon, or an object without category and position.
    """
    room_list = []
    for i, item in enumerate(rooms):
        try:
            category, polygon = item
            poly = tuple((float(x), float(y)) for x, y in polygon)
        except (TypeError, ValueError):
            raise DataError(f"rooms[{i}]: expected (category, [(x, y), ...]), got {item!r}") from None
        if len(poly) < 3:
            raise DataError(f"rooms[{i}]: a polygon needs at least 3 points, got {len(poly)}")
        room_list.append(Room(str(category), poly))
    if hasattr(objects, "to_dict"):
        objects = objects.to_dict("records")
    house = House(name, room_list, _wall_boxes(grid), [], [], None)
    objs = []
    for i, o in enumerate(objects):
        try:
            cat, x, y = str(o["category"]), float(o["x"]), float(o["y"])
        except (KeyError, TypeError, ValueError):
            raise DataError(f"objects[{i}]: expected category, x and y, got {o!r}") from None
        size = o.get("size")
        if size is None or (isinstance(size, float) and np.isnan(size)):
            size = (0.3, 0.3, 0.3)
        size = tuple(float(s) for s in size)
        z = float(o.get("z", 0.0) or 0.0)
        objs.append(WorldObject(str(o.get("name", f"{cat}_{i}")), cat, "object", house.room_at((x, y)), x, y, z, size,
                                float(o.get("yaw", 0.0) or 0.0)))
    house.objects = objs
    return house
