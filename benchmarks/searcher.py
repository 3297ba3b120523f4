"""The online searcher's cost per update: the median and 90th percentile of the seconds one
``Searcher.update`` takes, in total and by phase (map, model, inference, value, plan), over
chain-graph searches in evaluation houses of every size.

    .venv/bin/python benchmarks/searcher.py                 # 6 houses x 2 searches, 300 s each
    .venv/bin/python benchmarks/searcher.py --houses 12 --searches 3 --time-limit 600
    .venv/bin/python benchmarks/searcher.py --option pairwise=learned    # a method option, as a Python literal

Only the updates that replan count (a frame that confirms a sighting costs next to nothing).
Each line gives the house's size, so the cost can be read against the map's growth; the
searches are run_trial's (the same seeds give the same searches).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _common import parse_options  # noqa: E402

import chainsearch as cs  # noqa: E402
from chainsearch.search.simulation import simulate  # noqa: E402
from chainsearch.world.poses import sample_free_pose  # noqa: E402

PHASES = ("map", "model", "inference", "value", "plan")


def searches(names, n: int, time_limit: float, *, params=None, **options) -> pd.DataFrame:
    """One row per replanning update of ``n`` chain-graph searches in each named house."""
    rows = []
    for name in names:
        house = cs.datasets.house(name)
        for k in range(n):
            rng = np.random.default_rng(1000 + k)
            target = sorted(house.categories)[k % len(house.categories)]
            robot = cs.world.Robot(sample_free_pose(house, rng), odometry_noise=0.05, seed=rng)
            searcher = cs.search.Searcher(target, params=params, method="chain-graph", seed=rng,
                                          time_limit=time_limit, options=options or None)

            def update(grid, pose, detections, time_s, floor, searcher=searcher):
                t0 = time.perf_counter()
                d = searcher.update(grid, pose, detections, time_s=time_s, floor=floor)
                wall = time.perf_counter() - t0
                if d.timings:
                    m = getattr(getattr(searcher, "policy", searcher), "model", None)  # option incremental
                    change = {} if m is None else {
                        "added": len(m.change.added), "removed": len(m.change.removed),
                        "links": len(m.links), "links_added": m.change.links_added,
                        "links_removed": m.change.links_removed}
                    rows.append({"house": name, "search": k, "time_s": time_s, "total": wall,
                                 "viewpoints": len(d.viewpoint_ids),
                                 "known_m2": float((grid.data >= 0).sum()) * grid.resolution ** 2,
                                 **{p: d.timings.get(p, 0.0) for p in PHASES}, **change})
                return d

            simulate(house, searcher, robot, seed=rng, update=update)
    return pd.DataFrame(rows)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--houses", type=int, default=6)
    ap.add_argument("--searches", type=int, default=2)
    ap.add_argument("--time-limit", type=float, default=300.0)
    ap.add_argument("--option", action="append", default=[], metavar="NAME=VALUE",
                    help="a searcher option (ChainGraphOptions); VALUE a Python literal or a bare string")
    args = ap.parse_args()
    options = parse_options(args.option)
    names = cs.datasets.house_names()
    evals = [n for n in names if n.startswith("eval-")]
    step = max(1, len(evals) // args.houses)
    chosen = evals[::step][: args.houses]
    t0 = time.perf_counter()
    df = searches(chosen, args.searches, args.time_limit, **options)
    print(f"{len(df)} replanning updates over {len(chosen)} houses x {args.searches} searches "
          f"({args.time_limit:.0f} s limit), {time.perf_counter() - t0:.0f} s wall; ray casting "
          f"{cs.world.geometry.default_backend()}; options {options or 'the defaults'}")
    cols = ["total", *PHASES]
    q = df[cols].quantile([0.5, 0.9]).mul(1000).round(1)
    q.index = ["median ms", "p90 ms"]
    print(q.to_string())
    df["stage"] = pd.cut(df["viewpoints"], [0, 100, 200, 400, 10_000], labels=["<=100", "101-200", "201-400", ">400"])
    by = df.groupby("stage", observed=True)["total"].agg(["count", "median", lambda s: s.quantile(0.9)])
    by.columns = ["updates", "median ms", "p90 ms"]
    print("\nby the model's viewpoints:")
    print((by * [1, 1000, 1000]).round(1).to_string())
    size = df.groupby("house")[["total", "viewpoints"]].median()
    size["total"] *= 1000
    print("\nmedian by house (ms, viewpoints):")
    print(size.round(1).to_string())


if __name__ == "__main__":
    main()
