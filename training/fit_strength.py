"""Fit the strength of the environment model's room links on the training houses.

    python training/fit_strength.py        # prints the held-out scores and the fitted strength

See ``chainsearch.search.calibrate`` for what is scored. The fitted strength (0.1) predicts the
held-out rooms and objects best, but searched slower in the 600-trial experiment than the
counted potential (strength 1), which the search keeps (``docs/results.md``).
"""

from __future__ import annotations

import argparse
import glob

import chainsearch as cs
from chainsearch.search.calibrate import fit_link_strength, link_strength_scores
from chainsearch.world import House


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--houses", default="datasets/houses/train/*.json")
    ap.add_argument("--strengths", default="0,0.05,0.1,0.15,0.2,0.3,0.5,1")
    ap.add_argument("--patterns", type=int, default=3, help="places looked around per house")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    houses = [House.load(f) for f in sorted(glob.glob(args.houses))]
    strengths = [float(s) for s in args.strengths.split(",")]
    scores = link_strength_scores(houses, cs.search.default_parameters(), strengths, n_patterns=args.patterns,
                                  seed=args.seed, progress=True)
    table = scores.groupby(["strength", "region"])[["object_score", "room_score"]].mean().unstack("region")
    print(f"{len(houses)} houses x {args.patterns} places; mean held-out log scores per unobserved viewpoint")
    print(table.round(3).to_string())
    print(f"fitted strength: {fit_link_strength(scores):g}")


if __name__ == "__main__":
    main()
