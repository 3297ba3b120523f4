"""One sensing step in a generated house: a 360-beam lidar scan with its grid update, plus one
logical-camera frame (occlusion rays to every candidate object), with embree and, for reference,
trimesh's exact numpy intersector. Prints median milliseconds per step and rays per second.
"""

from __future__ import annotations

import statistics
import time

import numpy as np

from chainsearch.world import Camera, Lidar, empty_grid, generate_house
from chainsearch.world.geometry import World
from chainsearch.world.poses import sample_free_pose


def main() -> None:
    house = generate_house(0, seed=1)
    rng = np.random.default_rng(0)
    poses = [sample_free_pose(house, rng) for _ in range(30)]
    lidar, camera = Lidar(), Camera()
    print(f"{house!r}")
    print(f"{'backend':<8}{'step ms':>10}{'lidar ms':>10}{'camera ms':>11}{'rays/s (bulk)':>16}")
    for backend in ("embree", "numpy"):
        world = World(house, backend=backend)
        grid = empty_grid(house)
        reps = poses if backend == "embree" else poses[:5]
        lidar.update(grid, poses[0], lidar.scan(world, poses[0]))
        camera.detect(world, poses[0], seed=0)
        steps, scans, frames = [], [], []
        for i, pose in enumerate(reps):
            t0 = time.perf_counter()
            ranges = lidar.scan(world, pose)
            lidar.update(grid, pose, ranges)
            t1 = time.perf_counter()
            camera.detect(world, pose, seed=i)
            t2 = time.perf_counter()
            steps.append(t2 - t0)
            scans.append(t1 - t0)
            frames.append(t2 - t1)
        n = 200_000 if backend == "embree" else 5_000
        o = np.column_stack([rng.uniform(1, 12, n), rng.uniform(1, 8, n), np.full(n, 0.5)])
        d = np.column_stack([rng.normal(size=n), rng.normal(size=n), np.zeros(n)])
        t0 = time.perf_counter()
        world.first_hits(o, d)
        rate = n / (time.perf_counter() - t0)
        print(f"{backend:<8}{statistics.median(steps) * 1e3:>10.2f}{statistics.median(scans) * 1e3:>10.2f}"
              f"{statistics.median(frames) * 1e3:>11.2f}{rate:>16,.0f}")


if __name__ == "__main__":
    main()
