"""Skeleton node maps: the paper's search-space reduction (section 3).

1. Inflate the occupied cells by the robot's radius (the cells of ``skimage.morphology.isotropic_dilation``);
   what is left of the known free space is where the robot's centre can be.
2. Skeletonize that space (Lee's thinning, pixel for pixel ``skimage.morphology.skeletonize``'s
   ``method="lee"``, in a 2-D form some seven times faster): thinning keeps its topology, so it is
   never split and its loops stay loops.
3. Trace the skeleton into a graph with skan, merge the clusters of junction pixels that skan keeps
   as several nodes, prune spurs shorter than ``min_spur`` (repeatedly, as pruning can expose new
   spurs), and dissolve the degree-2 nodes left behind.
4. Keep end points and branch points as nodes, and add waypoints along every edge longer than
   ``waypoint_spacing``, evenly spaced along the skeleton.

Nodes are keyed by their position (``"x_mm:y_mm"`` in the map frame), so rebuilding the map as the
grid grows keeps the identity of every node that did not move.
"""

from __future__ import annotations

import math

import networkx as nx
import numba as nb
import numpy as np

from chainsearch.exceptions import MapError
from chainsearch.maps._coverage import (_disk, _ensure_coverage, _frontier_near, _known_box, _mark_frontiers,
                                        _polyline_length, _stamp_at)
from chainsearch.maps._multigraph import Multigraph
from chainsearch.maps._thin import thin_lee
from chainsearch.maps.grid import OccupancyGrid

__all__ = ["build_node_map", "node_id", "safe_space", "inflate", "skeleton_paths", "WAYPOINT_SPACING"]

#: Metres between waypoints along a node map's edges in the searches (the paper's node maps; a viewpoint
#: every 1.5 m of corridor).
WAYPOINT_SPACING = 1.5


def node_id(xy) -> str:
    """The stable key of a node at ``xy`` (metres): its position in millimetres, ``"x:y"``.

    A node that does not move keeps its key when the map grows and the node map is rebuilt.

    Parameters
    ----------
    xy : sequence of float
        The node's position in metres in the map frame.

    Returns
    -------
    str
        ``"<x mm>:<y mm>"``, rounded to the millimetre.

    Examples
    --------
    >>> node_id((1.2345, -0.5))
    '1234:-500'
    """
    return f"{int(round(xy[0] * 1000))}:{int(round(xy[1] * 1000))}"


def safe_space(grid: OccupancyGrid, robot_radius: float, *, free_threshold: int = 25, occupied_threshold: int = 65) -> np.ndarray:
    """Cells where the robot's centre may be: known free, farther than ``robot_radius`` from any
    occupied cell.

    Parameters
    ----------
    grid : OccupancyGrid
        The map.
    robot_radius : float
        Metres; occupied cells are inflated by it (unknown cells are not safe either).
    free_threshold, occupied_threshold : int
        Occupancy values at or below which a cell is free, at or above which it is occupied.

    Returns
    -------
    ndarray of bool
        The grid's shape, True where the robot fits.

    Raises
    ------
    MapError
        If ``robot_radius`` is negative or not finite.

    Examples
    --------
    >>> import numpy as np
    >>> import chainsearch as cs
    >>> from chainsearch.maps import safe_space
    >>> d = np.zeros((20, 20), dtype=np.int8)
    >>> d[:, 10] = 100                                   # a wall down the middle
    >>> grid = cs.OccupancyGrid(d, 0.05, (0.0, 0.0, 0.0))
    >>> safe = safe_space(grid, 0.2)
    >>> bool(safe[10, 2]), bool(safe[10, 8])             # 0.4 m and 0.1 m from the wall
    (True, False)
    """
    if isinstance(robot_radius, bool) or not isinstance(robot_radius, (int, float, np.floating, np.integer)) \
            or not np.isfinite(robot_radius) or robot_radius < 0:
        raise MapError(f"robot_radius: expected a finite number of metres >= 0, got {robot_radius!r}")
    occupied = grid.occupied(occupied_threshold)
    radius = robot_radius / grid.resolution
    inflated = inflate(occupied, radius) if radius > 0 and occupied.any() else occupied
    return grid.free(free_threshold) & ~inflated


