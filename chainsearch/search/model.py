"""The paper's environment model (section 4, Fig. 3), written in the declarative DSL.

For the viewpoints of the current node map and fitted :class:`SearchParameters`:

- a room variable ``V[v]`` per viewpoint, with the unary potential ``P(V)``;
- a symmetric potential between linked viewpoints (the viewpoints of one node, and those of
  connected nodes): the ratio ``P(Vi, Vj) / (P(Vi) P(Vj))`` by default, which leaves each site's
  marginal near ``P(V)`` when nothing is observed, or the joint ``P(Vi, Vj)`` itself;
- ``E[c, v]`` with CPD ``P(E_c | V)`` and ``O[c, v]`` with CPD ``P(O | E)``.

Observed viewpoints carry ``E``/``O`` for every category (their detections are evidence on ``O``:
seen = 1, not seen = 0); unobserved viewpoints carry only the target's ``E`` (the quantity to
infer). The other categories' ``E``/``O`` at unobserved viewpoints would be barren leaves whose
sum is one, so leaving them out changes no posterior; the mutual-information term of the value
is computed from the same tables in :mod:`chainsearch.search.value`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from chainsearch.learning.search_parameters import SearchParameters
from chainsearch.model.chain_graph import ChainGraph
from chainsearch.model.document import build_model

__all__ = ["ENVIRONMENT_TEMPLATE", "environment_model", "environment_inputs", "pairwise_table", "detection_evidence"]

#: The template document; index sets and tables are filled in per node map.
ENVIRONMENT_TEMPLATE = {
    "format": "chainsearch-model",
    "version": 1,
    "name": "active object search environment model",
    "variables": [
        {"name": "V[{v}]", "for": {"v": "viewpoints"}, "states": "@rooms"},
        {"name": "E[{c},{v}]", "for": {"v": "observed", "c": "categories"}, "states": [0, 1]},
        {"name": "O[{c},{v}]", "for": {"v": "observed", "c": "categories"}, "states": [0, 1]},
        {"name": "E[{t},{v}]", "for": {"v": "unobserved", "t": "target"}, "states": [0, 1]},
    ],
    "potentials": [
        {"variables": ["V[{v}]"], "for": {"v": "viewpoints"}, "table": "@room_prior"},
        {"variables": ["V[{a}]", "V[{b}]"], "for": {"a,b": "links"}, "table": "@room_pair"},
    ],
    "cpds": [
        {"child": "E[{c},{v}]", "parents": ["V[{v}]"], "for": {"v": "observed", "c": "categories"}, "table": "@E|V[{c}]"},
        {"child": "O[{c},{v}]", "parents": ["E[{c},{v}]"], "for": {"v": "observed", "c": "categories"}, "table": "@O|E"},
        {"child": "E[{t},{v}]", "parents": ["V[{v}]"], "for": {"v": "unobserved", "t": "target"}, "table": "@E|V[{t}]"},
    ],
}


def pairwise_table(params: SearchParameters, kind: str = "ratio", *, strength: float = 1.0) -> np.ndarray:
    """The potential between linked viewpoints: ``"ratio"`` or ``"joint"``, raised to ``strength``."""
    joint = params.room_pair
    if kind == "joint":
        table = joint
    elif kind == "ratio":
        marg = joint.sum(axis=1)
        table = joint / np.outer(marg, marg)
    else:
        raise ValueError(f'pairwise kind: expected "ratio" or "joint", got {kind!r}')
    return table**strength


def environment_model(
    viewpoint_ids: Sequence[str],
    links: Sequence[tuple[int, int]],
    params: SearchParameters,
    *,
    target: str,
    observed: Sequence[str] = (),
    pairwise: str = "ratio",
    strength: float = 1.0,
) -> ChainGraph:
    """Build the environment model for these viewpoints (see the module docstring).

    Parameters
    ----------
    viewpoint_ids : sequence of str
    links : sequence of (i, j)
        Pairs of viewpoint indices whose rooms are linked.
    params : SearchParameters
    target : str
        The target category (must be one of ``params.categories``).
    observed : sequence of str
        Viewpoints with detections: they get ``E`` and ``O`` for every category.
    pairwise, strength
        The link potential (see :func:`pairwise_table`).
    """
    index, tables = environment_inputs(viewpoint_ids, links, params, target=target, observed=observed,
                                       pairwise=pairwise, strength=strength)
    return build_model(ENVIRONMENT_TEMPLATE, index=index, tables=tables)


def environment_inputs(
    viewpoint_ids: Sequence[str],
    links: Sequence[tuple[int, int]],
    params: SearchParameters,
    *,
    target: str,
    observed: Sequence[str] = (),
    pairwise: str = "ratio",
    strength: float = 1.0,
) -> tuple[dict, dict]:
    """The index sets and tables that fill :data:`ENVIRONMENT_TEMPLATE` (arguments as for
    :func:`environment_model`)."""
    if target not in params.categories:
        raise ValueError(f"target: {target!r} is not one of the {len(params.categories)} categories of the parameters")
    seen = set(observed)
    ids = list(viewpoint_ids)
    tables = {"room_prior": params.room_prior, "room_pair": pairwise_table(params, pairwise, strength=strength),
              "O|E": params.detection}
    p = params.object_given_room
    for c, cat in enumerate(params.categories):
        tables[f"E|V[{cat}]"] = np.stack([1 - p[:, c], p[:, c]], axis=1)
    index = {
        "viewpoints": ids,
        "observed": [v for v in ids if v in seen],
        "unobserved": [v for v in ids if v not in seen],
        "categories": list(params.categories),
        "target": [target],
        "rooms": list(params.rooms),
        "links": [[ids[i], ids[j]] for i, j in links],
    }
    return index, tables


def detection_evidence(observations: Mapping[str, frozenset], categories: Sequence[str]) -> dict:
    """Evidence ``{O[c, v]: 0/1}`` for every category at every observed viewpoint."""
    return {f"O[{c},{v}]": int(c in seen) for v, seen in observations.items() for c in categories}
