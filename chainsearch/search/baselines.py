"""The baselines: frontier coverage with 360-degree looks, a random walk, and the oracle."""

from __future__ import annotations

import math
import time as _time

import networkx as nx
import numpy as np

from chainsearch.maps.nodemap import build_node_map
from chainsearch.maps.views import HEADINGS
from chainsearch.search.simulation import HEADING_STEP, _Sim
from chainsearch.world.poses import is_free
from chainsearch.world.sensors import Camera, true_grid

__all__: list[str] = []   # the methods are known by their registered names (search.agent)


def _coverage(sim: _Sim, opts: dict) -> None:
    """Frontier exploration with 360-degree looks (after Yamauchi, and Shubina & Tsotsos)."""
    visited: set[str] = set()
    while not sim.over:
        for _ in range(HEADINGS):
            sim.look()
            if sim.over:
                return
            sim.robot.turn(sim.robot.pose[2] + HEADING_STEP)
        t0 = _time.perf_counter()
        nm, here = sim.node_map()
        visited.add(here)
        dist = nx.single_source_dijkstra_path_length(nm, here, weight="length")
        frontier = [n for n, f in nm.nodes(data="frontier") if f and n not in visited]
        pool = frontier or [n for n in nm.nodes if n not in visited]
        sim.compute += _time.perf_counter() - t0
        sim.replans += 1
        if not pool:
            visited.clear()
            continue
        goal = min(pool, key=lambda n: (dist.get(n, np.inf), n))
        x0, y0 = nm.nodes[here]["xy"]
        x1, y1 = nm.nodes[goal]["xy"]
        sim.go(nm, here, goal, math.atan2(y1 - y0, x1 - x0))
        sim.last_node_map = nm
        visited.add(goal)


def _random(sim: _Sim, opts: dict) -> None:
    """Random turn-left / turn-right / forward actions, looking after each (the paper's baseline)."""
    step = opts.get("step", 0.5)
    sim.look()
    while not sim.over:
        a = int(sim.rng.integers(3))
        x, y, yaw = sim.robot.pose
        if a == 2:
            nx_, ny_ = x + step * math.cos(yaw), y + step * math.sin(yaw)
            if is_free(sim.house, nx_, ny_, 0.2):
                sim.robot.move([(nx_, ny_)], yaw)
            else:
                sim.robot.turn(yaw + HEADING_STEP)
        else:
            sim.robot.turn(yaw + (HEADING_STEP if a == 0 else -HEADING_STEP))
        sim.look()


def _oracle(sim: _Sim, opts: dict) -> None:
    """Knows the house: the quickest way to a pose that sees the target (a lower bound).

    Candidate places are the nodes of the true map's node map and the free points of a 0.25 m
    lattice within 3 m that the robot reaches in a straight line (the place it stands on
    included); at each, the headings that see a target object (facing it, turned just enough to
    bring it to either edge of the view, or not turned at all). The quickest candidate under the
    robot's time model wins. If the noisy move lost the object, the robot faces it from where it
    really is; if it is hidden from there too, the next quickest candidate is tried.
    """
    truth = Camera(false_negative=0.0, false_positive=0.0)
    sim.look()
    if sim.over:
        return
    targets = sim.house.objects_of(sim.target)
    if not targets:
        sim.robot.time_s = sim.time_limit
        return
    grid = true_grid(sim.house, sim.grid)
    nm = build_node_map(grid, robot_radius=sim.robot_radius, waypoint_spacing=0.75)
    nodes = list(nm.nodes)
    xy = np.array([nm.nodes[n]["xy"] for n in nodes])
    from skimage.morphology import isotropic_dilation

    blocked = isotropic_dilation(grid.data != 0, radius=sim.robot_radius / grid.resolution)

    def facing(p, o):
        return math.atan2(o.y - p[1], o.x - p[0])

    def sees(pose):
        return sim.target in truth.detect(sim.world, pose, seed=0).visible_categories

    def reachable(a, b) -> bool:
        n = max(2, int(math.hypot(b[0] - a[0], b[1] - a[1]) / (grid.resolution / 2)) + 1)
        pts = np.linspace(a, b, n)
        rc = grid.world_to_cell(pts)
        ok = grid.contains(rc)
        return bool(ok.all() and not blocked[rc[:, 0], rc[:, 1]].any())

    def seeing(places):
        # per place, the headings that see a target: facing it, turned to either edge of the
        # field of view (the least turn that brings it in), and the robot's own heading
        out = []
        edge = 0.45 * truth.fov
        for p in places:
            for o in targets:
                if math.hypot(o.x - p[0], o.y - p[1]) > truth.range_m + 0.5:
                    continue
                f = facing(p, o)
                for yaw in (f, f - edge, f + edge, sim.robot.pose[2]):
                    if sees((*p, yaw)):
                        out.append((tuple(p), yaw))
        return out

    node_cand = [(n, yaw) for n, p in zip(nodes, xy) for (_, yaw) in seeing([p])]
    tried: set = set()
    while not sim.over:
        here_xy = np.array(sim.robot.pose[:2])
        here = nodes[int(np.argmin(((xy - here_xy) ** 2).sum(1)))]
        _, routes = nx.single_source_dijkstra(nm, here, weight="length")
        options = []  # (seconds, waypoints, yaw, key)
        for n, yaw in node_cand:
            if (n, yaw) in tried or n not in routes:
                continue
            pts = [nm.nodes[m]["xy"] for m in routes[n][1:]] or [nm.nodes[n]["xy"]]  # as sim.go drives
            options.append((sim.robot.move_time(pts, yaw)[0], pts, yaw, (n, yaw)))
        g = np.arange(-3.0, 3.0 + 1e-9, 0.25)
        lattice = [here_xy + (dx, dy) for dx in g for dy in g if dx * dx + dy * dy <= 9.0]
        lattice = [p for p in [here_xy, *lattice] if reachable(here_xy, p)]
        for p, yaw in seeing(lattice):
            key = ("direct", round(p[0], 3), round(p[1], 3), round(yaw, 3))
            if key not in tried:
                options.append((sim.robot.move_time([p], yaw)[0], [p], yaw, key))
        if not options:
            sim.robot.time_s = sim.time_limit
            return
        _, pts, yaw, key = min(options, key=lambda o: o[0])
        tried.add(key)
        sim.drive(pts, yaw)
        if not sees(sim.robot.pose):  # the noisy move lost it: face the nearest target
            aim = min(targets, key=lambda o: math.hypot(o.x - sim.robot.pose[0], o.y - sim.robot.pose[1]))
            sim.robot.turn(facing(sim.robot.pose, aim))
        for _ in range(20):  # a miss by the noisy camera: look again
            if not sees(sim.robot.pose):
                break
            sim.look()
            if sim.over:
                return
            sim.robot.time_s += 0.5
