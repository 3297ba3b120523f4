"""The baselines as policies: frontier coverage with 360-degree looks, a random walk, and the oracle."""

from __future__ import annotations

import math
import time as _time

import networkx as nx
import numpy as np

from chainsearch.exceptions import MapError
from chainsearch.maps.nodemap import WAYPOINT_SPACING, build_node_map
from chainsearch.maps.views import HEADINGS
from chainsearch.search.decision import Decision, _leg
from chainsearch.search.moves import HEADING_STEP, awaiting_map, back_up, cross, retrace, robot_component, route
from chainsearch.search.options import RandomOptions
from chainsearch.search.policy import Policy, register_method
from chainsearch.search.loop import MOVE_CLEARANCE
from chainsearch.world.robot import move_time
from chainsearch.world.sensors import Camera, true_grid

__all__ = ["CoveragePolicy", "RandomPolicy", "OraclePolicy", "free_at"]


def free_at(grid, xy, radius: float) -> bool:
    """Whether a robot of ``radius`` metres fits at ``xy`` on ``grid``: every cell within the
    radius known and free.

    >>> import numpy as np
    >>> import chainsearch as cs
    >>> d = np.zeros((20, 20), dtype=np.int8)
    >>> d[:, 15:] = 100
    >>> grid = cs.OccupancyGrid(d, 0.05)
    >>> free_at(grid, (0.3, 0.5), 0.2), free_at(grid, (0.6, 0.5), 0.2)
    (True, False)
    """
    r = int(math.ceil(radius / grid.resolution))
    c = grid.world_to_cell([xy])[0]
    rr, cc = np.mgrid[-r:r + 1, -r:r + 1]
    disc = (rr ** 2 + cc ** 2) * grid.resolution ** 2 <= radius ** 2
    cells = np.stack([rr[disc] + c[0], cc[disc] + c[1]], axis=1)
    if not grid.contains(cells).all():
        return False
    return bool(grid.free()[cells[:, 0], cells[:, 1]].all())


