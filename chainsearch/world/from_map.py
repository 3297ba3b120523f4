"""A house from a real occupancy map: walls from occupied cells, the user's rooms and objects."""

from __future__ import annotations

import numpy as np

from chainsearch.exceptions import DataError
from chainsearch.maps.grid import OccupancyGrid
from chainsearch.world.house import House, Room, WorldObject, check_rooms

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
    """See [`House.from_ros_map`][chainsearch.world.House.from_ros_map].

    Raises
    ------
    DataError
        On a room without a category or polygon (or with non-finite or degenerate corners), an
        object without category and position, with a non-finite position, size or height, a
        position outside the map, or a footprint all of whose cells are occupied (it would sit
        inside the walls built from them, where no camera can ever see it).
    """
    from shapely.geometry import Polygon
    from skimage.draw import polygon as fill

    room_list = []
    for i, item in enumerate(rooms):
        try:
            category, polygon = item
            poly = tuple((float(x), float(y)) for x, y in polygon)
        except (TypeError, ValueError):
            raise DataError(f"rooms[{i}]: expected (category, [(x, y), ...]), got {item!r}") from None
        if len(poly) < 3:
            raise DataError(f"rooms[{i}]: a polygon needs at least 3 points, got {len(poly)}")
        if not np.isfinite(poly).all():
            raise DataError(f"rooms[{i}] ({category}): expected finite corners, got {poly!r}")
        if not Polygon(poly).buffer(0).area > 0:
            raise DataError(f"rooms[{i}] ({category}): the polygon has no area: {poly!r}")
        room_list.append(Room(str(category), poly))
    check_rooms(room_list, DataError, "rooms", extent=grid.extent)
    if hasattr(objects, "to_dict"):
        objects = objects.to_dict("records")
    house = House(name, room_list, _wall_boxes(grid), [], [], None)
    occupied = grid.occupied()
    objs = []
    for i, o in enumerate(objects):
        try:
            cat, x, y = str(o["category"]), float(o["x"]), float(o["y"])
        except (KeyError, TypeError, ValueError):
            raise DataError(f"objects[{i}]: expected category, x and y, got {o!r}") from None
        size = o.get("size")
        if size is None or (isinstance(size, float) and np.isnan(size)):
            size = (0.3, 0.3, 0.3)
        try:
            size = tuple(float(s) for s in size)
            z = float(o.get("z", 0.0) or 0.0)
            yaw = float(o.get("yaw", 0.0) or 0.0)
        except (TypeError, ValueError):
            raise DataError(f"objects[{i}] ({cat}): expected a numeric size (sx, sy, sz), z and yaw, got {o!r}") from None
        if not (np.isfinite([x, y, z, yaw]).all() and len(size) == 3 and np.isfinite(size).all() and min(size) > 0):
            raise DataError(f"objects[{i}] ({cat}): expected finite x, y, z, yaw and three positive sizes, "
                            f"got x={x}, y={y}, z={z}, yaw={yaw}, size={size}")
        cell = grid.world_to_cell([[x, y]])
        if not grid.contains(cell).all():
            xmin, xmax, ymin, ymax = grid.extent
            raise DataError(f"objects[{i}] ({cat}): ({x:g}, {y:g}) is outside the map "
                            f"(x {xmin:g}..{xmax:g}, y {ymin:g}..{ymax:g})")
        obj = WorldObject(str(o.get("name", f"{cat}_{i}")), cat, "object", house.room_at((x, y)), x, y, z, size, yaw)
        rc = grid.world_to_cell(np.asarray(obj.footprint().exterior.coords))
        rr, cc = fill(rc[:, 0], rc[:, 1], shape=grid.shape)
        under = occupied[rr, cc] if len(rr) else occupied[cell[:, 0], cell[:, 1]]
        if under.all():
            raise DataError(f"objects[{i}] ({cat}) at ({x:g}, {y:g}): every map cell under it is occupied, so it "
                            "would sit inside the walls built from them, where no camera can see it")
        objs.append(obj)
    house.objects = objs
    return house
