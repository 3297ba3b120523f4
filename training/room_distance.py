"""How often two viewpoints of a training house show the same room, by their distance apart.

    python training/room_distance.py        # prints the table (about 30 s)

A pairwise model whose links all favour equal rooms (every table with a positive contrast) can
only make two viewpoints more alike than their unary tables say, at any distance. The table
shows where the data disagree: past about 5 m two viewpoints show the same room less often than
two independent draws from the room frequencies would, since a house has one kitchen and one
living room (the design notes, "Learned links").
"""

from __future__ import annotations

import argparse
import glob

import numpy as np
import pandas as pd

import chainsearch as cs
from chainsearch.search.calibrate import _house_truth
from chainsearch.world import House


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--houses", default="datasets/houses/train/*.json")
    ap.add_argument("--bins", default="0,1,3,5,8,12,20,60", help="distance bin edges in metres")
    args = ap.parse_args()
    rooms = list(cs.search.default_parameters().rooms)
    edges = np.array([float(b) for b in args.bins.split(",")])
    same = np.zeros(len(edges) - 1)
    pairs = np.zeros(len(edges) - 1)
    labels = []
    for f in sorted(glob.glob(args.houses)):
        _, _, vp, room_of, _ = _house_truth(House.load(f), rooms, (), None)
        ok = room_of >= 0
        xy, r = np.asarray(vp.poses)[ok, :2], room_of[ok]
        labels.append(r)
        iu = np.triu_indices(len(r), 1)
        d = np.linalg.norm(xy[iu[0]] - xy[iu[1]], axis=1)
        b = np.digitize(d, edges) - 1
        inside = (b >= 0) & (b < len(pairs))
        pairs += np.bincount(b[inside], minlength=len(pairs))
        same += np.bincount(b[inside], weights=(r[iu[0]] == r[iu[1]])[inside], minlength=len(pairs))
    freq = np.bincount(np.concatenate(labels), minlength=len(rooms)) / sum(map(len, labels))
    table = pd.DataFrame({"distance (m)": [f"{a:g}-{b:g}" for a, b in zip(edges[:-1], edges[1:])],
                          "pairs": pairs.astype(int), "P(same room)": (same / np.maximum(pairs, 1)).round(3)})
    print(table.to_string(index=False))
    print(f"two independent draws from the room frequencies: P(same room) = {float(freq @ freq):.3f}")


if __name__ == "__main__":
    main()
