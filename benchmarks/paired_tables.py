"""Two runs of one experiment, paired by house and trial: each method's mean time before and
after, the mean paired difference with its 95% interval, success and median.

    python benchmarks/paired_tables.py [NEW.parquet OLD.parquet]

By default the current Table 1 against the one before honest motion (``docs/results/``).
"""

import sys
from pathlib import Path

import pandas as pd

import chainsearch as cs

HERE = Path(__file__).resolve().parent.parent / "docs" / "results"


def main(new_path: str, old_path: str) -> None:
    new, old = pd.read_parquet(new_path), pd.read_parquet(old_path)
    print(cs.experiments.summary(new).round(3).to_string())
    m = new.merge(old, on=["house", "trial", "method"], suffixes=("", " old"))
    same_start = (m["start"].apply(tuple) == m["start old"].apply(tuple)).mean()
    print(f"paired trials {len(m)}, same target {(m['target'] == m['target old']).mean():.2f}, "
          f"same start {same_start:.2f}")
    both = pd.concat([new.assign(method=new["method"] + " (new)"), old.assign(method=old["method"] + " (old)")])
    for meth in dict.fromkeys(new["method"]):
        if meth not in set(old["method"]):
            continue
        sub = both[both["method"].isin([f"{meth} (new)", f"{meth} (old)"])]
        r = cs.experiments.paired(sub, f"{meth} (old)").iloc[0]
        o, n = old[old.method == meth], new[new.method == meth]
        print(f"{meth:12s} old {r['against mean']:7.1f} s  new {r['mean']:7.1f} s  diff {r['diff']:+6.1f} s  "
              f"95% [{r['low']:+.1f}, {r['high']:+.1f}]  success {o.found.mean():.3f} -> {n.found.mean():.3f}  "
              f"median {o.time_s.median():.1f} -> {n.time_s.median():.1f}")


if __name__ == "__main__":
    args = sys.argv[1:] or [str(HERE / "experiment-600-current.parquet"),
                            str(HERE / "experiment-600-before-honest-motion.parquet")]
    main(*args)
