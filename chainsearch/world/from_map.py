"""A house from a real occupancy map: walls from occupied cells, furniture from the outlines a
SLAM map draws of it and from the listed objects, the user's rooms.

A SLAM map draws furniture as an occupied outline round unknown cells (the lidar sees its sides,
never its inside), and leaves unknown whatever it never saw beyond the house's open edges. Made
into a house naively, every occupied cell is a wall-high block and the unknown is empty space: the
furniture and what stands on it cannot be seen, and the robot's lidar sees out of the house where
the map has gaps. Here, an enclosed pocket of unknown cells with its outline is one piece of
furniture, of the height of the listed object inside it (or `UNLISTED_HEIGHT`); a listed piece
of furniture outside any pocket is a box of its category's size (``datasets/commonsense``) whose
cells are no wall; an object standing on occupied cells above the floor gets a support of its
height (a shelf); the unknown cells that touch free ones are walls (the map's edge: nothing was seen
beyond); and every listed object must be visible from some free pose, else it is refused by name.
"""

from __future__ import annotations

import math

import numpy as np

from chainsearch.exceptions import DataError
from chainsearch.maps.grid import OccupancyGrid
from chainsearch.world.house import House, Room, WorldObject, check_rooms

__all__ = ["house_from_grid", "furniture_pockets", "is_listed", "POCKET_MAX_AREA", "UNLISTED_HEIGHT"]

#: Square metres: an enclosed pocket of unknown cells up to this size is a piece of furniture's
#: inside (a bed's is about 3.9 m² with its outline); a larger one is unexplored space, walled off.
POCKET_MAX_AREA = 6.0
#: Metres: the height of furniture whose outline the map draws but no listed object names (a
#: table's or a desk's, the catalogue's commonest furniture top).
UNLISTED_HEIGHT = 0.75
#: The category of such furniture and of an object's support (no category the camera reports).
UNLISTED = "unlisted furniture"
#: Cells (of 5 cm): listed furniture outside any pocket takes in the map's outline of it and the
#: unknown cells it holds this far round its catalogue box.
GROW_CELLS = 3
#: A pocket's one rotated rectangle is kept when its area is at most this many times the pocket's.
FILL = 1.5
#: Metres: an object above the floor on occupied cells stands on a shelf this much wider than it
#: on each side, and this thick.
SUPPORT_MARGIN = 0.1
SHELF = 0.03
#: Metres: the thickness of the top of listed furniture over free cells of the map (a table).
TOP = 0.05
#: Metres: a pocket narrower than the first and longer than the second is the inside of a wall
#: the map drew as two lines (the catalogue's shallowest furniture is 0.4 m deep).
WALL_LIKE = (0.3, 1.0)
#: Metres: the nearest and farthest a pose that sees a listed object is looked for.
LOOK_FROM = (0.6, 3.5)


def is_listed(obj: WorldObject) -> bool:
    """Whether ``obj`` is one of the objects the house was made with, not furniture of the map's
    own (``"unlisted furniture"``, a shelf) nor a second box of a listed piece (``"name (2)"``).

    >>> from chainsearch.world import WorldObject
    >>> [is_listed(WorldObject(n, c, "furniture", 0, 0.0, 0.0, 0.0, (1.0, 1.0, 1.0)))
    ...  for n, c in [("Sofa_1", "sofa"), ("Sofa_1 (2)", "sofa"), ("unlisted furniture 3", UNLISTED)]]
    [True, False, False]
    """
    import re

    return obj.category != UNLISTED and not re.search(r" \(\d+\)$", obj.name)


def _wall_boxes(occ: np.ndarray, grid: OccupancyGrid) -> list[tuple[tuple[float, float], ...]]:
    """Cells of ``occ`` as rectangles: one per horizontal run of cells in a row."""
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


