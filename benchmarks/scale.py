"""Per-decision compute as the map grows: the seconds one ``Searcher.update`` takes, in total and
by phase (map, model, inference, value, plan), against the known area and the model's viewpoints,
in the 13.5 m x 9 m houses, the 22 m x 14.5 m house and the large floors (576-1,000 m²), with the
decision on the whole map (option ``region=0``, the default) and on the square around the robot
(``region``), and each with the environment model built from scratch at every decision or kept
and updated (option ``incremental``: the same decisions), side by side in one run.

    .venv/bin/python benchmarks/scale.py                       # 2 searches per house, 300 s each
    .venv/bin/python benchmarks/scale.py --region 12 --searches 3 --time-limit 600
    .venv/bin/python benchmarks/scale.py --plot docs/images/scale.png     # and the picture
    .venv/bin/python benchmarks/scale.py --sets 2 --option max_viewpoints=400   # a viewpoint budget too
    .venv/bin/python benchmarks/scale.py --sets 2 --waypoints even,anchored     # both waypoint layouts

Only the updates that replan count. The first search of the run (a short one, not counted)
compiles the kernels. "late / early" is the median of the updates in the last third of each
search's time over that of the first third.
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
from searcher import PHASES, searches  # noqa: E402

import chainsearch as cs  # noqa: E402

SETS = (
    ("houses 13.5 x 9 m", ("eval-s0-00", "eval-s1-00", "eval-s2-00", "eval-s3-00"), "default"),
    ("house 22 x 14.5 m", ("eval-s4-00", "eval-s4-01"), "default"),
    ("floors 720-1,000 m2", ("eval-floor-00", "eval-floor-01", "eval-floor-02"), "floors"),
)


def late_over_early(df: pd.DataFrame) -> float:
    ratios = []
    for _, s in df.groupby(["house", "search"]):
        end = s["time_s"].max()
        early = s.loc[s["time_s"] <= end / 3, "total"]
        late = s.loc[s["time_s"] >= 2 * end / 3, "total"]
        if len(early) and len(late):
            ratios.append(late.median() / early.median())
    return float(np.median(ratios)) if ratios else float("nan")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--searches", type=int, default=2, help="searches per house")
    ap.add_argument("--time-limit", type=float, default=300.0)
    ap.add_argument("--region", type=float, default=16.0, help="the bounded decisions' square, metres")
    ap.add_argument("--sets", default="all", help="comma-separated indices into the house sets (0, 1, 2)")
    ap.add_argument("--plot", default=None, metavar="FILE.png", help="draw the cost against the known area")
    ap.add_argument("--option", action="append", default=[], metavar="NAME=VALUE",
                    help="a searcher option for the bounded decisions (e.g. max_viewpoints=400)")
    ap.add_argument("--waypoints", default="even", metavar="LAYOUTS",
                    help="comma-separated node map waypoint layouts (option waypoints: even, anchored), "
                         "each run on every set and mode")
    args = ap.parse_args()
    layouts = args.waypoints.split(",")
    chosen = SETS if args.sets == "all" else [SETS[int(i)] for i in args.sets.split(",")]
    bounded = parse_options(args.option)
    params = {"default": cs.datasets.default_parameters(), "floors": cs.datasets.floor_parameters()}
    t0 = time.perf_counter()
    searches(["eval-s0-01"], 1, 10.0)  # compiles the kernels; not counted
    frames = []
    for label, names, which in chosen:
        square = f"region {args.region:g} m" + "".join(f", {k}={v}" for k, v in bounded.items())
        for (mode, region), layout in ((m, w) for m in (("whole map", 0.0), (square, args.region)) for w in layouts):
            # the same searches from scratch and with the model kept (option incremental): the
            # same decisions, so their costs compare decision by decision
            more = {**(bounded if region else {}), "waypoints": layout}
            if len(layouts) > 1:
                mode = f"{mode}, {layout} waypoints"
            pair = [searches(names, args.searches, args.time_limit, params=params[which], region=region,
                             incremental=inc, **more) for inc in (False, True)]
            same = len(pair[0]) == len(pair[1]) and (pair[0]["viewpoints"].to_numpy() == pair[1]["viewpoints"].to_numpy()).all()
            if not same:
                raise SystemExit(f"{label}, {mode}: the incremental searches took other decisions than from scratch")
            for build, d in zip(("scratch", "incremental"), pair):
                frames.append(d.assign(set=label, mode=mode, build=build))
    df = pd.concat(frames, ignore_index=True)
    print(f"{len(df)} replanning updates, {args.searches} chain-graph searches per house, "
          f"{args.time_limit:.0f} s limit, {time.perf_counter() - t0:.0f} s wall; ray casting "
          f"{cs.world.geometry.default_backend()}; chainsearch {cs.__version__}")
    rows = []
    for (label, mode, build), g in df.groupby(["set", "mode", "build"], sort=False):
        rows.append({"set": label, "mode": mode, "model": build, "updates": len(g),
                     "viewpoints": int(g["viewpoints"].median()),
                     "median ms": 1000 * g["total"].median(), "p90 ms": 1000 * g["total"].quantile(0.9),
                     **{f"{p} ms": 1000 * g[p].median() for p in PHASES}, "late / early": late_over_early(g)})
    print(pd.DataFrame(rows).round(2).to_string(index=False))
    inc = df[df["build"] == "incremental"]
    changed = inc.groupby(["set", "mode"], sort=False).apply(lambda g: pd.Series({
        "viewpoints": g["viewpoints"].median(),
        "viewpoints added %": 100 * (g["added"] / g["viewpoints"]).iloc[1:].median(),
        "links": g["links"].median(),
        "links added %": 100 * (g["links_added"] / g["links"].clip(lower=1)).iloc[1:].median()}),
        include_groups=False)
    model = df.groupby(["set", "mode", "build"], sort=False)["model"].median().unstack("build")
    changed["model ms, incremental / scratch"] = model["incremental"] / model["scratch"]
    print("\nwhat one decision changes in the model (medians over the decisions after the first):")
    print(changed.round(2).to_string())
    df = df[df["build"] == "scratch"]
    edges = [0, 100, 200, 400, 700, 10_000]
    df["known m2"] = pd.cut(df["known_m2"], edges, labels=["<=100", "101-200", "201-400", "401-700", ">700"])
    by = df.groupby(["known m2", "mode"], observed=True, sort=False).agg(
        updates=("total", "size"), viewpoints=("viewpoints", "median"),
        median_ms=("total", lambda s: 1000 * s.median()), p90_ms=("total", lambda s: 1000 * s.quantile(0.9)))
    print("\nby the known area of the map (all sets):")
    print(by.sort_index().round(1).to_string())
    if args.plot:
        plot(df, args.plot, args.region)
        print(f"wrote {args.plot}")


def plot(df: pd.DataFrame, path: str, region: float) -> None:
    """Per-decision cost against the known area (medians and 90th percentiles in bins of the
    area), whole map against the square, and the floors' phases."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax, bx) = plt.subplots(1, 2, figsize=(11, 4.2), gridspec_kw={"width_ratios": [3, 2]})
    edges = np.arange(0, df["known_m2"].max() + 50, 50.0)
    for (mode, g), colour in zip(df.groupby("mode", sort=False), ("tab:red", "tab:blue", "tab:orange", "tab:green")):
        b = pd.cut(g["known_m2"], edges)
        q = g.groupby(b, observed=True)["total"].quantile([0.5, 0.9]).unstack() * 1000
        mid = [i.mid for i in q.index]
        ax.plot(mid, q[0.5], "-o", ms=3, color=colour, label=f"{mode}: median")
        ax.plot(mid, q[0.9], "--", color=colour, alpha=0.7, label=f"{mode}: 90th percentile")
    ax.axhline(100, color="grey", lw=0.8, ls=":")
    ax.axhline(200, color="grey", lw=0.8, ls=":")
    ax.set(xlabel="known area of the map (m²)", ylabel="ms per decision", title="Per-decision compute as the map grows")
    ax.legend(fontsize=8)
    floors = df[df["set"].str.startswith("floors")]
    med = floors.groupby("mode", sort=False)[list(PHASES)].median() * 1000
    bottom = np.zeros(len(med))
    for p in PHASES:
        bx.bar(med.index, med[p], bottom=bottom, label=p)
        bottom += med[p].to_numpy()
    bx.set(ylabel="median ms", title=f"Large floors, by phase (square {region:g} m)")
    bx.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


if __name__ == "__main__":
    main()
