"""The search-path planner's scoring: the compiled scores against their array form (the
reference), per call of a colony's iteration (16 ants, 12 moves, 400 viewpoints) and per plan
of a bounded floor decision's size (400 viewpoints, 16 candidates, 40 iterations), side by
side, with whether they are equal to the bit.

    .venv/bin/python benchmarks/scoring.py
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _common import timed  # noqa: E402

import chainsearch.aco._plan as plan  # noqa: E402
from chainsearch import aco  # noqa: E402
from chainsearch.aco._scoring import _array_scores, score_paths  # noqa: E402


def main() -> None:
    rng = np.random.default_rng(0)
    n = 400
    xy = rng.random((n, 2)) * 16
    times = np.sqrt(((xy[:, None] - xy[None]) ** 2).sum(-1)) / 0.5
    values = rng.random(n) ** 6
    paths = rng.integers(0, n, (16, 13))
    paths[3, 9:] = -1  # one ant cut short
    print(f"{'':<44}{'array form':>14}{'compiled':>12}{'ratio':>8}{'equal':>7}")
    for objective, leftover in (("expected-time", 30.0), ("ratio", 0.0)):
        t_ref, ref = timed(lambda: _array_scores(paths, values, times, False, objective, leftover), repeats=501)
        t_new, new = timed(lambda: score_paths(paths, values, times, False, objective, leftover), repeats=501)
        equal = all(np.array_equal(a, b) for a, b in zip(ref, new))
        print(f"{'scores of 16 ants, ' + objective:<44}{t_ref * 1e6:>11.1f} us{t_new * 1e6:>9.1f} us"
              f"{t_ref / t_new:>7.1f}x{str(equal):>7}")
    kw = dict(start=0, max_steps=12, seed=3, iterations=40, objective="expected-time", leftover_time=30.0,
              neighbours=aco.nearest_neighbours(times, 16))
    t_new, a = timed(lambda: aco.plan_search_path(values, times, **kw), repeats=21)
    plan.score_paths = _array_scores
    t_ref, b = timed(lambda: aco.plan_search_path(values, times, **kw), repeats=21)
    plan.score_paths = score_paths
    equal = a.path.tolist() == b.path.tolist() and a.quality == b.quality
    print(f"{'one plan, 400 viewpoints, 40 iterations':<44}{t_ref * 1e3:>11.1f} ms{t_new * 1e3:>9.1f} ms"
          f"{t_ref / t_new:>7.1f}x{str(equal):>7}")


if __name__ == "__main__":
    main()
