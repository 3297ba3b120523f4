"""Fit the strength of the environment model's room links on the training houses.

    python training/fit_strength.py        # prints the held-out scores and the fitted strength

It scores the learned links (``datasets/params/links.json``, ``training/fit_links.py``) on the
same looks beside the counted ones at every strength.

See ``chainsearch.search.calibrate`` for what is scored. The fitted strength (0.1) predicts the
held-out rooms and objects best, but searched slower in the 600-trial experiment than the
counted potential (strength 1), which the search keeps (``docs/results.md``).
"""

from __future__ import annotations

import argparse
import glob

import chainsearch as cs
from chainsearch.learning import LinkPotentials
from chainsearch.search.calibrate import fit_link_strength, link_strength_scores
from chainsearch.world import House


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--houses", default="datasets/houses/train/*.json")
    ap.add_argument("--strengths", default="0,0.05,0.1,0.15,0.2,0.3,0.5,1")
    ap.add_argument("--patterns", type=int, default=3, help="places looked around per house")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--learned", default="datasets/params/links.json",
                    help="learned link potentials to score beside the counted ones ('' for none)")
    ap.add_argument("--samples", type=int, default=60, help="draws per chain (the search's: 60)")
    ap.add_argument("--burn-in", type=int, default=20, help="sweeps before them (the search's: 20)")
    ap.add_argument("--chains", type=int, default=2, help="independent chains (the search's: 2)")
    ap.add_argument("-o", "--output", help="write every score to this CSV")
    args = ap.parse_args()
    houses = [House.load(f) for f in sorted(glob.glob(args.houses))]
    strengths = [float(s) for s in args.strengths.split(",")]
    learned = LinkPotentials.load(args.learned) if args.learned else None
    scores = link_strength_scores(houses, cs.search.default_parameters(), strengths, n_patterns=args.patterns,
                                  seed=args.seed, progress=True, potentials=learned,
                                  n_samples=args.samples, burn_in=args.burn_in,
                                  n_chains=args.chains)
    table = scores.groupby(["links", "strength", "region"])[["object_score", "room_score"]].mean().unstack("region")
    print(f"{len(houses)} houses x {args.patterns} places; mean held-out log scores per unobserved viewpoint "
          "(higher is better; a uniform guess of the room scores log(1/7) = -1.946)")
    print(table.round(3).to_string())
    print(f"fitted strength: {fit_link_strength(scores):g}")
    if args.output:
        scores.to_csv(args.output, index=False)


if __name__ == "__main__":
    main()
