"""The search model's parameters, fitted by counting labelled image pairs (paper section 4).

From images taken in pairs at adjacent viewpoints, with the room each shows, the objects truly in
view and what the detector reported, [`fit_search_parameters`][chainsearch.fit_search_parameters] counts

- ``room``: images of each room category (for ``P(V)``);
- ``room_pair``: the two views' rooms of each pair, symmetrised (for ``P(Vi, Vj)``);
- ``object``: images of room ``r`` that contain category ``c`` (for ``P(E_c = 1 | V = r)``);
- ``detection``: over every image and category, presence ``E`` against report ``O`` (for ``P(O | E)``),

and turns them into probabilities with a symmetric Dirichlet pseudocount. The raw counts are
kept, so fits of several files merge exactly by adding counts.
"""

from __future__ import annotations

import itertools
import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from chainsearch._utils import document_checksum, name_list, read_checksummed, write_checksummed
from chainsearch.exceptions import DataError, FormatError
from chainsearch.learning.pairs import read_pairs, validate_pairs

__all__ = ["SearchParameters", "fit_search_parameters", "FORMAT_NAME", "FORMAT_VERSION"]

FORMAT_NAME = "chainsearch-search-parameters"
FORMAT_VERSION = 1
_COUNT_KEYS = ("room", "room_pair", "object", "detection")


def _normalise(counts: np.ndarray, pseudocount: float, axis) -> np.ndarray:
    """(counts + a) / sum over ``axis``; where the total is zero, uniform (as pgmpy does)."""
    num = counts + pseudocount
    tot = num.sum(axis=axis, keepdims=True)
    size = np.prod([counts.shape[a] for a in np.atleast_1d(axis)])
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(tot > 0, num / np.where(tot > 0, tot, 1.0), 1.0 / size)


