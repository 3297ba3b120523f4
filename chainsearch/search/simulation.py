"""The simulated robot in a house (sensing, moving, reporting, the clock) and what a trial did.

A sighting of the target is reported once two more frames from the same pose name it, with one
miss among them allowed (:func:`confirmed`): a false report takes three of the camera's 1% false
positives within four frames (three in a million per look, against one in ten thousand with a
single confirming frame, which misreported 3 of 600 experiment trials), and a target in view is
confirmed 99.3% of the time; a trial succeeds only if the target is truly in view when it is
reported, and ends unsuccessfully at the time limit.
"""

from __future__ import annotations

import math
import time as _time
from collections.abc import Callable
from dataclasses import dataclass, field

import networkx as nx
import numpy as np

from chainsearch._utils import check_number, check_random_state
from chainsearch.exceptions import MapError, WorldError
from chainsearch.maps.nodemap import build_node_map
from chainsearch.maps.views import HEADINGS
from chainsearch.world.poses import clear_of_floor_objects, is_free
from chainsearch.world.robot import Robot
from chainsearch.world.sensors import Camera, Lidar, empty_grid, seen_floor

__all__ = ["TrialResult", "confirmed", "robot_component", "check_time_limit", "check_start", "CONFIRM_FRAMES",
           "CONFIRM_MISSES", "HEADING_STEP"]


#: Frames after a sighting of the target that must name it too before the robot reports it ...
CONFIRM_FRAMES = 2


#: ... of which at most this many may miss it (see :func:`confirmed`).
CONFIRM_MISSES = 1


#: The turn between neighbouring viewpoints of a node (45 degrees).
HEADING_STEP = 2 * math.pi / HEADINGS


def confirmed(named: Callable[[], bool], *, frames: int = CONFIRM_FRAMES, misses: int = CONFIRM_MISSES) -> bool:
    """Whether a sighting of the target is confirmed: ``named()`` takes one more frame from the
    same pose and says whether it names the target; frames are taken until ``frames`` of them do
    (confirmed) or more than ``misses`` do not (not confirmed).

    With the camera's 5% misses a target in view is confirmed 99.3% of the time (two frames in a
    row: 90%), and with its 1% false positives a false sighting 0.03% of the time.

    >>> frames = iter([True, False, True])
    >>> confirmed(lambda: next(frames))
    True
    >>> frames = iter([False, True, False])
    >>> confirmed(lambda: next(frames))
    False
    """
    hit = miss = 0
    while hit < frames and miss <= misses:
        if named():
            hit += 1
        else:
            miss += 1
    return hit >= frames


@dataclass
class TrialResult:
    """What one search trial did (:func:`run_trial` returns one).

    Parameters
    ----------
    method, target : str
        The method and the target category.
    start : (x, y, yaw)
        The start pose.
    found : bool
        The target was reported and truly in view.
    reported : bool
        The method reported the target (a report of a target not in view is a false report).
    time_s : float
        Simulated seconds until the report or the end.
    area_m2 : float
        Floor area the camera saw.
    path_length_m : float
        Distance driven.
    path : list of (x, y, yaw)
        The poses the robot went through.
    replans : int
        Model-based replans (0 for methods that do not replan).
    compute_s : float
        Seconds of computing.
    timings : dict
        Compute seconds by phase (``map``, ``model``, ``inference``, ``value``, ``plan``).
    detections : list
        Each camera frame's reported categories.
    grid : OccupancyGrid
        The map built.
    node_map : networkx.Graph
        The last node map.
    backend : str
        The ray-cast backend used.
    stopped : str
        Why it ended: ``"reported"``, ``"time limit"``, ``"exhausted"`` (the method gave up) or
        ``"boxed in: ..."``.

    Examples
    --------
    >>> import chainsearch as cs
    >>> r = cs.search.run_trial(cs.datasets.house("eval-s1-00"), target="bed", start=(2.0, 2.0, 0.0),
    ...                         method="coverage", seed=0)
    >>> r.method, r.found, round(r.time_s, 1), r.backend in ("embree", "numpy")
    ('coverage', True, 28.5, True)
    """

    method: str
    target: str
    start: tuple[float, float, float]
    found: bool
    reported: bool
    time_s: float
    area_m2: float
    path_length_m: float
    path: list = field(repr=False)
    replans: int
    compute_s: float
    timings: dict = field(repr=False, default_factory=dict)
    detections: list = field(repr=False, default_factory=list)
    grid: object = field(repr=False, default=None)
    node_map: object = field(repr=False, default=None)
    backend: str = ""
    stopped: str = ""  # "reported", "time limit", "exhausted" (the method gave up) or "boxed in: ..."


