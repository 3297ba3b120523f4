"""Write a small synthetic labelled-pair file from an explicit generative model.

This is *not* data collected in simulated houses (``training/collect_pairs.py`` does that once the
world simulator exists); it is a small, transparent file for the learning tutorial and tests:
rooms and objects drawn from the hand-written commonsense table below, two adjacent views in the
same room with probability 0.75, and a detector with 5% misses and 1% false reports.

    python training/synthesize_pairs.py -o datasets/pairs/example-pairs.csv
"""

from __future__ import annotations

import argparse

import numpy as np
import pandas as pd

import chainsearch as cs

ROOMS = ["kitchen", "dining room", "living room", "dressing room", "bedroom", "study", "bathroom"]
#: P(object in view | room), hand-written commonsense for the example.
TABLE = {
    "kitchen": {"refrigerator": 0.5, "coffeemaker": 0.35, "microwave": 0.35, "mug": 0.4, "sink": 0.4, "plate": 0.3},
    "dining room": {"plate": 0.4, "chair": 0.7, "table": 0.7, "mug": 0.15, "plant": 0.15},
    "living room": {"sofa": 0.6, "television": 0.45, "remote": 0.3, "plant": 0.3, "book": 0.2, "pillow": 0.2},
    "dressing room": {"wardrobe": 0.6, "mirror": 0.4, "shoe": 0.4, "hanger": 0.35},
    "bedroom": {"bed": 0.7, "pillow": 0.6, "lamp": 0.35, "wardrobe": 0.2, "book": 0.15, "alarm clock": 0.3},
    "study": {"desk": 0.6, "laptop": 0.45, "book": 0.5, "chair": 0.4, "lamp": 0.3},
    "bathroom": {"toothbrush": 0.45, "toothpaste": 0.4, "towel": 0.55, "toilet": 0.5, "mirror": 0.45, "sink": 0.5},
}
CATEGORIES = sorted({c for row in TABLE.values() for c in row})


def synthesize(n_envs: int = 3, pairs_per_env: int = 50, *, seed: int = 0) -> pd.DataFrame:
    rng = np.random.default_rng(seed)
    rows = []
    pid = 0
    for e in range(n_envs):
        for _ in range(pairs_per_env):
            r0 = ROOMS[rng.integers(len(ROOMS))]
            r1 = r0 if rng.random() < 0.75 else ROOMS[rng.integers(len(ROOMS))]
            for view, room in enumerate((r0, r1)):
                objects = [c for c in CATEGORIES if rng.random() < TABLE[room].get(c, 0.01)]
                detections = [c for c in CATEGORIES if rng.random() < (0.95 if c in objects else 0.01)]
                rows.append({"pair": pid, "view": view, "environment": f"synthetic-{e}", "room": room,
                             "objects": objects, "detections": detections})
            pid += 1
    return pd.DataFrame(rows)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("-o", "--output", default="datasets/pairs/example-pairs.csv")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    df = synthesize(seed=args.seed)
    cs.write_pairs(df, args.output)
    print(f"wrote {len(df) // 2} pairs ({len(df)} images) to {args.output}")


if __name__ == "__main__":
    main()