def furniture_pockets(grid: OccupancyGrid, *, max_area: float = POCKET_MAX_AREA) -> tuple[np.ndarray, np.ndarray]:
    """Where ``grid`` draws furniture as an outline, and where its known part ends.

    Parameters
    ----------
    grid : OccupancyGrid
        A SLAM map.
    max_area : float
        Square metres: larger enclosed pockets of unknown cells are unexplored space.

    Returns
    -------
    pockets : (H, W) int ndarray
        0, or the pocket's number (1, 2, ...) on each cell of an enclosed pocket of unknown cells
        (4-connected, not touching the map's edge, at most ``max_area``) and of the occupied
        cells round it (its outline).
    edge : (H, W) bool ndarray
        The other unknown cells that touch a free cell: the map's open edge, where nothing was
        seen beyond.

    Examples
    --------
    >>> import numpy as np
    >>> from chainsearch.maps.grid import OccupancyGrid
    >>> d = np.zeros((12, 12), dtype=np.int8)
    >>> d[4:8, 4:8] = 100; d[5:7, 5:7] = -1          # an outline round unknown cells
    >>> d[:, 11] = -1                                # the map's open edge
    >>> pockets, edge = furniture_pockets(OccupancyGrid(d, 0.05))
    >>> int(pockets.max()), int((pockets == 1).sum()), int(edge.sum())
    (1, 16, 12)
    """
    from scipy import ndimage

    unknown, occupied = grid.unknown(), grid.occupied()
    labels, n = ndimage.label(unknown)
    edge_labels = np.unique(np.concatenate([labels[0], labels[-1], labels[:, 0], labels[:, -1]]))
    area = np.bincount(labels.ravel(), minlength=n + 1) * grid.resolution ** 2
    pocket = np.zeros(n + 1, dtype=bool)
    pocket[1:] = area[1:] <= max_area
    pocket[edge_labels] = False
    out = np.zeros(grid.shape, dtype=np.int32)
    ring = np.ones((3, 3), dtype=bool)
    number = 0
    for k, box in enumerate(ndimage.find_objects(labels), start=1):
        if box is None or not pocket[k]:
            continue
        number += 1
        r, c = box
        r = slice(max(r.start - 1, 0), min(r.stop + 1, grid.shape[0]))
        c = slice(max(c.start - 1, 0), min(c.stop + 1, grid.shape[1]))
        inside = labels[r, c] == k
        cells = inside | (ndimage.binary_dilation(inside, structure=ring) & occupied[r, c])
        out[r, c][cells & (out[r, c] == 0)] = number
    touches_free = ndimage.binary_dilation(grid.free(), structure=ring)
    edge = unknown & touches_free & (out == 0)
    return out, edge


def _box_of(cells: np.ndarray, grid: OccupancyGrid) -> tuple[float, float, float, float, float]:
    """(x, y, sx, sy, yaw) of the smallest rotated rectangle round the cells ((k, 2) rows, cols)."""
    from shapely import MultiPoint

    centres = grid.cell_to_world(cells)
    h = grid.resolution / 2
    corners = np.concatenate([centres + (dx, dy) for dx in (-h, h) for dy in (-h, h)])
    rect = MultiPoint(corners).minimum_rotated_rectangle
    xy = np.asarray(rect.exterior.coords)[:4]
    e1, e2 = xy[1] - xy[0], xy[2] - xy[1]
    sx, sy = float(np.hypot(*e1)), float(np.hypot(*e2))
    yaw = math.atan2(e1[1], e1[0])
    cx, cy = xy.mean(0)
    return float(cx), float(cy), max(sx, grid.resolution), max(sy, grid.resolution), float(yaw)


