"""Do the two ray-cast backends see the same world?

Over free poses spread over all 60 evaluation houses (4 per house), every ray the sensors cast
(the lidar's scan, the camera's occlusion rays and floor fan, and a 32 x 24 label image) is cast
through embree and through trimesh's exact numpy intersector. Prints, per sensor, the rays cast,
the share where the backends differ in hit/miss or in the instance hit, and the largest
distance difference where both hit the same instance (target: no differing ray, distances within
1e-4 m).

Run: ``.venv/bin/python benchmarks/backends.py [poses per house]``.
"""

from __future__ import annotations

import sys
import time

import numpy as np

import chainsearch as cs
from chainsearch._datasets import dataset_path
from chainsearch.world import Camera, Lidar, render_labels
from chainsearch.world.geometry import World
from chainsearch.world.training import sample_free_pose


class Twin:
    """Stands in for a world: every ``first_hits`` goes through both backends and is compared."""

    def __init__(self, house):
        self.house = house
        self.a = World(house, backend="embree")
        self.b = World(house, backend="numpy")
        self.object_instance = self.a.object_instance
        self.instances = self.a.instances
        self.sensor = ""
        self.stats: dict[str, list] = {}

    def first_hits(self, origins, directions):
        da, ia = self.a.first_hits(origins, directions)
        db, ib = self.b.first_hits(origins, directions)
        s = self.stats.setdefault(self.sensor, [0, 0, 0.0])
        differ = (np.isfinite(da) != np.isfinite(db)) | (ia != ib)
        both = ~differ & np.isfinite(da)
        s[0] += len(da)
        s[1] += int(differ.sum())
        if both.any():
            s[2] = max(s[2], float(np.abs(da[both] - db[both]).max()))
        return da, ia


def main() -> None:
    per_house = int(sys.argv[1]) if len(sys.argv) > 1 else 4
    names = sorted(dataset_path("houses", "eval").glob("*.json"))
    lidar, camera = Lidar(), Camera()
    totals: dict[str, list] = {}
    t0 = time.perf_counter()
    poses = 0
    for k, name in enumerate(names):
        house = cs.world.House.load(name)
        twin = Twin(house)
        rng = np.random.default_rng(k)
        for _ in range(per_house):
            pose = sample_free_pose(house, rng)
            twin.sensor = "lidar scan"
            lidar.scan(twin, pose)
            twin.sensor = "camera occlusion"
            camera.visible_objects(twin, pose)
            twin.sensor = "camera floor fan"
            camera.floor_polygon(twin, pose)
            twin.sensor = "label image"
            render_labels(twin, pose, 32, 24, camera=camera)
            poses += 1
        for s, (n, d, m) in twin.stats.items():
            t = totals.setdefault(s, [0, 0, 0.0])
            t[0] += n
            t[1] += d
            t[2] = max(t[2], m)
    print(f"{poses} free poses over {len(names)} houses, chainsearch {cs.__version__}, "
          f"{time.perf_counter() - t0:.0f} s")
    print(f"{'sensor':<18}{'rays':>9}{'differing':>11}{'share':>10}{'max |d| m':>12}")
    n_all = d_all = 0
    m_all = 0.0
    for s, (n, d, m) in totals.items():
        print(f"{s:<18}{n:>9}{d:>11}{d / n:>10.5f}{m:>12.2e}")
        n_all, d_all, m_all = n_all + n, d_all + d, max(m_all, m)
    print(f"{'all':<18}{n_all:>9}{d_all:>11}{d_all / n_all:>10.5f}{m_all:>12.2e}")


if __name__ == "__main__":
    main()
