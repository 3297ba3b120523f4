"""Table 3 of the results: the searches of a real map, per method and per target.

    python benchmarks/real_map_tables.py [TABLE.parquet ...]

For each table (rows of ``chainsearch experiment``): mean, SD, median, success and SPL per
method with the mean over the oracle's; the mean time per target and method with the number of
trials; and the chain-graph method's mean over coverage's and random's, with a paired bootstrap
interval. By default the shipped Table 3 runs (``docs/results/``).
"""

import sys
from pathlib import Path

import pandas as pd

import chainsearch as cs

HERE = Path(__file__).resolve().parent.parent / "docs" / "results"
DEFAULT = ["aws-small-house-88-categories.parquet", "aws-bookstore-80.parquet"]


def main(paths) -> None:
    for path in paths:
        df = pd.read_parquet(path)
        houses = ", ".join(dict.fromkeys(df["house"]))
        print(f"== {Path(path).name}: {houses}; {len(df)} rows; backend {', '.join(dict.fromkeys(df['backend']))}")
        table = cs.experiments.summary(df)
        table["median"] = df.groupby("method", sort=False)["time_s"].median()
        cols = ["time mean (s)", "time SD", "median", "success", "SPL", "x oracle", "trials"]
        print(table[[c for c in cols if c in table]].round(3).to_string())
        by_target = df.pivot_table(index="target", columns="method", values="time_s", aggfunc="mean", sort=True)
        by_target = by_target[list(dict.fromkeys(df["method"]))]
        by_target["trials"] = df[df["method"] == df["method"].iloc[0]].groupby("target").size()
        print(by_target.round(1).to_string())
        for against in ("coverage", "random"):
            if {"chain-graph", against} <= set(df["method"]):
                r = cs.experiments.mean_ratio(df, "chain-graph", against)
                print(f"chain-graph / {against}: {r['ratio']:.3f}  95% [{r['low']:.3f}, {r['high']:.3f}]  "
                      f"({r['trials']} paired trials)")
        print()


if __name__ == "__main__":
    main(sys.argv[1:] or [str(HERE / name) for name in DEFAULT])
