"""Pictures of grids and node maps."""

from __future__ import annotations

import io

import numpy as np

from chainsearch.maps.grid import OccupancyGrid

__all__ = ["plot_node_map", "plot_grid"]

_KIND_STYLE = {"end": ("o", "tab:orange"), "branch": ("s", "tab:red"), "waypoint": ("o", "tab:blue")}


def plot_grid(grid: OccupancyGrid, ax=None):
    """Draw an occupancy grid: occupied black, free white, unknown grey, in map-frame metres.

    Parameters
    ----------
    grid : OccupancyGrid
        The map.
    ax : matplotlib Axes, optional
        Draw into these axes (default: a new figure).

    Returns
    -------
    matplotlib Axes
        The axes drawn into.

    Examples
    --------
    >>> import numpy as np
    >>> import chainsearch as cs
    >>> from chainsearch.maps import plot_grid
    >>> grid = cs.OccupancyGrid(np.zeros((20, 40), dtype=np.int8), 0.05, (1.0, 2.0, 0.0))
    >>> ax = plot_grid(grid)
    >>> [round(float(v), 2) for v in ax.get_xlim()], [round(float(v), 2) for v in ax.get_ylim()]
    ([1.0, 3.0], [2.0, 3.0])
    """
    import matplotlib.pyplot as plt

    if ax is None:
        _, ax = plt.subplots(figsize=(8, 8))
    d = grid.data.astype(float)
    shade = np.where(d < 0, 0.75, 1.0 - d / 100.0)
    xmin, xmax, ymin, ymax = grid.extent
    ax.imshow(shade, cmap="gray", vmin=0, vmax=1, origin="lower", extent=(xmin, xmax, ymin, ymax), interpolation="nearest")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_aspect("equal")
    return ax


def plot_node_map(grid: OccupancyGrid, node_map, ax=None, *, path=None, crop: bool = True, title: str | None = None):
    """Draw the grid, the skeleton edges, the nodes by kind, and frontier nodes ringed.

    Parameters
    ----------
    grid : OccupancyGrid
        The map the node map was built from.
    node_map : networkx.Graph
        From [`build_node_map`][chainsearch.build_node_map].
    ax : matplotlib Axes, optional
        Draw into these axes (default: a new figure).
    path : path-like, optional
        Save the figure there (PNG), atomically; checked before anything is drawn.
    crop : bool
        Zoom to the known part of the map.
    title : str, optional
        The axes' title (default: the node and edge counts).

    Returns
    -------
    matplotlib Axes
        The axes drawn into; the legend names the node kinds and the frontier ring.

    Raises
    ------
    OutputError
        If ``path`` cannot be written.

    Examples
    --------
    >>> import numpy as np
    >>> import chainsearch as cs
    >>> d = np.full((40, 80), 100, dtype=np.int8)
    >>> d[5:35, 5:75] = 0
    >>> grid = cs.OccupancyGrid(d, 0.05, (0.0, 0.0, 0.0))
    >>> ax = cs.plot_node_map(grid, cs.build_node_map(grid, robot_radius=0.2, waypoint_spacing=1.0))
    >>> sorted(t.get_text() for t in ax.get_legend().get_texts())[:2]
    ['end (2)', 'waypoint (2)']
    """
    if path is not None:
        from chainsearch._utils import check_output_path

        check_output_path(path, what="figure")  # before any drawing
    import matplotlib

    if path is not None and ax is None:
        matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    if ax is None:
        _, ax = plt.subplots(figsize=(9, 9))
    plot_grid(grid, ax)
    for u, v, d in node_map.edges(data=True):
        line = np.asarray(d["polyline"])
        ax.plot(line[:, 0], line[:, 1], color="tab:green", lw=1.5, zorder=2)
    for kind, (marker, colour) in _KIND_STYLE.items():
        pts = np.array([d["xy"] for _, d in node_map.nodes(data=True) if d["kind"] == kind]).reshape(-1, 2)
        if len(pts):
            ax.scatter(pts[:, 0], pts[:, 1], marker=marker, c=colour, s=28, zorder=3, label=f"{kind} ({len(pts)})")
    fr = np.array([d["xy"] for _, d in node_map.nodes(data=True) if d.get("frontier")]).reshape(-1, 2)
    if len(fr):
        ax.scatter(fr[:, 0], fr[:, 1], s=140, facecolors="none", edgecolors="magenta", lw=1.5, zorder=4,
                   label=f"frontier ({len(fr)})")
    if crop:
        known = np.argwhere(grid.data >= 0)
        if len(known):
            lo = grid.cell_to_world([known.min(axis=0)])[0] - 0.5
            hi = grid.cell_to_world([known.max(axis=0)])[0] + 0.5
            ax.set_xlim(lo[0], hi[0])
            ax.set_ylim(lo[1], hi[1])
    ax.legend(loc="upper right", fontsize=8, framealpha=0.9)
    ax.set_title(title or f"node map: {node_map.number_of_nodes()} nodes, {node_map.number_of_edges()} edges")
    if path is not None:
        from chainsearch._utils import atomic_write_bytes

        buf = io.BytesIO()
        ax.figure.savefig(buf, format="png", dpi=110, bbox_inches="tight")
        atomic_write_bytes(path, buf.getvalue())
    return ax
