"""Experiment: learned links with a fourth kind, "far", between viewpoints 5-12 m apart.

    python training/far_links.py        # fits and scores; about 4 min

``training/room_distance.py`` shows that past about 5 m two viewpoints show the same room less
often than chance. This links each viewpoint of a training house's viewpoint graph to up to
``--per-viewpoint`` others 5-12 m away (evenly spread in distance), fits the four kinds by
pseudo-likelihood as ``training/fit_links.py`` fits three, and scores, on the same looks as
``chainsearch.search.calibrate`` (in the training houses themselves, so in favour of the learned
links), no links, the counted links at strength 0.3, the shipped learned links and the learned
links with the far kind. The result is in the design notes ("Learned links"); the far kind is
not used by the search.
"""

from __future__ import annotations

import argparse
import glob
import time

import networkx as nx
import numpy as np
import pandas as pd

import chainsearch as cs
from chainsearch.inference.sampling import sample
from chainsearch.learning import LabelledViewpoints, LinkPotentials, fit_link_potentials
from chainsearch.search.calibrate import _held_out_scores, _house_truth
from chainsearch.search.model import environment_model
from chainsearch.world import House
from chainsearch.world.sensors import Camera


def far_links(vp, k: int, low: float = 5.0, high: float = 12.0) -> np.ndarray:
    """Up to ``k`` links per viewpoint to viewpoints ``low``-``high`` m away, spread in distance."""
    xy = np.asarray(vp.poses)[:, :2]
    d = np.linalg.norm(xy[:, None] - xy[None], axis=-1)
    out = set()
    for i in range(len(xy)):
        cand = np.flatnonzero((d[i] >= low) & (d[i] < high))
        if cand.size:
            cand = cand[np.argsort(d[i, cand], kind="stable")]
            for j in cand[np.linspace(0, cand.size - 1, min(k, cand.size)).round().astype(int)]:
                out.add((min(i, int(j)), max(i, int(j))))
    return np.array(sorted(out), dtype=np.int64).reshape(-1, 2)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--houses", default="datasets/houses/train/*.json")
    ap.add_argument("--per-viewpoint", type=int, default=3)
    ap.add_argument("--chains", type=int, default=32)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    t0 = time.perf_counter()
    params = cs.search.default_parameters()
    rooms, cats = list(params.rooms), list(params.categories)
    rng = np.random.default_rng(args.seed)
    houses, graphs = [], []
    for f in sorted(glob.glob(args.houses)):
        house = House.load(f)
        grid, nm, vp, room_of, present = _house_truth(house, rooms, cats, rng)
        base = np.asarray(vp.links("aligned"), dtype=np.int64).reshape(-1, 2)
        kinds = np.asarray(vp.link_kinds(grid, "aligned"))
        far = far_links(vp, args.per_viewpoint)
        graphs.append(LabelledViewpoints([rooms[r] if r >= 0 else None for r in room_of], np.vstack([base, far]),
                                         np.concatenate([kinds, ["far"] * len(far)]), name=house.name))
        houses.append((house, nm, vp, room_of, present, base, kinds, far))
    four = fit_link_potentials(graphs, rooms, l2=1.0)
    three = LinkPotentials.load(cs.datasets.path("params", "links.json"))
    print(f"links per kind {four.info['links']}; contrasts (equal minus different rooms):")
    print(four.contrast().round(3).to_string())
    camera, rows = Camera(), []
    for house, nm, vp, room_of, present, base, kinds, far in houses:
        both = np.vstack([base, far])
        models = [("no links", base, dict(strength=0.0)), ("counted, strength 0.3", base, dict(strength=0.3)),
                  ("learned", base, dict(pairwise="learned", potentials=three, link_kinds=kinds)),
                  ("learned with far", both, dict(pairwise="learned", potentials=four,
                                                  link_kinds=np.concatenate([kinds, ["far"] * len(far)])))]
        nodes, vocab = list(nm.nodes), sorted(house.categories)
        for _ in range(3):
            dist = nx.single_source_dijkstra_path_length(nm, nodes[int(rng.integers(len(nodes)))], weight="length")
            looked = [i for i, n in enumerate(vp.nodes) if dist.get(n, np.inf) <= 3.0]
            obs = {vp.ids[i]: camera.detect(house.world, tuple(float(v) for v in vp.poses[i]), seed=rng,
                                            categories=vocab).categories for i in looked}
            rest = np.array([i for i in range(len(vp.ids)) if vp.ids[i] not in obs], dtype=np.int64)
            near = np.array([dist.get(vp.nodes[i], np.inf) <= 5.0 for i in rest])
            for name, pairs, kw in models:
                g = environment_model(vp.ids, [tuple(p) for p in pairs.tolist()], params, target=cats[0],
                                      detections=obs, **kw)
                res = sample(g, n_samples=60, n_chains=args.chains, burn_in=20, seed=rng)
                rows += [{"model": name, **r} for r in _held_out_scores(res, vp.ids, rest, near, room_of, present,
                                                                        params.object_given_room)]
    table = pd.DataFrame(rows).groupby(["model", "region"], sort=False)[["object_score", "room_score"]].mean()
    print(f"mean held-out log scores, {len(houses)} houses x 3 places, {args.chains} chains of 60 draws:")
    print(table.unstack("region").round(3).to_string())
    print(f"{time.perf_counter() - t0:.0f} s")


if __name__ == "__main__":
    main()
