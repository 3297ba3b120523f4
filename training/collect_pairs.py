"""Collect labelled image pairs in the training houses (paper section 4: 300 pairs per house).

    python training/collect_pairs.py                       # datasets/pairs/training-pairs.csv
    python training/collect_pairs.py --pairs 20 --houses 1 -o /tmp/sample.csv --images /tmp/img
"""

from __future__ import annotations

import argparse
from pathlib import Path

import pandas as pd
from tqdm import tqdm

import chainsearch as cs
from chainsearch.world import House
from chainsearch.world.training import collect_pairs


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--houses-dir", default="datasets/houses/train")
    ap.add_argument("--houses", type=int, default=None, help="use only the first N houses")
    ap.add_argument("--pairs", type=int, default=300, help="pairs per house")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--images", default=None, help="folder for the label images (PNG); none by default")
    ap.add_argument("-o", "--output", default="datasets/pairs/training-pairs.csv")
    args = ap.parse_args()
    paths = sorted(Path(args.houses_dir).glob("*.json"))[: args.houses]
    frames = []
    for i, path in enumerate(tqdm(paths, desc="houses", unit="house")):
        house = House.load(path)
        frames.append(collect_pairs(house, args.pairs, seed=args.seed + i, image_dir=args.images,
                                    pair_offset=i * args.pairs))
    df = pd.concat(frames, ignore_index=True).drop(columns=["x", "y", "yaw"])
    df = df[df["room"] != "unknown"]
    df = df[df.groupby("pair")["view"].transform("count") == 2]
    cs.write_pairs(df, args.output)
    print(f"wrote {len(df) // 2} pairs from {len(paths)} houses to {args.output}")


if __name__ == "__main__":
    main()