class CoveragePolicy(Policy):
    """Frontier exploration with 360-degree looks (after Yamauchi, and Shubina & Tsotsos):
    ``"coverage"``.

    Eight looks a node, a turn of 45 degrees after each; then to the nearest frontier node not
    visited yet (or any node not visited); once every node of the robot's part of the node map
    has been visited, out to another part if there is one (back along its track,
    `retrace`, or across free cells,
    `cross`), else it starts over, once: when the second pass is done too, the search ends
    ``"exhausted"`` (reason ``"covered twice"``; the camera misses 5% of what it sees, two passes
    0.25%), so that a search for a target that is not in the house ends by itself.

    Parameters
    ----------
    searcher : Searcher
        The searcher it serves.
    options : NoOptions
        The method's options (it reads none).

    Examples
    --------
    >>> import numpy as np
    >>> import chainsearch as cs
    >>> grid = cs.OccupancyGrid(np.zeros((60, 60), dtype=np.int8), 0.05)
    >>> s = cs.search.Searcher(target="bed", method="coverage", seed=0)
    >>> d = s.update(grid, (1.5, 1.5, 0.0), set(), time_s=0.0)
    >>> d.reason, round(d.goal[2], 4)
    ('turn', 0.7854)
    """

    def __init__(self, searcher, options) -> None:
        super().__init__(searcher, options)
        self._visited: set = set()
        self._looks_here = 0
        self._passes = 1
        self._retraces: set = set()

    def decide(self, searcher, grid, pose) -> Decision:
        self._looks_here += 1
        spin = _leg((), pose[2] + HEADING_STEP)
        if self._looks_here < HEADINGS:
            return Decision("searching", spin.end(pose), (spin,), "turn")
        self._looks_here = 0
        t0 = _time.perf_counter()
        try:
            nm = build_node_map(grid, robot_radius=searcher.robot.radius, waypoint_spacing=WAYPOINT_SPACING)
        except MapError as exc:
            if awaiting_map(grid, pose[:2]):
                return Decision("searching", spin.end(pose), (spin,), f"waiting for a map: {exc}")
            return Decision("exhausted", None, (), f"boxed in: {exc}")
        nm, here = robot_component(nm, pose[:2])
        self._visited.add(here)
        dist = nx.single_source_dijkstra_path_length(nm, here, weight="length")
        frontier = [n for n, f in nm.nodes(data="frontier") if f and n not in self._visited]
        pool = frontier or [n for n in nm.nodes if n not in self._visited]
        searcher.lap({}, "plan", t0)
        searcher.replans += 1
        searcher.node_map = nm
        if not pool or searcher.stalls >= 2:
            # all of the robot's part covered, or two moves in a row that went nowhere (the part
            # lies beyond something the robot cannot pass): if there are other parts of the node
            # map (a pocket that odometry noise or furniture closed behind it, a half-seen
            # doorway), back out along its track, or across free cells to one; else once more
            # from here
            if searcher.stalls >= 2:
                # two moves that went nowhere: back the way the robot came, once from each place
                up = back_up(searcher.track, safe=nm.graph.get("safe"))
                here_up = (round(pose[0], 2), round(pose[1], 2), None if up is None else up.waypoints)
                if up is not None and here_up not in self._retraces:
                    self._retraces.add(here_up)
                    return Decision("searching", up.end(pose), (up,), "back up")
            back = retrace(searcher.track, nm)
            here_back = (round(pose[0], 2), round(pose[1], 2), None if back is None else back.waypoints)
            if back is not None and here_back not in self._retraces:
                self._retraces.add(here_back)  # a way back leading nowhere is not taken again
                return Decision("searching", back.end(pose), (spin, back), "retrace")
            over = cross(nm, here, grid, start_xy=pose[:2])
            if over is not None:
                return Decision("searching", over[-1].end(pose), (spin, *over), "cross")
        if not pool:
            if self._passes >= 2:
                return Decision("exhausted", None, (), "covered twice")
            self._passes += 1
            self._visited.clear()
            return Decision("searching", spin.end(pose), (spin,), "turn")
        goal = min(pool, key=lambda n: (dist.get(n, np.inf), n))
        x0, y0 = nm.nodes[here]["xy"]
        x1, y1 = nm.nodes[goal]["xy"]
        go = route(nm, here, goal, math.atan2(y1 - y0, x1 - x0), start_xy=pose[:2])
        self._visited.add(goal)
        return Decision("searching", go.end(pose), (spin, go), "cover")


class RandomPolicy(Policy):
    """Random turn-left / turn-right / forward actions, a look after each (the paper's baseline):
    ``"random"``. A forward move of ``step`` metres (option) needs free cells for the robot on the
    map; else it turns.

    Parameters
    ----------
    searcher : Searcher
        The searcher it serves.
    options : RandomOptions
        The method's options (``step``).

    Examples
    --------
    >>> import numpy as np
    >>> import chainsearch as cs
    >>> grid = cs.OccupancyGrid(np.zeros((60, 60), dtype=np.int8), 0.05)
    >>> s = cs.search.Searcher(target="bed", method="random", seed=0)
    >>> s.update(grid, (1.5, 1.5, 0.0), set(), time_s=0.0).reason
    'random'
    """

    Options = RandomOptions

    def decide(self, searcher, grid, pose) -> Decision:
        step = self.options.step
        a = int(searcher.rng.integers(3))
        x, y, yaw = pose
        if a == 2:
            ahead = (x + step * math.cos(yaw), y + step * math.sin(yaw))
            # the whole step in free cells at the robot's radius, not only where it ends
            n = max(2, int(math.ceil(step / (grid.resolution / 2))) + 1)
            along = [(x + t * (ahead[0] - x), y + t * (ahead[1] - y)) for t in np.linspace(0.0, 1.0, n)[1:]]
            clear = all(free_at(grid, p, searcher.robot.radius) for p in along)
            leg = _leg([ahead], yaw) if clear else _leg((), yaw + HEADING_STEP)
        else:
            leg = _leg((), yaw + (HEADING_STEP if a == 0 else -HEADING_STEP))
        return Decision("searching", leg.end(pose), (leg,), "random")


