"""Where a robot fits in a house: free-space checks and random free poses.

Used by the simulation (start poses, the oracle's goals), the experiments (each trial's start)
and pair collection (each pair's first view).
"""

from __future__ import annotations

import math

import numpy as np

from chainsearch._utils import check_random_state
from chainsearch.exceptions import WorldError

__all__ = ["is_free", "clear_of_floor_objects", "sample_free_pose", "obstacles", "first_contact"]

#: A pose's position is this much farther than ``clearance`` from the room's outline.
ROOM_MARGIN = 0.05
#: Objects whose base is below this height (metres) stand on the floor.
ON_THE_FLOOR = 1e-6


def obstacles(house):
    """What a robot in ``house`` can touch, as one (prepared) shapely geometry: the walls, the
    furniture's footprints, and everything outside the box that holds the rooms and the walls. A
    doorway, a gap in a wall between two rooms, is not an obstacle; nor is a boundary between
    rooms that no wall marks, nor free floor outside the rooms' outlines (a house made from a
    real map, whose rooms are drawn by hand, has free cells beyond them that its lidar sees as
    free): only what the sensors can see stops the robot.

    Parameters
    ----------
    house : House
        The house.

    Returns
    -------
    shapely geometry
        Prepared for many queries (the simulator asks it at every move).

    Examples
    --------
    >>> import chainsearch as cs
    >>> house = cs.datasets.house("eval-s1-00")
    >>> geom = cs.world.obstacles(house)
    >>> cs.world.first_contact(geom, [(2.0, 2.0), (2.0, 1.0), (-1.0, 2.0)], 0.15)   # the way to the third leaves
    2
    """
    import shapely
    from shapely.geometry import Polygon, box
    from shapely.ops import unary_union

    walls = [Polygon(w) for w in house.walls]
    x0, y0, x1, y1 = unary_union([r.shape for r in house.rooms] + walls).bounds
    parts = [box(x0 - 1.0, y0 - 1.0, x1 + 1.0, y1 + 1.0).difference(box(x0, y0, x1, y1))]
    parts += walls
    parts += [o.footprint() for o in house.objects if o.kind == "furniture"]
    geom = unary_union(parts)
    shapely.prepare(geom)
    return geom


#: Metres: a move from where the robot stands is blocked only where it would come this much
#: nearer an obstacle than it stands (a robot at contact can back away, or slide along).
CONTACT_SLACK = 1e-6


def first_contact(geometry, points, radius: float) -> int:
    """The index of the first of ``points`` that a disc of ``radius`` moving from the first
    along the polyline through them cannot reach without touching ``geometry``.

    The disc is swept along each straight segment, not checked at the points alone (a segment
    may graze an obstacle between two clear points), and a robot already nearer an obstacle
    than ``radius`` (stopped at contact) is blocked only by what would take it nearer still:
    it can back away the way it came. The first point is where the robot stands, never
    unreachable.

    Parameters
    ----------
    geometry : shapely geometry
        What can be touched ([`obstacles`][chainsearch.world.obstacles]).
    points : (k, 2) array_like
        Metres: where the robot stands, then the places it passes, in order.
    radius : float
        The robot's radius, metres.

    Returns
    -------
    int
        The index (at least 1), or -1 if the disc reaches every point.

    Examples
    --------
    >>> from shapely.geometry import box
    >>> first_contact(box(1.0, -1.0, 2.0, 1.0), [(0.0, 0.0), (0.5, 0.0), (0.9, 0.0)], 0.2)
    2
    >>> first_contact(box(1.0, -1.0, 2.0, 1.0), [(0.9, 0.0), (0.5, 0.0)], 0.2)   # backing away
    -1
    """
    import shapely

    pts = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    if len(pts) < 2:
        return -1
    reach = min(float(radius), float(shapely.distance(geometry, shapely.points(pts[0])))) - CONTACT_SLACK
    segments = shapely.linestrings(np.stack([pts[:-1], pts[1:]], axis=1))
    hit = np.flatnonzero(shapely.dwithin(geometry, segments, reach))
    return int(hit[0]) + 1 if hit.size else -1


def is_free(house, x: float, y: float, clearance: float = 0.3) -> bool:
    """Whether a robot of radius ``clearance`` fits at (x, y): inside the rooms, clear of walls and furniture.

    The rooms count as one floor: a boundary between two rooms that no wall marks (an open-plan
    room split in two, or the rooms drawn on a real map) is free; only the rooms' outer outline
    keeps the robot ``clearance`` (and a small margin) away.

    What the simulator uses to keep the robot's odometry noise off obstacles.

    Parameters
    ----------
    house : House
        The house.
    x, y : float
        The place, metres.
    clearance : float
        The robot's radius, metres.

    Returns
    -------
    bool
        True if it fits.

    Examples
    --------
    >>> import chainsearch as cs
    >>> house = cs.datasets.house("eval-s1-00")
    >>> cs.world.is_free(house, 2.0, 2.0, 0.15), cs.world.is_free(house, -5.0, 2.0, 0.15)
    (True, False)
    """
    return bool(free_points(house, [(x, y)], clearance)[0])


