"""Fit the default search parameters from the collected training pairs.

    python training/fit.py                  # datasets/params/default.json
"""

from __future__ import annotations

import argparse

import chainsearch as cs
from chainsearch.world import ROOMS, object_table


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("pairs", nargs="?", default="datasets/pairs/training-pairs.csv")
    ap.add_argument("-o", "--output", default="datasets/params/default.json")
    ap.add_argument("--pseudocount", type=float, default=1.0)
    args = ap.parse_args()
    params = cs.fit_search_parameters(args.pairs, rooms=list(ROOMS), categories=sorted(object_table()["category"]),
                                      pseudocount=args.pseudocount)
    from pathlib import Path

    Path(args.output).parent.mkdir(parents=True, exist_ok=True)
    params.save(args.output)
    print(params.summary())
    print(f"wrote {args.output}")


if __name__ == "__main__":
    main()
