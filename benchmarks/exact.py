"""Exact inference: all single-variable marginals, chainsearch vs pgmpy's VariableElimination.

Prints, for each model, the median time of both in the same run and their ratio. Models:
child.bif (from ../shared/data, skipped when absent) and a 12-variable, 7-state pairwise model
(a 3 x 4 grid of random positive potentials).
"""

from __future__ import annotations

import sys
import warnings
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
warnings.filterwarnings("ignore", category=FutureWarning)

import chainsearch as cs  # noqa: E402
from _common import median_time  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
BIF = ROOT / ".." / "shared" / "data" / "real" / "bif" / "child.bif"


def grid_model(rows: int = 3, cols: int = 4, k: int = 7, seed: int = 0) -> cs.ChainGraph:
    rng = np.random.default_rng(seed)
    g = cs.ChainGraph()
    name = lambda r, c: f"x{r}{c}"  # noqa: E731
    for r in range(rows):
        for c in range(cols):
            g.add_variable(name(r, c), [f"s{i}" for i in range(k)])
            g.add_potential([name(r, c)], rng.random(k) + 0.1)
    for r in range(rows):
        for c in range(cols):
            if c + 1 < cols:
                g.add_potential([name(r, c), name(r, c + 1)], rng.random((k, k)) + 0.1)
            if r + 1 < rows:
                g.add_potential([name(r, c), name(r + 1, c)], rng.random((k, k)) + 0.1)
    return g


def compare(label: str, g: cs.ChainGraph, pg_model, evidence: dict) -> None:
    from pgmpy.inference import VariableElimination

    ve = VariableElimination(pg_model)
    names = [v for v in g.variables if v not in evidence]

    def ours():
        fresh = g.copy()  # a new model, so nothing is cached: the whole job is timed, normalisers included
        return cs.exact_marginals(fresh, evidence=evidence)

    def theirs():
        return {v: ve.query([v], evidence=evidence or None, show_progress=False) for v in names}

    a, b = ours(), theirs()
    err = max(
        float(np.abs(a[v] - np.array([b[v].values[b[v].state_names[v].index(s)] for s in g.states(v)]) / b[v].values.sum()).max())
        for v in names
    )
    t_ours = median_time(ours, repeats=7)
    t_pg = median_time(theirs, repeats=3)
    print(
        f"{label:<34} chainsearch {t_ours * 1e3:9.2f} ms   pgmpy VE {t_pg * 1e3:9.2f} ms   "
        f"ratio pgmpy/ours {t_pg / t_ours:7.1f}x   max |diff| {err:.1e}"
    )


def main() -> None:
    print("all single-variable marginals, median wall time")
    if BIF.exists():
        from pgmpy.readwrite import BIFReader

        bn = BIFReader(str(BIF)).get_model()
        g = cs.from_pgmpy(bn)
        compare("child.bif (20 vars), no evidence", g, bn, {})
        compare("child.bif, 2 observed leaves", g, bn, {"LowerBodyO2": "<5", "CO2Report": ">=7.5"})
    else:
        print("child.bif: ../shared/data absent, skipped")
    g = grid_model()
    mn = cs.to_pgmpy(g)
    compare("pairwise 3x4 grid, 7 states", g, mn, {})
    compare("pairwise 3x4 grid, 1 observed", g, mn, {"x00": "s3"})


if __name__ == "__main__":
    main()