def free_points(house, points, clearance: float = 0.3) -> np.ndarray:
    """[`is_free`][chainsearch.world.is_free] at many places at once: the same test, with the
    house's outlines built once.

    Parameters
    ----------
    house : House
        The house.
    points : (k, 2) array_like
        Places, metres.
    clearance : float
        The robot's radius, metres.

    Returns
    -------
    (k,) bool ndarray
        True where a robot of radius ``clearance`` fits.

    Examples
    --------
    >>> import chainsearch as cs
    >>> house = cs.datasets.house("eval-s1-00")
    >>> cs.world.free_points(house, [(2.0, 2.0), (-5.0, 2.0)], 0.15).tolist()
    [True, False]
    """
    import shapely
    from shapely.geometry import Polygon

    pts = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    p = shapely.points(pts)
    free = np.zeros(len(pts), dtype=bool)
    for r in house.rooms:
        free |= shapely.covers(r.shape, p)
    todo = np.flatnonzero(free)
    if todo.size:
        edge = shapely.distance(_floor(house).boundary, p[todo]) >= clearance + ROOM_MARGIN
        free[todo[~edge]] = False
        shapes = [Polygon(w) for w in house.walls]
        shapes += [o.footprint() for o in house.objects if o.kind == "furniture"]
        todo = np.flatnonzero(free)
        if shapes and todo.size:
            near = shapely.distance(np.array(shapes, dtype=object)[:, None], p[todo][None, :]) < clearance
            free[todo[near.any(axis=0)]] = False
    return free


def _floor(house):
    """The union of the rooms' outlines (kept on the house: it does not change)."""
    floor = house.__dict__.get("_floor_shape")
    key = tuple(r.polygon for r in house.rooms)
    if floor is None or floor[0] != key:
        from shapely.ops import unary_union

        floor = (key, unary_union([r.shape for r in house.rooms]))
        house.__dict__["_floor_shape"] = floor
    return floor[1]


def clear_of_floor_objects(house, x: float, y: float, clearance: float) -> bool:
    """Whether a robot of radius ``clearance`` at (x, y) is clear of every object standing on the
    floor (a robot cannot stand on a handbag, and its lidar would start inside one)."""
    from shapely.geometry import Point

    p = Point(x, y)
    return not any(o.kind == "object" and o.z < ON_THE_FLOOR and o.footprint().distance(p) < clearance for o in house.objects)


def sample_free_pose(house, rng, *, clearance: float = 0.3, headings: int = 8, max_tries: int = 1000):
    """A random pose (x, y, yaw) with free space around it; yaw one of ``headings`` directions.

    A robot of radius ``clearance`` fits there: inside a room, clear of walls and furniture
    ([`is_free`][chainsearch.world.is_free]) and of the objects standing on the floor (`clear_of_floor_objects`).

    Parameters
    ----------
    house : House
        The house.
    rng : int, Generator or None
        The random stream (``run_trial`` draws its start from the trial's own stream first).
    clearance : float
        The robot's radius, metres.
    headings : int
        The yaw is one of this many directions.
    max_tries : int
        Random places tried before giving up.

    Returns
    -------
    (x, y, yaw)
        Metres and radians.

    Raises
    ------
    WorldError
        If no free place is found in ``max_tries`` tries.

    Examples
    --------
    >>> import numpy as np
    >>> import chainsearch as cs
    >>> house = cs.datasets.house("eval-s1-00")
    >>> x, y, yaw = cs.world.sample_free_pose(house, np.random.default_rng(0))
    >>> cs.world.is_free(house, x, y, 0.3)
    True
    """
    rng = check_random_state(rng)
    area = np.array([r.shape.area for r in house.rooms])
    for _ in range(max_tries):
        room = house.rooms[int(rng.choice(len(area), p=area / area.sum()))]
        xmin, ymin, xmax, ymax = room.shape.bounds
        x, y = rng.uniform(xmin, xmax), rng.uniform(ymin, ymax)
        if is_free(house, x, y, clearance) and clear_of_floor_objects(house, x, y, clearance):
            return (float(x), float(y), 2 * math.pi * int(rng.integers(headings)) / headings)
    raise WorldError(f"house {house.name!r}: no free pose for a robot of radius {clearance:g} m found in {max_tries} "
                     "tries (is there floor clear of walls, furniture and floor objects?)")
