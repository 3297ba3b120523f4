"""Do the two ray-cast backends see the same world?

Over free poses spread over all 60 evaluation houses (4 per house), every ray the sensors cast
(the lidar's scan, the camera's occlusion rays and floor fan, and a 32 x 24 label image) is cast
through embree and through trimesh's exact numpy intersector. Prints, per sensor, the rays cast,
the share where the backends differ in hit/miss or in the instance hit, and the largest
distance difference where both hit the same instance (target: no differing ray, distances within
1e-4 m).

Run: ``.venv/bin/python benchmarks/backends.py [poses per house]``.

With ``--table RESULTS.parquet``, it reruns trials of a published table under the numpy backend
instead (``--houses`` of its houses, evenly spread, one trial per house and method, the trial
number cycling with the house, 2 jobs) and prints how many give the table's row exactly (found,
time, area, path length, replans).
"""

from __future__ import annotations

import sys
import time

import numpy as np

import chainsearch as cs
from chainsearch._datasets import dataset_path
from chainsearch.world import Camera, Lidar, render_labels
from chainsearch.world.geometry import World
from chainsearch.world.poses import sample_free_pose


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


def rerun_table(path: str, methods: list[str] | None, jobs: int, n_houses: int, time_limit: float) -> None:
    import pandas as pd
    from joblib import Parallel, delayed

    from chainsearch.experiments import rerun

    df = pd.read_parquet(path)
    methods = methods or [m for m in dict.fromkeys(df["method"]) if m != "oracle"]
    names = list(dict.fromkeys(df["house"]))
    names = names[:: max(1, len(names) // n_houses)][:n_houses]
    picks = [(h, k % int(df["trial"].max() + 1), m) for k, h in enumerate(names) for m in methods]
    limit = time_limit
    print(f"{len(picks)} trials of {path} rerun under the numpy backend (table: {df['backend'].iloc[0]}), "
          f"time limit {limit:.0f} s, {jobs} jobs")

    def one(h, k, m):
        house = cs.world.House.load(dataset_path("houses", "eval", f"{h}.json"))
        r = rerun(house, k, method=m, time_limit=limit, backend="numpy")
        return h, k, m, (bool(r.found), r.time_s, r.area_m2, r.path_length_m, int(r.replans))

    t0 = time.perf_counter()
    out = Parallel(n_jobs=jobs)(delayed(one)(h, k, m) for h, k, m in picks)
    rows = df.set_index(["house", "trial", "method"])
    same = {m: [0, 0] for m in methods}
    for h, k, m, got in out:
        r = rows.loc[(h, k, m)]
        want = (bool(r["found"]), r["time_s"], r["area_m2"], r["path_length_m"], int(r["replans"]))
        same[m][0] += got == want
        same[m][1] += 1
        if got != want:
            print(f"  differs: {h} trial {k} {m}: table {want}, numpy {got}")
    print(f"{'method':<14}{'trials':>8}{'identical':>11}")
    for m, (n_same, n) in same.items():
        print(f"{m:<14}{n:>8}{n_same:>11}")
    print(f"{time.perf_counter() - t0:.0f} s")


def main() -> None:
    import argparse

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("per_house", nargs="?", type=int, default=4, help="free poses per house (default 4)")
    ap.add_argument("--table", default=None, metavar="RESULTS.parquet", help="rerun this table's trials instead")
    ap.add_argument("--methods", default=None, help="with --table: comma-separated (default: all but the oracle)")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--houses", type=int, default=20, help="with --table: this many of its houses, evenly spread")
    ap.add_argument("--time-limit", type=float, default=600.0, help="with --table: the table's time limit")
    args = ap.parse_args()
    if args.table:
        rerun_table(args.table, args.methods.split(",") if args.methods else None, args.jobs, args.houses,
                    args.time_limit)
        return
    per_house = args.per_house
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
            render_labels(twin, pose, width=32, height=24, camera=camera)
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