def inflate(image: np.ndarray, radius: float) -> np.ndarray:
    """The cells within ``radius`` cells (Euclidean, centre to centre) of a True cell of
    ``image``: ``skimage.morphology.isotropic_dilation(image, radius)``, the same cells.

    scikit-image takes a distance transform of the whole image and compares it with the radius;
    a map's occupied cells are few (walls, furniture), so this stamps the disk of offsets whose
    distance (the same square root of the same integer) is within the radius on each of them.

    Parameters
    ----------
    image : (H, W) ndarray of bool
    radius : float
        Cells; at least 0.

    Returns
    -------
    ndarray of bool
        The image's shape.

    Examples
    --------
    >>> import numpy as np
    >>> from skimage.morphology import isotropic_dilation
    >>> img = np.zeros((9, 9), dtype=bool)
    >>> img[4, 4] = img[0, 8] = True
    >>> bool((inflate(img, 2.5) == isotropic_dilation(img, 2.5)).all()), int(inflate(img, 1.0).sum())
    (True, 8)
    """
    image = np.asarray(image, dtype=bool)
    if image.ndim != 2:
        raise MapError(f"inflate: expected a 2-D image, got {image.ndim} dimensions")
    if not (radius >= 0 and math.isfinite(radius)):
        raise MapError(f"inflate: radius: expected a finite number of cells >= 0, got {radius!r}")
    return _stamp_at(image.shape, np.argwhere(image), *_disk(radius, 1.0))


def skeleton_paths(skel: np.ndarray):
    """skan's paths through a skeleton image, as ``skan.Skeleton(skel)`` traces them.

    The same pixel graph (``skan.csr.pixel_graph``), the same junction clusters replaced by their
    minimum spanning tree and the same paths (``skan.csr.PathGraph.from_graph``): what
    ``Skeleton`` does, with its junction step (a Python loop over every pixel that is not a
    junction) done by array operations on the same matrix.

    Parameters
    ----------
    skel : (H, W) ndarray of bool
        The skeleton (any binary image: every True pixel is a node, linked to its 8 neighbours).

    Returns
    -------
    paths : scipy.sparse.csr_matrix
        Row ``i`` lists path ``i``'s pixels in order (``Skeleton.paths``).
    coordinates : (N, 2) ndarray of int
        Each pixel's ``(row, col)`` (``Skeleton.coordinates``).

    Examples
    --------
    >>> import numpy as np
    >>> from skan import Skeleton
    >>> skel = np.zeros((7, 7), dtype=bool)
    >>> skel[3, :] = skel[:, 3] = True                  # a cross: four paths from its centre
    >>> paths, coords = skeleton_paths(skel)
    >>> sk = Skeleton(skel)
    >>> paths.shape[0], bool((paths != sk.paths).nnz == 0), bool((coords == sk.coordinates).all())
    (4, True, True)
    """
    from scipy.sparse import csgraph
    from skan.csr import PathGraph, pixel_graph

    skel = np.asarray(skel, dtype=bool)
    graph, pixels = pixel_graph(skel, mask=skel, connectivity=skel.ndim, spacing=np.ones(skel.ndim))
    # skan's _mst_junctions: the edges between junction pixels (degree > 2) are cut to their
    # minimum spanning tree; the same matrices, without a loop per pixel
    degree = np.diff(graph.indptr)
    junction = degree >= 3
    among = graph.copy()
    rows = np.repeat(np.arange(graph.shape[0]), degree)
    among.data = np.where(junction[rows] & junction[among.indices], among.data, 0.0)
    among.eliminate_zeros()
    among.sort_indices()
    mst = csgraph.minimum_spanning_tree(among)
    adj = graph - (among - (mst + mst.T))
    coords = np.transpose(np.unravel_index(pixels, skel.shape))
    return PathGraph.from_graph(adj=adj, node_coordinates=coords).paths, coords


