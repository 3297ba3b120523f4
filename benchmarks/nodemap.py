"""Node-map construction time on the real SLAM map, a shipped 1,000 m² floor and a larger
synthetic grid.

Prints the median build time after warm-up (skan compiles with numba on first use), node and
edge counts, and the thinning alone side by side: scikit-image's
``skeletonize(method="lee")`` (the reference) and the node map's own 2-D form of it
(``chainsearch.maps._thin.thin_lee``), with their ratio and whether the skeletons are equal;
then the tracing of that skeleton: skan's ``Skeleton`` (the reference) and the node map's
``skeleton_paths`` (skan's pixel graph and paths, its junction step by array operations).
"""

from __future__ import annotations

import sys
from collections import Counter
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _common import timed  # noqa: E402

from chainsearch.maps import OccupancyGrid, build_node_map, safe_space  # noqa: E402



def synthetic_grid(h=700, w=1000, seed=0) -> OccupancyGrid:
    """A 50 m x 35 m floor of rooms at 5 cm: walls on a grid of rooms with doors."""
    rng = np.random.default_rng(seed)
    d = np.zeros((h, w), dtype=np.int8)
    d[:4, :] = d[-4:, :] = d[:, :4] = d[:, -4:] = 100
    for x in range(120, w - 60, 120):
        d[:, x : x + 3] = 100
        for y0 in range(0, h, 140):
            y = y0 + int(rng.integers(20, 100))
            d[y : y + 20, x : x + 3] = 0
    for y in range(140, h - 60, 140):
        d[y : y + 3, :] = 100
        for x0 in range(0, w, 120):
            x = x0 + int(rng.integers(20, 80))
            d[y : y + 3, x : x + 20] = 0
    for _ in range(60):  # furniture
        y, x = int(rng.integers(10, h - 30)), int(rng.integers(10, w - 30))
        d[y : y + 12, x : x + 16] = 100
    return OccupancyGrid(d, 0.05)


def report(label: str, grid: OccupancyGrid) -> None:
    from skimage.morphology import skeletonize

    from chainsearch.maps._thin import thin_lee

    t_build, nm = timed(lambda: build_node_map(grid, robot_radius=0.2, waypoint_spacing=1.5), repeats=7)
    safe = safe_space(grid, 0.2)
    t_ref, ref = timed(lambda: skeletonize(safe, method="lee"), repeats=7)
    t_ours, ours = timed(lambda: thin_lee(safe), repeats=7)
    kinds = Counter(k for _, k in nm.nodes(data="kind"))
    print(f"{label:<34}{grid.shape[1]:>5} x {grid.shape[0]:<5}{t_build * 1e3:>10.1f} ms{nm.number_of_nodes():>7}"
          f"{nm.number_of_edges():>7}{t_ref * 1e3:>12.1f} ms{t_ours * 1e3:>10.1f} ms{t_ref / t_ours:>8.1f}x"
          f"{str(bool((ref == ours).all())):>7}   {dict(sorted(kinds.items()))}")
    return ours


def report_tracing(label: str, skel: np.ndarray) -> None:
    from skan import Skeleton

    from chainsearch.maps.nodemap import skeleton_paths

    t_ref, sk = timed(lambda: Skeleton(skel), repeats=7)
    t_ours, (paths, coords) = timed(lambda: skeleton_paths(skel), repeats=7)
    equal = (paths != sk.paths).nnz == 0 and bool((coords == sk.coordinates).all())
    print(f"{label:<34}{int(skel.sum()):>9}{paths.shape[0]:>7}{t_ref * 1e3:>16.1f} ms{t_ours * 1e3:>10.1f} ms"
          f"{t_ref / t_ours:>8.1f}x{str(equal):>7}")


def main() -> None:
    import chainsearch as cs
    from chainsearch.world.sensors import true_grid

    print(f"{'grid':<34}{'cells':>13}{'build':>13}{'nodes':>7}{'edges':>7}{'skimage lee':>15}{'ours':>13}"
          f"{'ratio':>9}{'equal':>7}")
    real = cs.datasets.path("real", "aws-small-house", "map.yaml")  # the shipped copy of the real map
    grids = {"aws_small_house (real SLAM map)": OccupancyGrid.from_ros(real),
             "eval-floor-06 (1,000 m2 floor)": true_grid(cs.datasets.house("eval-floor-06")),
             "synthetic rooms": synthetic_grid()}
    skeletons = {label: report(label, grid) for label, grid in grids.items()}
    print(f"\n{'skeleton traced':<34}{'pixels':>9}{'paths':>7}{'skan Skeleton':>19}{'ours':>13}{'ratio':>9}"
          f"{'equal':>7}")
    for label, skel in skeletons.items():
        report_tracing(label, skel)


if __name__ == "__main__":
    main()