class _BoxedIn(Exception):
    """The robot's own map yields no node map around it: the trial cannot go on."""


class _Sim:
    """The simulated robot in a house: sensing, moving, reporting, the clock."""

    def __init__(self, house, target, start, seed, time_limit, robot_radius, linear_speed, angular_speed, odometry_noise,
                 backend=None):
        self.house, self.target, self.time_limit = house, target, time_limit
        self.rng = check_random_state(seed)
        self.world = house.world_for(backend)
        self.lidar, self.camera = Lidar(), Camera()
        self.grid = empty_grid(house)
        self.seen = np.zeros(self.grid.shape, dtype=bool)
        self.robot = Robot(start, linear_speed=linear_speed, angular_speed=angular_speed,
                           odometry_noise=odometry_noise, seed=self.rng)
        self.robot_radius = robot_radius
        self.vocab = sorted(house.categories)
        self.observations: list[tuple[tuple[float, float, float], frozenset]] = []
        self.done = False
        self.found = False
        self.reported = False
        self.replans = 0
        self.compute = 0.0  # seconds spent modelling and planning
        self.timings: dict[str, float] = {}  # the same, by phase of the replan
        self.last_node_map = None
        self.on_look = None
        self.stopped = ""  # why the trial ended early, if it did

    def lap(self, phase: str, since: float) -> float:
        """Charge the time since ``since`` to ``phase``; returns now."""
        now = _time.perf_counter()
        self.timings[phase] = self.timings.get(phase, 0.0) + now - since
        return now

    @property
    def over(self) -> bool:
        return self.done or self.robot.time_s >= self.time_limit

    def look(self) -> frozenset:
        """Scan, look, and report the target if a frame names it and more frames confirm it
        (:func:`confirmed`)."""
        pose = self.robot.pose
        self.lidar.update(self.grid, pose, self.lidar.scan(self.world, pose))
        seen_floor(self.world, pose, self.camera, self.grid, self.seen)
        det = self.camera.detect(self.world, pose, seed=self.rng, categories=self.vocab)
        self.observations.append((pose, det.categories))
        if self.on_look is not None:
            self.on_look(self, det)
        if self.target in det.categories and not self.done:
            frames = [det]

            def named() -> bool:
                frames.append(self.camera.detect(self.world, pose, seed=self.rng, categories=self.vocab))
                return self.target in frames[-1].categories

            if confirmed(named):
                self.done = self.reported = True
                self.found = any(self.target in f.visible_categories for f in frames)
        return det.categories

    def node_map(self):
        """The node map of the robot's map, cut to the robot's part, and the node nearest it."""
        try:
            nm = build_node_map(self.grid, robot_radius=self.robot_radius, waypoint_spacing=1.5)
            return robot_component(nm, self.robot.pose[:2])
        except MapError as exc:
            raise _BoxedIn(str(exc)) from exc

    def drive(self, waypoints, yaw: float) -> None:
        """Drive through ``waypoints`` to face ``yaw``, with the odometry noise kept off obstacles."""
        self.robot.move(np.asarray(waypoints), yaw, is_free=lambda x, y: is_free(self.house, x, y, 0.15))

    def retrace(self, nm) -> bool:
        """Drive back along the robot's own track to the nearest place of it that lies nearer
        another part of the node map than the robot's part ``nm`` (their places are
        ``nm.graph["elsewhere"]``, see :func:`robot_component`); whether there was one.

        The way out of a pocket: the robot can end up in a small part of the node map (a gap it
        drove through closes as the map fills in, or odometry noise puts it behind furniture),
        and once the pocket has nothing left to see, no plan leads out. The track it came by is
        free, so it drives back along it.
        """
        elsewhere = nm.graph.get("elsewhere", np.zeros((0, 2)))
        if not len(elsewhere):
            return False
        mine = np.array([xy for _, xy in nm.nodes(data="xy")], dtype=float).reshape(-1, 2)
        here = self.robot.pose[:2]
        back: list[tuple[float, float]] = []
        for x, y, _ in reversed(self.robot.trajectory[:-1]):
            if (x, y) == (back[-1] if back else here):
                continue
            back.append((x, y))
            p = np.array([x, y])
            if ((elsewhere - p) ** 2).sum(1).min() < ((mine - p) ** 2).sum(1).min():
                break
        else:
            return False
        (x0, y0), (x1, y1) = (back[-2] if len(back) > 1 else here), back[-1]
        self.drive(back, math.atan2(y1 - y0, x1 - x0))
        return True

    def cross(self, nm, here, reach: float = 3.0) -> bool:
        """Drive from the robot's part ``nm`` to the nearest place of another part (see
        :func:`robot_component`) that a node of it sees within ``reach`` metres along a straight
        line of free cells of the robot's map; whether there was one.

        A doorway the lidar saw through only from one side can leave the space beyond it a part
        of its own, joined to the robot's part by free cells too narrow for the node map's
        inflated obstacles. The straight line is the way through.
        """
        elsewhere = nm.graph.get("elsewhere", np.zeros((0, 2)))
        if not len(elsewhere):
            return False
        names = list(nm.nodes)
        mine = np.array([nm.nodes[n]["xy"] for n in names], dtype=float).reshape(-1, 2)
        d = np.sqrt(((mine[:, None, :] - elsewhere[None]) ** 2).sum(-1))  # (mine, elsewhere)
        free = self.grid.free()
        for k in np.argsort(d, axis=None, kind="stable"):
            i, j = np.unravel_index(k, d.shape)
            if d[i, j] > reach:
                break
            steps = max(2, int(math.ceil(d[i, j] / self.grid.resolution)) + 1)
            if not self.grid.segment_in(free, mine[i], elsewhere[j], steps):
                continue
            x0, y0 = mine[i]
            x1, y1 = elsewhere[j]
            yaw = math.atan2(y1 - y0, x1 - x0)
            self.go(nm, here, names[i], yaw)
            self.drive([(float(x1), float(y1))], yaw)
            return True
        return False

    def wander(self, nm, here, min_gap: float = 0.5) -> bool:
        """Drive to the node of the robot's part ``nm`` farthest from every place a look was taken
        from, if one lies more than ``min_gap`` metres from all of them; whether there was one.

        The way on when nothing is worth a move and there is no pocket to leave: a doorway the
        lidar has mapped only as a thin wedge from one place leaves no node beyond it, and turning
        in place scans it from that place again. Looks from the other places of the part can open
        it.
        """
        nodes = [n for n in nm.nodes if n != here]
        if not nodes or not self.observations:
            return False
        looks = np.array([pose[:2] for pose, _ in self.observations], dtype=float)
        xy = np.array([nm.nodes[n]["xy"] for n in nodes], dtype=float)
        gap = np.sqrt(((xy[:, None, :] - looks[None]) ** 2).sum(-1).min(1))
        far = int(np.argmax(gap))
        if gap[far] <= min_gap:
            return False
        x0, y0 = nm.nodes[here]["xy"]
        self.go(nm, here, nodes[far], math.atan2(xy[far, 1] - y0, xy[far, 0] - x0))
        return True

    def go(self, nm, start_node, node, yaw) -> None:
        """Drive along the node map from ``start_node`` to ``node`` and turn to ``yaw``."""
        path = nx.shortest_path(nm, start_node, node, weight="length")
        pts = [nm.nodes[n]["xy"] for n in path[1:]] if len(path) > 1 else [nm.nodes[node]["xy"]]
        self.drive(pts, yaw)

    def area(self) -> float:
        return float(self.seen.sum()) * self.grid.resolution**2


