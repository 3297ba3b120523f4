"""The search model's room links, learned on whole labelled viewpoint graphs.

Counting gives ``P(Vi, Vj)`` for one pair of adjacent views; the search model multiplies such
tables around every loop of its viewpoint graph, so the counted links are far too strong there
(``docs/design-decisions.md``, "Link strength by held-out prediction"). Here the links are fitted
where they are used: on the viewpoint graphs of fully labelled houses (every viewpoint's room
known), as one pairwise Markov network per house with

- one unary table over rooms, shared by every viewpoint (it replaces ``P(V)``);
- one table per kind of link (`LINK_KINDS`: two headings of one node,
  connected nodes in open space, connected nodes through a door or narrow passage), shared by
  every link of that kind;

fitted by maximum pseudo-likelihood with [`fit_potentials`][chainsearch.fit_potentials]. Each link
enters the fit in both orientations with one tied table ``T``, so the link's potential is
``T T^T``: symmetric by construction, as the link is (which of its two viewpoints is "first" is
an accident of numbering); the antisymmetric part of ``log T`` is left to the L2 penalty, which
sets it to zero.

[`LinkPotentials`][chainsearch.learning.LinkPotentials] holds the result, saves and loads it as JSON with a
checksum, and gives
the table of each kind to the search model (``ChainGraphOptions(pairwise="learned")``).
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from chainsearch._utils import check_number, read_checksummed, write_checksummed
from chainsearch.exceptions import DataError, FormatError

__all__ = ["LinkPotentials", "LabelledViewpoints", "fit_link_potentials", "LINKS_FORMAT_NAME",
           "LINKS_FORMAT_VERSION"]

LINKS_FORMAT_NAME = "chainsearch-link-potentials"
LINKS_FORMAT_VERSION = 1


@dataclass(frozen=True)
class LabelledViewpoints:
    """One house's viewpoint graph with the room each viewpoint truly shows.

    Parameters
    ----------
    rooms : sequence of str or None
        The room category each viewpoint shows (None where it shows none of the rooms: a wall
        close up, a room category outside the vocabulary); such viewpoints and their links are
        left out of the fit.
    links : (P, 2) int
        Linked viewpoints (indices into ``rooms``).
    kinds : (P,) str
        Each link's kind.
    name : str
        What the graph is (a house's name), for messages.

    Examples
    --------
    >>> lv = LabelledViewpoints(["kitchen", "kitchen", None], [(0, 1), (1, 2)], ["heading", "open"])
    >>> lv.links.shape, lv.kinds.tolist()
    ((2, 2), ['heading', 'open'])
    """

    rooms: tuple
    links: np.ndarray
    kinds: np.ndarray
    name: str = ""

    def __post_init__(self) -> None:
        links = np.asarray(self.links, dtype=np.int64).reshape(-1, 2)
        kinds = np.asarray(self.kinds, dtype=str).reshape(-1)
        what = f"labelled viewpoints {self.name!r}" if self.name else "labelled viewpoints"
        if len(kinds) != len(links):
            raise DataError(f"{what}: expected one kind per link, got {len(kinds)} kinds for {len(links)} links")
        if len(links) and (links.min() < 0 or links.max() >= len(self.rooms) or (links[:, 0] == links[:, 1]).any()):
            raise DataError(f"{what}: expected links between two different viewpoints of 0..{len(self.rooms) - 1}")
        object.__setattr__(self, "rooms", tuple(self.rooms))
        object.__setattr__(self, "links", links)
        object.__setattr__(self, "kinds", kinds)


@dataclass(frozen=True, eq=False)
class LinkPotentials:
    """Learned room links of the search model: a unary table and one symmetric table per kind.

    Parameters
    ----------
    rooms : tuple of str
        The room categories, R of them (the order of `SearchParameters.rooms`).
    kinds : tuple of str
        The kinds of link, K of them.
    prior : ndarray (R,)
        The unary potential of every room variable, positive, largest entry 1.
    tables : ndarray (K, R, R)
        One symmetric positive potential per kind, largest entry 1.
    info : dict
        How they were fitted (method, penalty, graphs, viewpoints and links per kind).

    Examples
    --------
    >>> import numpy as np
    >>> lp = LinkPotentials(("kitchen", "hall"), ("open",), np.array([1.0, 0.5]),
    ...                     np.array([[[1.0, 0.2], [0.2, 0.8]]]))
    >>> lp.table("open")
    array([[1. , 0.2],
           [0.2, 0.8]])
    >>> lp.table("door")
    Traceback (most recent call last):
    ...
    chainsearch.exceptions.DataError: link kind: expected one of ('open',), got 'door'
    """

    rooms: tuple
    kinds: tuple
    prior: np.ndarray
    tables: np.ndarray
    info: dict = field(default_factory=dict, compare=False)

    def __post_init__(self) -> None:
        rooms, kinds = tuple(map(str, self.rooms)), tuple(map(str, self.kinds))
        R, K = len(rooms), len(kinds)
        if R < 1 or len(set(rooms)) != R:
            raise DataError(f"rooms: expected distinct room names, got {list(rooms)!r}")
        if K < 1 or len(set(kinds)) != K:
            raise DataError(f"kinds: expected distinct link kinds, got {list(kinds)!r}")
        prior = np.array(self.prior, dtype=np.float64)
        tables = np.array(self.tables, dtype=np.float64)
        if prior.shape != (R,) or not np.isfinite(prior).all() or not (prior > 0).all():
            raise DataError(f"prior: expected {R} positive finite numbers, got shape {prior.shape}")
        if tables.shape != (K, R, R) or not np.isfinite(tables).all() or not (tables > 0).all():
            raise DataError(f"tables: expected ({K}, {R}, {R}) positive finite numbers, got shape {tables.shape}")
        if not np.allclose(tables, tables.transpose(0, 2, 1), rtol=1e-12, atol=0):
            raise DataError("tables: expected symmetric tables (a link has no direction)")
        prior.flags.writeable = False
        tables.flags.writeable = False
        object.__setattr__(self, "rooms", rooms)
        object.__setattr__(self, "kinds", kinds)
        object.__setattr__(self, "prior", prior)
        object.__setattr__(self, "tables", tables)
        object.__setattr__(self, "info", dict(self.info))

    def __eq__(self, other: object) -> bool:
        """Equal rooms, kinds and tables, entry for entry (how they were fitted aside)."""
        if not isinstance(other, LinkPotentials):
            return NotImplemented
        return (self.rooms, self.kinds) == (other.rooms, other.kinds) and np.array_equal(self.prior, other.prior) \
            and np.array_equal(self.tables, other.tables)

    __hash__ = None

    def table(self, kind: str) -> np.ndarray:
        """The potential of links of ``kind`` (R, R)."""
        if kind not in self.kinds:
            raise DataError(f"link kind: expected one of {self.kinds!r}, got {kind!r}")
        return self.tables[self.kinds.index(kind)]

    def for_rooms(self, rooms: Sequence[str]) -> "LinkPotentials":
        """The same potentials with the rooms in the order of ``rooms`` (the same set of names)."""
        rooms = tuple(rooms)
        if rooms == self.rooms:
            return self
        if sorted(rooms) != sorted(self.rooms):
            raise DataError(f"rooms: the link potentials are over {list(self.rooms)!r}, got {list(rooms)!r}")
        order = [self.rooms.index(r) for r in rooms]
        return LinkPotentials(rooms, self.kinds, self.prior[order], self.tables[:, order][:, :, order], self.info)

    def contrast(self) -> pd.Series:
        """Per kind, the mean log potential of two equal rooms minus that of two different ones:
        how strongly a link of that kind ties its viewpoints to one room (0: not at all)."""
        logs = np.log(self.tables)
        R = len(self.rooms)
        diag = np.trace(logs, axis1=1, axis2=2) / R
        off = (logs.sum(axis=(1, 2)) - diag * R) / max(R * (R - 1), 1)
        return pd.Series(diag - off, index=list(self.kinds), name="contrast")

    def _payload(self) -> dict:
        return {"format": LINKS_FORMAT_NAME, "version": LINKS_FORMAT_VERSION, "rooms": list(self.rooms),
                "kinds": list(self.kinds), "prior": self.prior.tolist(), "tables": self.tables.tolist(),
                "info": self.info}

    def save(self, path: str | os.PathLike) -> Path:
        """Write a JSON file (format version, tables, how they were fitted, checksum), atomically."""
        return write_checksummed(path, self._payload())

    @classmethod
    def load(cls, path: str | os.PathLike) -> "LinkPotentials":
        """Read a file written by [`save`][chainsearch.learning.LinkPotentials.save].

        Raises
        ------
        FormatError
            On an unreadable, corrupted or hand-edited file (the checksum no longer matches),
            another format or another format version.
        """
        path = Path(path)
        doc = read_checksummed(path, "link potentials file", LINKS_FORMAT_NAME, LINKS_FORMAT_VERSION, fix="refit it")
        try:
            return cls(doc["rooms"], doc["kinds"], doc["prior"], doc["tables"], doc.get("info", {}))
        except (KeyError, TypeError, ValueError, DataError) as exc:
            raise FormatError(f"{path}: invalid link potentials file ({exc})") from None


def fit_link_potentials(
    graphs: Sequence[LabelledViewpoints],
    rooms: Sequence[str],
    *,
    kinds: Sequence[str] | None = None,
    l2: float = 1.0,
    method: str = "pseudo-likelihood",
    max_iter: int = 500,
    **likelihood,
) -> LinkPotentials:
    """Fit the unary and per-kind link potentials on labelled viewpoint graphs (module docstring).

    Parameters
    ----------
    graphs : sequence of LabelledViewpoints
        One per house; viewpoints without a room are left out with their links.
    rooms : sequence of str
        The room categories (a label outside them is an error).
    kinds : sequence of str, optional
        The kinds of link to fit (default: those found, sorted); a link of another kind is an
        error, and a kind with no link in the data keeps a table of ones (no tie).
    l2 : float
        The L2 penalty's weight (see [`fit_potentials`][chainsearch.fit_potentials]); it also sets
        the unidentified parts (a constant moved between the unary and the links, the
        antisymmetric part of each table) to zero. At least 0.
    method : {"pseudo-likelihood", "likelihood"}
        The objective (see [`fit_potentials`][chainsearch.fit_potentials]); likelihood needs
        ``inference="sampling"`` on graphs this large.
    max_iter : int
        The optimiser's limit.
    **likelihood
        Passed to [`fit_potentials`][chainsearch.fit_potentials] (``inference``, ``n_iter``,
        ``n_chains``, ``seed``, ...).

    Returns
    -------
    LinkPotentials

    Raises
    ------
    DataError
        For no graphs, an unknown room or kind, or no labelled link at all.

    Examples
    --------
    Two rooms in a ring of eight viewpoints, linked to their neighbours:

    >>> ring = LabelledViewpoints(["kitchen"] * 4 + ["hall"] * 4, [(i, (i + 1) % 8) for i in range(8)],
    ...                           ["open"] * 8)
    >>> lp = fit_link_potentials([ring], ["kitchen", "hall"], l2=0.1)
    >>> lp.kinds, bool(lp.contrast()["open"] > 0)
    (('open',), True)
    """
    from chainsearch.learning.potentials import fit_potentials
    from chainsearch.model.chain_graph import ChainGraph

    rooms = tuple(rooms)
    if not len(graphs):
        raise DataError("graphs: expected at least one labelled viewpoint graph, got none")
    l2 = check_number(l2, "l2")
    found = sorted({str(k) for g in graphs for k in g.kinds})
    kinds = tuple(found if kinds is None else kinds)
    code = {r: i for i, r in enumerate(rooms)}
    model = ChainGraph()
    row: dict[str, Any] = {}
    kind_of: dict[frozenset, str] = {}
    n_links = dict.fromkeys(kinds, 0)
    n_vp = 0
    for h, g in enumerate(graphs):
        if not isinstance(g, LabelledViewpoints):
            raise DataError(f"graphs: expected LabelledViewpoints, got {type(g).__name__}")
        for v, r in enumerate(g.rooms):
            if r is None:
                continue
            if r not in code:
                raise DataError(f"graph {g.name or h!r}: room {r!r} of viewpoint {v} is not one of {list(rooms)!r}")
            name = f"V[{h},{v}]"
            model.add_variable(name, list(rooms))
            model.add_potential([name], np.ones(len(rooms)))
            row[name] = r
            n_vp += 1
        for (a, b), k in zip(g.links.tolist(), g.kinds.tolist()):
            if k not in n_links:
                raise DataError(f"graph {g.name or h!r}: link kind {k!r} is not one of {list(kinds)!r}")
            if g.rooms[a] is None or g.rooms[b] is None:
                continue
            va, vb = f"V[{h},{a}]", f"V[{h},{b}]"
            for x, y in ((va, vb), (vb, va)):  # both orientations, one tied table: T T^T
                model.add_potential([x, y], np.ones((len(rooms), len(rooms))))
            kind_of[frozenset((va, vb))] = k
            n_links[k] += 1
    if not sum(n_links.values()):
        raise DataError("graphs: no link joins two labelled viewpoints; nothing to fit")

    def tie(factor):
        if len(factor.variables) == 1:
            return "prior"
        return kind_of[frozenset(factor.variables)]

    fitted = fit_potentials(model, pd.DataFrame([row]), tie=tie, l2=l2, method=method, max_iter=max_iter,
                            **likelihood)
    table = {}  # the tied table of each group, from its first member
    for f in fitted.potentials:
        table.setdefault(tie(f), np.asarray(f.table, dtype=np.float64))
    R = len(rooms)
    out = np.ones((len(kinds), R, R))
    for i, k in enumerate(kinds):
        if k in table:
            both = table[k] * table[k].T  # t[i, j] t[j, i]: exactly symmetric in floating point
            out[i] = both / both.max()
    info = {"method": method, "l2": l2, "graphs": len(graphs), "viewpoints": n_vp, "links": n_links}
    return LinkPotentials(rooms, kinds, table["prior"] / table["prior"].max(), out, info)