def _trace(skel: np.ndarray) -> tuple[Multigraph, dict]:
    """skan's branches as a multigraph on pixel nodes; returns it and each node's pixel."""
    paths, coords = skeleton_paths(skel)
    coords = coords.astype(np.int64)
    # every path's pixels in one array, then each path a slice of it
    along = coords[paths.indices].astype(np.float64)
    ptr, ids = paths.indptr.tolist(), paths.indices.tolist()
    cells = coords.tolist()
    g = Multigraph()
    pix = {}
    for i in range(paths.shape[0]):
        a, b = ptr[i], ptr[i + 1]
        pts = along[a:b]
        u, v = ids[a], ids[b - 1]
        pix[u], pix[v] = tuple(cells[u]), tuple(cells[v])
        g.add_edge(u, v, pts=pts, length=_polyline_length(pts))
    return g, pix


def _at(point, px) -> bool:
    """``np.array_equal(point, px)`` for one (2,) point and a pixel's (row, col)."""
    return point[0] == px[0] and point[1] == px[1]


@nb.njit(cache=True)
def _cumulative(pts):  # pragma: no cover - compiled
    """``np.concatenate([[0.0], np.cumsum(np.sqrt((np.diff(pts, axis=0) ** 2).sum(axis=1)))])``,
    the same additions in the same order (a running sum from the first segment)."""
    out = np.empty(pts.shape[0])
    out[0] = 0.0
    total = 0.0
    for i in range(1, pts.shape[0]):
        a = pts[i, 0] - pts[i - 1, 0]
        b = pts[i, 1] - pts[i - 1, 1]
        total += np.sqrt(a * a + b * b)
        out[i] = total
    return out


def _lasting(g: Multigraph, pix: dict, grid: OccupancyGrid, distance: float, free_threshold: int) -> dict:
    """How lasting each node of the traced skeleton is, as an end to count waypoints from: 2 for
    one away from every frontier (a frontier tip moves as the map grows there), plus 1 for a
    branch point (an end point is a dead end, which a new opening can extend)."""
    nodes = list(g.nodes)
    near = _frontier_near(grid, [(int(round(pix[n][0])), int(round(pix[n][1]))) for n in nodes], distance,
                          free_threshold)
    return {n: 2 * (not f) + (g.degree(n) >= 3) for n, f in zip(nodes, near)}


def _anchored(length: float, spacing: float, anchor: str) -> np.ndarray:
    """Arc lengths (from the start, increasing) of an anchored edge's waypoints.

    From one end: whole multiples of ``spacing``, none closer than a quarter spacing to the
    other end. From both: whole multiples from each end up to the middle, and one at the middle
    when the gap left there is over 1.5 spacings.
    """
    if anchor != "both":
        k = np.arange(1, math.floor((length - spacing / 4) / spacing + 1e-9) + 1) * spacing
        return k if anchor == "start" else (length - k)[::-1]
    m = max(0, math.floor((length - spacing / 2) / (2 * spacing) + 1e-9))
    k = np.arange(1, m + 1) * spacing
    middle = [length / 2] if length - 2 * m * spacing > 1.5 * spacing else []
    return np.concatenate([k, middle, (length - k)[::-1]])


def _merge_junctions(g: Multigraph, pix: dict, max_gap: float) -> None:
    """Contract edges of at most ``max_gap`` pixels between junction pixels into one node."""
    short = [(d["length"], u, v, k) for u, v, k, d in g.edges(keys=True, data=True) if u != v and d["length"] <= max_gap]
    alias: dict = {}

    def find(n):
        while n in alias:
            n = alias[n]
        return n

    for _, u0, v0, k in sorted(short, key=lambda t: t[0]):
        u, v = find(u0), find(v0)
        if u == v or not g.has_edge(u0, v0, k) or g.degree(u) < 3 or g.degree(v) < 3:
            continue
        g.remove_edge(u0, v0, k)
        alias[v] = u
        # move v's edges to u; extend their polylines to u's pixel
        for _, w, kk, d in list(g.edges(v, keys=True, data=True)):
            pts = d["pts"]
            pts = pts if _at(pts[0], pix[v]) else pts[::-1]
            pts = np.vstack([np.asarray(pix[u], dtype=np.float64)[None], pts])
            g.remove_edge(v, w, kk)
            g.add_edge(u, u if w == v else w, pts=pts, length=_polyline_length(pts))
        g.remove_node(v)


