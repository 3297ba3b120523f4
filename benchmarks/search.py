"""The search: a reduced experiment with every method, and the cost of one replan.

    .venv/bin/python benchmarks/search.py            # 12 houses x 5 trials, all methods, 2 jobs
    .venv/bin/python benchmarks/search.py --replan   # one replan's model and inference, against
                                                     # building the model one call at a time, and
                                                     # the E/O form against looks as likelihoods
    .venv/bin/python benchmarks/search.py --skip-replan --methods chain-graph --option strength=0.5

The reduced experiment prints the paper's Tables 1-2 per method (mean and SD of search time and
floor area seen), success, SPL, the ratio to the oracle, the chain-graph method's time over
coverage's and random's, and the compute per replan by phase.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import median_time, parse_options  # noqa: E402

import chainsearch as cs  # noqa: E402
from chainsearch._datasets import dataset_path  # noqa: E402
from chainsearch.experiments import PHASES, run, summary  # noqa: E402
from chainsearch.model.document import _resolve  # noqa: E402
from chainsearch.search.model import (  # noqa: E402
    ENVIRONMENT_TEMPLATE, detection_evidence, environment_inputs, environment_model)
from chainsearch.world import House  # noqa: E402


def reduced_experiment(n_houses: int, n_trials: int, jobs: int, time_limit: float, methods=None, **options) -> None:
    files = sorted(Path(dataset_path("houses", "eval")).glob("*.json"))
    step = max(1, len(files) // n_houses)
    houses = [House.load(f) for f in files[::step][:n_houses]]
    methods = methods or cs.search.methods()
    print(f"{len(houses)} houses x {n_trials} trials x {len(methods)} methods, {jobs} jobs, time limit "
          f"{time_limit:.0f} s, options {options or 'none'}")
    t0 = time.perf_counter()
    df = run(houses, methods=methods, n_trials=n_trials, seed=1, n_jobs=jobs, time_limit=time_limit, progress=False,
             **options)
    wall = time.perf_counter() - t0
    table = summary(df)
    with pd.option_context("display.width", 200, "display.max_columns", 20):
        print(table.round(3).to_string())
    mean = table["time mean (s)"]
    if "chain-graph" in mean:
        for base in ("coverage", "random"):
            if base in mean:
                print(f"chain-graph mean time / {base}: {mean['chain-graph'] / mean[base]:.3f}")
        for m in ("probability-only", "greedy"):
            if m in mean:
                print(f"ablation {m}: mean time {mean[m]:.1f} s against chain-graph {mean['chain-graph']:.1f} s")
    model_based = df[(df["replans"] > 0) & (df[[f"{p}_s" for p in PHASES]].sum(axis=1) > 0)]
    per = model_based.groupby("method")[[f"{p}_s" for p in PHASES]].sum().div(
        model_based.groupby("method")["replans"].sum(), axis=0) * 1000
    print("compute per replan (ms), by phase:")
    print(per.round(1).to_string())
    print(f"wall time {wall:.0f} s")


def _one_at_a_time(items) -> cs.ChainGraph:
    """The reference: the same model built with one checked add_* call per entry."""
    g = cs.ChainGraph()
    for name, states in items["variables"]:
        g.add_variable(name, states)
    for scope, table in items["potentials"]:
        g.add_potential(scope, table)
    for child, parents, table in items["cpds"]:
        g.add_cpd(child, parents, table)
    return g


def replan_cost(repeats: int) -> None:
    params = cs.search.default_parameters()
    n = 480  # 60 nodes x 8 headings: a fully mapped 13.5 m x 9 m house
    ids = [f"{i // 8}#{i % 8}" for i in range(n)]
    links = [(i, j) for i in range(n) for j in range(i + 1, min(n, i + 12))]
    obs = {ids[i]: frozenset({"sofa"} if i % 3 else ()) for i in range(0, 300, 2)}  # 150 looks
    ev = detection_evidence(obs, params.categories)

    def ours():
        g = environment_model(ids, links, params, target="toothbrush", observed=list(obs))
        return cs.sample(g, ev, n_samples=60, n_chains=2, burn_in=20, seed=0)

    # the reference's items: what the document builder expands, added one call at a time
    g0 = environment_model(ids, links, params, target="toothbrush", observed=list(obs))
    index, tables = environment_inputs(ids, links, params, target="toothbrush", observed=list(obs))
    items = {k: [item for _, item in v] for k, v in _resolve(ENVIRONMENT_TEMPLATE, index, tables).items()}

    def reference():
        g = _one_at_a_time(items)
        return cs.sample(g, ev, n_samples=60, n_chains=2, burn_in=20, seed=0)

    ref_model = _one_at_a_time(items)
    assert ref_model == g0, "the two builds differ"
    a, b = ours(), reference()
    np.testing.assert_array_equal(a.draws, b.draws)
    print(f"search model: {len(g0)} variables, {len(g0.factors())} factors ({len(obs)} of {n} viewpoints looked from)")
    t_ours = median_time(ours, repeats=repeats)
    t_ref = median_time(reference, repeats=repeats)
    t_build = median_time(lambda: environment_model(ids, links, params, target="toothbrush", observed=list(obs)), repeats=repeats)
    t_build_ref = median_time(lambda: _one_at_a_time(items), repeats=repeats)
    print(f"{'':28s}{'ours':>10s}{'one call each':>16s}{'ratio':>8s}")
    print(f"{'build the model (ms)':28s}{t_build * 1e3:10.1f}{t_build_ref * 1e3:16.1f}{t_build_ref / t_build:8.2f}")
    print(f"{'build + sample (ms)':28s}{t_ours * 1e3:10.1f}{t_ref * 1e3:16.1f}{t_ref / t_ours:8.2f}")

    # the form the search uses: each look as a likelihood potential on its room
    def short_model():
        return environment_model(ids, links, params, target="toothbrush", detections=obs)

    def short():
        return cs.sample(short_model(), n_samples=60, n_chains=2, burn_in=20, seed=0)

    c = short()
    rooms = [f"V[{v}]" for v in ids]
    cols = [list(r.kept_variables).index(v) for r in (a, c) for v in rooms]
    np.testing.assert_array_equal(a.kept_draws[:, :, cols[:n]], c.kept_draws[:, :, cols[n:]])
    g1 = short_model()
    print(f"detections as likelihoods: {len(g1)} variables, {len(g1.factors())} factors, the same room draws")
    t_short_build = median_time(short_model, repeats=repeats)
    t_short = median_time(short, repeats=repeats)
    print(f"{'':28s}{'E/O form':>10s}{'likelihoods':>16s}{'ratio':>8s}")
    print(f"{'build the model (ms)':28s}{t_build * 1e3:10.1f}{t_short_build * 1e3:16.1f}{t_build / t_short_build:8.2f}")
    print(f"{'build + sample (ms)':28s}{t_ours * 1e3:10.1f}{t_short * 1e3:16.1f}{t_ours / t_short:8.2f}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--replan", action="store_true", help="only the replan cost")
    ap.add_argument("--houses", type=int, default=12)
    ap.add_argument("--trials", type=int, default=5)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--time-limit", type=float, default=600.0)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--methods", default=None, help="comma-separated (default: every method)")
    ap.add_argument("--option", action="append", default=[], metavar="KEY=VALUE",
                    help="a method option, e.g. strength=0.5 (repeatable)")
    ap.add_argument("--skip-replan", action="store_true", help="only the reduced experiment")
    args = ap.parse_args()
    options = parse_options(args.option)
    if not args.skip_replan:
        replan_cost(args.repeats)
    if not args.replan:
        methods = args.methods.split(",") if args.methods else None
        reduced_experiment(args.houses, args.trials, args.jobs, args.time_limit, methods, **options)


if __name__ == "__main__":
    main()