def robot_component(nm: nx.Graph, xy) -> tuple[nx.Graph, object]:
    """The part of node map ``nm`` the robot at ``xy`` is in (in place), and the node nearest it.

    The places of the nodes cut off are kept as ``nm.graph["elsewhere"]`` ((k, 2) metres), the
    way out of a pocket (:meth:`_Sim.retrace`). The nodes keep their order in ``nm``. (``nm.subgraph(component).copy()`` would not: when the
    component is under half the graph, networkx copies it in the order of the component's set,
    which for string nodes changes with Python's hash seed, and so would a search's course.)

    >>> nm = nx.Graph([("c", "b"), ("x", "y"), ("y", "z"), ("z", "w"), ("w", "v")])
    >>> nx.set_node_attributes(nm, {n: (float(i), 0.0) for i, n in enumerate(nm)}, "xy")
    >>> part, near = robot_component(nm, (0.2, 0.0))
    >>> list(part), near, part.graph["elsewhere"][:, 0].tolist()
    (['c', 'b'], 'c', [2.0, 3.0, 4.0, 5.0, 6.0])
    """
    nodes = list(nm.nodes)
    pts = np.array([nm.nodes[n]["xy"] for n in nodes], dtype=float).reshape(-1, 2)
    near = nodes[int(np.argmin(((pts - np.asarray(xy, dtype=float)) ** 2).sum(1)))]
    keep = nx.node_connected_component(nm, near)
    cut = np.array([n not in keep for n in nodes], dtype=bool)
    nm.graph["elsewhere"] = pts[cut]
    if cut.any():
        nm.remove_nodes_from([n for n, c in zip(nodes, cut) if c])
    return nm, near


