"""The picture of a search: the house, the map the robot built, its node map, its path and looks."""

from __future__ import annotations

import io

import numpy as np

__all__ = ["plot_trial"]


def plot_trial(house, result, *, path=None):
    """Two panels: the true house with the robot's path and the target; the robot's map and node map.

    Saved atomically to ``path`` (PNG) when given. Returns the figure.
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
        from chainsearch._utils import atomic_write_bytes

        buf = io.BytesIO()
        fig.savefig(buf, format="png", dpi=90, bbox_inches="tight")
        atomic_write_bytes(path, buf.getvalue())
    return fig
