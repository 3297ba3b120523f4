"""Simulated houses: rooms with categories, walls with doors, furniture and small objects.

A house is plain data and saves to and loads from a versioned JSON spec; ``world.generate``
makes the paper's houses, ``House.from_ros_map`` one from a real map.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from chainsearch._utils import atomic_write_text, read_document
from chainsearch.exceptions import FormatError

__all__ = ["ROOMS", "Room", "Door", "WorldObject", "House"]

ROOMS = ("kitchen", "dining room", "living room", "dressing room", "bedroom", "study", "bathroom")
WALL_THICKNESS = 0.1
WALL_HEIGHT = 2.4
DOOR_WIDTH = 0.9
FORMAT_NAME = "chainsearch-house"
FORMAT_VERSION = 1

@dataclass(frozen=True)
class Room:
    """A room: its category and its floor polygon.

    Parameters
    ----------
    category : str
        One of `ROOMS` for generated houses; any name for a house from a map.
    polygon : tuple of (x, y)
        The floor's corners in metres, counter-clockwise.

    Examples
    --------
    >>> from chainsearch.world import Room
    >>> room = Room("kitchen", ((0, 0), (4, 0), (4, 3), (0, 3)))
    >>> room.category, room.shape.area
    ('kitchen', 12.0)
    """

    category: str
    polygon: tuple[tuple[float, float], ...]

    @property
    def shape(self):
        from shapely.geometry import Polygon

        return Polygon(self.polygon)


@dataclass(frozen=True)
class Door:
    """A door: the two rooms it joins and its opening as a segment of the shared wall.

    Parameters
    ----------
    rooms : (int, int)
        Indices into ``House.rooms``.
    a, b : (x, y)
        The opening's ends, in metres.

    Examples
    --------
    >>> import chainsearch as cs
    >>> door = cs.datasets.house("eval-s0-00").doors[0]
    >>> len(door.rooms), len(door.a)
    (2, 2)
    """

    rooms: tuple[int, int]
    a: tuple[float, float]
    b: tuple[float, float]


@dataclass(frozen=True)
class WorldObject:
    """An object of the house: a box of ``size`` (metres) centred at ``(x, y)``, standing on ``z``.

    Parameters
    ----------
    name : str
        Unique within the house.
    category : str
        The object category the camera reports.
    kind : {"furniture", "object"}
        Furniture stands on the floor and occludes; small objects stand on furniture or the floor.
    room : int
        Index into ``House.rooms``, -1 if unknown.
    x, y, z : float
        The box's centre on the floor plan and the height it stands on, in metres.
    size : (float, float, float)
        Its extent along x, y and z, in metres.
    yaw : float
        Its rotation about the vertical, in radians.

    Examples
    --------
    >>> from chainsearch.world import WorldObject
    >>> mug = WorldObject("mug-1", "mug", "object", 0, 1.0, 2.0, 0.9, (0.1, 0.1, 0.12))
    >>> mug.footprint().bounds
    (0.95, 1.95, 1.05, 2.05)
    """

    name: str
    category: str
    kind: str  # "furniture" or "object"
    room: int  # index into House.rooms, -1 if unknown
    x: float
    y: float
    z: float
    size: tuple[float, float, float]
    yaw: float = 0.0

    def footprint(self):
        """The object's footprint as a shapely polygon."""
        from shapely import affinity
        from shapely.geometry import box

        sx, sy, _ = self.size
        b = box(self.x - sx / 2, self.y - sy / 2, self.x + sx / 2, self.y + sy / 2)
        return affinity.rotate(b, self.yaw, origin=(self.x, self.y), use_radians=True) if self.yaw else b

    @property
    def top(self) -> float:
        return self.z + self.size[2]


#: Square metres two rooms may share (rounding at a common wall) before they count as overlapping.
ROOM_OVERLAP_M2 = 1e-6


def check_rooms(rooms, error: type[Exception], source: str, *, extent=None) -> None:
    """Refuse a house's rooms unless there is at least one, each a simple polygon with area, no two
    overlapping, and (with ``extent``, a map's ``(xmin, xmax, ymin, ymax)``) each inside the map."""
    from shapely.geometry import Polygon

    if not rooms:
        raise error(f"{source}: a house needs at least one room, got none")
    shapes = []
    for i, r in enumerate(rooms):
        shape = Polygon(r.polygon)
        if not shape.is_valid or not shape.area > 0:
            raise error(f"{source}: rooms[{i}] ({r.category}): expected a simple polygon with an area, got {r.polygon!r}")
        if extent is not None:
            xmin, xmax, ymin, ymax = extent
            bx0, by0, bx1, by1 = shape.bounds
            if bx0 < xmin or by0 < ymin or bx1 > xmax or by1 > ymax:
                raise error(f"{source}: rooms[{i}] ({r.category}): its polygon reaches ({bx0:g}, {by0:g})..({bx1:g}, "
                            f"{by1:g}), outside the map (x {xmin:g}..{xmax:g}, y {ymin:g}..{ymax:g})")
        shapes.append(shape)
    for i, a in enumerate(shapes):
        for j in range(i + 1, len(shapes)):
            shared = a.intersection(shapes[j]).area
            if shared > ROOM_OVERLAP_M2:
                raise error(f"{source}: rooms[{i}] ({rooms[i].category}) and rooms[{j}] ({rooms[j].category}) overlap "
                            f"by {shared:.3g} m²; a place belongs to one room")


