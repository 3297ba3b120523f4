"""Pictures of houses: rooms by category, walls, doors, furniture and objects, and a robot's view."""

from __future__ import annotations

import io

import numpy as np

__all__ = ["plot_house", "ROOM_COLOURS"]

ROOM_COLOURS = {
    "kitchen": "#f6d8ae", "dining room": "#f3b6a0", "living room": "#c9e4ca", "dressing room": "#e2cfea",
    "bedroom": "#bcd4e6", "study": "#f2efb6", "bathroom": "#b8e0e0",
}


def plot_house(house, ax=None, *, labels: bool = True, poses=None, camera=None, path=None, title: str | None = None):
    """Draw ``house``: rooms coloured by category, walls, doors, furniture (hatched) and objects.

    ``poses`` ((k, 3) x, y, yaw) are drawn as arrows; with ``camera`` their view fans too.
    Saved atomically to ``path`` (PNG) when given. Returns the Axes.
    """
    if path is not None:
        from chainsearch._utils import check_output_path

        check_output_path(path, what="figure")  # before any drawing
    import matplotlib

    if path is not None and ax is None:
        matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt
    from matplotlib.patches import Polygon as Patch

    if ax is None:
        xmin, ymin, xmax, ymax = house.bounds()
        _, ax = plt.subplots(figsize=(max(6, (xmax - xmin) * 0.8), max(4, (ymax - ymin) * 0.8)))
    for r in house.rooms:
        ax.add_patch(Patch(r.polygon, closed=True, fc=ROOM_COLOURS.get(r.category, "#eeeeee"), ec="none", zorder=0))
    for w in house.walls:
        ax.add_patch(Patch(w, closed=True, fc="#333333", ec="none", zorder=2))
    for d in house.doors:
        ax.plot([d.a[0], d.b[0]], [d.a[1], d.b[1]], color="#a0522d", lw=3, zorder=3)
    for o in house.objects:
        fp = np.asarray(o.footprint().exterior.coords)
        if o.kind == "furniture":
            ax.add_patch(Patch(fp, closed=True, fc="#d9d9d9", ec="#777777", hatch="//", lw=0.6, zorder=1))
        else:
            ax.add_patch(Patch(fp, closed=True, fc="#1f77b4", ec="k", lw=0.3, zorder=4))
    if poses is not None:
        for x, y, yaw in np.asarray(poses, dtype=float).reshape(-1, 3):
            ax.arrow(x, y, 0.4 * np.cos(yaw), 0.4 * np.sin(yaw), width=0.05, color="crimson", zorder=6)
            if camera is not None:
                poly = camera.floor_polygon(house.world, (x, y, yaw))
                for part in getattr(poly, "geoms", [poly]):
                    ax.add_patch(Patch(np.asarray(part.exterior.coords), closed=True, fc="crimson", alpha=0.15, zorder=5))
    xmin, ymin, xmax, ymax = house.bounds()
    ax.set_xlim(xmin - 0.3, xmax + 0.3)
    ax.set_ylim(ymin - 0.3, ymax + 0.3)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(title or repr(house).strip("<>"))
    if labels:
        _label_rooms(ax, house)
    if path is not None:
        from chainsearch._utils import atomic_write_bytes

        buf = io.BytesIO()
        ax.figure.savefig(buf, format="png", dpi=100, bbox_inches="tight")
        atomic_write_bytes(path, buf.getvalue())
    return ax


def _label_rooms(ax, house) -> None:
    """Each room's category inside it: on one line if it fits the room's width, else one word per
    line, else turned upright, else smaller, so that labels of narrow rooms do not run into each
    other (the sizes are measured with the figure's renderer, in the axes' final scale)."""
    ax.apply_aspect()
    renderer = ax.figure.canvas.get_renderer()
    to_data = ax.transData.inverted()
    for r in house.rooms:
        x0, y0, x1, y1 = r.shape.bounds
        room_w, room_h = 0.9 * (x1 - x0), 0.9 * (y1 - y0)
        c = r.shape.representative_point()
        words = r.category.replace(" ", "\n")
        for text, rotation, size in ((r.category, 0, 8), (words, 0, 8), (r.category, 90, 8), (words, 0, 6)):
            t = ax.text(c.x, c.y, text, ha="center", va="center", fontsize=size, rotation=rotation,
                        color="#555555", zorder=5, multialignment="center")
            (a, b), (e, f) = to_data.transform(t.get_window_extent(renderer).get_points())
            if abs(e - a) <= room_w and abs(f - b) <= room_h:
                break
            t.remove()
        else:
            ax.text(c.x, c.y, words, ha="center", va="center", fontsize=6, color="#555555", zorder=5,
                    multialignment="center")
