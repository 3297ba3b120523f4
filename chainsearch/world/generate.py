"""The paper's houses (section 6.1): five structures, furniture and objects placed by commonsense.

Four structures of about 13.5 m x 9 m and one of about 22 m x 14.5 m, over the seven room
categories. Objects are placed by the room-conditional table ``datasets/commonsense/objects.csv``
(its header states its source): furniture against the walls of rooms that hold it, small objects
on furniture tops of their room or on its floor.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from chainsearch._datasets import dataset_path
from chainsearch._utils import check_random_state
from chainsearch.exceptions import MapError
from chainsearch.world.house import DOOR_WIDTH, WALL_THICKNESS, Door, House, Room, WorldObject

__all__ = ["STRUCTURES", "FLOOR_ROOMS", "generate_house", "generate_floor", "object_table"]

#: The room categories of the generated floors: the houses' seven and the corridor that joins
#: their units.
FLOOR_ROOMS = ("kitchen", "dining room", "living room", "dressing room", "bedroom", "study", "bathroom", "corridor")

# The units a floor is made of: the room by the corridor (its door to the corridor), then the rooms
# behind it, side by side (each with a door to the front room). Widths are shares of the unit's.
_UNITS = (
    ("living room", ("kitchen", "bedroom", "bathroom")),
    ("living room", ("bedroom", "bathroom")),
    ("dining room", ("kitchen", "living room")),
    ("study", ("study", "bathroom")),
    ("living room", ("dining room", "kitchen", "bedroom", "dressing room")),
    ("study", ("bedroom", "dressing room", "bathroom")),
)


# Structures: rooms as axis-aligned rectangles (category, x0, y0, x1, y1) tiling the footprint,
# and doors as pairs of room indices (a door is cut in the middle of their shared wall).
STRUCTURES: dict[int, dict] = {
    0: {
        "size": (13.5, 9.0),
        "rooms": [("living room", 0, 0, 6, 5), ("kitchen", 6, 0, 9.5, 5), ("dining room", 9.5, 0, 13.5, 5),
                  ("bedroom", 0, 5, 4.5, 9), ("bathroom", 4.5, 5, 7, 9), ("study", 7, 5, 10, 9),
                  ("dressing room", 10, 5, 13.5, 9)],
        "doors": [(0, 1), (1, 2), (0, 3), (0, 4), (1, 5), (5, 6)],
    },
    1: {
        "size": (13.5, 9.0),
        "rooms": [("living room", 0, 0, 7, 4.5), ("dining room", 7, 0, 13.5, 4.5), ("kitchen", 9.5, 4.5, 13.5, 9),
                  ("bedroom", 0, 4.5, 4, 9), ("dressing room", 4, 4.5, 5.5, 9), ("bathroom", 5.5, 4.5, 7.5, 9),
                  ("study", 7.5, 4.5, 9.5, 9)],
        "doors": [(0, 1), (1, 2), (0, 3), (3, 4), (0, 5), (1, 6)],
    },
    2: {
        "size": (13.5, 9.0),
        "rooms": [("bedroom", 0, 0, 4.5, 4), ("bathroom", 4.5, 0, 6.5, 4), ("study", 6.5, 0, 9.5, 4),
                  ("dressing room", 9.5, 0, 13.5, 4), ("living room", 0, 4, 8, 9), ("kitchen", 8, 4, 13.5, 6.5),
                  ("dining room", 8, 6.5, 13.5, 9)],
        "doors": [(4, 0), (4, 1), (4, 2), (2, 3), (4, 5), (4, 6), (5, 6)],
    },
    3: {
        "size": (13.5, 9.0),
        "rooms": [("kitchen", 0, 0, 4, 4), ("dining room", 4, 0, 8.5, 4), ("living room", 8.5, 0, 13.5, 5.5),
                  ("study", 0, 4, 3.5, 9), ("bathroom", 3.5, 4, 5.5, 9), ("bedroom", 5.5, 4, 8.5, 9),
                  ("dressing room", 8.5, 5.5, 13.5, 9)],
        "doors": [(0, 1), (1, 2), (0, 3), (1, 4), (1, 5), (2, 6)],
    },
    4: {
        "size": (22.0, 14.5),
        "rooms": [("living room", 0, 0, 9, 7), ("kitchen", 9, 0, 15, 7), ("dining room", 15, 0, 22, 7),
                  ("bedroom", 0, 7, 6, 14.5), ("bathroom", 6, 7, 9, 11), ("dressing room", 6, 11, 9, 14.5),
                  ("study", 9, 7, 14, 14.5), ("bedroom", 14, 7, 19, 14.5), ("bathroom", 19, 7, 22, 14.5)],
        "doors": [(0, 1), (1, 2), (0, 3), (0, 4), (3, 5), (1, 6), (2, 7), (7, 8)],
    },
}



@lru_cache(maxsize=1)
def object_table():
    """The commonsense placement table (``datasets/commonsense/objects.csv``) as a DataFrame."""
    import pandas as pd

    return pd.read_csv(dataset_path("commonsense", "objects.csv"), comment="#")


def _walls_and_doors(rooms: list[Room], door_pairs, rng) -> tuple[list, list[Door]]:
    from shapely.geometry import LineString
    from shapely.ops import unary_union

    from shapely.ops import linemerge

    # Every straight stretch of wall once (shared walls are not doubled), as a simple rectangle.
    noded = unary_union([r.shape.exterior for r in rooms])
    merged = linemerge(noded)
    pieces = []
    for line in getattr(merged, "geoms", [merged]):
        coords = list(line.coords)
        for p, q in zip(coords[:-1], coords[1:]):
            pieces.append(LineString([p, q]).buffer(WALL_THICKNESS / 2, cap_style="square"))
    doors, cuts = [], []
    for i, j in door_pairs:
        shared = rooms[i].shape.intersection(rooms[j].shape)
        if shared.is_empty or shared.length < DOOR_WIDTH + 0.4:
            raise MapError(f"rooms {i} and {j} share no wall long enough for a door")
        seg = max(getattr(shared, "geoms", [shared]), key=lambda s: s.length)
        (x0, y0), (x1, y1) = seg.coords[0], seg.coords[-1]
        length = math.hypot(x1 - x0, y1 - y0)
        t = (0.5 + rng.uniform(-0.25, 0.25) * max(0.0, 1 - (DOOR_WIDTH + 0.4) / length)) * length
        ux, uy = (x1 - x0) / length, (y1 - y0) / length
        a = (x0 + ux * (t - DOOR_WIDTH / 2), y0 + uy * (t - DOOR_WIDTH / 2))
        b = (x0 + ux * (t + DOOR_WIDTH / 2), y0 + uy * (t + DOOR_WIDTH / 2))
        doors.append(Door((i, j), a, b))
        cuts.append(LineString([a, b]).buffer(WALL_THICKNESS, cap_style="flat"))
    cut = unary_union(cuts)
    parts = []
    for piece in pieces:
        rest = piece.difference(cut)
        for p in getattr(rest, "geoms", [rest]):
            if p.area > 1e-6:
                parts.append(tuple(map(tuple, p.exterior.coords[:-1])))
    return parts, doors


def _place_furniture(rooms, doors, table, rng) -> list[WorldObject]:
    from shapely.geometry import LineString
    from shapely.ops import unary_union

    furniture = table[table["kind"] == "furniture"]
    door_zones = unary_union([LineString([d.a, d.b]).buffer(0.9) for d in doors]) if doors else None
    out: list[WorldObject] = []
    for ri, room in enumerate(rooms):
        inner = room.shape.buffer(-WALL_THICKNESS / 2 - 0.02)
        taken = []
        weights = furniture[room.category].to_numpy()
        for _, row in furniture[weights > 0].iterrows():
            w = float(row[room.category])
            count = 1 if rng.random() < min(1.0, w + 0.1) else 0
            if row["category"] in ("counter",) and room.category == "kitchen":
                count = 2
            for _ in range(count):
                for _attempt in range(30):
                    sx, sy, sz = float(row["size_x"]), float(row["size_y"]), float(row["size_z"])
                    xmin, ymin, xmax, ymax = inner.bounds
                    side = int(rng.integers(4))
                    yaw = 0.0 if side in (0, 2) else math.pi / 2
                    ex, ey = (sx, sy) if yaw == 0 else (sy, sx)
                    if ex > xmax - xmin or ey > ymax - ymin:  # not this way round in this room
                        continue
                    if side == 0:  # against the south wall
                        x, y = rng.uniform(xmin + ex / 2, xmax - ex / 2), ymin + ey / 2
                    elif side == 2:
                        x, y = rng.uniform(xmin + ex / 2, xmax - ex / 2), ymax - ey / 2
                    elif side == 1:
                        x, y = xmax - ex / 2, rng.uniform(ymin + ey / 2, ymax - ey / 2)
                    else:
                        x, y = xmin + ex / 2, rng.uniform(ymin + ey / 2, ymax - ey / 2)
                    if row["category"] in ("dining table", "bed") and rng.random() < 0.5:
                        x = rng.uniform(xmin + ex / 2 + 0.6, max(xmin + ex / 2 + 0.6, xmax - ex / 2 - 0.6))
                    obj = WorldObject(f"{row['category']}_{ri}_{len(out)}", row["category"], "furniture", ri,
                                      float(x), float(y), 0.0, (sx, sy, sz), yaw)
                    fp = obj.footprint()
                    if not inner.contains(fp) or (door_zones is not None and fp.intersects(door_zones)):
                        continue
                    if any(fp.buffer(0.05).intersects(t) for t in taken):
                        continue
                    taken.append(fp)
                    out.append(obj)
                    break
    return out


def _place_objects(rooms, furniture, table, rng, n_objects: int) -> list[WorldObject]:
    small = table[table["kind"] == "object"].reset_index(drop=True)
    area = np.array([r.shape.area for r in rooms])
    out: list[WorldObject] = []
    per_room = rng.multinomial(n_objects, area / area.sum())
    by_room: dict[int, list[WorldObject]] = {}
    for f in furniture:
        by_room.setdefault(f.room, []).append(f)
    for ri, room in enumerate(rooms):
        weights = small[room.category].to_numpy(dtype=float)
        if weights.sum() <= 0:
            continue
        p = weights / weights.sum()
        inner = room.shape.buffer(-WALL_THICKNESS / 2 - 0.05)
        surfaces = [f for f in by_room.get(ri, []) if f.top < 1.3]
        placed = []
        for _ in range(int(per_room[ri])):
            c = int(rng.choice(len(small), p=p))
            row = small.iloc[c]
            sx, sy, sz = float(row["size_x"]), float(row["size_y"]), float(row["size_z"])
            for _attempt in range(20):
                if surfaces and rng.random() < 0.85:
                    s = surfaces[int(rng.integers(len(surfaces)))]
                    fx, fy = (s.size[0], s.size[1]) if s.yaw == 0 else (s.size[1], s.size[0])
                    x = s.x + rng.uniform(-max(0.0, fx / 2 - sx / 2), max(0.0, fx / 2 - sx / 2))
                    y = s.y + rng.uniform(-max(0.0, fy / 2 - sy / 2), max(0.0, fy / 2 - sy / 2))
                    z = s.top
                else:
                    xmin, ymin, xmax, ymax = inner.bounds
                    x, y, z = rng.uniform(xmin + sx, xmax - sx), rng.uniform(ymin + sy, ymax - sy), 0.0
                obj = WorldObject(f"{row['category']}_{ri}_{len(out)}", row["category"], "object", ri, float(x), float(y),
                                  float(z), (sx, sy, sz))
                fp = obj.footprint()
                if not inner.contains(fp):
                    continue
                if z == 0.0 and any(fp.intersects(f.footprint()) for f in by_room.get(ri, [])):
                    continue
                if any(abs(o.z - z) < 1e-9 and fp.intersects(o.footprint()) for o in placed):
                    continue
                placed.append(obj)
                out.append(obj)
                break
    return out


def generate_house(structure: int, *, seed=None, n_objects: int | None = None, name: str | None = None) -> House:
    """A house of one of the five structures (0-3: 13.5 m x 9 m, 4: 22 m x 14.5 m).

    The seed decides door positions, furniture and object placement: the same seed gives the same
    house. Furniture and objects follow the commonsense table (``cs.datasets.commonsense()``).

    Parameters
    ----------
    structure : int
        0 to 4, the paper's five layouts (`STRUCTURES`).
    seed : int, Generator or None
        Decides doors and placement.
    n_objects : int, optional
        Small objects placed besides the furniture (default 60, or 110 in the large structure).
    name : str, optional
        The house's name (default ``"structure<k>"``).

    Returns
    -------
    House
        Seven rooms (nine in the large structure), their doors, furniture and objects.

    Raises
    ------
    MapError
        For an unknown structure.

    Examples
    --------
    >>> h = generate_house(0, seed=1)
    >>> [r.category for r in h.rooms][:3], len(h.doors)
    (['living room', 'kitchen', 'dining room'], 6)
    >>> generate_house(0, seed=1) == h
    True
    """
    if structure not in STRUCTURES:
        raise MapError(f"structure: expected one of {sorted(STRUCTURES)}, got {structure!r}")
    rng = check_random_state(seed)
    spec = STRUCTURES[structure]
    rooms = [Room(c, ((x0, y0), (x1, y0), (x1, y1), (x0, y1))) for c, x0, y0, x1, y1 in spec["rooms"]]
    walls, doors = _walls_and_doors(rooms, spec["doors"], rng)
    table = object_table()
    furniture = _place_furniture(rooms, doors, table, rng)
    n = n_objects if n_objects is not None else (110 if structure == 4 else 60)
    objects = furniture + _place_objects(rooms, furniture, table, rng, n)
    return House(name or f"structure{structure}", rooms, walls, doors, objects, structure)


def generate_floor(seed=None, *, size: tuple[float, float] = (40.0, 22.0), corridor: float = 2.0,
                   unit_width: tuple[float, float] = (6.0, 9.0), n_objects: int | None = None,
                   name: str | None = None) -> House:
    """A large floor: units of two to five rooms on both sides of one corridor.

    The corridor runs the floor's length in its middle; the rest is cut into units across its
    width (each ``unit_width`` metres wide, drawn), and every unit into a room by the corridor,
    with the floor's only door to the corridor, and the rooms behind it side by side, each with
    a door to the front room (the unit types are in ``_UNITS``). Furniture and objects follow
    the commonsense table as in [`generate_house`][chainsearch.world.generate_house]; the corridor's column is
    written by hand.

    Parameters
    ----------
    seed : int, Generator or None
        Decides units, doors and placement: the same seed gives the same floor.
    size : (float, float)
        Length and width in metres (default 40 m x 22 m = 880 m²).
    corridor : float
        The corridor's width in metres.
    unit_width : (float, float)
        The range units' widths are drawn from.
    n_objects : int, optional
        Small objects placed besides the furniture (default one per 8 m²).
    name : str, optional
        The floor's name (default ``"floor"``).

    Returns
    -------
    House
        With room categories from `FLOOR_ROOMS` and ``structure`` None.

    Raises
    ------
    MapError
        For a size, corridor or unit width that leaves no room for units.

    Examples
    --------
    >>> f = generate_floor(seed=1)
    >>> f.floor_area() >= 800, 20 <= len(f.rooms) <= 40, f.rooms[0].category
    (True, True, 'corridor')
    >>> generate_floor(seed=1) == f
    True
    """
    length, width = (float(v) for v in size)
    lo, hi = (float(v) for v in unit_width)
    depth = (width - corridor) / 2
    if not (corridor >= 1.2 and depth >= 5.0 and 3.0 <= lo <= hi <= length):
        raise MapError(f"size, corridor, unit_width: expected a corridor of at least 1.2 m, units at least "
                       f"5 m deep and 3 m <= unit_width <= the length, got size {size!r}, corridor "
                       f"{corridor!r}, unit_width {unit_width!r}")
    rng = check_random_state(seed)
    top = depth + corridor  # the corridor runs from y = depth to y = top
    rooms = [Room("corridor", ((0.0, depth), (length, depth), (length, top), (0.0, top)))]
    doors = []
    front = 0.45
    for side in (0, 1):  # below the corridor, then above it
        x = 0.0
        while x < length - 1e-9:
            w = round(float(rng.uniform(lo, hi)) * 20) / 20  # on a 5 cm grid
            if length - (x + w) < lo:  # the last unit takes what is left
                w = length - x
            kind = _UNITS[int(rng.integers(len(_UNITS)))]
            cut = round(depth * float(rng.uniform(front - 0.1, front + 0.1)) * 20) / 20
            if side == 0:  # the front room touches the corridor at y = depth
                fy0, fy1, by0, by1 = depth - cut, depth, 0.0, depth - cut
            else:
                fy0, fy1, by0, by1 = top, top + cut, top + cut, width
            fi = len(rooms)
            rooms.append(Room(kind[0], ((x, fy0), (x + w, fy0), (x + w, fy1), (x, fy1))))
            doors.append((0, fi))
            back = kind[1]
            while len(back) > 1 and w / len(back) < 2.0:  # every back room at least 2 m wide
                back = back[:-1]
            spare = w - 2.0 * len(back)  # every back room 2 m wide, and a drawn share of the rest
            widths = 2.0 + spare * rng.dirichlet(np.full(len(back), 4.0))
            edges = np.round((x + np.concatenate([[0.0], np.cumsum(widths)])) * 20) / 20
            edges[0], edges[-1] = x, x + w
            for k, category in enumerate(back):
                a, b = float(edges[k]), float(edges[k + 1])
                doors.append((fi, len(rooms)))
                rooms.append(Room(category, ((a, by0), (b, by0), (b, by1), (a, by1))))
            x += w
    walls, door_list = _walls_and_doors(rooms, doors, rng)
    table = object_table()
    furniture = _place_furniture(rooms, door_list, table, rng)
    n = n_objects if n_objects is not None else int(round(length * width / 8))
    objects = furniture + _place_objects(rooms, furniture, table, rng, n)
    return House(name or "floor", rooms, walls, door_list, objects, None)