@dataclass
class House:
    """A house: rooms, walls (shapely polygons, extruded to ``WALL_HEIGHT``), doors and objects.

    Made by [`generate_house`][chainsearch.world.generate_house],
    [`from_ros_map`][chainsearch.world.House.from_ros_map] or `load`; ``house.world`` is
    its ray-cast world, built on first use.

    Parameters
    ----------
    name : str
        Its name (trials of an experiment are keyed by it).
    rooms : list of Room
        The rooms.
    walls : list of (k, 2) coordinate tuples
        Wall footprints, door openings already cut out.
    doors : list of Door
        The doors.
    objects : list of WorldObject
        Furniture and small objects.
    structure : int or None
        The structure it was generated from (None for a house from a map).

    Examples
    --------
    >>> import chainsearch as cs
    >>> house = cs.world.generate_house(0, seed=1)
    >>> house
    <House 'structure0': 13.5 m x 9.0 m, 7 rooms, 6 doors, 77 objects of 37 categories>
    >>> cs.world.House.from_dict(house.to_dict()) == house
    True
    """

    name: str
    rooms: list[Room]
    walls: list[tuple[tuple[float, float], ...]]
    doors: list[Door]
    objects: list[WorldObject]
    structure: int | None = None
    _world: object = field(default=None, repr=False, compare=False)

    # ------------------------------------------------------------------ queries
    @property
    def categories(self) -> list[str]:
        """Categories present in the house, sorted."""
        return sorted({o.category for o in self.objects})

    def bounds(self) -> tuple[float, float, float, float]:
        """``(xmin, ymin, xmax, ymax)`` of the rooms."""
        pts = np.array([p for r in self.rooms for p in r.polygon])
        return float(pts[:, 0].min()), float(pts[:, 1].min()), float(pts[:, 0].max()), float(pts[:, 1].max())

    def room_at(self, xy) -> int:
        """Index of the room containing ``xy``, or -1."""
        from shapely.geometry import Point

        p = Point(float(xy[0]), float(xy[1]))
        for i, r in enumerate(self.rooms):
            if r.shape.covers(p):
                return i
        return -1

    def floor_area(self) -> float:
        return float(sum(r.shape.area for r in self.rooms))

    def objects_of(self, category: str) -> list[WorldObject]:
        return [o for o in self.objects if o.category == category]

    def room_graph(self):
        """networkx Graph of rooms joined by doors."""
        import networkx as nx

        g = nx.Graph()
        g.add_nodes_from(range(len(self.rooms)))
        g.add_edges_from(d.rooms for d in self.doors)
        return g

    @property
    def world(self):
        """The ray-casting world of this house with the default backend (built once, on first use)."""
        return self.world_for(None)

    def world_for(self, backend: str | None):
        """The ray-casting world of this house with ``backend`` (one of
        `BACKENDS`, None for embree when it imports), built
        once per backend."""
        from chainsearch.world.geometry import World, default_backend

        name = default_backend() if backend is None else backend
        if self._world is None:
            self._world = {}
        if name not in self._world:
            self._world[name] = World(self, backend=name)
        return self._world[name]

    def __repr__(self) -> str:
        xmin, ymin, xmax, ymax = self.bounds()
        return (f"<House {self.name!r}: {xmax - xmin:.1f} m x {ymax - ymin:.1f} m, {len(self.rooms)} rooms, "
                f"{len(self.doors)} doors, {len(self.objects)} objects of {len(self.categories)} categories>")

    # ------------------------------------------------------------------ files
    def to_dict(self) -> dict:
        return {
            "format": FORMAT_NAME,
            "version": FORMAT_VERSION,
            "name": self.name,
            "structure": self.structure,
            "rooms": [{"category": r.category, "polygon": [list(p) for p in r.polygon]} for r in self.rooms],
            "walls": [[list(p) for p in w] for w in self.walls],
            "doors": [{"rooms": list(d.rooms), "a": list(d.a), "b": list(d.b)} for d in self.doors],
            "objects": [
                {"name": o.name, "category": o.category, "kind": o.kind, "room": o.room, "x": o.x, "y": o.y,
                 "z": o.z, "size": list(o.size), "yaw": o.yaw}
                for o in self.objects
            ],
        }

    @classmethod
    def from_dict(cls, doc: dict, *, source: str = "house spec") -> "House":
        if not isinstance(doc, dict) or doc.get("format") != FORMAT_NAME:
            raise FormatError(f"{source}: expected a {FORMAT_NAME!r} document")
        if doc.get("version") != FORMAT_VERSION:
            raise FormatError(f"{source}: expected format version {FORMAT_VERSION}, got {doc.get('version')!r}")
        try:
            rooms = [Room(r["category"], tuple(tuple(map(float, p)) for p in r["polygon"])) for r in doc["rooms"]]
            walls = [tuple(tuple(map(float, p)) for p in w) for w in doc["walls"]]
            doors = [Door(tuple(d["rooms"]), tuple(d["a"]), tuple(d["b"])) for d in doc["doors"]]
            objects = [
                WorldObject(o["name"], o["category"], o["kind"], int(o["room"]), float(o["x"]), float(o["y"]),
                            float(o["z"]), tuple(map(float, o["size"])), float(o.get("yaw", 0.0)))
                for o in doc["objects"]
            ]
        except (KeyError, TypeError, ValueError) as exc:
            raise FormatError(f"{source}: malformed house spec ({type(exc).__name__}: {exc})") from None
        for i, r in enumerate(rooms):
            if len(r.polygon) < 3 or not np.isfinite(r.polygon).all():
                raise FormatError(f"{source}: rooms[{i}] ({r.category}): expected at least 3 finite corners, "
                                  f"got {r.polygon!r}")
        check_rooms(rooms, FormatError, source)
        for i, w in enumerate(walls):
            if not np.isfinite(w).all():
                raise FormatError(f"{source}: walls[{i}]: expected finite corners, got {w!r}")
        for i, o in enumerate(objects):
            if not (np.isfinite([o.x, o.y, o.z, o.yaw]).all() and len(o.size) == 3 and np.isfinite(o.size).all()
                    and min(o.size) > 0):
                raise FormatError(f"{source}: objects[{i}] ({o.name}): expected finite x, y, z, yaw and three "
                                  f"positive sizes, got x={o.x}, y={o.y}, z={o.z}, yaw={o.yaw}, size={o.size}")
        return cls(str(doc.get("name", "house")), rooms, walls, doors, objects, doc.get("structure"))

    def save(self, path: str | os.PathLike) -> Path:
        """Write the JSON spec, atomically."""
        return atomic_write_text(path, json.dumps(self.to_dict()))

    @classmethod
    def load(cls, path: str | os.PathLike) -> "House":
        path = Path(path)
        return cls.from_dict(read_document(path, "house spec"), source=str(path))

    @classmethod
    def from_ros_map(cls, yaml_path, *, rooms, objects, name: str | None = None, check_visible: bool = True) -> "House":
        """A house from a real occupancy map: walls and furniture from its cells, your rooms and objects.

        A SLAM map draws furniture as an occupied outline round unknown cells. Each enclosed
        pocket of unknown cells (up to ``from_map.POCKET_MAX_AREA`` m²) with its outline becomes furniture:
        the listed piece of furniture whose footprint it is under (its category's height from
        the catalogue, ``datasets/commonsense/objects.csv``), else ``"unlisted furniture"``
        ``from_map.UNLISTED_HEIGHT`` m high; listed furniture outside any pocket is a box of its category's
        size grown over the map's outline of it; an object above the floor where the map is
        occupied stands on a thin shelf; the other occupied cells, and the unknown cells that
        touch free ones or what became furniture, are wall-high walls. The rooms count as one
        floor: a boundary between two of them that no wall marks is free.

        Parameters
        ----------
        yaml_path : path
            ROS map_server YAML file.
        rooms : sequence of (category, polygon)
            Room polygons ((k, 2) metres, map frame) with their categories.
        objects : sequence of mappings, or a DataFrame
            Each with ``category``, ``x``, ``y`` and optionally ``z`` (default 0), ``yaw``,
            ``size`` (``(sx, sy, sz)`` metres; default the category's in the catalogue, else a
            0.3 m cube) and ``name``.
        name : str, optional
            The house's name (default the file's stem).
        check_visible : bool
            Refuse the objects that the default camera sees from no free pose 0.6 to 3.5 m away
            (inside walls or furniture, or above its view), all of them named in one error.

        Returns
        -------
        House
            The house, its listed objects first (in their order), then the furniture parts,
            unlisted furniture and shelves it made.

        Raises
        ------
        DataError
            For a malformed room or object, one outside the map, or one nobody could see.

        Examples
        --------
        >>> import chainsearch as cs
        >>> house = cs.datasets.aws_small_house()       # House.from_ros_map on the shipped map
        >>> bed = next(o for o in house.objects if o.category == "bed")
        >>> bed.kind, bed.size[2]                        # furniture of a bed's height
        ('furniture', 0.55)

        See Also
        --------
        chainsearch.world.from_map.furniture_pockets : the pockets and the map's open edge.
        """
        from chainsearch.maps.grid import OccupancyGrid
        from chainsearch.world.from_map import house_from_grid

        grid = OccupancyGrid.from_ros(yaml_path)
        return house_from_grid(grid, rooms=rooms, objects=objects, name=name or Path(yaml_path).stem,
                               check_visible=check_visible)
