"""Sampler speed and mixing, side by side with a plain numpy chromatic Gibbs and pgmpy, in one run.

    .venv/bin/python benchmarks/samplers.py

Part 1, on: the dense viewpoint model (80 room variables of 7 states on 10 nodes x 8 headings,
every two viewpoints of a node and of consecutive nodes linked: 856 pairwise potentials
exp(0.3 N(0, 1)), unary exp(N(0, 1))), its sparse variant (viewpoint k of node n linked to
viewpoint k of node n + 1), an 8 x 10 grid of 7-state variables, the search model of a late
decision in the 22 m x 14.5 m house, and the Bayesian networks of ``../shared/data`` with evidence
(when present). For gibbs and suwa-todo: site updates per second (the sampling alone, no
Rao-Blackwell record; the last column with it), the ratio to the numpy reference in the same run,
ESS per second (median over the variables of the worst state indicator's bulk ESS, over the
sampling seconds) and median tau_int (sweeps), both from the run of seed 0; the same for the
numpy reference (all chains of one colour class at once, over the compiled arrays) and, on the
small networks, pgmpy's own GibbsSampling.

Part 2: the search model's shape (60 nodes, 480 viewpoints, 40 categories, 38,880 variables,
20% of the viewpoints observed): wall time of one inference call (compile with new evidence,
sample, posterior P(E_target, v) at every viewpoint) and its largest error against a 20x longer
run, at two couplings of the room potentials.
"""

from __future__ import annotations

import contextlib
import io
import statistics
import sys
import time
import warnings
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
warnings.filterwarnings("ignore", category=FutureWarning)

import chainsearch as cs  # noqa: E402
from models import search_shape_model  # noqa: E402


def numpy_chromatic_gibbs(m, n_chains: int, n_sweeps: int, seed: int = 0) -> tuple[np.ndarray, float]:
    """A plain numpy chromatic Gibbs sampler over a compiled pairwise model's arrays: the variables
    of one colour class, in all chains at once, drawn from their full conditionals (log domain).
    Returns the draws (chains, sweeps, variables) and the seconds the sweeps took."""
    from chainsearch.inference.sweep import SweepKernel

    rng = np.random.default_rng(seed)
    kp = m.unary.shape[1]
    x = SweepKernel(m, "gibbs").init(rng, n_chains).x.copy()  # the package's starting states (in the support)
    classes = []
    for col in m.colours:
        deg = m.pair_ptr[col + 1] - m.pair_ptr[col]
        inc = np.concatenate([np.arange(m.pair_ptr[i], m.pair_ptr[i + 1]) for i in col]) if deg.sum() else \
            np.zeros(0, np.int64)
        starts = np.concatenate([[0], np.cumsum(deg)[:-1]])
        # factors over three or more variables: each incidence's other variables and strides
        hdeg = m.inc_ptr[col + 1] - m.inc_ptr[col]
        hinc = np.concatenate([np.arange(m.inc_ptr[i], m.inc_ptr[i + 1]) for i in col]) if hdeg.sum() else \
            np.zeros(0, np.int64)
        high = []
        for k, owner in zip(hinc, np.repeat(np.arange(col.size), hdeg)):
            j = slice(m.oth_ptr[k], m.oth_ptr[k + 1])
            high.append((owner, m.inc_off[k], m.oth_var[j], m.oth_stride[j]))
        classes.append((col, m.pair_var[inc], m.pair_off[inc], starts, deg > 0, high))
    log_t = m.pair_log_tables
    states = np.arange(kp)
    draws = np.empty((n_chains, n_sweeps, m.n_kept), dtype=np.int64)
    t0 = time.perf_counter()
    for s in range(n_sweeps):
        for col, ov, off, starts, has, high in classes:
            lw = np.repeat(m.unary[col][None], n_chains, axis=0)  # (C, n, P)
            if ov.size:
                vals = log_t[(off[None, :] + x[:, ov] * kp)[..., None] + states]  # (C, incidences, P)
                # each variable's incidences are contiguous: one segment sum per variable
                lw[:, has] += np.add.reduceat(vals, starts[has], axis=1)
            for owner, base, oth, stride in high:  # (rare) one incidence at a time, all chains at once
                at = base + x[:, oth] @ stride
                card = int(m.cards[col[owner]])
                lw[:, owner, :card] += m.log_tables[at[:, None] + np.arange(card)]
            w = np.exp(lw - lw.max(axis=2, keepdims=True))
            cum = np.cumsum(w, axis=2)
            u = rng.random((n_chains, col.size, 1)) * cum[:, :, -1:]
            x[:, col] = np.minimum((u >= cum).sum(axis=2), m.cards[col] - 1)
        draws[:, s] = x
    return draws, time.perf_counter() - t0


