"""The moves a searcher plans on its node map: a route to a node, and the ways on when nothing is
worth a move (back out of a pocket, across to another part of the map, to the place farthest from
every look). Each returns the [`Leg`][chainsearch.search.Leg] s to drive, or None."""

from __future__ import annotations

import math

import networkx as nx
import numpy as np

from chainsearch.maps.views import HEADINGS
from chainsearch.search.decision import Leg, _leg

__all__ = ["robot_component", "route", "pull_straight", "retrace", "back_up", "cross", "wander", "awaiting_map",
           "HEADING_STEP"]

#: Metres: a track that comes back this close to a place already on the way back has made a loop.
LOOP_GAP = 0.25

#: Metres: how far `back_up` takes the robot back along its track.
BACK_UP = 0.5

#: The turn between neighbouring viewpoints of a node (45 degrees).
HEADING_STEP = 2 * math.pi / HEADINGS


def robot_component(nm: nx.Graph, xy) -> tuple[nx.Graph, object]:
    """The part of node map ``nm`` the robot at ``xy`` is in (in place), and the node nearest it.

    The places of the nodes cut off are kept as ``nm.graph["elsewhere"]`` ((k, 2) metres), the
    way out of a pocket (`retrace`). The nodes keep their order in ``nm``. (``nm.subgraph(component).copy()`` would not: when the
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
    gone = [n for n, c in zip(nodes, cut) if c]
    nm.graph["elsewhere"] = pts[cut]
    # how many nodes the part of each of those places has (see `retrace`)
    size = {}
    for part in nx.connected_components(nm.subgraph(gone)):
        size.update(dict.fromkeys(part, len(part)))
    nm.graph["elsewhere_size"] = np.array([size[n] for n in gone], dtype=np.int64)
    nm.remove_nodes_from(gone)
    return nm, near


def nearest_part(nm: nx.Graph, start_node, n_nodes: int) -> nx.Graph:
    """The ``n_nodes`` nodes of ``nm`` nearest ``start_node`` along its edges, and the edges
    between them, as a new graph (option ``max_viewpoints``).

    Nearest by path length (ties by the order of ``nm``), so the part is connected: each node's
    predecessor on its shortest path is nearer. The nodes keep their order in ``nm``.

    >>> nm = nx.Graph()
    >>> for u, v in [("a", "b"), ("b", "c"), ("c", "d"), ("b", "e")]:
    ...     nm.add_edge(u, v, length=1.0)
    >>> list(nearest_part(nm, "b", 3)), list(nearest_part(nm, "b", 10))
    (['a', 'b', 'c'], ['a', 'b', 'c', 'd', 'e'])
    """
    if n_nodes >= nm.number_of_nodes():
        return nm
    dist = nx.single_source_dijkstra_path_length(nm, start_node, weight="length")
    order = {n: i for i, n in enumerate(nm.nodes)}
    keep = set(sorted(dist, key=lambda n: (dist[n], order[n]))[:n_nodes])
    part = nx.Graph(**nm.graph)
    part.add_nodes_from((n, d) for n, d in nm.nodes(data=True) if n in keep)
    part.add_edges_from((u, v, d) for u, v, d in nm.edges(data=True) if u in keep and v in keep)
    return part


def route(nm: nx.Graph, start_node, node, yaw: float, *, start_xy=None) -> Leg:
    """Along the node map's shortest path from ``start_node`` to ``node``, then facing ``yaw``.

    The leg follows the edges' own geometry (their ``polyline``, on the skeleton of the space
    where the robot fits), not straight lines between nodes, which cut corners round obstacles;
    where the node map knows that space (``nm.graph["safe"]``, as `build_node_map` leaves it),
    the polyline is pulled straight wherever a straight line stays in it, from ``start_xy`` (the
    robot's actual place) if given, else from ``start_node``.

    >>> nm = nx.Graph()
    >>> nm.add_edge("a", "b", length=1.0); nm.add_edge("b", "c", length=1.0)
    >>> nx.set_node_attributes(nm, {"a": (0.0, 0.0), "b": (1.0, 0.0), "c": (2.0, 0.0)}, "xy")
    >>> route(nm, "a", "c", 0.5)
    Leg(waypoints=((1.0, 0.0), (2.0, 0.0)), yaw=0.5)
    """
    path = nx.shortest_path(nm, start_node, node, weight="length")
    if len(path) == 1 and (start_xy is None or nm.graph.get("safe") is None):
        return _leg([nm.nodes[node]["xy"]], yaw)
    pts = [np.asarray(nm.nodes[path[0]]["xy"], dtype=float)[None]]
    for u, v in zip(path[:-1], path[1:]):
        line = nm.edges[u, v].get("polyline")
        if line is None:
            pts.append(np.asarray(nm.nodes[v]["xy"], dtype=float)[None])
            continue
        line = np.asarray(line, dtype=float)
        a = np.asarray(nm.nodes[u]["xy"], dtype=float)
        if np.hypot(*(line[0] - a)) > np.hypot(*(line[-1] - a)):
            line = line[::-1]
        pts.append(line[1:])
        pts.append(np.asarray(nm.nodes[v]["xy"], dtype=float)[None])
    line = np.vstack(pts)
    safe = nm.graph.get("safe")
    if safe is None:
        return _leg([nm.nodes[n]["xy"] for n in path[1:]], yaw)
    start = np.asarray(start_xy if start_xy is not None else line[0], dtype=float)
    return _leg([tuple(map(float, p)) for p in pull_straight(start, line, *safe)], yaw)


def pull_straight(start: np.ndarray, line: np.ndarray, grid, mask: np.ndarray, *, escape: bool = True) -> list:
    """The corners of ``line`` ((k, 2) metres) a robot at ``start`` needs: from each corner, the
    farthest point of the line reached by a straight segment that stays in ``mask`` (cells of
    ``grid``), checked every half cell. Where no straight segment from the start stays in it, the
    way there is the shortest one through the mask; where the robot stands outside the mask (in
    its margin, or in a pocket of it cut off from the line), a way out through free cells
    (``escape``), to the first cell of the mask's part that holds the line, pulled straight over
    free cells in turn."""
    out = []
    anchor, i = start, 0
    step = grid.resolution / 2
    n = len(line)
    parts = None

    def clear(a, b) -> bool:
        k = max(2, int(np.ceil(np.hypot(*(b - a)) / step)) + 1)
        return grid.segment_in(mask, a, b, k)

    def part(xy) -> int:  # the mask's connected part a place is in (0: none)
        nonlocal parts
        if parts is None:
            from skimage.measure import label

            parts = label(mask, connectivity=2)
        rc = grid.world_to_cell(np.asarray(xy, dtype=float)[None])[0]
        return int(parts[rc[0], rc[1]]) if grid.contains(rc[None]).all() else 0

    escaped = -1
    while i < n:
        j = i
        while j + 1 < n and clear(anchor, line[j + 1]):
            j += 1
        if j == i and not clear(anchor, line[i]):
            # not even the next point in a straight line (the robot stands off the skeleton, across
            # a corner from it): the shortest way there through the mask, pulled straight in turn
            detour = _way_through(grid, mask, anchor, line[i])
            if detour is None and part(anchor) and part(anchor) == part(line[i]):
                detour = _way_through(grid, mask, anchor, line[i], margin=grid.resolution * max(grid.shape))
            if detour is not None and len(detour) > 2:
                out.extend(pull_straight(anchor, detour[1:-1], grid, mask, escape=False))
                anchor = out[-1]
            elif detour is None and escape and escaped != i:
                # the robot stands outside the safe space (it stopped at contact, or odometry put
                # it near an obstacle) or in a pocket of it cut off from the line: out through free
                # cells, the nearer an obstacle the dearer, round what the map knows is in the way
                # (a bumper's marks), as far as the part of the safe space that holds the line
                escaped = i
                out_of = _way_out(grid, mask, anchor, line[i])
                if out_of is not None and len(out_of) > 2:
                    way = out_of[1:-1]
                    goal = part(line[i])
                    on = [k for k, p in enumerate(way) if goal and part(p) == goal]
                    way = way[: on[0] + 1] if on else way
                    out.extend(pull_straight(anchor, way, grid, grid.free(), escape=False))
                    anchor = out[-1]
                    if on:
                        continue
        out.append(line[j])
        anchor, i = line[j], j + 1
    return out


def _way_out(grid, mask: np.ndarray, a, b, margin: float = 1.0) -> np.ndarray | None:
    """The cheapest way from ``a`` to ``b`` (metres) through free cells of ``grid`` within
    ``margin`` metres of the box they span, a cell of ``mask`` costing 1 and one outside it the
    more the nearer it is to a cell that is not free (up to 11): from the margin of the safe space
    away from the obstacle first. Outside the mask the way keeps at least as far from what is not
    free as the robot stands at ``a`` (less half a cell), where such a way exists: a robot that
    stopped at contact with what only its bumper's marks show backs away from them, not along
    the gap between them and itself. As cell centres in metres, both ends included; None if the
    way is closed.

    >>> from chainsearch.maps.grid import OccupancyGrid
    >>> data = np.zeros((30, 30), dtype=np.int8)
    >>> data[10, 8:16] = 100                        # a bumper's marks, 4 cells in front of the robot
    >>> mask = np.zeros((30, 30), dtype=bool)
    >>> mask[:4] = True                             # the safe space, beyond the marks
    >>> grid = OccupancyGrid(data, 0.05)
    >>> way = _way_out(grid, mask, (0.6, 0.725), (0.6, 0.1))  # the robot 0.2 m from the marks
    >>> marks = grid.cell_to_world(np.argwhere(data == 100))
    >>> float(np.sqrt(((way[:, None] - marks[None]) ** 2).sum(-1)).min().round(3))   # round them, never nearer
    0.2
    """
    from scipy import ndimage

    ra = grid.world_to_cell(np.asarray(a, dtype=float)[None])[0]

    def cost(box, keep_clear: bool) -> np.ndarray:
        free, inside = grid.free()[box], mask[box]
        d = ndimage.distance_transform_edt(free)
        reach = d[inside].min() if inside.any() else 4.0
        out = np.where(inside, 1.0, 1.0 + 10.0 * np.clip(1.0 - d / reach, 0.0, 1.0))
        out[~free] = np.inf
        if keep_clear:
            here = d[ra[0] - box[0].start, ra[1] - box[1].start]
            out[~inside & (d < here - 0.5)] = np.inf
        return out

    way = _cheapest_way(grid, a, b, lambda box: cost(box, True), margin)
    return way if way is not None else _cheapest_way(grid, a, b, lambda box: cost(box, False), margin)


def _way_through(grid, mask: np.ndarray, a, b, margin: float = 1.0) -> np.ndarray | None:
    """The shortest way from ``a`` to ``b`` (metres) through the cells of ``mask``, as cell
    centres in metres (both ends included), within ``margin`` metres of the box they span; None
    if there is none there."""
    return _cheapest_way(grid, a, b, lambda box: np.where(mask[box], 1.0, np.inf), margin)


def _cheapest_way(grid, a, b, cost, margin: float) -> np.ndarray | None:
    """The way of least ``cost`` from ``a`` to ``b`` (metres) within ``margin`` metres of the
    box of cells they span: ``cost(box)`` gives the box's cells their costs (a pair of slices of
    the grid; inf where the way is closed). As cell centres in metres, both ends included; None
    if the way is closed."""
    from skimage.graph import route_through_array

    ra, rb = grid.world_to_cell(np.array([a, b], dtype=float))
    pad = int(np.ceil(margin / grid.resolution))
    r0, c0 = np.maximum(np.minimum(ra, rb) - pad, 0)
    r1, c1 = np.minimum(np.maximum(ra, rb) + pad + 1, grid.shape)
    costs = cost((slice(r0, r1), slice(c0, c1)))
    ia, ib = (ra[0] - r0, ra[1] - c0), (rb[0] - r0, rb[1] - c0)
    if not (np.isfinite(costs[ia]) and np.isfinite(costs[ib])):
        return None
    try:
        cells, total = route_through_array(costs, ia, ib, fully_connected=True, geometric=True)
    except ValueError:  # no way through the box
        return None
    if not np.isfinite(total):
        return None
    cells = np.asarray(cells) + (r0, c0)
    return np.vstack([np.asarray(a, dtype=float)[None], grid.cell_to_world(cells)[1:-1], np.asarray(b, dtype=float)[None]])


def retrace(track, nm: nx.Graph) -> Leg | None:
    """Back along the robot's own ``track`` ((x, y) places, the last one where it stands) to the
    nearest place of it whose nearest node is another part's of the node map, not the robot's part
    ``nm`` (their places are ``nm.graph["elsewhere"]``, see `robot_component`); None if
    there is none.

    The way out of a pocket: the robot can end up in a small part of the node map (a gap it
    drove through closes as the map fills in, or odometry noise puts it behind furniture), and
    once the pocket has nothing left to see, no plan leads out. The track it came by is free, so
    it drives back along it. Only parts larger than the robot's count, where there are any
    (``nm.graph["elsewhere_size"]`` against ``nm``'s nodes): a pocket leads out to more of the
    map, and two pockets side by side do not send the robot from one to the other and back.

    >>> nm = nx.Graph()
    >>> nm.add_node("p", xy=(5.0, 0.0))
    >>> nm.graph["elsewhere"] = np.array([[0.0, 0.1]])
    >>> retrace([(0.0, 0.0), (1.0, 0.0), (4.0, 0.0), (5.0, 0.0)], nm)
    Leg(waypoints=((4.0, 0.0), (1.0, 0.0)), yaw=3.141592653589793)
    """
    elsewhere = nm.graph.get("elsewhere", np.zeros((0, 2)))
    if not len(elsewhere) or not len(track):
        return None
    # the parts to make for: those larger than the robot's, if any, else any other
    sizes = nm.graph.get("elsewhere_size")
    wanted = np.ones(len(elsewhere), dtype=bool)
    if sizes is not None and len(sizes) == len(elsewhere) and (sizes > nm.number_of_nodes()).any():
        wanted = sizes > nm.number_of_nodes()
    mine = np.array([xy for _, xy in nm.nodes(data="xy")], dtype=float).reshape(-1, 2)
    here = tuple(track[-1])
    back: list[tuple[float, float]] = []
    for x, y in reversed(track[:-1]):
        if (x, y) == (back[-1] if back else here):
            continue
        p = np.array([x, y])
        # loops of the track are left out (where it comes back within LOOP_GAP of a place already
        # on the way back, the way back goes on from there): a track that went back and forth, or
        # a retrace cut short at contact, does not make the next way back longer
        way = [here, *back][:-1]  # the places before the last one (a next place near that is a step)
        if way:
            near = np.flatnonzero(((np.asarray(way) - p) ** 2).sum(1) < LOOP_GAP ** 2)
            if near.size:
                del back[int(near[0]):]  # back to that place (index 0: where the robot stands)
                continue
        back.append((x, y))
        # where the node nearest the place is one of those parts'
        d_else = ((elsewhere - p) ** 2).sum(1)
        d_other = d_else[~wanted].min(initial=np.inf)
        if d_else[wanted].min() < min(((mine - p) ** 2).sum(1).min(), d_other):
            break
    else:
        return None
    (x0, y0), (x1, y1) = (back[-2] if len(back) > 1 else here), back[-1]
    return _leg(back, math.atan2(y1 - y0, x1 - x0))


def back_up(track, distance: float = BACK_UP, *, safe=None) -> Leg | None:
    """Back along the robot's own ``track`` ((x, y) places, the last one where it stands) for
    ``distance`` metres (or to its start), facing the way it goes; None if it has not moved.

    The way out of a tight spot after moves that went nowhere: the robot squeezed past
    something its map does not show well enough (a gap between two posts narrower than it, a
    table top the lidar passes under), every plan leads into it again, and the way it came is
    the one way it knows it can drive. With ``safe`` (``(grid, mask)``, the node map's
    ``graph["safe"]``) the way stops short of a cell of the grid that is not free, and where it
    would leave the mask after being in it (the robot fits there again, and plans from there).

    >>> back_up([(0.0, 0.0), (1.0, 0.0), (1.0, 0.2), (1.0, 0.3)], 0.4)
    Leg(waypoints=((1.0, 0.2), (1.0, 0.0), (0.9, 0.0)), yaw=3.141592653589793)
    >>> back_up([(1.0, 1.0)]) is None
    True
    """
    pts = [tuple(map(float, p)) for p in track]
    while len(pts) > 1 and pts[-2] == pts[-1]:
        pts.pop()
    if len(pts) < 2:
        return None
    here = np.asarray(pts[-1])
    way, left = [], float(distance)
    for p in reversed(pts[:-1]):
        a, b = (np.asarray(way[-1]) if way else here), np.asarray(p)
        step = float(np.hypot(*(b - a)))
        if step == 0.0:
            continue
        if step >= left:
            way.append(tuple(map(float, a + (b - a) * (left / step))))
            break
        way.append(p)
        left -= step
    if safe is not None:
        way = _within(here, way, *safe)
    if not way:
        return None
    (x0, y0), (x1, y1) = (way[-2] if len(way) > 1 else pts[-1]), way[-1]
    return _leg(way, math.atan2(y1 - y0, x1 - x0))


def _within(here: np.ndarray, way: list, grid, mask: np.ndarray) -> list:
    """``way`` (the places after ``here``) cut at its last point, checked every half cell, before
    a cell of ``grid`` that is not free or a step out of ``mask`` after being in it; [] if that
    leaves less than a cell."""
    line = np.vstack([here[None], np.asarray(way, dtype=float)])
    step = grid.resolution / 2
    free = grid.free()
    out: list = []
    last, was_in = here, False
    for a, b in zip(line[:-1], line[1:]):
        n = max(1, int(np.ceil(np.hypot(*(b - a)) / step)))
        for p in a + (b - a) * (np.arange(1, n + 1) / n)[:, None]:
            rc = grid.world_to_cell(p[None])
            r, c = rc[0]
            ok = bool(grid.contains(rc).all()) and bool(free[r, c])
            inside = ok and bool(mask[r, c])
            if not ok or (was_in and not inside):
                if not np.array_equal(last, out[-1] if out else here):
                    out.append(last)
                break
            was_in |= inside
            last = p
        else:
            out.append(b)
            continue
        break
    if not out or np.hypot(*(np.asarray(out[-1]) - here)) < grid.resolution:
        return []
    return [tuple(map(float, q)) for q in out]


def cross(nm: nx.Graph, here, grid, reach: float = 3.0, *, start_xy=None) -> tuple[Leg, Leg] | None:
    """From the robot's part ``nm`` to the nearest place of another part (see
    `robot_component`) that a node of it sees within ``reach`` metres along a straight
    line of free cells of ``grid``: to that node (by `route`, from ``start_xy``, the robot's
    actual place, if given), then straight on; None if there is none.

    A doorway the lidar saw through only from one side can leave the space beyond it a part of
    its own, joined to the robot's part by free cells too narrow for the node map's inflated
    obstacles. The straight line is the way through.

    >>> import chainsearch as cs
    >>> grid = cs.OccupancyGrid(np.zeros((20, 60), dtype=np.int8), 0.05)
    >>> nm = nx.Graph()
    >>> nm.add_node("p", xy=(0.5, 0.5))
    >>> nm.graph["elsewhere"] = np.array([[2.5, 0.5]])
    >>> cross(nm, "p", grid)
    (Leg(waypoints=((0.5, 0.5),), yaw=0.0), Leg(waypoints=((2.5, 0.5),), yaw=0.0))
    """
    elsewhere = nm.graph.get("elsewhere", np.zeros((0, 2)))
    if not len(elsewhere):
        return None
    names = list(nm.nodes)
    mine = np.array([nm.nodes[n]["xy"] for n in names], dtype=float).reshape(-1, 2)
    d = np.sqrt(((mine[:, None, :] - elsewhere[None]) ** 2).sum(-1))  # (mine, elsewhere)
    free = grid.free()
    for k in np.argsort(d, axis=None, kind="stable"):
        i, j = np.unravel_index(k, d.shape)
        if d[i, j] > reach:
            break
        steps = max(2, int(math.ceil(d[i, j] / grid.resolution)) + 1)
        if not grid.segment_in(free, mine[i], elsewhere[j], steps):
            continue
        x0, y0 = mine[i]
        x1, y1 = elsewhere[j]
        yaw = math.atan2(y1 - y0, x1 - x0)
        return route(nm, here, names[i], yaw, start_xy=start_xy), _leg([(float(x1), float(y1))], yaw)
    return None


def wander(nm: nx.Graph, here, looks, min_gap: float = 0.5, *, start_xy=None) -> Leg | None:
    """To the node of the robot's part ``nm`` farthest from every place a look was taken from
    (``looks``: (x, y, ...) poses), if one lies more than ``min_gap`` metres from all of them (by
    `route`, from ``start_xy``, the robot's actual place, if given); None otherwise.

    The way on when nothing is worth a move and there is no pocket to leave: a doorway the lidar
    has mapped only as a thin wedge from one place leaves no node beyond it, and turning in place
    scans it from that place again. Looks from the other places of the part can open it.

    >>> nm = nx.Graph([("p", "q"), ("q", "r")])
    >>> nx.set_node_attributes(nm, {"p": (0.0, 0.0), "q": (0.3, 0.0), "r": (0.6, 0.0)}, "xy")
    >>> wander(nm, "p", [(0.0, 0.0, 0.0)])
    Leg(waypoints=((0.3, 0.0), (0.6, 0.0)), yaw=0.0)
    >>> wander(nm, "p", [(0.0, 0.0, 0.0), (0.6, 0.0, 0.0)]) is None
    True
    """
    nodes = [n for n in nm.nodes if n != here]
    if not nodes or not len(looks):
        return None
    pts = np.array([pose[:2] for pose in looks], dtype=float)
    xy = np.array([nm.nodes[n]["xy"] for n in nodes], dtype=float)
    gap = np.sqrt(((xy[:, None, :] - pts[None]) ** 2).sum(-1).min(1))
    far = int(np.argmax(gap))
    if gap[far] <= min_gap:
        return None
    x0, y0 = nm.nodes[here]["xy"]
    return route(nm, here, nodes[far], math.atan2(xy[far, 1] - y0, xy[far, 0] - x0), start_xy=start_xy)


def awaiting_map(grid, xy) -> bool:
    """Whether the map around the robot at ``xy`` can still grow: its cell is not yet known, or
    the free cells it stands in touch unknown ones (a frontier it is in front of). A robot whose
    first frames come before SLAM has mapped anything, or has mapped only a small square around
    it, is waiting for a map, not boxed in; one in a closed pocket of free cells, or in a cell its
    own map says is occupied, is boxed in.

    >>> import numpy as np
    >>> from chainsearch.maps.grid import OccupancyGrid
    >>> data = np.full((40, 40), -1, dtype=np.int8)
    >>> awaiting_map(OccupancyGrid(data, 0.05), (1.0, 1.0))            # nothing mapped yet
    True
    >>> data[15:25, 15:25] = 0                                         # a small free square
    >>> awaiting_map(OccupancyGrid(data, 0.05), (1.0, 1.0))
    True
    >>> data[14, 14:26] = data[25, 14:26] = data[14:26, 14] = data[14:26, 25] = 100   # closed
    >>> awaiting_map(OccupancyGrid(data, 0.05), (1.0, 1.0))
    False
    """
    from scipy import ndimage

    r, c = (int(v) for v in grid.world_to_cell(np.asarray(xy, dtype=float)[None])[0])
    if not grid.contains(np.array([[r, c]]))[0]:
        return True
    if grid.unknown()[r, c]:
        return True
    free = grid.free()
    if not free[r, c]:
        return False
    labels, _ = ndimage.label(free)  # 4-connected: the robot's free region
    mine = labels == labels[r, c]
    return bool((ndimage.binary_dilation(mine, structure=np.ones((3, 3), bool)) & grid.unknown()).any())
