"""Viewpoints on a node map: poses, the links the model and the planner need, and travel times."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import networkx as nx
import numpy as np

from chainsearch.exceptions import MapError
from chainsearch.maps.grid import OccupancyGrid

#: Viewpoints per node: the paper's one every 45 degrees.
HEADINGS = 8


def viewpoint_id(node: str, k: int) -> str:
    """The id of the ``k``-th heading's viewpoint of ``node``: ``"<node>#<k>"``.

    Parameters
    ----------
    node : str
        A node map's node id ([`node_id`][chainsearch.maps.node_id]).
    k : int
        The heading's index, 0 facing along +x, counting anticlockwise.

    Returns
    -------
    str
        The one form every part of the package names viewpoints by.

    Examples
    --------
    >>> viewpoint_id("1250:-300", 3)
    '1250:-300#3'
    """
    return f"{node}#{int(k)}"


def heading_index(yaw: float, *, n: int = HEADINGS) -> int:
    """The index of the heading nearest to ``yaw`` (radians) among ``n`` evenly spaced ones.

    Parameters
    ----------
    yaw : float
        A heading in radians.
    n : int
        Headings per node.

    Returns
    -------
    int
        In ``0 .. n - 1``.

    Examples
    --------
    >>> import math
    >>> heading_index(math.radians(100)), heading_index(-0.1)
    (2, 0)
    """
    return int(round(yaw / (2 * math.pi / n))) % n

__all__ = ["Viewpoints", "viewpoints", "room_segments", "LINK_KINDS", "PASSAGE_WIDTH"]

#: The kinds of link ``Viewpoints.link_kinds`` tells apart: two headings of one node; two
#: viewpoints of connected nodes in one room of ``room_segments``; and two in different ones
#: (the connection passes a door or a narrow passage).
LINK_KINDS = ("heading", "open", "door")

#: Metres: free space narrower than this separates rooms (``room_segments``). Interior doors
#: are 0.7 to 1 m wide; the 0.05 m over 1 m is a grid cell of rounding at their frames.
PASSAGE_WIDTH = 1.05


def room_segments(grid, *, passage_width: float = PASSAGE_WIDTH, min_area: float = 0.5) -> np.ndarray:
    """Split a grid's free space into rooms at its doors and narrow passages.

    The morphological room segmentation (Bormann et al., "Room segmentation: survey,
    implementation, and analysis", ICRA 2016): the free space is eroded until passages narrower
    than ``passage_width`` close (the cells farther than half of it from every occupied cell);
    each connected piece of at least ``min_area`` is a room's core, and every free cell joins
    the core it reaches first uphill along the distance to the obstacles (a watershed). Unknown
    cells count as free (a frontier is not a wall).

    Parameters
    ----------
    grid : OccupancyGrid
    passage_width : float
        Metres.
    min_area : float
        Square metres; smaller cores (the space between two pieces of furniture) join a
        neighbour.

    Returns
    -------
    ndarray of int, the grid's shape
        A room number per cell (1, 2, ...), 0 for occupied cells and free space no core reaches.

    Raises
    ------
    MapError
        For something other than an OccupancyGrid, a passage width that is not a positive number
        of metres, or a negative area.

    Examples
    --------
    >>> import numpy as np
    >>> import chainsearch as cs
    >>> d = np.full((60, 140), 100, dtype=np.int8)
    >>> d[5:55, 5:65] = 0; d[5:55, 75:135] = 0   # two 3 m x 2.5 m rooms ...
    >>> d[25:41, 65:75] = 0                       # ... joined by a door 0.8 m wide
    >>> seg = room_segments(cs.OccupancyGrid(d, 0.05))
    >>> int(seg[30, 30]), int(seg[30, 100]), int(seg[0, 0])
    (1, 2, 0)
    """
    from scipy.ndimage import distance_transform_edt, label
    from skimage.segmentation import watershed

    if not isinstance(grid, OccupancyGrid):
        raise MapError(f"room_segments: expected an OccupancyGrid, got {type(grid).__name__}")
    if not (passage_width > 0 and math.isfinite(passage_width)):
        raise MapError(f"passage_width: expected metres > 0, got {passage_width!r}")
    if not (min_area >= 0 and math.isfinite(min_area)):
        raise MapError(f"min_area: expected square metres >= 0, got {min_area!r}")
    free = ~grid.occupied()
    clear = distance_transform_edt(free) * grid.resolution
    cores, _ = label(clear > passage_width / 2)
    big = np.bincount(cores.ravel()) * grid.resolution**2 >= min_area
    big[0] = False
    cores[~big[cores]] = 0
    _, cores = np.unique(cores, return_inverse=True)  # numbered 1, 2, ... in raster order
    cores = cores.reshape(free.shape) if big.any() else np.zeros(free.shape, dtype=np.int64)
    return watershed(-clear, cores, mask=free).astype(np.int64)


@dataclass(frozen=True)
class Viewpoints:
    """``n`` viewpoints per node of a node map, one every ``2 pi / n`` radians ([`viewpoints`][chainsearch.viewpoints]
    makes them).

    Parameters
    ----------
    ids : tuple of str
        ``"<node>#<k>"`` for the k-th heading of a node.
    nodes : tuple of str
        The node of each viewpoint.
    poses : (N, 3) ndarray
        ``x, y, yaw`` (metres, radians) in the map frame.
    per_node : int
        Headings per node.
    node_map : networkx.Graph
        The node map they stand on.

    Examples
    --------
    >>> import numpy as np
    >>> import chainsearch as cs
    >>> d = np.full((40, 80), 100, dtype=np.int8)
    >>> d[5:35, 5:75] = 0
    >>> grid = cs.OccupancyGrid(d, 0.05, (0.0, 0.0, 0.0))
    >>> vp = cs.viewpoints(cs.build_node_map(grid, robot_radius=0.2, waypoint_spacing=1.0), n=4)
    >>> len(vp), vp.ids[:2], vp.per_node
    (16, ('975:1025#0', '975:1025#1'), 4)
    """

    ids: tuple[str, ...]
    nodes: tuple[str, ...]
    poses: np.ndarray
    per_node: int
    node_map: nx.Graph = field(repr=False)

    def __len__(self) -> int:
        return len(self.ids)

    @property
    def index(self) -> dict[str, int]:
        return {v: i for i, v in enumerate(self.ids)}

    def links(self, mode: str = "all") -> list[tuple[int, int]]:
        """Pairs of viewpoints (i < j) whose room categories the model ties together.

        ``"all"``: every two viewpoints of one node, and every viewpoint of a node with every
        viewpoint of a connected node (the paper's structure). ``"aligned"``: neighbouring
        headings of one node, and viewpoints of connected nodes whose headings differ by at most
        one step (they look at much the same part of the house); about a third of the links.
        """
        if mode not in ("all", "aligned"):
            raise MapError(f'links mode: expected "all" or "aligned", got {mode!r}')
        n = self.per_node
        first: dict[str, int] = {}
        for i, node in enumerate(self.nodes):
            first.setdefault(node, i)
        a, b = np.triu_indices(n, 1)  # headings of one node
        if mode == "aligned":
            keep = np.isin(b - a, (1, n - 1))
            a, b = a[keep], b[keep]
        bases = np.fromiter(first.values(), dtype=np.int64, count=len(first))
        same_i, same_j = (bases[:, None] + a).ravel(), (bases[:, None] + b).ravel()
        ha, hb = np.divmod(np.arange(n * n), n)  # headings of connected nodes
        if mode == "aligned":
            keep = np.minimum((ha - hb) % n, (hb - ha) % n) <= 1
            ha, hb = ha[keep], hb[keep]
        ends = np.array([(first[u], first[v]) for u, v in self.node_map.edges], dtype=np.int64).reshape(-1, 2)
        i = (ends[:, :1] + ha).ravel()
        j = (ends[:, 1:] + hb).ravel()
        lo = np.concatenate([same_i, np.minimum(i, j)])
        hi = np.concatenate([same_j, np.maximum(i, j)])
        codes = np.unique(lo * max(len(self.ids), 1) + hi)  # sorted, without repeats
        lo, hi = np.divmod(codes, max(len(self.ids), 1))
        return list(zip(lo.tolist(), hi.tolist()))

    def link_kinds(self, grid, mode: str = "all", *, passage_width: float = PASSAGE_WIDTH) -> np.ndarray:
        """The kind of each link of [`links`][chainsearch.maps.Viewpoints.links] (same ``mode``), one of `LINK_KINDS`.

        ``"heading"`` for two headings of one node; for viewpoints of connected nodes, ``"door"``
        when the two nodes stand in different rooms of [`room_segments`][chainsearch.maps.room_segments] (the connection
        passes a door or a passage narrower than ``passage_width``), else ``"open"``.

        Parameters
        ----------
        grid : OccupancyGrid
            The grid the node map was built from.
        mode : {"all", "aligned"}
        passage_width : float
            Metres.

        Returns
        -------
        ndarray of str, shape (len(links(mode)),)

        Raises
        ------
        MapError
            For an unknown ``mode`` or a bad ``passage_width``.

        Examples
        --------
        >>> import numpy as np
        >>> import chainsearch as cs
        >>> d = np.full((60, 140), 100, dtype=np.int8)
        >>> d[5:55, 5:65] = 0; d[5:55, 75:135] = 0   # two 3 m x 2.5 m rooms ...
        >>> d[25:41, 65:75] = 0                       # ... joined by a door 0.8 m wide
        >>> grid = cs.OccupancyGrid(d, 0.05)
        >>> vp = cs.viewpoints(cs.build_node_map(grid, robot_radius=0.2, waypoint_spacing=1.0), n=4)
        >>> kinds = vp.link_kinds(grid, "aligned")
        >>> sorted(set(kinds.tolist())), int((kinds == "door").sum())  # one connection, 4 x 3 headings
        (['door', 'heading', 'open'], 12)
        """
        pairs = np.asarray(self.links(mode), dtype=np.int64).reshape(-1, 2)
        seg = room_segments(grid, passage_width=passage_width)
        nodes = list(dict.fromkeys(self.nodes))
        cells = np.array([self.node_map.nodes[n]["cell"] for n in nodes], dtype=np.int64).reshape(-1, 2)
        inside = grid.contains(cells)
        room = np.zeros(len(nodes), dtype=np.int64)
        room[inside] = seg[cells[inside, 0], cells[inside, 1]]
        at = {n: i for i, n in enumerate(nodes)}
        which = np.array([at[n] for n in self.nodes], dtype=np.int64)
        ra, rb = room[which[pairs[:, 0]]], room[which[pairs[:, 1]]]
        same_node = which[pairs[:, 0]] == which[pairs[:, 1]]
        kinds = np.where(same_node, "heading", np.where((ra != rb) & (ra > 0) & (rb > 0), "door", "open"))
        return kinds.astype(str)

    def neighbours(self, mode: str = "all") -> list[np.ndarray]:
        """Adjacency lists over viewpoints, from [`links`][chainsearch.maps.Viewpoints.links]."""
        adj: list[list[int]] = [[] for _ in self.ids]
        for i, j in self.links(mode):
            adj[i].append(j)
            adj[j].append(i)
        return [np.array(sorted(a), dtype=np.int64) for a in adj]

    def _node_table(self) -> tuple[np.ndarray, np.ndarray, int]:
        """The shortest node-to-node distances, each viewpoint's node, and ``k`` when the viewpoints
        are node-major with ``k`` headings each (as [`viewpoints`][chainsearch.viewpoints] makes them), else 0."""
        from scipy.sparse import coo_matrix
        from scipy.sparse.csgraph import shortest_path

        names = list(dict.fromkeys(self.nodes))
        idx = {n: i for i, n in enumerate(names)}
        rows, cols, w = [], [], []
        for u, v, d in self.node_map.edges(data=True):
            rows += [idx[u], idx[v]]
            cols += [idx[v], idx[u]]
            w += [d["length"], d["length"]]
        m = len(names)
        graph = coo_matrix((w, (rows, cols)), shape=(m, m)).tocsr()
        node_dist = shortest_path(graph, method="D", directed=False)
        which = np.array([idx[n] for n in self.nodes], dtype=np.int64)
        k = len(which) // max(m, 1)
        blocks = k if m and k * m == len(which) and np.array_equal(which, np.repeat(np.arange(m), k)) else 0
        return node_dist, which, blocks

    def travel_distances(self) -> np.ndarray:
        """(N, N) metres along the node map between the viewpoints' nodes (inf if unreachable)."""
        node_dist, which, k = self._node_table()
        if k:
            # node-major with k headings each (as ``viewpoints`` makes them): blocks of k
            return np.repeat(np.repeat(node_dist, k, axis=0), k, axis=1)
        return node_dist[np.ix_(which, which)]

    def travel_times(self, *, linear_speed: float = 1.0, angular_speed: float = math.radians(45)) -> np.ndarray:
        """(N, N) seconds between viewpoints: path length / linear speed + heading change / angular speed.

        This is the paper's model (45 degrees and 2 m at 45 deg/s and 1 m/s take 3 s): driving
        and turning are charged separately and the turns along the way are not.

        Examples
        --------
        >>> g = nx.Graph()
        >>> g.add_node("a", xy=(0.0, 0.0)); g.add_node("b", xy=(2.0, 0.0))
        >>> g.add_edge("a", "b", length=2.0)
        >>> vp = viewpoints(g, n=8)
        >>> float(vp.travel_times()[vp.index["a#0"], vp.index["b#1"]])
        3.0
        """
        if not (linear_speed > 0 and angular_speed > 0):
            raise MapError(f"speeds must be positive, got linear {linear_speed!r} m/s and angular {angular_speed!r} rad/s")
        # the turn between each two headings, worked out once per pair of distinct headings
        yaw, which = np.unique(self.poses[:, 2], return_inverse=True)
        turn = np.abs((yaw[:, None] - yaw[None, :] + math.pi) % (2 * math.pi) - math.pi) / angular_speed
        which = which.reshape(-1)
        k = len(yaw)
        node_dist, node_of, blocks = self._node_table()
        if k and blocks == k and np.array_equal(which, np.tile(np.arange(k), len(which) // k)):
            # node-major, every node with the same k headings in the same order: one broadcast sum
            # over (node, heading, node, heading)
            m = len(node_dist)
            drive = (node_dist / linear_speed)[:, None, :, None]
            return (drive + turn[None, :, None, :]).reshape(m * k, m * k)
        dist = node_dist[np.ix_(node_of, node_of)]
        return dist / linear_speed + turn[which[:, None], which[None, :]]


def viewpoints(node_map: nx.Graph, *, n: int = HEADINGS) -> Viewpoints:
    """``n`` viewpoints on every node of ``node_map`` (headings ``2 pi k / n``), in node order.

    Parameters
    ----------
    node_map : networkx.Graph
        From [`build_node_map`][chainsearch.build_node_map]: nodes with an ``xy`` attribute.
    n : int
        Headings per node (the paper's 8: one every 45 degrees).

    Returns
    -------
    Viewpoints
        Their ids, nodes and poses, with ``links`` and ``travel_times``.

    Raises
    ------
    MapError
        If ``n`` is not a positive integer or a node has no ``xy``.

    Examples
    --------
    >>> import numpy as np
    >>> import chainsearch as cs
    >>> d = np.full((40, 80), 100, dtype=np.int8)
    >>> d[5:35, 5:75] = 0
    >>> grid = cs.OccupancyGrid(d, 0.05, (0.0, 0.0, 0.0))
    >>> vp = cs.viewpoints(cs.build_node_map(grid, robot_radius=0.2, waypoint_spacing=1.0), n=8)
    >>> len(vp), vp.poses[1].round(3).tolist()
    (32, [0.975, 1.025, 0.785])
    """
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
        raise MapError(f"viewpoints n: expected a positive integer, got {n!r}")
    ids, nodes, poses = [], [], []
    for node, d in node_map.nodes(data=True):
        if "xy" not in d:
            raise MapError(f"viewpoints: node {node!r} has no 'xy' attribute")
        x, y = d["xy"]
        for k in range(n):
            ids.append(viewpoint_id(node, k))
            nodes.append(node)
            poses.append((x, y, 2 * math.pi * k / n))
    return Viewpoints(tuple(ids), tuple(nodes), np.array(poses, dtype=np.float64).reshape(-1, 3), int(n), node_map)