def ess_per_second(draws: np.ndarray, cards: np.ndarray, seconds: float) -> tuple[float, float]:
    """(median over variables of the worst state's bulk ESS per second, median tau_int)."""
    from chainsearch.inference.diagnostics import ess_bulk, tau_int

    C, S, K = draws.shape
    kc = int(cards.max())
    ind = (draws[..., None] == np.arange(kc)).reshape(C, S, K * kc).astype(np.float64)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        eb = np.nanmin(ess_bulk(ind).reshape(K, kc), axis=1)
        ta = np.nanmax(tau_int(ind).reshape(K, kc), axis=1)
    return float(np.nanmedian(eb)) / seconds, float(np.nanmedian(ta))


def pgmpy_gibbs(g: cs.ChainGraph, n_draws: int) -> tuple[float, float] | None:
    """pgmpy's own GibbsSampling on a Bayesian network without evidence (it takes none): (updates/s,
    median tau_int), or None where it cannot be built (it tabulates each variable's conditional over
    every joint state of the others)."""
    from chainsearch.inference.diagnostics import tau_int

    if g.potentials or np.prod([float(g.cardinality(v)) for v in g.variables]) > 2**16:
        return None
    from pgmpy.sampling import GibbsSampling

    from pgmpy.factors.discrete import State
    from pgmpy.sampling import BayesianModelSampling

    model = cs.to_pgmpy(g)
    with contextlib.redirect_stderr(io.StringIO()), warnings.catch_warnings():
        warnings.simplefilter("ignore")
        # a start in the support (a forward sample): a random start may have probability zero,
        # where pgmpy's kernel divides by zero
        first = BayesianModelSampling(model).forward_sample(size=1, seed=0).iloc[0]
        t0 = time.perf_counter()
        sampler = GibbsSampling(model)
        start = [State(v, model.get_cpds(v).state_names[v].index(first[v])) for v in model.nodes()]
        df = sampler.sample(start_state=start, size=n_draws, seed=0)
        seconds = time.perf_counter() - t0
    d = df[list(g.variables)].to_numpy(dtype=np.int64)[None]
    kc = max(g.cardinality(v) for v in g.variables)
    ind = (d[..., None] == np.arange(kc)).reshape(1, n_draws, -1).astype(float)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        tau = float(np.nanmedian(np.nanmax(tau_int(ind).reshape(len(g.variables), kc), axis=1)))
    return n_draws * len(g.variables) / seconds, tau


def late_search_model():
    """The compiled environment model of a late decision in the 22 m x 14.5 m house (eval-s4-02)."""
    from chainsearch.search import model_based
    from chainsearch.search.model import compiled_environment

    last = []

    def keep(*args, **kwargs):
        last[:] = [compiled_environment(*args, **kwargs)]
        return last[0]

    model_based.compiled_environment = keep
    try:
        house = cs.datasets.house("eval-s4-02")
        cs.search.run_trial(house, target=sorted(house.categories)[0], method="chain-graph", seed=0, time_limit=200)
    finally:
        model_based.compiled_environment = compiled_environment
    return last[0]


