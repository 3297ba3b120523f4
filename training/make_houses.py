"""Generate the shipped houses: 60 evaluation houses (5 structures x 12 arrangements, as in the
paper) and 20 training houses (5 structures x 4 arrangements, other seeds): parameters are never
fitted on the houses they are evaluated in.

    python training/make_houses.py            # writes datasets/houses/{eval,train}/*.json
"""

from __future__ import annotations

import argparse
from pathlib import Path

from chainsearch.world import generate_house

EVAL_SEED, TRAIN_SEED = 1000, 5000


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--out", default="datasets/houses")
    ap.add_argument("--eval-per-structure", type=int, default=12)
    ap.add_argument("--train-per-structure", type=int, default=4)
    args = ap.parse_args()
    for split, per, base in (("eval", args.eval_per_structure, EVAL_SEED), ("train", args.train_per_structure, TRAIN_SEED)):
        folder = Path(args.out) / split
        folder.mkdir(parents=True, exist_ok=True)
        for s in range(5):
            for k in range(per):
                name = f"{split}-s{s}-{k:02d}"
                generate_house(s, seed=base + 100 * s + k, name=name).save(folder / f"{name}.json")
        print(f"wrote {5 * per} houses to {folder}")


if __name__ == "__main__":
    main()