def _boxes_of(cells: np.ndarray, grid: OccupancyGrid) -> list[tuple[float, float, float, float, float]]:
    """Boxes (x, y, sx, sy, yaw) that cover a pocket's cells ((k, 2) rows, cols): one rotated
    rectangle where it fills most of it (a bed, a wardrobe, a table at an angle), else axis-aligned
    rectangles of the cells, largest first (an L of kitchen cabinets along two walls, whose one
    rectangle would fill the corner between them)."""
    box = _box_of(cells, grid)
    if box[2] * box[3] <= FILL * len(cells) * grid.resolution ** 2:
        return [box]
    r0, c0 = cells.min(0)
    mask = np.zeros(tuple(cells.max(0) - (r0, c0) + 1), dtype=bool)
    mask[cells[:, 0] - r0, cells[:, 1] - c0] = True
    rects = []  # (row, col, rows, cols): runs of a row, merged with the same run of the rows below
    open_runs: dict[tuple[int, int], int] = {}
    for r in range(mask.shape[0] + 1):
        row = mask[r] if r < mask.shape[0] else np.zeros(mask.shape[1], dtype=bool)
        edges = np.flatnonzero(np.diff(np.concatenate([[0], row.astype(np.int8), [0]])))
        runs = set(zip(edges[0::2].tolist(), edges[1::2].tolist()))
        for run in list(open_runs):
            if run not in runs:
                top = open_runs.pop(run)
                rects.append((top, run[0], r - top, run[1] - run[0]))
        for run in runs:
            open_runs.setdefault(run, r)
    res = grid.resolution
    out = []
    for r, c, nr, nc in sorted(rects, key=lambda q: -q[2] * q[3]):
        (x, y), = grid.cell_to_world([[r0 + r, c0 + c]])
        out.append((float(x - res / 2 + nc * res / 2), float(y - res / 2 + nr * res / 2), nc * res, nr * res, 0.0))
    return out


def _cells_under(poly, grid: OccupancyGrid) -> tuple[np.ndarray, np.ndarray]:
    """Rows and columns of the cells of ``grid`` whose centres a shapely polygon covers (at least
    the cell of its centroid)."""
    from skimage.draw import polygon as fill

    rc = grid.world_to_cell(np.asarray(poly.exterior.coords))
    rr, cc = fill(rc[:, 0], rc[:, 1], shape=grid.shape)
    if not len(rr):
        (r, c), = grid.world_to_cell([[poly.centroid.x, poly.centroid.y]])
        rr, cc = np.array([r]), np.array([c])
    return rr, cc


def _catalogue() -> dict:
    from chainsearch.world.generate import object_table

    table = object_table()
    return {str(row.category): (str(row.kind), (float(row.size_x), float(row.size_y), float(row.size_z)))
            for row in table.itertuples()}