@dataclass(frozen=True)
class SearchParameters:
    """Fitted parameters of the search model, with the counts they came from.

    Made by [`fit_search_parameters`][chainsearch.fit_search_parameters] (or
    [`from_counts`][chainsearch.learning.SearchParameters.from_counts]); saved and loaded as JSON
    with a format version and a checksum. Fits merge exactly, by adding counts (``a + b``).

    Parameters
    ----------
    rooms : tuple of str
        The room categories, R of them.
    categories : tuple of str
        The object categories, C of them.
    counts : dict of ndarray
        ``room`` (R,), ``room_pair`` (R, R) symmetric, ``object`` (R, C), ``detection`` (2, 2)
        indexed ``[E, O]``, and ``pairs`` (number of pairs) and ``images`` as 0-d arrays.
    pseudocount : float
        The symmetric Dirichlet pseudocount used for the probabilities.

    Attributes
    ----------
    room_prior : ndarray (R,)
        ``P(V = r)``.
    room_pair : ndarray (R, R)
        Symmetric joint ``P(Vi = r, Vj = s)`` of adjacent views.
    object_given_room : ndarray (R, C)
        ``P(E_c = 1 | V = r)``.
    detection : ndarray (2, 2)
        ``P(O = o | E = e)`` indexed ``[e, o]``.

    Examples
    --------
    >>> p = SearchParameters.from_counts(["kitchen", "bath"], ["mug"], {
    ...     "room": [3, 1], "room_pair": [[2, 1], [1, 0]], "object": [[2], [0]],
    ...     "detection": [[3, 0], [0, 1]], "pairs": 2, "images": 4}, pseudocount=0.0)
    >>> p.object_given_room[:, 0]
    array([0.66666667, 0.        ])
    """

    rooms: tuple[str, ...]
    categories: tuple[str, ...]
    counts: dict[str, np.ndarray] = field(repr=False)
    pseudocount: float = 1.0

    def __post_init__(self) -> None:
        R, C = len(self.rooms), len(self.categories)
        shapes = {"room": (R,), "room_pair": (R, R), "object": (R, C), "detection": (2, 2), "pairs": (), "images": ()}
        counts = {}
        for key, shape in shapes.items():
            if key not in self.counts:
                raise DataError(f"SearchParameters: missing counts {key!r}")
            arr = np.array(self.counts[key], dtype=np.float64)
            if arr.shape != shape:
                raise DataError(f"SearchParameters: counts {key!r} should have shape {shape}, got {arr.shape}")
            if not np.isfinite(arr).all() or (arr < 0).any():
                raise DataError(f"SearchParameters: counts {key!r} must be finite and non-negative")
            arr.setflags(write=False)
            counts[key] = arr
        if not np.array_equal(counts["room_pair"], counts["room_pair"].T):
            raise DataError("SearchParameters: counts 'room_pair' must be symmetric")
        if len(set(self.rooms)) != R or len(set(self.categories)) != C:
            raise DataError("SearchParameters: room and category names must be distinct")
        for what, names in (("room", self.rooms), ("category", self.categories)):
            blank = [n for n in names if not isinstance(n, str) or not n.strip()]
            if blank:
                raise DataError(f"SearchParameters: {what} names must be non-empty strings, got {blank[0]!r}")
        if not (np.isfinite(self.pseudocount) and self.pseudocount >= 0):
            raise DataError(f"SearchParameters: pseudocount must be finite and >= 0, got {self.pseudocount!r}")
        object.__setattr__(self, "counts", counts)
        object.__setattr__(self, "rooms", tuple(self.rooms))
        object.__setattr__(self, "categories", tuple(self.categories))

    # ------------------------------------------------------------------ constructors
    @classmethod
    def from_counts(cls, rooms, categories, counts, *, pseudocount: float = 1.0) -> "SearchParameters":
        """Build from raw counts (see the class attributes for their shapes)."""
        return cls(tuple(rooms), tuple(categories), dict(counts), float(pseudocount))

    # ------------------------------------------------------------------ probabilities
    @property
    def room_prior(self) -> np.ndarray:
        return _normalise(self.counts["room"], self.pseudocount, 0)

    @property
    def room_pair(self) -> np.ndarray:
        return _normalise(self.counts["room_pair"], self.pseudocount, (0, 1))

    @property
    def object_given_room(self) -> np.ndarray:
        present = self.counts["object"]
        absent = self.counts["room"][:, None] - present
        both = np.stack([absent, present], axis=-1)  # (R, C, 2)
        return _normalise(both, self.pseudocount, 2)[..., 1]

    @property
    def detection(self) -> np.ndarray:
        return _normalise(self.counts["detection"], self.pseudocount, 1)

    @property
    def n_pairs(self) -> int:
        return int(self.counts["pairs"])

    # ------------------------------------------------------------------ combining
    def merge(self, other: "SearchParameters") -> "SearchParameters":
        """Parameters of the union of both fits' data: counts added over the union of vocabularies.

        Raises
        ------
        DataError
            If the pseudocounts differ.
        """
        if other.pseudocount != self.pseudocount:
            raise DataError(f"merge: pseudocounts differ ({self.pseudocount} and {other.pseudocount})")
        rooms = tuple(dict.fromkeys(self.rooms + other.rooms))
        cats = tuple(dict.fromkeys(self.categories + other.categories))

        def lift(p: SearchParameters) -> dict[str, np.ndarray]:
            ri = [rooms.index(r) for r in p.rooms]
            ci = [cats.index(c) for c in p.categories]
            out = {k: np.zeros_like(v) for k, v in p.counts.items()}
            out["room"] = np.zeros(len(rooms))
            out["room"][ri] = p.counts["room"]
            out["room_pair"] = np.zeros((len(rooms), len(rooms)))
            out["room_pair"][np.ix_(ri, ri)] = p.counts["room_pair"]
            out["object"] = np.zeros((len(rooms), len(cats)))
            out["object"][np.ix_(ri, ci)] = p.counts["object"]
            out["detection"] = np.array(p.counts["detection"])
            out["pairs"], out["images"] = p.counts["pairs"], p.counts["images"]
            return out

        a, b = lift(self), lift(other)
        return SearchParameters(rooms, cats, {k: a[k] + b[k] for k in a}, self.pseudocount)

    def __add__(self, other: "SearchParameters") -> "SearchParameters":
        return self.merge(other)

    def with_pseudocount(self, pseudocount: float) -> "SearchParameters":
        """The same counts with another pseudocount."""
        return SearchParameters(self.rooms, self.categories, dict(self.counts), float(pseudocount))

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, SearchParameters):
            return NotImplemented
        return (
            self.rooms == other.rooms
            and self.categories == other.categories
            and self.pseudocount == other.pseudocount
            and all(np.array_equal(self.counts[k], other.counts[k]) for k in self.counts)
        )

    __hash__ = None  # type: ignore[assignment]

    # ------------------------------------------------------------------ reading
    def most_tied(self, room: str, k: int = 5) -> list[tuple[str, float, float]]:
        """The ``k`` categories most tied to ``room``: ``(category, P(E=1 | room), lift)``.

        The lift ``P(E=1 | room) / P(E=1)`` ranks them: how much likelier the object is in this
        room than in a random image.
        """
        if room not in self.rooms:
            raise DataError(f"most_tied: unknown room {room!r}; rooms are {list(self.rooms)}")
        r = self.rooms.index(room)
        p = self.object_given_room
        overall = self.room_prior @ p
        lift = p[r] / np.where(overall > 0, overall, 1.0)
        order = np.lexsort((-p[r], -lift))[:k]
        return [(self.categories[i], float(p[r, i]), float(lift[i])) for i in order]

    def summary(self, k: int = 5) -> str:
        """A readable multi-line summary."""
        lines = [
            f"SearchParameters: {len(self.rooms)} rooms, {len(self.categories)} categories, "
            f"{self.n_pairs} pairs ({int(self.counts['images'])} images), pseudocount {self.pseudocount:g}",
            "room prior: " + "  ".join(f"{r}={p:.3f}" for r, p in zip(self.rooms, self.room_prior)),
            f"P(same room for adjacent views) = {np.trace(self.room_pair):.3f}",
            "detection P(O | E):  P(report | absent) = {:.4f}   P(miss | present) = {:.4f}".format(
                self.detection[0, 1], self.detection[1, 0]
            ),
            f"objects most tied to each room (P(E=1 | room), lift), top {k}:",
        ]
        width = max(len(r) for r in self.rooms) if self.rooms else 0
        for room in self.rooms:
            cells = ", ".join(f"{c} ({p:.2f}, x{lift:.1f})" for c, p, lift in self.most_tied(room, k))
            lines.append(f"  {room:<{width}}  {cells}")
        return "\n".join(lines)

    def __repr__(self) -> str:
        return (
            f"<SearchParameters: {len(self.rooms)} rooms, {len(self.categories)} categories, "
            f"{self.n_pairs} pairs, pseudocount {self.pseudocount:g}>"
        )

    # ------------------------------------------------------------------ files
    def _payload(self) -> dict:
        return {
            "format": FORMAT_NAME,
            "version": FORMAT_VERSION,
            "rooms": list(self.rooms),
            "categories": list(self.categories),
            "pseudocount": self.pseudocount,
            "counts": {k: v.tolist() for k, v in self.counts.items()},
            "probabilities": {
                "room_prior": self.room_prior.tolist(),
                "room_pair": self.room_pair.tolist(),
                "object_given_room": self.object_given_room.tolist(),
                "detection": self.detection.tolist(),
            },
        }

    def digest(self) -> str:
        """A SHA-256 hex digest of the parameters' content (the checksum
        [`save`][chainsearch.learning.SearchParameters.save] writes):
        equal parameters, equal digests, whatever object or file they came from."""
        return document_checksum(self._payload())

    def save(self, path: str | os.PathLike) -> Path:
        """Write a JSON file (format version, counts, probabilities, checksum), atomically."""
        return write_checksummed(path, self._payload())

    @classmethod
    def load(cls, path: str | os.PathLike) -> "SearchParameters":
        """Read a file written by [`save`][chainsearch.learning.SearchParameters.save].

        Raises
        ------
        FormatError
            On an unreadable, truncated, corrupted or hand-edited file (the checksum no longer
            matches), another format, or another format version. Nothing is returned half-read.
        """
        path = Path(path)
        doc = read_checksummed(path, "parameter file", FORMAT_NAME, FORMAT_VERSION,
                               fix="refit it, or build new parameters with SearchParameters.from_counts")
        try:
            params = cls.from_counts(doc["rooms"], doc["categories"], doc["counts"], pseudocount=doc["pseudocount"])
        except (KeyError, TypeError, DataError) as exc:
            raise FormatError(f"{path}: invalid parameter file ({exc})") from None
        # the probabilities are derived from the counts: a file whose two disagree was edited
        derived = params._payload()["probabilities"]
        for name, table in (doc.get("probabilities") or {}).items():
            if name not in derived or np.shape(table) != np.shape(derived[name]) or \
                    not np.allclose(table, derived[name], rtol=1e-12, atol=1e-15):
                raise FormatError(f"{path}: its probabilities {name!r} are not those of its counts (the section was "
                                  "edited); the counts are what the file holds: refit it, or edit the counts")
        return params


