"""Learn the search model's room links on the fully labelled training houses.

    python training/fit_links.py        # writes datasets/params/links.json and prints the tables' contrasts

Each training house's viewpoint graph (the search's node map and viewpoints on its true map, the
links the search uses) with the room every viewpoint truly shows is one pairwise Markov network;
a unary table and one table per kind of link (two headings of one node, connected nodes in open
space, connected nodes through a door or narrow passage) are fitted on all of them at once by
pseudo-likelihood (``chainsearch.learning.fit_link_potentials``). The search uses them with
``ChainGraphOptions(pairwise="learned")``; ``training/fit_strength.py`` scores them against the
counted links.
"""

from __future__ import annotations

import argparse
import glob

import numpy as np

import chainsearch as cs
from chainsearch.learning import fit_link_potentials
from chainsearch.search import pairwise_table
from chainsearch.search.calibrate import labelled_viewpoints
from chainsearch.world import House


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--houses", default="datasets/houses/train/*.json")
    ap.add_argument("--links", default="aligned", choices=("aligned", "all"))
    ap.add_argument("--l2", type=float, default=1.0)
    ap.add_argument("-o", "--output", default="datasets/params/links.json")
    args = ap.parse_args()
    params = cs.search.default_parameters()
    houses = [House.load(f) for f in sorted(glob.glob(args.houses))]
    graphs = [labelled_viewpoints(h, params.rooms, links=args.links) for h in houses]
    lp = fit_link_potentials(graphs, params.rooms, l2=args.l2)
    lp = type(lp)(lp.rooms, lp.kinds, lp.prior, lp.tables, {**lp.info, "mode": args.links,
                                                              "houses": [h.name for h in houses]})
    lp.save(args.output)
    counted = np.log(pairwise_table(params))
    R = len(params.rooms)
    same = np.trace(counted) / R - (counted.sum() - np.trace(counted)) / (R * (R - 1))
    print(f"{len(houses)} houses, {lp.info['viewpoints']} viewpoints, links per kind {lp.info['links']}")
    print("log potential of equal rooms minus different ones, per kind of link:")
    print(lp.contrast().round(3).to_string())
    print(f"counted ratio (strength 1): {same:.3f}")
    print(f"wrote {args.output}")


if __name__ == "__main__":
    main()
