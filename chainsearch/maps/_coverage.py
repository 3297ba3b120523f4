"""The disks a node map stamps on a grid (inflation's kernel), the cells far from every node that
it covers with more nodes, and the nodes near a frontier: the compiled scans of ``build_node_map``."""

from __future__ import annotations

import math

import networkx as nx
import numba as nb
import numpy as np

from chainsearch._utils import polyline_length
from chainsearch.maps.grid import OccupancyGrid

__all__: list[str] = []


def _polyline_length(pts: np.ndarray) -> float:
    # np.sqrt((np.diff(pts, axis=0) ** 2).sum(axis=1)).sum(), to the bit, in one compiled pass
    return float(polyline_length(np.asarray(pts, dtype=np.float64)))


def _disk(radius: float, cell: float) -> tuple[np.ndarray, np.ndarray]:
    """The offsets ``(dr, dc)`` whose distance, ``sqrt(dr**2 + dc**2) * cell`` in float64 (the
    square root of the same integer as scipy's distance transform and a k-d tree take), is at
    most ``radius``."""
    reach = int(math.floor(radius / cell)) + 1
    dr, dc = np.mgrid[-reach:reach + 1, -reach:reach + 1]
    inside = np.sqrt((dr * dr + dc * dc).astype(np.float64)) * cell <= radius
    return dr[inside].astype(np.int64), dc[inside].astype(np.int64)


@nb.njit(cache=True)
def _stamp_at(shape, at, dr, dc):  # pragma: no cover - compiled
    """The cells of ``shape`` at an offset ``(dr[k], dc[k])`` from a cell of ``at`` (n, 2)."""
    H, W = shape
    out = np.zeros((H, W), dtype=np.bool_)
    for i in range(at.shape[0]):
        r, c = at[i, 0], at[i, 1]
        for k in range(dr.size):
            rr, cc = r + dr[k], c + dc[k]
            if 0 <= rr < H and 0 <= cc < W:
                out[rr, cc] = True
    return out


@nb.njit(cache=True)
def _nearest_square(cells, at):  # pragma: no cover - compiled
    """For each cell (m, 2): the smallest squared offset to a cell of ``at`` (n, 2)."""
    out = np.empty(cells.shape[0], dtype=np.int64)
    for i in range(cells.shape[0]):
        best = np.iinfo(np.int64).max
        for j in range(at.shape[0]):
            a = cells[i, 0] - at[j, 0]
            b = cells[i, 1] - at[j, 1]
            d = a * a + b * b
            if d < best:
                best = d
        out[i] = best
    return out


def _known_box(grid: OccupancyGrid, margin: int) -> tuple[int, int, int, int]:
    """``(row, col, height, width)`` of the known cells' bounding box grown by ``margin``."""
    known = grid.data >= 0
    rows, cols = np.flatnonzero(known.any(axis=1)), np.flatnonzero(known.any(axis=0))
    h, w = grid.shape
    r0, c0 = max(0, int(rows.min()) - margin), max(0, int(cols.min()) - margin)
    return r0, c0, min(h, int(rows.max()) + margin + 1) - r0, min(w, int(cols.max()) + margin + 1) - c0


def _far_from(mask: np.ndarray, seeds: np.ndarray, res: float, radius: float) -> tuple[np.ndarray, np.ndarray]:
    """The cells of ``mask`` farther than ``radius`` metres from every cell of ``seeds`` (n, 2),
    in raster order, and how far: what ``distance_transform_edt(~seeds) * res`` gives there, to
    the bit, from a disk stamped on each seed and the seeds' nearest squared offsets of the rest
    (a node map's seeds are its hundred-odd nodes, its cells far from them few)."""
    covered = _stamp_at(mask.shape, seeds, *_disk(radius, res))
    cells = np.argwhere(mask & ~covered)
    return cells, np.sqrt(_nearest_square(cells, seeds).astype(np.float64)) * res


