"""The picture of a search: the house, the map the robot built, its node map, its path and looks."""

from __future__ import annotations

import io

import numpy as np

__all__ = ["plot_trial", "plot_searcher"]


def plot_trial(house, result, *, path=None):
    """Two panels: the true house with the robot's path and the target; the robot's map and node map.

    Parameters
    ----------
    house : House
        The house the trial ran in.
    result : TrialResult
        What [`run_trial`][chainsearch.search.run_trial] returned.
    path : str or PathLike, optional
        Save the figure here (PNG, atomically).

    Returns
    -------
    matplotlib.figure.Figure
        The figure.

    Examples
    --------
    >>> import chainsearch as cs
    >>> house = cs.datasets.house("eval-s1-00")
    >>> r = cs.search.run_trial(house, target="bed", start=(2.0, 2.0, 0.0), method="coverage", seed=0)
    >>> len(cs.search.plot_trial(house, r).axes)
    2
    """
    if path is not None:
        from chainsearch._utils import check_output_path

        check_output_path(path, what="figure")  # before any drawing
    import matplotlib

    if path is not None:
        matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    from chainsearch.maps.plot import plot_grid
    from chainsearch.world.plot import plot_house

    xmin, ymin, xmax, ymax = house.bounds()
    aspect = (ymax - ymin) / (xmax - xmin)
    fig, (left, right) = plt.subplots(1, 2, figsize=(16, 8 * aspect + 1.5))
    plot_house(house, left, labels=True, title=f"{result.method}: {'found' if result.found else 'not found'} "
               f"{result.target!r} in {result.time_s:.1f} s, {result.path_length_m:.1f} m, {result.area_m2:.1f} m^2 seen")
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    from chainsearch.world.sensors import Camera

    traj = np.array([p[:2] for p in result.path])
    for ax in (left, right):
        ax.plot(traj[:, 0], traj[:, 1], "-", color="crimson", lw=2, zorder=7, label="path")
        ax.scatter(*traj[0], s=120, c="limegreen", edgecolors="k", zorder=8, label="start")
        ax.scatter(*traj[-1], s=120, c="royalblue", edgecolors="k", zorder=8, label="end")
    places = [(o.x, o.y) for o in house.objects_of(result.target)]
    if places:
        arr = np.array(places)
        left.scatter(arr[:, 0], arr[:, 1], s=260, facecolors="none", edgecolors="red", lw=2.5, zorder=9,
                     label=f"{result.target}: where it is")
    # frames that named the target: true where the camera had it in view, false reports otherwise
    camera, target_ids = Camera(), {i for i, o in enumerate(house.objects) if o.category == result.target}
    looked = [(p, bool(target_ids & set(camera.visible_objects(house.world, p).tolist())))
              for p, cats in result.detections if result.target in cats]
    for truth, style, what in ((True, dict(marker="*", s=200, c="gold"), "seen"),
                               (False, dict(marker="X", s=110, c="black"), "reported falsely")):
        arr = np.array([p[:2] for p, ok in looked if ok == truth]).reshape(-1, 2)
        if len(arr):
            for ax in (left, right):
                ax.scatter(arr[:, 0], arr[:, 1], edgecolors="k", zorder=9, label=f"{result.target} {what}", **style)
    if result.grid is not None:
        plot_grid(result.grid, right)
    if result.node_map is not None:
        for _, _, d in result.node_map.edges(data=True):
            line = np.asarray(d["polyline"])
            right.plot(line[:, 0], line[:, 1], color="tab:green", lw=1, zorder=3)
        pts = np.array([d["xy"] for _, d in result.node_map.nodes(data=True)])
        right.scatter(pts[:, 0], pts[:, 1], s=12, c="tab:blue", zorder=4, label="nodes")
    right.set_xlim(xmin - 0.5, xmax + 0.5)
    right.set_ylim(ymin - 0.5, ymax + 0.5)
    right.set_aspect("equal")
    right.set_title("the robot's map, node map and path")
    right.legend(loc="upper right", fontsize=8)
    handles, names = left.get_legend_handles_labels()
    handles += [Patch(fc="#d9d9d9", ec="#777777", hatch="//", label="furniture"),
                Patch(fc="#1f77b4", ec="k", label="small object"),
                Line2D([], [], color="#a0522d", lw=3, label="door")]
    left.legend(handles=handles, loc="upper left", bbox_to_anchor=(0.0, -0.12), ncol=4, fontsize=8, frameon=False)
    if path is not None:
        _save(fig, path)
    return fig