def _dissolve(g: Multigraph, pix: dict, node) -> bool:
    """Join the two edges of a degree-2 node into one; False if it sits on a bare loop."""
    edges = list(g.edges(node, keys=True, data=True))
    if len(edges) != 2:
        return False
    (_, a, ka, da), (_, b, kb, db) = edges
    if a == node or b == node:
        return False  # a self-loop: keep the node so the loop has a vertex
    pa = da["pts"] if _at(da["pts"][-1], pix[node]) else da["pts"][::-1]  # ends at node
    pb = db["pts"] if _at(db["pts"][0], pix[node]) else db["pts"][::-1]  # starts at node
    pts = np.vstack([pa, pb[1:]])
    g.remove_node(node)
    g.add_edge(a, b, pts=pts, length=_polyline_length(pts))
    return True


def _prune_spurs(g: Multigraph, pix: dict, min_len: float) -> None:
    changed = True
    while changed:
        changed = False
        for u, v, k, d in list(g.edges(keys=True, data=True)):
            if not g.has_edge(u, v, k):
                continue
            if u == v:  # small loops left by merged junctions are noise, as spurs are
                if d["length"] < min_len and g.degree(u) > 2:
                    g.remove_edge(u, v, k)
                    changed = True
                continue
            du, dv = g.degree(u), g.degree(v)
            leaf = v if dv == 1 and du >= 3 else u if du == 1 and dv >= 3 else None
            if leaf is not None and d["length"] < min_len:
                other = u if leaf == v else v
                g.remove_edge(u, v, k)
                g.remove_node(leaf)
                if g.degree(other) == 2:
                    _dissolve(g, pix, other)
                changed = True
        for n in [n for n in list(g.nodes) if g.has_node(n) and g.degree(n) == 2]:
            changed |= _dissolve(g, pix, n)