def _ensure_coverage(grid: OccupancyGrid, nm: nx.Graph, mask: np.ndarray, radius: float, add_node) -> None:
    """Add waypoints until every cell of ``mask`` is within ``radius`` (straight line) of a node.

    The farthest cell is covered by splitting the edge whose skeleton passes nearest to it, when
    that point is within ``radius``; otherwise by a node on the cell itself, joined by a straight
    edge to the nearest node it can see through free space.
    """
    if not nm.number_of_nodes():
        return
    seeds = np.array([d["cell"] for _, d in nm.nodes(data=True)], dtype=np.int64).reshape(-1, 2)
    cells, dist = _far_from(mask, seeds, grid.resolution, radius)
    if not len(cells):
        return
    xy = grid.cell_to_world(cells)
    for _ in range(len(xy)):
        far = int(np.argmax(dist))
        if dist[far] <= radius:
            return
        target = xy[far]
        edges = list(nm.edges(data=True))
        pts = np.vstack([d["polyline"] for *_, d in edges]) if edges else np.zeros((0, 2))
        owner = np.repeat(np.arange(len(edges)), [len(d["polyline"]) for *_, d in edges])
        offset = np.concatenate([[0], np.cumsum([len(d["polyline"]) for *_, d in edges])])
        new = None
        if len(pts):
            j = int(np.argmin(((pts - target) ** 2).sum(axis=1)))
            e = int(owner[j])
            u, v, d = edges[e]
            k = j - int(offset[e])
            line = d["polyline"]
            if 0 < k < len(line) - 1 and np.sqrt(((line[k] - target) ** 2).sum()) <= radius:
                first = line if np.allclose(line[0], nm.nodes[u]["xy"]) else line[::-1]
                k = k if first is line else len(line) - 1 - k
                new = add_node(grid.world_to_cell([first[k]])[0], "waypoint")
                if new not in (u, v):
                    nm.remove_edge(u, v)
                    nm.add_edge(u, new, length=_polyline_length(first[: k + 1]), polyline=first[: k + 1])
                    nm.add_edge(new, v, length=_polyline_length(first[k:]), polyline=first[k:])
                else:
                    new = None
        if new is None:
            new = _spur(grid, nm, mask, cells[far], add_node)
        if new is None:
            dist[far] = 0.0  # nothing can reach it: give up on this cell
            continue
        dist = np.minimum(dist, np.sqrt(((xy - nm.nodes[new]["xy"]) ** 2).sum(axis=1)))


def _spur(grid: OccupancyGrid, nm: nx.Graph, mask: np.ndarray, cell, add_node):
    """A node on ``cell`` joined to the nearest node it sees through ``mask``; None if none."""
    target = grid.cell_to_world([cell])[0]
    names = list(nm.nodes)
    xy = np.array([nm.nodes[n]["xy"] for n in names])
    # nearest first; of nodes at the same distance the first one (numpy's default sort orders
    # ties by the CPU's SIMD network, so another machine would join another node)
    for i in np.argsort(((xy - target) ** 2).sum(axis=1), kind="stable"):
        start = xy[i]
        steps = max(2, int(np.ceil(np.linalg.norm(target - start) / (grid.resolution / 2))))
        if grid.segment_in(mask, start, target, steps):
            new = add_node(cell, "waypoint")
            if new == names[i]:
                return None
            seg = np.array([start, nm.nodes[new]["xy"]])
            nm.add_edge(names[i], new, length=_polyline_length(seg), polyline=seg)
            return new
    return None


def _mark_frontiers(grid: OccupancyGrid, nm: nx.Graph, distance: float, free_threshold: int) -> None:
    """Mark each node whose nearest frontier cell (a free cell with an unknown one among its
    eight neighbours) lies within ``distance`` metres, centre to centre."""
    nodes = list(nm.nodes(data=True))
    if not nodes:
        return
    for (_, d), f in zip(nodes, _frontier_near(grid, [d["cell"] for _, d in nodes], distance, free_threshold)):
        d["frontier"] = bool(f)


def _frontier_near(grid: OccupancyGrid, cells, distance: float, free_threshold: int) -> np.ndarray:
    """For each (row, col) of ``cells``: whether a frontier cell lies within ``distance`` metres."""
    cells = np.array(cells, dtype=np.int64).reshape(-1, 2)
    # a k-d tree's distance to the nearest frontier cell, times the resolution, against the
    # distance: the same square root of the same integer, so the same answer
    return _near_frontier(grid.free(free_threshold), grid.unknown(), cells, *_disk(distance, grid.resolution))


@nb.njit(cache=True)
def _near_frontier(free, unknown, cells, dr, dc):  # pragma: no cover - compiled
    """For each cell (n, 2): whether a frontier cell lies at one of the offsets ``(dr, dc)``."""
    H, W = free.shape
    out = np.zeros(cells.shape[0], dtype=np.bool_)
    for i in range(cells.shape[0]):
        for k in range(dr.size):
            r, c = cells[i, 0] + dr[k], cells[i, 1] + dc[k]
            if r < 0 or r >= H or c < 0 or c >= W or not free[r, c]:
                continue
            hit = False
            for rr in range(max(r - 1, 0), min(r + 2, H)):
                for cc in range(max(c - 1, 0), min(c + 2, W)):
                    if unknown[rr, cc]:
                        hit = True
            if hit:
                out[i] = True
                break
    return out