def _multi_hot(lists: Sequence[list[str]], names: Sequence[str]) -> np.ndarray:
    """(rows, len(names)) bool: which names each list holds (the lists hold only known names)."""
    lengths = np.fromiter(map(len, lists), dtype=np.int64, count=len(lists))
    code = {c: i for i, c in enumerate(names)}
    flat = np.fromiter(map(code.__getitem__, itertools.chain.from_iterable(lists)), dtype=np.int64,
                       count=int(lengths.sum()))
    rows = np.repeat(np.arange(len(lists)), lengths)
    out = np.zeros((len(lists), len(names)), dtype=bool)
    out[rows, flat] = True
    return out


def fit_search_parameters(
    pairs: pd.DataFrame | str | os.PathLike,
    *,
    rooms: Sequence[str] | None = None,
    categories: Sequence[str] | None = None,
    pseudocount: float = 1.0,
) -> SearchParameters:
    """Fit [`SearchParameters`][chainsearch.SearchParameters] by counting labelled image pairs.

    Parameters
    ----------
    pairs : DataFrame or path
        A labelled-pair table (see `chainsearch.learning.pairs`) or a CSV / Parquet file.
    rooms, categories : sequence of str, optional
        The vocabularies; by default the sorted names found in the data. Given, they also
        validate the data (an unknown name is an error) and may include names never seen.
    pseudocount : float
        Symmetric Dirichlet pseudocount (0 for maximum likelihood).

    Returns
    -------
    SearchParameters
        The probabilities and the counts they came from.

    Raises
    ------
    DataError
        If the data does not follow the schema, or the pseudocount is negative.

    Examples
    --------
    >>> import chainsearch as cs
    >>> params = cs.fit_search_parameters(cs.datasets.pairs("example"), pseudocount=1.0)
    >>> params
    <SearchParameters: 7 rooms, 27 categories, 150 pairs, pseudocount 1>
    >>> print(params.detection.round(3))      # rows: absent, present; columns: not reported, reported
    [[0.991 0.009]
     [0.053 0.947]]
    """
    rooms = name_list(rooms, "rooms", DataError) if rooms is not None else None
    categories = name_list(categories, "categories", DataError) if categories is not None else None
    if isinstance(pairs, (str, os.PathLike)):
        df = read_pairs(pairs, rooms=rooms, categories=categories)
    else:
        df = validate_pairs(pairs, rooms=rooms, categories=categories)
    if not (isinstance(pseudocount, (int, float)) and np.isfinite(pseudocount) and pseudocount >= 0):
        raise DataError(f"pseudocount: expected a finite number >= 0, got {pseudocount!r}")
    objects = df["objects"].tolist()
    detections = df["detections"].tolist()
    room_names = rooms if rooms is not None else tuple(sorted(df["room"].unique()))
    if categories is None:
        seen = set(itertools.chain.from_iterable(objects)) | set(itertools.chain.from_iterable(detections))
        cat_names = tuple(sorted(seen))
    else:
        cat_names = categories
    R = len(room_names)
    room_code = pd.Categorical(df["room"], categories=list(room_names)).codes.astype(np.int64)
    obj = _multi_hot(objects, cat_names)
    det = _multi_hot(detections, cat_names)
    onehot = np.zeros((len(df), R))
    onehot[np.arange(len(df)), room_code] = 1.0
    r0, r1 = room_code[0::2], room_code[1::2]  # rows are sorted by (pair, view)
    pair_counts = np.zeros((R, R))
    np.add.at(pair_counts, (r0, r1), 1.0)
    pair_counts = pair_counts + pair_counts.T
    e, o = obj.ravel(), det.ravel()
    detection = np.array(
        [[np.sum(~e & ~o), np.sum(~e & o)], [np.sum(e & ~o), np.sum(e & o)]], dtype=np.float64
    )
    counts = {
        "room": onehot.sum(axis=0),
        "room_pair": pair_counts,
        "object": onehot.T @ obj.astype(np.float64),
        "detection": detection,
        "pairs": np.array(len(df) // 2, dtype=np.float64),
        "images": np.array(len(df), dtype=np.float64),
    }
    return SearchParameters(room_names, cat_names, counts, float(pseudocount))