def house_from_grid(grid: OccupancyGrid, *, rooms, objects, name: str = "mapped house",
                    check_visible: bool = True) -> House:
    """See [`House.from_ros_map`][chainsearch.world.House.from_ros_map].

    Raises
    ------
    DataError
        On a room without a category or polygon (or with non-finite or degenerate corners), an
        object without category and position, with a non-finite position, size or height, a
        position outside the map, or (with ``check_visible``) one that no free pose from
        `LOOK_FROM` metres away sees: the message names every such object.
    """
    from dataclasses import replace

    from scipy import ndimage
    from shapely.geometry import Point, Polygon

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
    records = [_record(i, o, grid) for i, o in enumerate(objects)]
    house = House(name, room_list, [], [], [], None)
    catalogue = _catalogue()
    pockets, edge = furniture_pockets(grid)
    occupied, free = grid.occupied(), grid.free()
    not_wall = np.zeros(grid.shape, dtype=bool)  # cells that are furniture, not walls
    made: list[WorldObject | None] = [None] * len(records)
    claimed: set[int] = set()
    extra: dict[int, list[WorldObject]] = {}  # a listed piece's other boxes (an L of cabinets)
    # listed furniture first: the pocket its place is in (or next to), else a box of its size
    for i, (cat, x, y, z, yaw, size, label) in enumerate(records):
        kind, typical = catalogue.get(cat, ("object", None))
        if kind != "furniture":
            continue
        # the pocket under most of its footprint (the listed place may be the model's corner,
        # or on the outline)
        guess = WorldObject(label, cat, "furniture", -1, x, y, z, size or typical, yaw)
        footprint = _cells_under(guess.footprint(), grid)
        under = pockets[footprint]
        under = under[(under > 0) & ~np.isin(under, list(claimed))]
        height = (size or typical)[2]
        if under.size:
            k = int(np.bincount(under).argmax())
            claimed.add(k)
            cells = pockets == k
            boxes = _boxes_of(np.argwhere(cells), grid)
            parts = [WorldObject(label if j == 0 else f"{label} ({j + 1})", cat, "furniture", house.room_at((bx, by)),
                                 bx, by, 0.0, (sx, sy, height), byaw) for j, (bx, by, sx, sy, byaw) in enumerate(boxes)]
            obj, extra[i] = parts[0], parts[1:]
        elif free[footprint].mean() > 0.5:
            # the lidar mapped the floor under it (a table, a desk: legs the map does not draw):
            # its top only, which the camera sees and the lidar passes under
            top = min(TOP, height)
            obj = WorldObject(label, cat, "furniture", house.room_at((x, y)), x, y, z + height - top,
                              (*(size or typical)[:2], top), yaw)
            cells = np.zeros(grid.shape, dtype=bool)
        else:
            # no pocket: its box, grown over the map's outline of it and the unknown cells that
            # outline holds (a nightstand against a wall the lidar never saw behind it)
            cells = np.zeros(grid.shape, dtype=bool)
            cells[footprint] = True
            grown = ndimage.binary_dilation(cells, iterations=GROW_CELLS) & ~free & (pockets == 0)
            cells |= grown
            bx, by, sx, sy, byaw = _box_of(np.argwhere(cells), grid)
            obj = WorldObject(label, cat, "furniture", house.room_at((bx, by)), bx, by, z, (sx, sy, height), byaw)
        not_wall |= cells
        made[i] = obj
    # the pockets no listed object names: furniture all the same, of a table's height
    unlisted = []
    for k in range(1, int(pockets.max(initial=0)) + 1):
        if k in claimed or not (pockets == k).any():
            continue
        cells = np.argwhere(pockets == k)
        _, _, sx, sy, _ = _box_of(cells, grid)
        if min(sx, sy) < WALL_LIKE[0] and max(sx, sy) > WALL_LIKE[1]:
            continue  # a wall drawn as two lines, not furniture: its outline stays a wall
        for j, (bx, by, sx, sy, byaw) in enumerate(_boxes_of(cells, grid)):
            unlisted.append(WorldObject(f"{UNLISTED} {k}" + (f" ({j + 1})" if j else ""), UNLISTED, "furniture",
                                        house.room_at((bx, by)), bx, by, 0.0, (sx, sy, UNLISTED_HEIGHT), byaw))
        not_wall |= pockets == k
    # small objects: on the furniture under them, or on a support where the map is occupied
    supports: list[WorldObject] = []
    for i in sorted(range(len(records)), key=lambda i: (records[i][3], i)):  # the lowest first
        if made[i] is not None:
            continue
        cat, x, y, z, yaw, size, label = records[i]
        typical = catalogue.get(cat, ("object", None))[1]
        obj = WorldObject(label, cat, "object", house.room_at((x, y)), x, y, z, size or typical or (0.3, 0.3, 0.3), yaw)
        furniture = [*(m for m in made if m is not None and m.kind == "furniture"), *unlisted,
                     *(p for parts in extra.values() for p in parts), *supports]
        under = [f for f in furniture
                 if f.footprint().covers(Point(x, y))]
        if under:
            obj = replace(obj, z=max(obj.z, max(f.top for f in under)))
        else:
            rr, cc = _cells_under(obj.footprint(), grid)
            if occupied[rr, cc].any() or pockets[rr, cc].any():
                # the object stands where the map is occupied: those cells are the object, not a
                # wall; above the floor, it stands on a shelf (thin: what stands below stays seen)
                if obj.z > ON_THE_FLOOR:
                    sx, sy, _ = obj.size
                    shelf = min(SHELF, obj.z)
                    supports.append(WorldObject(f"shelf of {label}", UNLISTED, "furniture", obj.room, x, y,
                                                obj.z - shelf, (sx + 2 * SUPPORT_MARGIN, sy + 2 * SUPPORT_MARGIN, shelf),
                                                yaw))
                not_wall[rr, cc] = True
        made[i] = obj
    # what the map never saw is solid (but furniture's insides): the edge of the map's free space,
    # what was walls and is now furniture, and the unknown inside the rooms' outlines (a room
    # drawn by hand over space the robot never mapped must not be driven or started in)
    x0, y0, x1, y1 = _rooms_box(room_list)
    rows, cols = np.indices(grid.shape)
    centres = grid.cell_to_world(np.column_stack([rows.ravel(), cols.ravel()])).reshape(*grid.shape, 2)
    near = ((centres[..., 0] > x0 - 0.5) & (centres[..., 0] < x1 + 0.5)
            & (centres[..., 1] > y0 - 0.5) & (centres[..., 1] < y1 + 0.5))
    unseen = grid.unknown() & (pockets == 0) & (near | edge)
    house.walls = _wall_boxes((occupied | unseen) & ~not_wall, grid)
    house.objects = [*made, *(p for i in sorted(extra) for p in extra[i]), *unlisted, *supports]
    if check_visible:
        hidden = [i for i in range(len(records)) if not _seen_from_somewhere(house, i)]
        if hidden:
            names = ", ".join(f"objects[{i}] ({records[i][0]}) at ({records[i][1]:g}, {records[i][2]:g})" for i in hidden)
            raise DataError(f"{names}: no free pose {LOOK_FROM[0]:g} to {LOOK_FROM[1]:g} m away sees "
                            f"{'it' if len(hidden) == 1 else 'them'} (inside walls or furniture, or above the "
                            "camera's view); move or leave out these objects")
    return house


