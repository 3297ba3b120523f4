"""Sensors: a 2D lidar that maps as it goes, a logical camera that sees through occlusion, label images."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from chainsearch._utils import check_random_state
from chainsearch.exceptions import WorldError
from chainsearch.maps.grid import FREE, OCCUPIED, UNKNOWN, OccupancyGrid

__all__ = ["Lidar", "Bumper", "Camera", "Detection", "render_labels", "empty_grid", "true_grid", "seen_floor"]


def empty_grid(house, *, resolution: float = 0.05, margin: float = 1.0) -> OccupancyGrid:
    """An all-unknown occupancy grid covering ``house``, for the robot to map into.

    Parameters
    ----------
    house : House
        The house; the grid covers its bounds.
    resolution : float
        Cell size in metres.
    margin : float
        Metres of grid around the house's bounds.

    Returns
    -------
    OccupancyGrid
        Every cell unknown (-1).

    Raises
    ------
    WorldError
        For a resolution that is not positive, or a negative margin.

    Examples
    --------
    >>> import chainsearch as cs
    >>> grid = cs.world.empty_grid(cs.world.generate_house(0, seed=1))
    >>> grid
    <OccupancyGrid 310 x 220 cells at 0.05 m (15.5 m x 11.0 m), origin (-1.0, -1.0, 0.0), 0% known>
    """
    for value, what in ((resolution, "resolution"), (margin, "margin")):
        if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)) \
                or not math.isfinite(value) or value < 0 or (what == "resolution" and value == 0):
            raise WorldError(f"empty_grid {what}: expected a finite number of metres "
                             f"{'> 0' if what == 'resolution' else '>= 0'}, got {value!r}")
    xmin, ymin, xmax, ymax = house.bounds()
    w = int(math.ceil((xmax - xmin + 2 * margin) / resolution))
    h = int(math.ceil((ymax - ymin + 2 * margin) / resolution))
    return OccupancyGrid(np.full((h, w), UNKNOWN, dtype=np.int8), resolution, (xmin - margin, ymin - margin, 0.0))


def true_grid(house, like: OccupancyGrid | None = None) -> OccupancyGrid:
    """The house's true occupancy on the grid ``like`` (default [`empty_grid`][chainsearch.world.empty_grid]): walls and
    furniture occupied, the rest of the rooms free, outside unknown. What a complete mapping run
    would give, for the oracle and for fitting on known houses.

    >>> import chainsearch as cs
    >>> grid = true_grid(cs.world.generate_house(0, seed=1))
    >>> sorted(set(grid.data.ravel().tolist()))
    [-1, 0, 100]
    """
    from skimage.draw import polygon as fill

    like = empty_grid(house) if like is None else like
    data = np.full(like.shape, UNKNOWN, dtype=np.int8)

    def paint(coords, value):
        rc = like.world_to_cell(np.asarray(coords))
        rr, cc = fill(rc[:, 0], rc[:, 1], shape=like.shape)
        data[rr, cc] = value

    for r in house.rooms:
        paint(r.polygon, FREE)
    for w in house.walls:
        paint(w, OCCUPIED)
    for o in house.objects:
        if o.kind == "furniture":
            paint(np.asarray(o.footprint().exterior.coords), OCCUPIED)
    return OccupancyGrid(data, like.resolution, like.origin)


def _fill_polygon(data: np.ndarray, rc: np.ndarray, value: int) -> None:
    """Set the cells inside the polygon of cell coordinates ``rc`` to ``value`` (PIL's scanline fill)."""
    from PIL import Image, ImageDraw

    lo = np.maximum(rc.min(axis=0), 0)
    hi = np.minimum(rc.max(axis=0) + 1, data.shape)
    if (hi <= lo).any():
        return
    h, w = hi - lo
    img = Image.new("1", (int(w), int(h)), 0)
    pts = [(float(c - lo[1]), float(r - lo[0])) for r, c in rc]
    ImageDraw.Draw(img).polygon(pts, fill=1, outline=1)
    mask = np.asarray(img, dtype=bool)
    data[lo[0] : hi[0], lo[1] : hi[1]][mask] = value


def _sensor_number(owner: str, name: str, value, *, low: float, high: float = math.inf, low_open: bool = True) -> None:
    """A sensor setting checked: a finite number in its range, else a WorldError naming it."""
    ok = not isinstance(value, (bool, np.bool_)) and isinstance(value, (int, float, np.integer, np.floating)) \
        and math.isfinite(value) and (value > low if low_open else value >= low) and value <= high
    if not ok:
        rng = f"{'>' if low_open else '>='} {low:g}" + (f" and <= {high:g}" if high != math.inf else "")
        raise WorldError(f"{owner} {name}: expected a finite number {rng}, got {value!r}")



class Bumper:
    """Where the robot touched an obstacle, kept as occupied cells of its map: a bumper, or a
    collision monitor's layer. The simulator's robot stops at contact (``Robot.move``'s
    ``contact``); the bumper puts what it touched on the map, so the searcher learns it from the
    next frame even where the lidar does not see it.

    Parameters
    ----------
    shape : (H, W)
        The map's shape (the simulator's map does not grow).

    Examples
    --------
    >>> import numpy as np
    >>> from chainsearch.maps.grid import OccupancyGrid
    >>> from chainsearch.world import Bumper
    >>> grid = OccupancyGrid(np.zeros((20, 20), dtype=np.int8), 0.05)
    >>> bumper = Bumper(grid.shape)
    >>> bumper.touch(grid, ((0.30, 0.50), (0.35, 0.50)), reach=0.15)   # last clear place, first touching
    >>> int(grid.data[10, 10]), int(grid.data[10, 6])   # ahead, behind
    (100, 0)
    """

    def __init__(self, shape) -> None:
        self.cells = np.zeros(shape, dtype=bool)

    def touch(self, grid: OccupancyGrid, contact, *, reach: float) -> None:
        """Mark what a robot moving from ``contact[0]`` to ``contact[1]`` ((x, y) metres) touched:
        the cells up to ``reach`` metres ahead of the second place, over the front of the robot
        (45 degrees either side of the way it was going: a bumper says that it hit, and roughly
        where)."""
        (x0, y0), (x1, y1) = contact
        heading = math.atan2(y1 - y0, x1 - x0)
        ahead = np.array([(x1 + r * math.cos(heading + a), y1 + r * math.sin(heading + a))
                          for r in (reach * 0.5, reach) for a in np.radians(np.arange(-45.0, 46.0, 15.0))])
        rc = grid.world_to_cell(ahead)
        rc = rc[grid.contains(rc)]
        self.cells[rc[:, 0], rc[:, 1]] = True
        self.update(grid)

    def clear_under(self, grid: OccupancyGrid, pose, radius: float) -> None:
        """Forget the marks whose cells' centres lie within ``radius`` metres of ``pose``: the
        robot stands there, so nothing else does (a mark of a bump elsewhere can fall where the
        robot later drives, as a costmap clears the robot's footprint)."""
        if not self.cells.any():
            return
        rc = np.argwhere(self.cells)
        xy = grid.cell_to_world(rc)
        under = np.hypot(xy[:, 0] - pose[0], xy[:, 1] - pose[1]) <= radius
        self.cells[rc[under, 0], rc[under, 1]] = False

    def update(self, grid: OccupancyGrid) -> None:
        """Put the cells touched so far on ``grid`` (after the lidar has drawn it)."""
        grid.data[self.cells] = OCCUPIED


@dataclass(frozen=True)
class Lidar:
    """A planar laser scanner at ``height`` metres: ``beams`` rays over 360 degrees to ``range_m``.

    The default height, 0.245 m, is half a centimetre off the centimetre grid of the object
    catalogue's sizes, so the beams never graze the top of an object (a 0.25 m kettle is seen);
    a height within `PLANE_CLEARANCE` of a horizontal face of
    the world is refused when the scan is cast.

    Parameters
    ----------
    beams : int
        Rays per scan, evenly spaced from the robot's heading.
    range_m : float
        Metres; beams without a return closer than this report ``inf``.
    height : float
        Metres above the floor.

    Examples
    --------
    >>> import chainsearch as cs
    >>> house = cs.world.generate_house(0, seed=1)
    >>> lidar, grid = cs.world.Lidar(), cs.world.empty_grid(house)
    >>> ranges = lidar.scan(house.world, (3.0, 2.5, 0.0))
    >>> ranges.shape, bool((ranges[ranges < lidar.range_m] > 0).all())
    ((360,), True)
    >>> _ = lidar.update(grid, (3.0, 2.5, 0.0), ranges)
    >>> bool((grid.data == 0).sum() > 10_000)
    True
    """

    beams: int = 360
    range_m: float = 8.0
    height: float = 0.245

    def __post_init__(self) -> None:
        if isinstance(self.beams, (bool, np.bool_)) or not isinstance(self.beams, (int, np.integer)) or self.beams < 1:
            raise WorldError(f"Lidar beams: expected an int of at least 1, got {self.beams!r}")
        _sensor_number("Lidar", "range_m", self.range_m, low=0)
        _sensor_number("Lidar", "height", self.height, low=0)

    def scan(self, world, pose) -> np.ndarray:
        """Ranges (metres, inf for no return within range) of the beams from ``pose`` (x, y, yaw)."""
        x, y, yaw = pose
        ang = yaw + np.linspace(0, 2 * np.pi, self.beams, endpoint=False)
        dirs = np.stack([np.cos(ang), np.sin(ang), np.zeros_like(ang)], axis=1)
        orig = np.tile([x, y, self.height], (self.beams, 1))
        dist, _ = world.first_hits(orig, dirs)
        return np.where(dist <= self.range_m, dist, np.inf)

    def update(self, grid: OccupancyGrid, pose, ranges: np.ndarray) -> OccupancyGrid:
        """Mark the scanned area free and each return occupied, in place; returns ``grid``.

        The free area is the polygon through the beams' end points (a beam with no return ends
        at the range), filled as a whole, so the cells between neighbouring beams are covered
        however far they are.
        """
        x, y, yaw = pose
        ang = yaw + np.linspace(0, 2 * np.pi, self.beams, endpoint=False)
        reach = np.where(np.isfinite(ranges), ranges, self.range_m)
        # stop half a cell short of each return, so the wall cell itself is not freed
        short = np.maximum(reach - grid.resolution / 2, 0.0)
        ends = np.stack([x + np.cos(ang) * short, y + np.sin(ang) * short], axis=1)
        data = grid.data
        _fill_polygon(data, grid.world_to_cell(ends), FREE)
        here = grid.world_to_cell([[x, y]])
        if grid.contains(here).all():
            data[here[0, 0], here[0, 1]] = FREE
        hit = np.isfinite(ranges)
        hits = grid.world_to_cell(np.stack([x + np.cos(ang[hit]) * ranges[hit], y + np.sin(ang[hit]) * ranges[hit]], axis=1))
        hits = hits[grid.contains(hits)]
        data[hits[:, 0], hits[:, 1]] = OCCUPIED
        return grid


@dataclass(frozen=True)
class Detection:
    """What the camera reported from one pose: categories, and the objects truly visible.

    Parameters
    ----------
    categories : frozenset of str
        The categories reported (with the camera's misses and false reports).
    visible : tuple of int
        Indices into ``house.objects`` of the objects truly in view.
    visible_categories : frozenset of str
        Their categories: what an error-free camera would report.

    Examples
    --------
    >>> import chainsearch as cs
    >>> house = cs.world.generate_house(0, seed=1)
    >>> det = cs.world.Camera().detect(house.world, (3.0, 2.5, 0.0), seed=0)
    >>> sorted(det.visible_categories), sorted(det.categories)     # a false report
    (['plant'], ['hair dryer', 'plant'])
    """

    categories: frozenset[str]
    visible: tuple[int, ...]  # indices into house.objects
    visible_categories: frozenset[str]


@dataclass(frozen=True)
class Camera:
    """A logical camera: reports object categories in its field of view, occlusion-aware.

    Parameters
    ----------
    fov : float
        Horizontal field of view, radians (default 45 degrees).
    range_m : float
        Objects farther than this are not reported.
    height : float
        Camera height, metres (1.105 by default: off the catalogue's centimetre grid, so the
        horizontal rays of [`floor_polygon`][chainsearch.world.Camera.floor_polygon] never run in the plane of an
        object's top).
    vertical : (float, float)
        Lowest and highest elevation seen, radians from the horizontal.
    false_negative, false_positive : float
        Probability of missing a visible category, and of reporting an invisible one.

    Examples
    --------
    >>> import math
    >>> import chainsearch as cs
    >>> house = cs.world.generate_house(0, seed=1)
    >>> cam = cs.world.Camera(fov=math.radians(60), false_negative=0.0, false_positive=0.0)
    >>> det = cam.detect(house.world, (3.0, 2.5, 0.0), seed=0)
    >>> det.categories == det.visible_categories
    True
    """

    fov: float = math.radians(45)
    range_m: float = 4.0
    height: float = 1.105
    vertical: tuple[float, float] = (math.radians(-50), math.radians(25))
    false_negative: float = 0.05
    false_positive: float = 0.01

    def __post_init__(self) -> None:
        _sensor_number("Camera", "fov", self.fov, low=0, high=2 * math.pi)
        _sensor_number("Camera", "range_m", self.range_m, low=0)
        _sensor_number("Camera", "height", self.height, low=0)
        try:
            low, high = self.vertical
        except (TypeError, ValueError):
            raise WorldError(f"Camera vertical: expected (lowest, highest) elevations in radians, got "
                             f"{self.vertical!r}") from None
        _sensor_number("Camera", "vertical[0]", low, low=-math.pi / 2, low_open=False, high=math.pi / 2)
        _sensor_number("Camera", "vertical[1]", high, low=low, high=math.pi / 2)
        for name in ("false_negative", "false_positive"):
            _sensor_number("Camera", name, getattr(self, name), low=0, low_open=False, high=1)

    def visible_objects(self, world, pose) -> np.ndarray:
        """Indices of the house's objects with a point in view that no other surface hides."""
        house = world.house
        if not house.objects:
            return np.zeros(0, dtype=np.int64)
        x, y, yaw = pose
        eye = np.array([x, y, self.height])
        objs = house.objects
        centre = np.array([[o.x, o.y, o.z + o.size[2] / 2] for o in objs])
        dxy = centre[:, :2] - eye[:2]
        near = np.hypot(dxy[:, 0], dxy[:, 1]) <= self.range_m + 0.5 * max(max(o.size[:2]) for o in objs)
        idx = np.flatnonzero(near)
        if not idx.size:
            return idx
        # sample points of each candidate box: centre, top centre and four top corners pulled in
        pts, owner = [], []
        for i in idx:
            o = objs[i]
            sx, sy, sz = (0.4 * s for s in o.size)
            c, s = math.cos(o.yaw), math.sin(o.yaw)
            local = [(0, 0, 0.5), (0, 0, 0.95), (sx, sy, 0.9), (-sx, sy, 0.9), (sx, -sy, 0.9), (-sx, -sy, 0.9),
                     (sx, 0, 0.5), (-sx, 0, 0.5), (0, sy, 0.5), (0, -sy, 0.5)]
            for lx, ly, fz in local:
                pts.append((o.x + c * lx - s * ly, o.y + s * lx + c * ly, o.z + fz * o.size[2]))
                owner.append(i)
        pts = np.array(pts)
        owner = np.array(owner)
        d = pts - eye
        dist = np.linalg.norm(d, axis=1)
        bearing = np.arctan2(d[:, 1], d[:, 0])
        off = np.abs((bearing - yaw + np.pi) % (2 * np.pi) - np.pi)
        elev = np.arctan2(d[:, 2], np.hypot(d[:, 0], d[:, 1]))
        ok = (off <= self.fov / 2) & (dist <= self.range_m) & (elev >= self.vertical[0]) & (elev <= self.vertical[1])
        if not ok.any():
            return np.zeros(0, dtype=np.int64)
        hit_d, hit_i = world.first_hits(np.tile(eye, (int(ok.sum()), 1)), d[ok])
        mine = hit_i == world.object_instance[owner[ok]]
        unblocked = hit_d >= dist[ok] - 1e-3
        seen = owner[ok][mine | unblocked]
        return np.unique(seen)

    def detect(self, world, pose, *, seed=None, categories=None) -> Detection:
        """Categories reported from ``pose``: the visible ones, each missed with ``false_negative``,
        and every other category of ``categories`` (default: the house's) reported with
        ``false_positive``. The same seed gives the same report."""
        rng = check_random_state(seed)
        vis = self.visible_objects(world, pose)
        objs = world.house.objects
        visible_cats = frozenset(objs[i].category for i in vis)
        vocab = sorted(set(categories) if categories is not None else set(world.house.categories) | visible_cats)
        u = rng.random(len(vocab))
        reported = {c for c, r in zip(vocab, u) if (r >= self.false_negative if c in visible_cats else r < self.false_positive)}
        return Detection(frozenset(reported), tuple(int(i) for i in vis), visible_cats)

    def floor_polygon(self, world, pose, *, rays: int = 46):
        """The floor area in view (a shapely polygon): a fan of rays at camera height, cut at walls
        and tall furniture and at the range."""
        from shapely.geometry import Polygon

        x, y, yaw = pose
        ang = yaw + np.linspace(-self.fov / 2, self.fov / 2, rays)
        dirs = np.stack([np.cos(ang), np.sin(ang), np.zeros_like(ang)], axis=1)
        dist, _ = world.first_hits(np.tile([x, y, self.height], (rays, 1)), dirs)
        r = np.minimum(dist, self.range_m)
        ring = [(x, y)] + [(x + math.cos(a) * d, y + math.sin(a) * d) for a, d in zip(ang, r)]
        return Polygon(ring).buffer(0)


def seen_floor(world, pose, camera: Camera, grid_shape_like: OccupancyGrid, seen: np.ndarray) -> np.ndarray:
    """Mark in ``seen`` the floor cells inside the camera's view fan from ``pose``; returns it.

    Parameters
    ----------
    world : World
        The ray-cast world (``house.world``).
    pose : (x, y, yaw)
        The camera's pose.
    camera : Camera
        Its field of view and range.
    grid_shape_like : OccupancyGrid
        The grid whose cells ``seen`` indexes.
    seen : ndarray of bool
        The grid's shape; changed in place.

    Returns
    -------
    ndarray of bool
        ``seen``, with the cells of this view set.

    Examples
    --------
    >>> import numpy as np
    >>> import chainsearch as cs
    >>> house = cs.world.generate_house(0, seed=1)
    >>> grid = cs.world.empty_grid(house)
    >>> seen = cs.world.seen_floor(house.world, (3.0, 2.5, 0.0), cs.world.Camera(), grid,
    ...                            np.zeros(grid.shape, dtype=bool))
    >>> bool(0.5 < seen.sum() * grid.resolution ** 2 < 10)      # square metres of floor in view
    True
    """
    from skimage.draw import polygon as draw_polygon

    poly = camera.floor_polygon(world, pose)
    if poly.is_empty:
        return seen
    for part in getattr(poly, "geoms", [poly]):
        xy = np.asarray(part.exterior.coords)
        rc = grid_shape_like.world_to_cell(xy)
        rr, cc = draw_polygon(rc[:, 0], rc[:, 1], shape=seen.shape)
        seen[rr, cc] = True
    return seen


def render_labels(world, pose, *, width: int = 64, height: int = 48, camera: Camera | None = None) -> np.ndarray:
    """An instance-id image from ``pose`` (pinhole, the camera's horizontal field of view).

    Parameters
    ----------
    world : World
        The ray-cast world (``house.world``).
    pose : (x, y, yaw)
        The camera's pose.
    width, height : int
        The image's size in pixels.
    camera : Camera, optional
        Field of view, range and height (default ``Camera()``).

    Returns
    -------
    ndarray of int, shape (height, width)
        ``world.instances[id]`` tells what each pixel shows (-1 for nothing). Row 0 is the top.

    Examples
    --------
    >>> import numpy as np
    >>> import chainsearch as cs
    >>> house = cs.world.generate_house(0, seed=1)
    >>> labels = cs.world.render_labels(house.world, (3.0, 2.5, 0.0), width=64, height=48)
    >>> labels.shape, sorted({house.world.instances[i].kind for i in np.unique(labels) if i >= 0})
    ((48, 64), ['floor', 'furniture', 'object', 'wall'])
    """
    cam = camera or Camera()
    x, y, yaw = pose
    fx = (width / 2) / math.tan(cam.fov / 2)
    u = (np.arange(width) + 0.5 - width / 2) / fx
    v = (np.arange(height) + 0.5 - height / 2) / fx
    uu, vv = np.meshgrid(u, v)
    pitch = (cam.vertical[0] + cam.vertical[1]) / 2
    # camera frame: forward x, left y, up z; pixel (u, v) looks at (1, -u, -v), pitched
    fwd = np.stack([np.ones_like(uu), -uu, -vv], axis=-1).reshape(-1, 3)
    cp, sp = math.cos(pitch), math.sin(pitch)
    pitched = np.stack([fwd[:, 0] * cp - fwd[:, 2] * sp, fwd[:, 1], fwd[:, 0] * sp + fwd[:, 2] * cp], axis=1)
    cy, sy = math.cos(yaw), math.sin(yaw)
    world_dirs = np.stack([pitched[:, 0] * cy - pitched[:, 1] * sy, pitched[:, 0] * sy + pitched[:, 1] * cy, pitched[:, 2]], axis=1)
    dist, inst = world.first_hits(np.tile([x, y, cam.height], (len(world_dirs), 1)), world_dirs)
    inst = np.where(dist <= cam.range_m * 2, inst, -1)
    return inst.reshape(height, width)
