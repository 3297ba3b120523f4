"""Generate the shipped large floors: 10 evaluation floors of 576-1,000 m² and 6 training floors
(other seeds and sizes), units of two to five rooms on both sides of a corridor
(``chainsearch.world.generate_floor``).

    python training/make_floors.py            # writes datasets/floors/{eval,train}/*.json
"""

from __future__ import annotations

import argparse
from pathlib import Path

from chainsearch.world import generate_floor

EVAL_SEED, TRAIN_SEED = 7000, 8000
#: Length x width in metres of each floor, in order.
EVAL_SIZES = [(40, 25), (36, 20), (40, 22), (32, 18), (40, 24), (30, 20), (38, 22), (42, 20), (34, 22), (36, 24)]
TRAIN_SIZES = [(40, 22), (34, 20), (38, 24), (30, 18), (42, 22), (36, 22)]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default="datasets/floors")
    args = ap.parse_args()
    for split, sizes, base in (("eval", EVAL_SIZES, EVAL_SEED), ("train", TRAIN_SIZES, TRAIN_SEED)):
        folder = Path(args.out) / split
        folder.mkdir(parents=True, exist_ok=True)
        for k, size in enumerate(sizes):
            name = f"{split}-floor-{k:02d}"
            floor = generate_floor(base + k, size=size, name=name)
            floor.save(folder / f"{name}.json")
            print(f"{name}: {floor!r}, {floor.floor_area():.0f} m²")


if __name__ == "__main__":
    main()
