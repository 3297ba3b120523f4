"""Fit the strength of the environment model's room links on houses whose truth is known.

Counting labelled pairs gives ``P(Vi, Vj)`` for two adjacent viewpoints, but the model ties every
viewpoint to several others, around loops, so the counted ratio ``P(Vi, Vj) / (P(Vi) P(Vj))``
multiplies along every path of links: at full strength the room variables of a whole map fall
into one room together, and what the robot saw in one room decides the rooms of all the others.
Counting cannot see this; held-out prediction can. `link_strength_scores` lets a robot
"look" from the viewpoints around a random place of a fully mapped house (the noisy camera at the
true poses), infers the model at each strength (the potential raised to that power, with the
search's own sampler settings), and scores what it predicts at the viewpoints it did not look
from against the truth:

- ``object_score``: the mean, over those viewpoints, of the log-likelihood of the objects truly
  in view, ``sum_c log P(E_c = truth)`` with ``P(E_c) = sum_r P(V = r) P(E_c | r)`` (what the
  viewpoint values are made of);
- ``room_score``: the mean log-probability of the room the viewpoint truly shows.

Both are computed for the viewpoints ``near`` the looks (within ``ring`` metres along the node
map, where the search chooses its next moves) and for ``all`` unobserved viewpoints.
`fit_link_strength` picks the strength with the best object score, averaged over the two.
"""

from __future__ import annotations

from collections.abc import Sequence

import networkx as nx
import numpy as np
import pandas as pd

from chainsearch._utils import check_random_state
from chainsearch.exceptions import DataError
from chainsearch.inference.sampling import sample
from chainsearch.learning.link_potentials import LabelledViewpoints
from chainsearch.learning.search_parameters import SearchParameters
from chainsearch.maps.nodemap import WAYPOINT_SPACING, build_node_map
from chainsearch.maps.views import HEADINGS, viewpoints
from chainsearch.search.model import environment_model

__all__ = ["link_strength_scores", "fit_link_strength", "labelled_viewpoints"]

#: Probabilities are clipped to at least this before their logarithm is taken, so that one
#: confident mistake costs a bounded amount.
FLOOR = 1e-3


