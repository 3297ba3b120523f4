"""The ant colony on TSPLIB instances and on search paths.

TSPLIB (../shared/data/real/tsplib, optima in optimal.txt): mean and best excess over the optimum
over 5 seeds, without local search (5 s per run) and with 2-opt (2 s per run).
Search paths: twenty instances of 480 viewpoints with 16 neighbours each, five seeds each; the time
of one plan of 30 moves and its quality against the best of two 20x longer runs of the same planner
(the share of plans within 1%, overall and on each half of the instances, the worst, the mean and
the median), for each objective, for the default planner and for the colony alone.
"""

from __future__ import annotations

import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from chainsearch import aco  # noqa: E402
from models import viewpoint_instance  # noqa: E402

TSPLIB = Path(__file__).resolve().parents[1] / ".." / "shared" / "data" / "real" / "tsplib"


def tsplib_part() -> None:
    if not TSPLIB.is_dir():
        print("TSPLIB: ../shared/data absent, skipped")
        return
    optima = {k.strip(): int(v) for k, v in (l.split(":") for l in (TSPLIB / "optimal.txt").read_text().splitlines() if ":" in l)}
    runs = [("kroA100", None, 5.0), ("kroA100", "2-opt", 2.0), ("lin318", "2-opt", 2.0), ("a280", "2-opt", 2.0),
            ("ch150", "2-opt", 2.0)]
    print(f"{'instance':<10}{'local search':<14}{'limit s':>8}{'mean excess %':>15}{'best excess %':>15}{'median s to best':>18}")
    for name, ls, limit in runs:
        _, d = aco.read_tsplib(TSPLIB / f"{name}.tsp")
        aco.solve_tsp(d, seed=0, iterations=2, local_search=ls)  # load the compiled kernels
        excess, when = [], []
        for seed in range(5):
            r = aco.solve_tsp(d, seed=seed, time_limit=limit, local_search=ls, target=optima[name])
            excess.append(100 * (r.length / optima[name] - 1))
            when.append(r.history[-1][1])
        print(f"{name:<10}{str(ls):<14}{limit:>8.1f}{statistics.mean(excess):>15.3f}{min(excess):>15.3f}"
              f"{statistics.median(when):>18.2f}")


def path_part(n_instances: int = 20) -> None:
    print(f"\nsearch paths: {n_instances} instances of 480 viewpoints, 16 neighbours each, 30 moves, 5 seeds each;"
          " quality / best of two 20x longer runs of the same planner")
    print("(default: beam seeds, re-routing and drop-and-insert; colony only: beam=0, reroute=0, polish=0, regrow=0,"
          " relocate=False. The ratio defaults were chosen on instances 0-9; 10-19 are held out)")
    print(f"{'planner':<13}{'objective':<15}{'iterations':>11}{'median ms':>11}{'max ms':>8}{'share >= 0.99':>15}"
          f"{'0-9':>6}{'10-19':>7}{'worst':>8}{'mean':>8}{'median':>8}")
    plain = dict(beam=0, reroute=0, polish=0, regrow=0, relocate=False)
    # colony iterations per objective: the default planner's ratio leans on its beams
    default_its = {"ratio": 5, "best-prefix": 25, "expected-time": 25}
    colony_its = dict.fromkeys(default_its, 40)
    for label, extra, iterations in (("default", {}, default_its), ("colony only", plain, colony_its)):
        for objective, its in iterations.items():
            ts, qs = [], []
            for inst in range(n_instances):
                values, times, nb = viewpoint_instance(seed=inst)
                kw = dict(start=0, neighbours=nb, max_steps=30, objective=objective, **extra)
                aco.plan_search_path(values, times, seed=0, iterations=1, **kw)  # load the compiled kernels
                ref = max(aco.plan_search_path(values, times, seed=100 + r, iterations=20 * its, **kw).quality
                          for r in range(2))
                for seed in range(5):
                    t0 = time.perf_counter()
                    plan = aco.plan_search_path(values, times, seed=seed, iterations=its, **kw)
                    ts.append(time.perf_counter() - t0)
                    qs.append(plan.quality / ref)
            within = [q >= 0.99 for q in qs]
            half = len(qs) // 2
            print(f"{label:<13}{objective:<15}{its:>11}{statistics.median(ts) * 1e3:>11.1f}{max(ts) * 1e3:>8.1f}"
                  f"{statistics.mean(within):>15.2f}{statistics.mean(within[:half]):>6.2f}"
                  f"{statistics.mean(within[half:]):>7.2f}{min(qs):>8.4f}{statistics.mean(qs):>8.4f}"
                  f"{statistics.median(qs):>8.4f}")


if __name__ == "__main__":
    tsplib_part()
    path_part()