class OraclePolicy(Policy):
    """Knows the house (``truth=``): the quickest way to a pose that sees the target (a lower
    bound): ``"oracle"``.

    Candidate places are the nodes of the true map's node map and the free points of a 0.25 m
    lattice within 3 m that the robot reaches in a straight line (the place it stands on
    included); at each, the headings that see a target object (facing it, turned just enough to
    bring it to either edge of the view, or not turned at all). The quickest candidate under the
    robot's time model wins. If the noisy move lost the object, the robot faces it from where it
    really is; while it is in view, the robot looks again (up to 20 frames); then the next
    quickest candidate is tried. Obstacles are inflated by the robot's radius; where that leaves
    the robot in a pocket from which no candidate is reached (a start between furniture, with a
    way out narrower than the robot's diameter but not than the simulator lets it pass), the
    node map and the straight lines are taken again with the simulator's clearance,
    ``SQUEEZE`` (0.15 m).

    Parameters
    ----------
    searcher : Searcher
        The searcher it serves.
    options : NoOptions
        The method's options (it reads none).

    Examples
    --------
    >>> import chainsearch as cs
    >>> house = cs.datasets.house("eval-s1-00")
    >>> s = cs.search.Searcher(target="bed", method="oracle", truth=house, seed=0)
    >>> d = s.update(cs.world.empty_grid(house), (2.0, 2.0, 0.0), set(), time_s=0.0)
    >>> d.status, d.reason
    ('searching', 'oracle')
    """

    takes_truth = True
    #: metres: the clearance the simulator keeps a moving robot at (``search.simulation``)
    SQUEEZE = MOVE_CLEARANCE
    #: metres between the waypoints of the oracle's node map: half the searchers' spacing, more places to look from
    SPACING = WAYPOINT_SPACING / 2

    def __init__(self, searcher, options) -> None:
        super().__init__(searcher, options)
        # the truth belongs to the oracle: the house, and what it asks of the robot
        self.truth, self.targets, self.robot = searcher.truth, searcher.targets, searcher.robot
        cam = searcher.camera
        self._eye = Camera(fov=cam.fov, range_m=cam.range_m, height=cam.height, vertical=cam.vertical,
                           false_negative=0.0, false_positive=0.0)
        self._ready = False
        self._tried: set = set()
        self._arrived = self._turned = False
        self._again = 0

    def _sees(self, pose) -> bool:
        return bool(set(self.targets) & self._eye.detect(self.truth.world, pose, seed=0).visible_categories)

    def _setup(self, grid) -> None:
        self._ready = True
        house = self.truth
        self._objects = [o for t in self.targets for o in house.objects_of(t)]
        self._grid = true_grid(house, grid)
        self._clear(self.robot.radius)

    def _clear(self, radius: float) -> None:
        """The node map, the blocked cells and the node candidates with obstacles inflated by
        ``radius``."""
        from skimage.morphology import isotropic_dilation

        self._radius = radius
        self._nm = build_node_map(self._grid, robot_radius=radius, waypoint_spacing=self.SPACING)
        self._nodes = list(self._nm.nodes)
        self._xy = np.array([self._nm.nodes[n]["xy"] for n in self._nodes])
        self._blocked = isotropic_dilation(self._grid.data != 0, radius=radius / self._grid.resolution)
        self._node_cand = [(n, yaw) for n, p in zip(self._nodes, self._xy) for (_, yaw) in self._seeing([p], None)]

    def _reachable(self, a, b) -> bool:
        grid = self._grid
        n = max(2, int(math.hypot(b[0] - a[0], b[1] - a[1]) / (grid.resolution / 2)) + 1)
        rc = grid.world_to_cell(np.linspace(a, b, n))
        ok = grid.contains(rc)
        return bool(ok.all() and not self._blocked[rc[:, 0], rc[:, 1]].any())

    def _seeing(self, places, own_yaw):
        # per place, the headings that see a target: facing it, turned to either edge of the
        # field of view (the least turn that brings it in), and the robot's own heading
        out = []
        edge = 0.45 * self._eye.fov
        for p in places:
            for o in self._objects:
                if math.hypot(o.x - p[0], o.y - p[1]) > self._eye.range_m + 0.5:
                    continue
                f = math.atan2(o.y - p[1], o.x - p[0])
                for yaw in (f, f - edge, f + edge, self._start_yaw if own_yaw is None else own_yaw):
                    if self._sees((*p, yaw)):
                        out.append((tuple(p), yaw))
        return out

    def _move_time(self, pose, pts, yaw) -> float:
        return move_time(pose, pts, yaw, linear_speed=self.robot.linear_speed,
                         angular_speed=self.robot.angular_speed)[0]

    def decide(self, searcher, grid, pose) -> Decision:
        if not self._ready:
            self._start_yaw = pose[2]
            self._setup(grid)
        if not self._objects:
            return Decision("exhausted", None, (), "the target is not in the house")
        if self._arrived:
            if not self._turned and not self._sees(pose):  # the noisy move lost it: face the nearest target
                self._turned = True
                aim = min(self._objects, key=lambda o: math.hypot(o.x - pose[0], o.y - pose[1]))
                leg = _leg((), math.atan2(aim.y - pose[1], aim.x - pose[0]))
                return Decision("searching", leg.end(pose), (leg,), "oracle")
            if self._again < 20 and self._sees(pose):  # a miss by the noisy camera: look again
                self._again += 1
                return Decision("searching", pose, (), "oracle")
        options = self._options(pose)
        if not options and self._radius > self.SQUEEZE:  # boxed in at the robot's radius
            self._clear(self.SQUEEZE)
            options = self._options(pose)
        if not options:
            return Decision("exhausted", None, (), "no pose left that sees the target")
        _, pts, yaw, key = min(options, key=lambda o: o[0])
        self._tried.add(key)
        self._arrived, self._turned, self._again = True, False, 0
        if key[0] != "direct":
            # along the node map's edges from where the robot stands (straight lines between
            # nodes, and from the robot to the nearest node, can cut corners round furniture)
            leg = route(self._nm, self._here(pose), key[0], yaw, start_xy=pose[:2])
        else:
            leg = _leg(pts, yaw)
        return Decision("searching", leg.end(pose), (leg,), "oracle")

    def _here(self, pose):
        """The node nearest the robot."""
        return self._nodes[int(np.argmin(((self._xy - np.array(pose[:2])) ** 2).sum(1)))]

    def _options(self, pose) -> list:
        """The candidates not tried yet, reachable from ``pose``: (seconds, waypoints, yaw, key)."""
        here_xy, here = np.array(pose[:2]), self._here(pose)
        _, routes = nx.single_source_dijkstra(self._nm, here, weight="length")
        options = []  # (seconds, waypoints, yaw, key)
        for n, yaw in self._node_cand:
            if (n, yaw) in self._tried or n not in routes:
                continue
            pts = [self._nm.nodes[m]["xy"] for m in routes[n][1:]] or [self._nm.nodes[n]["xy"]]
            options.append((self._move_time(pose, pts, yaw), pts, yaw, (n, yaw)))
        g = np.arange(-3.0, 3.0 + 1e-9, 0.25)
        lattice = [here_xy + (dx, dy) for dx in g for dy in g if dx * dx + dy * dy <= 9.0]
        lattice = [p for p in [here_xy, *lattice] if self._reachable(here_xy, p)]
        for p, yaw in self._seeing(lattice, pose[2]):
            key = ("direct", round(p[0], 3), round(p[1], 3), round(yaw, 3))
            if key not in self._tried:
                options.append((self._move_time(pose, [p], yaw), [p], yaw, key))
        return options


register_method("coverage", CoveragePolicy)
register_method("random", RandomPolicy)
register_method("oracle", OraclePolicy)