def link_strength_scores(
    houses: Sequence,
    params: SearchParameters,
    strengths: Sequence[float] = (0.0, 0.05, 0.1, 0.2, 0.5, 1.0),
    *,
    n_patterns: int = 3,
    radius: float = 3.0,
    ring: float = 5.0,
    links: str = "aligned",
    n_samples: int = 60,
    burn_in: int = 20,
    n_chains: int = 2,
    seed=0,
    progress: bool = False,
    potentials=None,
) -> pd.DataFrame:
    """Held-out scores of the environment model at each link strength (see the module docstring).

    Parameters
    ----------
    houses : sequence of House
        Houses with known rooms and objects (the training houses, not the evaluation ones).
    params : SearchParameters
    strengths : sequence of float
        Exponents of the link potential to compare (0 leaves the rooms unlinked).
    n_patterns : int
        Random places looked around per house.
    radius : float
        The robot looks from every viewpoint of the nodes within this many metres (along the node
        map) of the place.
    ring : float
        Unobserved viewpoints within this many metres of the place count as ``near``.
    links : {"aligned", "all"}
    n_samples, burn_in, n_chains
        The sampler's settings; the defaults (60 draws after 20 sweeps, two chains) are the
        search's.
    seed : int, Generator or None
    progress : bool
        A tqdm bar over houses.
    potentials : LinkPotentials, optional
        Learned links ([`fit_link_potentials`][chainsearch.learning.fit_link_potentials]) to score as well, on
        the same looks, as the model with ``pairwise="learned"`` (their strength 1).

    Returns
    -------
    pandas.DataFrame
        One row per house, pattern, links (``"counted"``, ``"learned"``), strength and region
        (``"near"``, ``"all"``): ``object_score``, ``room_score`` and ``n_viewpoints``.

    Examples
    --------
    >>> import chainsearch as cs
    >>> house = cs.world.generate_house(0, seed=1)
    >>> df = link_strength_scores([house], cs.search.default_parameters(), [0.1, 1.0], n_patterns=1)
    >>> sorted(df.columns)
    ['house', 'links', 'n_viewpoints', 'object_score', 'pattern', 'region', 'room_score', 'strength']
    """
    from tqdm.auto import tqdm

    from chainsearch.world.sensors import Camera

    strengths = [_check_strength(s) for s in strengths]
    if not strengths:
        raise DataError("strengths: expected at least one strength, got none")
    if not len(houses):
        raise DataError("houses: expected at least one house, got none")
    if isinstance(n_patterns, bool) or not isinstance(n_patterns, (int, np.integer)) or n_patterns < 1:
        raise DataError(f"n_patterns: expected an integer of at least 1, got {n_patterns!r}")
    for name, value in (("n_samples", n_samples), ("n_chains", n_chains)):
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
            raise DataError(f"{name}: expected an integer of at least 1, got {value!r}")
    if not radius > 0 or not ring > radius:
        raise DataError(f"radius, ring: expected 0 < radius < ring metres, got {radius!r} and {ring!r}")
    rng = check_random_state(seed)
    cats, rooms = list(params.categories), list(params.rooms)
    pe = params.object_given_room  # (R, C)
    camera = Camera()
    rows = []
    for house in tqdm(houses, desc="houses", disable=not progress):
        world = house.world
        grid, nm, vp, room_of, present = _house_truth(house, rooms, cats, rng)
        pairs = vp.links(links)
        models = [("counted", s, {}) for s in strengths]
        if potentials is not None:
            models.append(("learned", 1.0, dict(pairwise="learned", potentials=potentials,
                                                link_kinds=vp.link_kinds(grid, links))))
        vocab = sorted(house.categories)
        nodes = list(nm.nodes)
        for pattern in range(n_patterns):
            centre = nodes[int(rng.integers(len(nodes)))]
            dist = nx.single_source_dijkstra_path_length(nm, centre, weight="length")
            looked = [i for i, n in enumerate(vp.nodes) if dist.get(n, np.inf) <= radius]
            obs = {vp.ids[i]: camera.detect(world, tuple(float(v) for v in vp.poses[i]), seed=rng,
                                            categories=vocab).categories for i in looked}
            rest = np.array([i for i in range(len(vp.ids)) if vp.ids[i] not in obs], dtype=np.int64)
            if rest.size == 0:
                continue
            near = np.array([dist.get(vp.nodes[i], np.inf) <= ring for i in rest])
            for kind, s, learned in models:
                # the looks as likelihoods on their rooms, as the search has them
                g = environment_model(vp.ids, pairs, params, target=cats[0], detections=obs, strength=s, **learned)
                res = sample(g, n_samples=n_samples, n_chains=n_chains, burn_in=burn_in, seed=rng)
                for row in _held_out_scores(res, vp.ids, rest, near, room_of, present, pe):
                    rows.append({"house": house.name, "pattern": pattern, "links": kind, "strength": s, **row})
    return pd.DataFrame(rows, columns=["house", "pattern", "links", "strength", "region", "object_score",
                                       "room_score", "n_viewpoints"])


def _held_out_scores(res, ids, rest, near, room_of, present, object_given_room) -> list[dict]:
    """The held-out scores of one sampled model at the viewpoints not looked from.

    ``res`` is the [`SampleResult`][chainsearch.SampleResult] of the environment model;
    ``rest`` the indices (into ``ids``) of the viewpoints not looked from, ``near`` which of
    them are within the ring; ``room_of`` each viewpoint's true room (-1 for none) and
    ``present`` the categories truly in its view (V, C). Returns a row per region (``"near"``,
    ``"all"``) with ``object_score``, ``room_score`` and ``n_viewpoints``.
    """
    names = [f"V[{ids[i]}]" for i in rest]
    marg = res.marginals(names)
    m = np.array([marg[name] for name in names])  # (U, R)
    p_obj = np.clip(m @ object_given_room, FLOOR, 1 - FLOOR)
    obj = (np.where(present[rest], np.log(p_obj), np.log1p(-p_obj))).sum(axis=1)
    known = room_of[rest] >= 0
    room = np.full(rest.size, np.nan)
    room[known] = np.log(np.clip(m[known, room_of[rest][known]], FLOOR, 1.0))
    rows = []
    for region, sel in (("near", near), ("all", np.ones(rest.size, dtype=bool))):
        if sel.any():
            rows.append({"region": region, "object_score": float(obj[sel].mean()),
                         "room_score": float(np.nanmean(room[sel])) if known[sel].any() else np.nan,
                         "n_viewpoints": int(sel.sum())})
    return rows