def _number(value, name: str, *, low: float = 0.0, strict: bool = True) -> float:
    """``value`` as a finite float above ``low`` (or at least, without ``strict``), else a WorldError."""
    return check_number(value, name, WorldError, low=low, strict=strict)


def check_time_limit(time_limit) -> float:
    """``time_limit`` (simulated seconds) as a finite positive float, else a :class:`WorldError`."""
    return _number(time_limit, "time_limit")


def check_start(house, start, *, clearance: float) -> tuple[float, float, float]:
    """A start pose ``(x, y, yaw)`` as floats, refused unless finite, inside a room of ``house``
    and with a robot of radius ``clearance`` clear of walls, furniture and floor objects there."""
    try:
        x, y, yaw = (float(v) for v in start)
    except (TypeError, ValueError):
        raise WorldError(f"start: expected (x, y, yaw) in metres and radians, got {start!r}") from None
    if not all(math.isfinite(v) for v in (x, y, yaw)):
        raise WorldError(f"start: expected finite (x, y, yaw), got {start!r}")
    if house.room_at((x, y)) < 0:
        raise WorldError(f"start: ({x:g}, {y:g}) is outside every room of {house.name!r} (bounds {house.bounds()})")
    if not (is_free(house, x, y, clearance) and clear_of_floor_objects(house, x, y, clearance)):
        raise WorldError(f"start: a robot of radius {clearance:g} m does not fit at ({x:g}, {y:g}) in {house.name!r} "
                         "(a wall, furniture or an object on the floor is in the way)")
    return x, y, yaw
