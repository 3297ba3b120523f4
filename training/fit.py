"""Fit the default search parameters from the collected training pairs.

    python training/fit.py                  # datasets/params/default.json
    python training/fit.py --floors         # datasets/params/floors.json: the houses' pairs and the floors'

With ``--floors`` the rooms are ``chainsearch.world.FLOOR_ROOMS`` (the houses' seven and the
corridor) and the pairs those of the training houses and of the training floors together.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import pandas as pd

import chainsearch as cs
from chainsearch.world import FLOOR_ROOMS, ROOMS, object_table


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("pairs", nargs="*", help="labelled-pair files (default: the houses', and the floors' with --floors)")
    ap.add_argument("--floors", action="store_true", help="fit the floors' parameters (rooms with the corridor)")
    ap.add_argument("-o", "--output", default=None, help="default datasets/params/default.json (floors.json with --floors)")
    ap.add_argument("--pseudocount", type=float, default=1.0)
    args = ap.parse_args()
    files = args.pairs or (["datasets/pairs/training-pairs.csv"]
                           + (["datasets/pairs/floor-pairs.csv"] if args.floors else []))
    output = args.output or ("datasets/params/floors.json" if args.floors else "datasets/params/default.json")
    rooms = FLOOR_ROOMS if args.floors else ROOMS
    frames, offset = [], 0
    for f in files:  # pair ids renumbered so that the files' ids do not collide
        df = cs.read_pairs(f)
        codes, _ = pd.factorize(df["pair"])
        frames.append(df.assign(pair=codes + offset))
        offset += int(codes.max()) + 1
    pairs = frames[0] if len(frames) == 1 else pd.concat(frames, ignore_index=True)
    params = cs.fit_search_parameters(pairs, rooms=list(rooms), categories=sorted(object_table()["category"]),
                                      pseudocount=args.pseudocount)
    Path(output).parent.mkdir(parents=True, exist_ok=True)
    params.save(output)
    print(params.summary())
    print(f"wrote {output}")


if __name__ == "__main__":
    main()