def build_node_map(
    grid: OccupancyGrid,
    *,
    robot_radius: float,
    waypoint_spacing: float,
    min_spur: float | None = None,
    min_region_area: float = 0.2,
    frontier_distance: float = 1.0,
    coverage_radius: float | None = 2.0,
    method: str = "lee",
    free_threshold: int = 25,
    occupied_threshold: int = 65,
    waypoints: str = "even",
) -> nx.Graph:
    """The node map of an occupancy grid: key positions and the connections between them.

    Parameters
    ----------
    grid : OccupancyGrid
    robot_radius : float
        Metres; obstacles are inflated by this much.
    waypoint_spacing : float
        Metres; edges longer than this get evenly spaced waypoints at most this far apart.
    min_spur : float, optional
        Metres; end branches shorter than this are pruned (default ``2 * robot_radius``, at least
        two cells).
    min_region_area : float
        Square metres; free regions smaller than this (after inflation) are ignored.
    frontier_distance : float
        Metres; a node is a frontier node when a free cell bordering unknown space lies this close.
    coverage_radius : float or None
        Metres; while some reachable cell lies farther than this from every node, a waypoint is
        added on the skeleton point nearest to the farthest such cell (None: no such waypoints).
    method : {'lee', 'zhang'}
        scikit-image's skeletonization method.
    free_threshold, occupied_threshold : int
        Cells below ``free_threshold`` percent are free, at or above ``occupied_threshold`` occupied.
    waypoints : {'even', 'anchored'}
        Where an edge's waypoints go. ``"even"``: spaced evenly along it, at most
        ``waypoint_spacing`` apart. ``"anchored"``: at whole multiples of ``waypoint_spacing``
        along the skeleton from the edge's more lasting end (one away from every frontier before
        one near a frontier, then a branch point before an end point), or from both ends up to
        the middle when they are alike, so that a waypoint stays where it is (and keeps its key)
        when the far end of its edge moves, as it does when the map grows at a frontier; pieces
        are then up to 1.5 spacings long. Loops and parallel edges are spaced evenly either way.

    Returns
    -------
    networkx.Graph
        Nodes keyed by [`node_id`][chainsearch.maps.node_id], with ``xy`` (metres, map frame), ``kind`` (``"end"``,
        ``"branch"`` or ``"waypoint"``), ``frontier`` (bool), ``cell`` (row, col) and ``region``
        (index of the free region, largest first). Edges carry ``length`` (metres along the
        skeleton) and ``polyline`` ((k, 2) metres). ``graph.graph`` holds the inputs.

    Raises
    ------
    MapError
        On non-positive sizes, a grid with no free space wide enough for the robot, or an unknown
        method.

    Examples
    --------
    >>> data = np.full((20, 60), 100, dtype=np.int8)
    >>> data[5:15, 2:58] = 0                       # a 2.8 m x 0.5 m corridor at 5 cm cells
    >>> nm = build_node_map(OccupancyGrid(data, 0.05), robot_radius=0.1, waypoint_spacing=1.0)
    >>> sorted(k for _, k in nm.nodes(data="kind"))
    ['end', 'end', 'waypoint', 'waypoint']
    """
    from skimage.measure import label
    from skimage.morphology import skeletonize

    if not isinstance(grid, OccupancyGrid):
        raise MapError(f"build_node_map: expected an OccupancyGrid, got {type(grid).__name__}")
    if not (robot_radius >= 0 and math.isfinite(robot_radius)):
        raise MapError(f"robot_radius: expected metres >= 0, got {robot_radius!r}")
    if not (waypoint_spacing > 0 and math.isfinite(waypoint_spacing)):
        raise MapError(f"waypoint_spacing: expected metres > 0, got {waypoint_spacing!r}")
    if coverage_radius is not None and not (coverage_radius >= 0 and math.isfinite(coverage_radius)):
        raise MapError(f"coverage_radius: expected metres >= 0 or None, got {coverage_radius!r}")
    if method not in ("lee", "zhang"):
        raise MapError(f'method: expected "lee" or "zhang", got {method!r}')
    if waypoints not in ("even", "anchored"):
        raise MapError(f'waypoints: expected "even" or "anchored", got {waypoints!r}')
    res = grid.resolution
    if not grid.free(free_threshold).any():
        raise MapError("build_node_map: the grid has no free cell (all occupied or unknown)")
    # Work on the bounding box of the known cells only (SLAM maps are mostly unknown).
    r0, c0, h, w = _known_box(grid, margin=int(math.ceil(max(robot_radius, frontier_distance) / res)) + 2)
    grid = grid.crop(r0, c0, h, w)
    safe = safe_space(grid, robot_radius, free_threshold=free_threshold, occupied_threshold=occupied_threshold)
    regions = label(safe, connectivity=2)
    areas = np.bincount(regions.ravel())[1:] * res * res
    keep = np.flatnonzero(areas >= min_region_area) + 1
    if keep.size == 0:
        raise MapError(
            f"build_node_map: no free region of at least {min_region_area} m^2 is left after inflating "
            f"obstacles by robot_radius={robot_radius} m (the largest is {areas.max(initial=0):.2f} m^2)"
        )
    rank = {int(r): i for i, r in enumerate(keep[np.argsort(-areas[keep - 1], kind="stable")])}
    mask = np.isin(regions, keep)
    # thinning only ever removes mask pixels and looks at their 3x3 neighbours, so the mask's own
    # bounding box (with a margin of background) gives the same skeleton, sooner
    rr, cc = np.nonzero(mask)
    box = (slice(max(0, int(rr.min()) - 2), int(rr.max()) + 3), slice(max(0, int(cc.min()) - 2), int(cc.max()) + 3))
    skel = np.zeros(mask.shape, dtype=bool)
    # Lee's thinning is scikit-image's, pixel for pixel, without its 3-D machinery (maps/_thin.py)
    skel[box] = thin_lee(mask[box]) if method == "lee" else skeletonize(mask[box], method=method)
    min_spur_px = max(2.0, (2 * robot_radius if min_spur is None else min_spur) / res)

    g, pix = _trace(skel)
    _merge_junctions(g, pix, max_gap=2.5)
    _prune_spurs(g, pix, min_spur_px)
    out = nx.Graph(robot_radius=robot_radius, waypoint_spacing=waypoint_spacing, resolution=res)
    ox, oy, yaw = (float(v) for v in grid.origin)

    def add_node(px, kind):
        px = (int(round(px[0])), int(round(px[1])))
        if not mask[px]:  # a merged junction may sit a pixel off the skeleton: snap to it
            rr, cc = np.nonzero(skel[max(0, px[0] - 3): px[0] + 4, max(0, px[1] - 3): px[1] + 4])
            if rr.size:
                j = int(np.argmin((rr - 3) ** 2 + (cc - 3) ** 2))
                px = (max(0, px[0] - 3) + int(rr[j]), max(0, px[1] - 3) + int(cc[j]))
        # grid.cell_to_world's arithmetic on one cell, without its arrays (once per node)
        xy = grid.cell_to_world([px])[0] if yaw else ((px[1] + 0.5) * res + ox, (px[0] + 0.5) * res + oy)
        key = node_id(xy)
        if key not in out:
            out.add_node(key, xy=(float(xy[0]), float(xy[1])), kind=kind, cell=px, region=rank[int(regions[px])])
        return key

    keys = {}
    for n in g.nodes:
        deg = g.degree(n)
        keys[n] = add_node(pix[n], "end" if deg <= 1 else "branch" if deg >= 3 else "waypoint")
    spacing_px = waypoint_spacing / res
    if waypoints == "anchored":
        lasting = _lasting(g, pix, grid, frontier_distance, free_threshold)
    for u, v, k, d in g.edges(keys=True, data=True):
        pts = d["pts"] if _at(d["pts"][0], pix[u]) else d["pts"][::-1]
        length = d["length"]
        parallel = g.number_of_edges(u, v) > 1
        pieces = max(1, math.ceil(length / spacing_px - 1e-9))
        if u == v:
            pieces = max(pieces, 3)  # a loop needs two waypoints to be a simple cycle
        elif parallel:
            pieces = max(pieces, 2)
        cum = _cumulative(pts)
        if waypoints == "anchored" and u != v and not parallel:
            lu, lv = lasting[u], lasting[v]
            at = _anchored(length, spacing_px, "both" if lu == lv else "start" if lu > lv else "end")
        else:
            at = length * np.arange(1, pieces) / pieces
        cuts = [0, *np.searchsorted(cum, at).tolist(), len(pts) - 1]
        # the edge's points in metres once (without a rotation, point by point what converting
        # each piece gives; with one, the product is taken piece by piece as it always was)
        whole = None if yaw else grid.cell_to_world(pts)
        prev = keys[u]
        for a, b in zip(cuts[:-1], cuts[1:]):
            end = keys[v] if b == cuts[-1] else add_node(pts[b], "waypoint")
            if end != prev:
                world = grid.cell_to_world(pts[a : b + 1]) if yaw else whole[a : b + 1].copy()
                if out.has_edge(prev, end):
                    if out.edges[prev, end]["length"] <= _polyline_length(world):
                        prev = end
                        continue
                out.add_edge(prev, end, length=_polyline_length(world), polyline=world)
            prev = end
    # a region whose skeleton is a single pixel (skan traces no path there) still gets a node
    for r in keep:
        if not any(d["region"] == rank[int(r)] for _, d in out.nodes(data=True)):
            rr, cc = np.nonzero(skel & (regions == r))
            if rr.size == 0:
                rr, cc = np.nonzero(regions == r)
            add_node((int(rr[len(rr) // 2]), int(cc[len(cc) // 2])), "end")
    if coverage_radius is not None:
        _ensure_coverage(grid, out, mask, coverage_radius, add_node)
    _mark_frontiers(grid, out, frontier_distance, free_threshold)
    for _, d in out.nodes(data=True):  # cells of the whole grid, not of the cropped box
        d["cell"] = (d["cell"][0] + r0, d["cell"][1] + c0)
    # where the robot's centre may be (on the cropped box): what a route is checked against
    out.graph["safe"] = (grid, safe)
    return out