def models() -> dict:
    from models import dense_viewpoints, lattice

    out = {"dense 10x8 viewpoints, 856 links": (dense_viewpoints(), None, 64),
           "sparse 10x8 viewpoints, 72 links": (dense_viewpoints(sparse=True), None, 64),
           "8 x 10 grid, 7 states": (lattice(), None, 64),
           "search model, late, eval-s4-02": (late_search_model(), None, 16)}
    bifs = Path(__file__).resolve().parents[1] / ".." / "shared" / "data" / "real" / "bif"
    for name, ev in (("asia", {"dysp": "yes"}), ("child", {"LowerBodyO2": "<5"})):
        if (bifs / f"{name}.bif").exists():
            out[f"{name}.bif, {list(ev)[0]}={list(ev.values())[0]}"] = (cs.read_bif(bifs / f"{name}.bif"), ev, 64)
    return out


def part1(n_sweeps: int = 2000) -> None:
    print(f"Part 1: site updates per second and ESS per second, {n_sweeps} sweeps after 200 of burn-in, "
          "median of 3 runs; the numpy reference is a chromatic Gibbs over the same compiled arrays")
    print(f"{'model':<36}{'sampler':<16}{'chains':>7}{'M upd/s':>9}{'x numpy':>9}{'ESS/s':>10}{'tau_int':>9}"
          f"{'M upd/s RB':>12}")
    for label, (g, ev, n_chains) in models().items():
        m = g if isinstance(g, cs.inference.CompiledModel) else cs.inference.compile_model(g, ev)
        ref = None
        try:
            rates, ess = [], []
            for rep in range(3):
                d, sec = numpy_chromatic_gibbs(m, n_chains, max(200, n_sweeps // 10), seed=rep)
                rates.append(d.shape[0] * d.shape[1] * d.shape[2] / sec)
                ess.append(ess_per_second(d, m.cards, sec))
            ref = statistics.median(rates)
            e, t = ess[0]  # mixing from the run of seed 0, the same chains in every run of this script
            print(f"{label:<36}{'numpy chromatic':<16}{n_chains:>7}{ref / 1e6:>9.3f}{1.0:>9.2f}{e:>10.0f}{t:>9.2f}")
        except ValueError as exc:
            print(f"{label:<36}{'numpy chromatic':<16}{'':>7}  n/a ({exc})")
        for name in ("gibbs", "suwa-todo"):
            cs.sample(m, sampler=name, n_samples=2, n_chains=1, burn_in=0, seed=0)  # the compiled kernel, loaded
            runs = []
            for rep in range(3):
                r = cs.sample(m, sampler=name, n_samples=n_sweeps, n_chains=n_chains, burn_in=200, seed=rep,
                              rao_blackwell=False)
                runs.append((r.site_updates_per_second, r))
            rate = statistics.median(x[0] for x in runs)
            r = runs[0][1]  # mixing from the run of seed 0 (the median speed may be another seed's)
            e, t = ess_per_second(r.kept_draws.astype(np.int64), m.cards, r.sampling_time)
            # with the Rao-Blackwell record (every full conditional kept), as marginals use by default
            rb = statistics.median(cs.sample(m, sampler=name, n_samples=n_sweeps, n_chains=n_chains, burn_in=200,
                                             seed=rep).site_updates_per_second for rep in range(3))
            ratio = f"{rate / ref:>9.2f}" if ref else f"{'':>9}"
            print(f"{'':<36}{name:<16}{n_chains:>7}{rate / 1e6:>9.3f}{ratio}{e:>10.0f}{t:>9.2f}{rb / 1e6:>12.3f}")
        if not isinstance(g, cs.inference.CompiledModel):
            pg = pgmpy_gibbs(g, 2000)
            if pg is None and not g.potentials:
                print(f"{'':<36}{'pgmpy Gibbs':<16}{'':>7}  not built: it tabulates each variable's conditional "
                      "over every joint state of the others")
            if pg is not None:
                print(f"{'':<36}{'pgmpy Gibbs':<16}{1:>7}{pg[0] / 1e6:>9.4f}{'':>9}{'':>10}{pg[1]:>9.2f}"
                      "   (no evidence: pgmpy's GibbsSampling takes none)")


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
    part1(int(sys.argv[1]) if len(sys.argv) > 1 else 2000)
    part2()