def plot_searcher(state, *, ax=None, path=None, title: str | None = None):
    """The searcher's view: its map, the floor it has seen, its track and looks, the target's
    probability at each viewpoint of its last model, and its next goal and plan.

    Parameters
    ----------
    state : SearcherState or Searcher
        ``searcher.state()`` (or the searcher itself).
    ax : matplotlib Axes, optional
        Draw here (default: a new figure).
    path : str or PathLike, optional
        Save the figure here (PNG, atomically).
    title : str, optional
        Default: the method, the targets and the last status.

    Returns
    -------
    matplotlib.figure.Figure
        The figure.

    Raises
    ------
    OutputError
        If ``path`` cannot be written (before anything is drawn).
    SearchError
        For a searcher that has had no frame yet.

    Examples
    --------
    >>> import numpy as np
    >>> import chainsearch as cs
    >>> d = np.zeros((60, 80), dtype=np.int8)
    >>> d[[0, -1], :] = d[:, [0, -1]] = 100
    >>> s = cs.search.Searcher(target="mug", seed=0)
    >>> _ = s.update(cs.OccupancyGrid(d, 0.05), (1.0, 1.5, 0.0), {"sofa"}, time_s=0.0)
    >>> fig = cs.search.plot_searcher(s)
    >>> len(fig.axes)
    2
    """
    from chainsearch.exceptions import SearchError

    if hasattr(state, "state") and callable(state.state):
        state = state.state()
    if state.grid is None:
        raise SearchError("plot_searcher: the searcher has had no frame yet; nothing to draw")
    if path is not None:
        from chainsearch._utils import check_output_path

        check_output_path(path, what="figure")
    import matplotlib

    if path is not None:
        matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    from chainsearch.maps.plot import plot_grid

    grid = state.grid
    if ax is None:
        xmin, xmax, ymin, ymax = grid.extent
        fig, ax = plt.subplots(figsize=(9, 9 * (ymax - ymin) / max(xmax - xmin, 1e-9) + 0.8))
    else:
        fig = ax.figure
    plot_grid(grid, ax)
    if state.seen is not None and state.seen.any():
        xmin, xmax, ymin, ymax = grid.extent
        overlay = np.zeros((*grid.shape, 4))
        overlay[state.seen] = (1.0, 0.85, 0.2, 0.35)
        ax.imshow(overlay, origin="lower", extent=(xmin, xmax, ymin, ymax), zorder=2, interpolation="nearest")
        ax.fill([], [], color=(1.0, 0.85, 0.2, 0.35), label="floor seen")
    if state.node_map is not None:
        for _, _, e in state.node_map.edges(data=True):
            line = np.asarray(e["polyline"])
            ax.plot(line[:, 0], line[:, 1], color="tab:green", lw=0.8, zorder=3)
    d = state.decision
    m = state.modelled
    if m is not None and len(m.viewpoint_poses):
        poses, p = m.viewpoint_poses, m.probability
        # each viewpoint a dot a little way from its node, in the direction it looks
        sc = ax.scatter(poses[:, 0] + 0.22 * np.cos(poses[:, 2]), poses[:, 1] + 0.22 * np.sin(poses[:, 2]), c=p,
                        cmap="viridis", s=9, zorder=5, vmin=0.0)
        fig.colorbar(sc, ax=ax, shrink=0.7, label=f"P({', '.join(state.targets)} at the viewpoint)")
    if len(state.track):
        ax.plot(state.track[:, 0], state.track[:, 1], "-", color="crimson", lw=1.5, zorder=6, label="track")
        ax.scatter(*state.track[0], s=90, c="limegreen", edgecolors="k", zorder=8, label="start")
    looks = np.array([p[:2] for p, _ in state.looks]).reshape(-1, 2)
    if len(looks):
        ax.scatter(looks[:, 0], looks[:, 1], s=10, c="k", zorder=7, label="looks")
    named = np.array([p[:2] for p, c in state.looks if set(c) & set(state.targets)]).reshape(-1, 2)
    if len(named):
        ax.scatter(named[:, 0], named[:, 1], marker="*", s=220, c="gold", edgecolors="k", zorder=9,
                   label="target reported")
    shown = d if d is not None and (d.plan or d.goal is not None) else m
    if shown is not None and shown.plan:
        plan = np.array([q[:2] for q in shown.plan])
        ax.plot(plan[:, 0], plan[:, 1], "--", color="tab:purple", lw=1.2, zorder=7, label="plan")
    if shown is not None and shown.goal is not None:
        gx, gy, gyaw = shown.goal
        ax.annotate("", xy=(gx + 0.4 * np.cos(gyaw), gy + 0.4 * np.sin(gyaw)), xytext=(gx, gy), zorder=10,
                    arrowprops=dict(arrowstyle="-|>", color="tab:purple", lw=2))
        ax.scatter([gx], [gy], s=90, c="tab:purple", edgecolors="k", zorder=10, label="goal")
    status = d.status if d is not None else "no decision"
    ax.set_title(title or f"{state.method} for {', '.join(state.targets)}: {status}, {len(state.looks)} looks"
                 + (f" at {state.time_s:.0f} s" if state.time_s is not None else ""))
    ax.set_aspect("equal")
    ax.legend(loc="upper left", bbox_to_anchor=(0.0, -0.08), ncol=4, fontsize=8, frameon=False)
    if path is not None:
        _save(fig, path)
    return fig


def _save(fig, path) -> None:
    """Write ``fig`` to ``path`` as a PNG, atomically."""
    from chainsearch._utils import atomic_write_bytes

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=90, bbox_inches="tight")
    atomic_write_bytes(path, buf.getvalue())