def _house_truth(house, rooms: Sequence[str], cats: Sequence[str], rng):
    """A house's true grid, its node map and viewpoints, each viewpoint's true room (an index
    into ``rooms``, -1 for none of them) and the categories truly in its view (V, C)."""
    from chainsearch.world.sensors import Camera, render_labels, true_grid
    from chainsearch.world.training import scene_room

    truth = Camera(false_negative=0.0, false_positive=0.0)
    world = house.world
    grid = true_grid(house)
    nm = build_node_map(grid, robot_radius=0.2, waypoint_spacing=WAYPOINT_SPACING)
    vp = viewpoints(nm, n=HEADINGS)
    room_of = np.full(len(vp.ids), -1)
    present = np.zeros((len(vp.ids), len(cats)), dtype=bool)
    for i, pose in enumerate(vp.poses):
        pose = tuple(float(v) for v in pose)
        r = scene_room(world, render_labels(world, pose, width=64, height=48), pose)
        if r >= 0 and house.rooms[r].category in rooms:
            room_of[i] = list(rooms).index(house.rooms[r].category)
        if rng is not None:
            seen = truth.detect(world, pose, seed=rng).visible_categories
            present[i] = [c in seen for c in cats]
    return grid, nm, vp, room_of, present


def labelled_viewpoints(house, rooms: Sequence[str], *, links: str = "aligned") -> LabelledViewpoints:
    """The viewpoint graph of a house's true map with the room each viewpoint truly shows, for
    [`fit_link_potentials`][chainsearch.learning.fit_link_potentials].

    The node map and viewpoints are the search's (0.2 m robot, 1.5 m waypoints, eight headings),
    on the house's true occupancy grid; each viewpoint's room is the room category that fills
    most of its rendered view (None where that is none of ``rooms``); the links are
    [`links`][chainsearch.maps.Viewpoints.links] with their
    [`link_kinds`][chainsearch.maps.Viewpoints.link_kinds].

    Parameters
    ----------
    house : House
    rooms : sequence of str
        The room categories (``params.rooms``).
    links : {"aligned", "all"}

    Returns
    -------
    LabelledViewpoints

    Examples
    --------
    >>> import chainsearch as cs
    >>> house = cs.world.generate_house(0, seed=1)
    >>> lv = labelled_viewpoints(house, cs.search.default_parameters().rooms)
    >>> len(lv.links) == len(lv.kinds), sorted(set(lv.kinds.tolist()))
    (True, ['door', 'heading', 'open'])
    """
    rooms = list(rooms)
    grid, _, vp, room_of, _ = _house_truth(house, rooms, (), None)
    return LabelledViewpoints([rooms[r] if r >= 0 else None for r in room_of], vp.links(links),
                              vp.link_kinds(grid, links), name=house.name)


def fit_link_strength(scores: pd.DataFrame) -> float:
    """The strength with the best mean ``object_score``, the ``near`` and ``all`` regions weighted
    equally, from a table of `link_strength_scores`.

    >>> table = pd.DataFrame({"strength": [0.1, 0.1, 1.0, 1.0], "region": ["near", "all"] * 2,
    ...                       "object_score": [-6.5, -6.7, -7.6, -8.4]})
    >>> fit_link_strength(table)
    0.1
    """
    need = {"strength", "region", "object_score"}
    if not isinstance(scores, pd.DataFrame) or not need <= set(scores.columns) or scores.empty:
        raise DataError(f"scores: expected a non-empty table with columns {sorted(need)}, as link_strength_scores "
                        "returns")
    if "links" in scores.columns:  # the counted links' strengths only
        scores = scores[scores["links"] == "counted"]
        if scores.empty:
            raise DataError("scores: expected rows of counted links, got only learned ones")
    by = scores.groupby(["strength", "region"])["object_score"].mean().unstack("region")
    return float(by.mean(axis=1).idxmax())


def _check_strength(s) -> float:
    try:
        value = float(s)
    except (TypeError, ValueError):
        raise DataError(f"strengths: expected numbers, got {s!r}") from None
    if not np.isfinite(value) or value < 0:
        raise DataError(f"strengths: expected finite numbers >= 0, got {s!r}")
    return value
