"""Digests of what the package computes, to show that a refactor changed nothing.

Prints one line per case: the same seed must give the same draws, plans and trials before and
after a change that is meant to keep behaviour. Run it at two commits and compare the lines::

    git stash; .venv/bin/python benchmarks/equivalence.py > before.txt; git stash pop
    .venv/bin/python benchmarks/equivalence.py > after.txt; diff before.txt after.txt

Cases: MCMC draws (gibbs, suwa-todo, metropolis) on a dense viewpoint model, the shipped
two-viewpoint model with evidence, and a BIF network when ../shared/data is there; exact
marginals; TSP tours and search-path plans (every objective) on random instances and, when
present, the TSPLIB files; a sample of experiment trials (every method).
"""

from __future__ import annotations

import hashlib
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from models import viewpoint_chain  # noqa: E402

import chainsearch as cs  # noqa: E402
from chainsearch import aco  # noqa: E402

DATA = Path(__file__).resolve().parents[1] / ".." / "shared" / "data" / "real"


def digest(*arrays) -> str:
    h = hashlib.sha256()
    for a in arrays:
        a = np.ascontiguousarray(np.asarray(a))
        h.update(str(a.dtype).encode() + str(a.shape).encode())
        h.update(a.tobytes())
    return h.hexdigest()[:16]


def sampling() -> None:
    models = {"dense viewpoint chain": (viewpoint_chain(5, 4, k=5), {}),
              "two-viewpoints, O[mug,1]=yes": (cs.datasets.model(), {"O[mug,1]": "yes"})}
    bif = DATA / "bif" / "asia.bif"
    if bif.exists():
        models["asia.bif, dysp=yes"] = (cs.read_bif(bif), {"dysp": "yes"})
    for name, (g, ev) in models.items():
        exact = cs.exact_marginals(g, evidence=ev)
        print(f"exact   {name:32s} {digest(*[exact[v].round(12) for v in g.variables])}")
        for sampler in cs.samplers():
            r = cs.sample(g, evidence=ev, sampler=sampler, n_samples=300, n_chains=3, burn_in=50, seed=7)
            m = r.marginals()
            print(f"sample  {name:32s} {sampler:10s} draws {digest(r.draws)} "
                  f"marginals {digest(*[m[v].round(12) for v in g.variables])}")


def planning() -> None:
    rng = np.random.default_rng(3)
    xy = rng.random((80, 2)) * 1000
    dist = np.floor(np.hypot(*(xy[:, None] - xy[None]).transpose(2, 0, 1)) + 0.5)
    for ls in (None, "2-opt", "2-opt+or-opt"):
        tour, length = aco.solve_tsp(dist, seed=1, iterations=60, local_search=ls)
        print(f"tsp     random-80 {str(ls):14s} length {length:.0f} tour {digest(tour)}")
    for f in sorted((DATA / "tsplib").glob("*.tsp"))[:3] if (DATA / "tsplib").is_dir() else []:
        _, d = aco.read_tsplib(f)
        tour, length = aco.solve_tsp(d, seed=0, iterations=40, local_search="2-opt")
        print(f"tsp     {f.stem:10s} 2-opt          length {length:.0f} tour {digest(tour)}")
    pts = rng.random((240, 2)) * [20, 12]
    times = np.linalg.norm(pts[:, None] - pts[None], axis=-1) + 0.5
    np.fill_diagonal(times, 0)
    values = rng.random(240) ** 6
    nb = [np.argsort(row)[1:9] for row in times]
    for objective in ("ratio", "best-prefix", "expected-time"):
        plan = aco.plan_search_path(values / values.sum(), times, start=0, neighbours=nb, max_steps=25, seed=0,
                                    objective=objective, iterations=20)
        warm = aco.plan_search_path(values / values.sum(), times, start=int(plan.path[1]), neighbours=nb,
                                    max_steps=25, seed=1, objective=objective, iterations=10, warm_start=plan,
                                    visited=[0])
        print(f"plan    240 viewpoints {objective:14s} quality {plan.quality:.12f} path {digest(plan.path)} "
              f"warm {digest(warm.path, warm.pheromone.round(12))}")


def trials() -> None:
    houses = [cs.datasets.house(n) for n in ("eval-s0-03", "eval-s2-07", "eval-s4-01")]
    df = cs.experiments.run(houses, methods=cs.search.methods(), n_trials=2, seed=5, time_limit=120,
                            progress=False, n_jobs=2)
    for (house, method), rows in df.groupby(["house", "method"], sort=False):
        print(f"trials  {house} {method:16s} found {rows['found'].tolist()} "
              f"time {[round(t, 9) for t in rows['time_s']]} path {[round(p, 9) for p in rows['path_length_m']]}")


if __name__ == "__main__":
    sampling()
    planning()
    trials()