#: Metres: an object's bottom this close to 0 stands on the floor.
ON_THE_FLOOR = 0.02


def _rooms_box(rooms) -> tuple[float, float, float, float]:
    """(xmin, ymin, xmax, ymax) of the rooms' corners."""
    xy = np.array([p for r in rooms for p in r.polygon], dtype=float)
    return float(xy[:, 0].min()), float(xy[:, 1].min()), float(xy[:, 0].max()), float(xy[:, 1].max())


def _record(i: int, o, grid: OccupancyGrid) -> tuple:
    """One listed object, checked: (category, x, y, z, yaw, size or None, name)."""
    try:
        cat, x, y = str(o["category"]), float(o["x"]), float(o["y"])
    except (KeyError, TypeError, ValueError):
        raise DataError(f"objects[{i}]: expected category, x and y, got {o!r}") from None
    size = o.get("size")
    if isinstance(size, float) and np.isnan(size):
        size = None
    try:
        size = None if size is None else tuple(float(v) for v in size)
        z = float(o.get("z", 0.0) or 0.0)
        yaw = float(o.get("yaw", 0.0) or 0.0)
    except (TypeError, ValueError):
        raise DataError(f"objects[{i}] ({cat}): expected a numeric size (sx, sy, sz), z and yaw, got {o!r}") from None
    if not (np.isfinite([x, y, z, yaw]).all() and (size is None or (len(size) == 3 and np.isfinite(size).all()
                                                                    and min(size) > 0))):
        raise DataError(f"objects[{i}] ({cat}): expected finite x, y, z, yaw and three positive sizes, "
                        f"got x={x}, y={y}, z={z}, yaw={yaw}, size={size}")
    if not grid.contains(grid.world_to_cell([[x, y]])).all():
        xmin, xmax, ymin, ymax = grid.extent
        raise DataError(f"objects[{i}] ({cat}): ({x:g}, {y:g}) is outside the map "
                        f"(x {xmin:g}..{xmax:g}, y {ymin:g}..{ymax:g})")
    name = o.get("name")
    return cat, x, y, max(z, 0.0), yaw, size, str(name) if isinstance(name, str) and name else f"{cat}_{i}"


def _seen_from_somewhere(house: House, index: int, *, clearance: float = 0.2, bearings: int = 16) -> bool:
    """Whether the default camera sees ``house.objects[index]`` from a free pose facing it,
    `LOOK_FROM` metres away (nearest first)."""
    from chainsearch.world.poses import free_points
    from chainsearch.world.sensors import Camera

    cam, obj = Camera(), house.objects[index]
    d, a = np.meshgrid(np.arange(LOOK_FROM[0], LOOK_FROM[1] + 1e-9, 0.3),
                       np.linspace(0.0, 2 * math.pi, bearings, endpoint=False), indexing="ij")
    d, a = d.ravel(), a.ravel()
    xy = np.column_stack([obj.x + d * np.cos(a), obj.y + d * np.sin(a)])
    for k in np.flatnonzero(free_points(house, xy, clearance)):
        if index in cam.visible_objects(house.world, (xy[k, 0], xy[k, 1], a[k] + math.pi)):
            return True
    return False
