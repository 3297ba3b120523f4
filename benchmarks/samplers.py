"""Sampler speed and mixing, with a pgmpy-factor Gibbs loop as the reference, in one run.

Part 1: 80 viewpoint variables (10 nodes x 8 viewpoints, 7 room states, every viewpoint linked
to all viewpoints of its own and of the neighbouring nodes; random positive potentials
exp(0.3 N(0, 1))). Prints site updates/s (the kernel alone, and with the Rao-Blackwell record
that marginals use), flip rate and median tau_int (in sweeps, over the variables' worst state
indicator) for each sampler, and the same for a single-chain Markov-blanket Gibbs loop written
with pgmpy's DiscreteFactor (pgmpy's own GibbsSampling cannot be built for this model: it
tabulates every joint state of the other variables).

Part 2: the search model's shape (60 nodes, 480 viewpoints, 40 categories, 38,880 variables,
20% of the viewpoints observed): wall time of one inference call (compile with new evidence,
sample, posterior P(E_target, v) at every viewpoint) and its largest error against a 20x longer
run, at two couplings of the room potentials.
"""

from __future__ import annotations

import statistics
import sys
import time
import warnings
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
warnings.filterwarnings("ignore", category=FutureWarning)

import chainsearch as cs  # noqa: E402
from chainsearch.inference.compare import chain_statistics  # noqa: E402
from models import search_shape_model, viewpoint_chain  # noqa: E402


def pgmpy_reference(g: cs.ChainGraph, n_sweeps: int, seed: int = 0) -> tuple[float, float]:
    """Single-chain Markov-blanket Gibbs over pgmpy DiscreteFactors: (updates/s, median tau_int)."""
    from chainsearch.inference.diagnostics import tau_int

    factors = cs.to_pgmpy(g).get_factors()
    names = list(g.variables)
    by_var = {v: [f for f in factors if v in f.variables] for v in names}
    rng = np.random.default_rng(seed)
    x = {v: int(rng.integers(g.cardinality(v))) for v in names}
    draws = np.zeros((n_sweeps, len(names)), dtype=np.int64)
    t0 = time.perf_counter()
    for s in range(n_sweeps):
        for i, v in enumerate(names):
            reduced = []
            for f in by_var[v]:
                ev = [(u, x[u]) for u in f.variables if u != v]
                reduced.append(f.reduce(ev, inplace=False, show_warnings=False) if ev else f)
            prod = reduced[0]
            for r in reduced[1:]:
                prod = prod.product(r, inplace=False)
            p = prod.values / prod.values.sum()
            x[v] = int(rng.choice(len(p), p=p))
            draws[s, i] = x[v]
    rate = n_sweeps * len(names) / (time.perf_counter() - t0)
    k = g.cardinality(names[0])
    ind = (draws[None, :, :, None] == np.arange(k)).reshape(1, n_sweeps, -1).astype(float)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        taus = np.nanmax(tau_int(ind).reshape(len(names), k), axis=1)
    return rate, float(np.nanmedian(taus))


def part1() -> None:
    g = viewpoint_chain(coupling=0.3)
    print("Part 1: 80 viewpoint variables, 7 states, 856 pairwise potentials, 4 chains x 5000 draws")
    print(f"{'sampler':<22}{'kernel M upd/s':>16}{'with RB M upd/s':>17}{'flip rate':>11}{'median tau_int':>16}")
    taus, speeds = {}, {}
    for name in ("gibbs", "suwa-todo", "metropolis"):
        cs.sample(g, sampler=name, n_samples=5, n_chains=1, burn_in=0, seed=0)  # load the compiled kernel
        rates = []
        for rep in range(3):
            r = cs.sample(g, sampler=name, n_samples=5000, burn_in=500, seed=rep, rao_blackwell=False)
            rates.append(r.site_updates_per_second)
        rb = cs.sample(g, sampler=name, n_samples=5000, burn_in=500, seed=0)
        taus[name] = chain_statistics(r)["tau_int_median"]
        speeds[name] = statistics.median(rates)
        print(f"{name:<22}{statistics.median(rates) / 1e6:>16.2f}{rb.site_updates_per_second / 1e6:>17.2f}"
              f"{r.flip_rate:>11.3f}{taus[name]:>16.2f}")
    rate, tau = pgmpy_reference(g, n_sweeps=300)
    print(f"{'pgmpy-factor Gibbs':<22}{rate / 1e6:>16.4f}{'':>17}{'':>11}{tau:>16.2f}")
    print(f"kernel speed over the pgmpy reference: gibbs {speeds['gibbs'] / rate:.0f}x, "
          f"suwa-todo {speeds['suwa-todo'] / rate:.0f}x")
    print(f"tau_int ratio suwa-todo / gibbs: {taus['suwa-todo'] / taus['gibbs']:.2f}")


def part2() -> None:
    print("\nPart 2: search-model shape, 480 viewpoints x 40 categories (38,880 variables), 20% observed")
    print("one inference call = compile with new evidence + sample + P(E_target, v) at all 480 viewpoints")
    print(f"{'coupling':>9} {'sampler':<11}{'chains':>7}{'sweeps':>8}{'median ms':>11}{'max |err|':>11}{'diag ratio':>12}")
    for coupling in (0.01, 0.02):
        g, vps, evidence_for = search_shape_model(coupling=coupling)
        target = [f"E[3,{v}]" for v in vps]
        ratio = g.potentials[-1].table.diagonal().mean()
        ev = evidence_for(0.2, seed=1)
        for name in ("suwa-todo", "gibbs"):
            cs.sample(g, ev, sampler=name, n_samples=2, n_chains=1, burn_in=0, seed=0)
            n_chains, burn_in, n_samples = 2, 20, 60
            ref = cs.sample(g, ev, sampler=name, n_samples=20 * n_samples, n_chains=2 * n_chains,
                            burn_in=10 * burn_in, seed=99).marginals(target)
            times, errs = [], []
            for rep in range(7):
                ev_rep = evidence_for(0.2, seed=1)  # a fresh dict each call, as in a search loop
                t0 = time.perf_counter()
                m = cs.sample(g, ev_rep, sampler=name, n_samples=n_samples, n_chains=n_chains,
                              burn_in=burn_in, seed=rep).marginals(target)
                times.append(time.perf_counter() - t0)
                errs.append(max(abs(m[v][1] - ref[v][1]) for v in target))
            print(f"{coupling:>9} {name:<11}{n_chains:>7}{burn_in + n_samples:>8}"
                  f"{statistics.median(times) * 1e3:>11.1f}{max(errs):>11.4f}{ratio:>12.2f}")


if __name__ == "__main__":
    part1()
    part2()
