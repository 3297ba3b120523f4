"""The labelled-pair schema: images taken in pairs at adjacent viewpoints, with their labels.

One row per image:

==============  ==============  ==========================================================
column          type            meaning
==============  ==============  ==========================================================
``pair``        int or str      id shared by the two images of a pair
``view``        0 or 1          which image of the pair
``environment`` str             the house (or map) the pair was taken in
``room``        str             room category of the scene the image shows
``objects``     list of str     object categories truly in view
``detections``  list of str     what the detector reported (may differ: misses, false alarms)
``image``       str, optional   path of the image file
==============  ==============  ==========================================================

CSV files store the list columns as JSON arrays (``["mug", "cup"]``); Parquet stores them as
list columns. Both round-trip exactly through [`read_pairs`][chainsearch.read_pairs] and
[`write_pairs`][chainsearch.write_pairs].
"""

from __future__ import annotations

import io
import itertools
import json
import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from chainsearch._utils import atomic_write_bytes
from chainsearch.exceptions import DataError

__all__ = ["PAIR_COLUMNS", "LIST_COLUMNS", "read_pairs", "write_pairs", "validate_pairs"]

#: Required columns, in file order.
PAIR_COLUMNS = ("pair", "view", "environment", "room", "objects", "detections")
#: Columns holding lists of category names.
LIST_COLUMNS = ("objects", "detections")


def _where(source: str | None) -> str:
    return f"{source}: " if source else ""


def _show(value) -> str:
    """repr of a cell, with numpy scalars shown as the Python values they hold."""
    return repr(value.item() if isinstance(value, np.generic) else value)


def _as_list(value, source, row, column) -> list[str]:
    if isinstance(value, str):
        text = value.strip()
        if not text:
            return []
        try:
            value = json.loads(text)
        except json.JSONDecodeError:
            raise DataError(
                f"{_where(source)}row {row}, column {column!r}: expected a JSON list of names, got {text[:60]!r}"
            ) from None
    if value is None or (isinstance(value, float) and np.isnan(value)):
        return []
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if not isinstance(value, (list, tuple)):
        raise DataError(f"{_where(source)}row {row}, column {column!r}: expected a list of names, got {value!r}")
    return list(value)


def validate_pairs(
    pairs: pd.DataFrame,
    *,
    rooms: Sequence[str] | None = None,
    categories: Sequence[str] | None = None,
    source: str | None = None,
) -> pd.DataFrame:
    """Check a labelled-pair table and return a normalised copy.

    The copy has list columns as Python lists of str, ``view`` as int, and rows ordered by
    ``(pair, view)``. Row numbers in messages count data rows from 1, as a spreadsheet shows them.

    Parameters
    ----------
    pairs : pandas.DataFrame
        One row per image, the columns of `PAIR_COLUMNS` (``docs/reference/labelled-pairs.md``).
    rooms, categories : sequence of str, optional
        Vocabularies to check the rooms and object categories against.
    source : str, optional
        The file the table came from, named in error messages.

    Returns
    -------
    pandas.DataFrame
        The normalised copy; ``pairs`` itself is not changed.

    Raises
    ------
    DataError
        On an empty table, a missing column, a bad list or view, a pair that lacks one of its
        two views (or has one twice), or a room or category outside the given vocabulary.

    Examples
    --------
    >>> import chainsearch as cs
    >>> pairs = cs.datasets.pairs("example")
    >>> cs.validate_pairs(pairs).equals(pairs)
    True
    >>> cs.validate_pairs(pairs.drop(index=1))
    Traceback (most recent call last):
    ...
    chainsearch.exceptions.DataError: row 1, column 'pair': pair 0 needs exactly one image of view 0 and one of view 1, got 1 and 0
    """
    if not isinstance(pairs, pd.DataFrame):
        raise DataError(f"{_where(source)}expected a pandas DataFrame of labelled pairs, got {type(pairs).__name__}")
    if pairs.empty:
        raise DataError(f"{_where(source)}the labelled-pair table is empty")
    missing = [c for c in PAIR_COLUMNS if c not in pairs.columns]
    if missing:
        raise DataError(f"{_where(source)}missing column(s) {missing}; a labelled-pair table needs {list(PAIR_COLUMNS)}")
    df = pairs.reset_index(drop=True).copy()
    vocabulary = None if categories is None else set(categories)
    for col in LIST_COLUMNS:
        # Lists of names are the common case: take them as they are, check their items in bulk.
        lists = [v if type(v) is list else _as_list(v, source, i + 1, col) for i, v in enumerate(df[col])]
        items = set(itertools.chain.from_iterable(lists))
        bad = {x for x in items if not isinstance(x, str)}
        if vocabulary is not None:
            bad |= {x for x in items if isinstance(x, str) and x not in vocabulary}
        if bad:
            i = next(i for i, v in enumerate(lists) if any(x in bad for x in v))
            extra = [x for x in lists[i] if x in bad]
            if all(isinstance(x, str) for x in extra):
                raise DataError(
                    f"{_where(source)}row {i + 1}, column {col!r}: unknown categor{'y' if len(extra) == 1 else 'ies'} "
                    f"{extra}; the vocabulary has {len(vocabulary or ())} categories"
                )
            raise DataError(f"{_where(source)}row {i + 1}, column {col!r}: expected a list of names, got {lists[i]!r}")
        df[col] = lists
    for col in ("environment", "room"):
        bad = df[col].isna() | ~df[col].map(lambda v: isinstance(v, str) and v != "")
        if bad.any():
            i = int(np.flatnonzero(bad.to_numpy())[0])
            raise DataError(f"{_where(source)}row {i + 1}, column {col!r}: expected a non-empty name, got {_show(df[col].iloc[i])}")
    views = pd.to_numeric(df["view"], errors="coerce")
    bad = ~views.isin([0, 1])
    if bad.any():
        i = int(np.flatnonzero(bad.to_numpy())[0])
        raise DataError(f"{_where(source)}row {i + 1}, column 'view': expected 0 or 1, got {_show(df['view'].iloc[i])}")
    df["view"] = views.astype(np.int64)
    if df["pair"].isna().any():
        i = int(np.flatnonzero(df["pair"].isna().to_numpy())[0])
        raise DataError(f"{_where(source)}row {i + 1}, column 'pair': missing pair id")
    counts = df.groupby(["pair", "view"]).size().unstack(fill_value=0)
    for v in (0, 1):
        if v not in counts.columns:
            counts[v] = 0
    broken = counts[(counts[0] != 1) | (counts[1] != 1)]
    if len(broken):
        pid = broken.index[0]
        i = int(np.flatnonzero((df["pair"] == pid).to_numpy())[0])
        have = {v: int(broken.loc[pid, v]) for v in (0, 1)}
        raise DataError(
            f"{_where(source)}row {i + 1}, column 'pair': pair {_show(pid)} needs exactly one image of view 0 and "
            f"one of view 1, got {have[0]} and {have[1]}"
        )
    if rooms is not None:
        known = set(rooms)
        bad = ~df["room"].isin(known)
        if bad.any():
            i = int(np.flatnonzero(bad.to_numpy())[0])
            raise DataError(f"{_where(source)}row {i + 1}, column 'room': unknown room {df['room'].iloc[i]!r}; known rooms are {sorted(known)}")
    env_per_pair = df.groupby("pair")["environment"].nunique()
    if (env_per_pair > 1).any():
        pid = env_per_pair[env_per_pair > 1].index[0]
        i = int(np.flatnonzero((df["pair"] == pid).to_numpy())[0])
        raise DataError(f"{_where(source)}row {i + 1}, column 'environment': the two views of pair {_show(pid)} name different environments")
    return df.sort_values(["pair", "view"], kind="stable").reset_index(drop=True)


def _format(path: Path) -> str:
    suffix = path.suffix.lower()
    if suffix == ".csv":
        return "csv"
    if suffix in (".parquet", ".pq"):
        return "parquet"
    raise DataError(f"{path}: expected a .csv or .parquet file name, got suffix {suffix!r}")


def read_pairs(
    path: str | os.PathLike,
    *,
    rooms: Sequence[str] | None = None,
    categories: Sequence[str] | None = None,
) -> pd.DataFrame:
    """Read and validate a labelled-pair file (CSV or Parquet, by suffix).

    Parameters
    ----------
    path : path-like
        A ``.csv`` or ``.parquet`` file (list columns as JSON lists in CSV).
    rooms, categories : sequence of str, optional
        Vocabularies to check the rooms and object categories against.

    Returns
    -------
    pandas.DataFrame
        The validated table (see [`validate_pairs`][chainsearch.validate_pairs]).

    Raises
    ------
    DataError
        If the file cannot be read or does not follow the schema; the message names the file,
        the row and the column.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> import chainsearch as cs
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "pairs.parquet"
    >>> _ = cs.write_pairs(cs.datasets.pairs("example"), path)
    >>> cs.read_pairs(path).shape
    (300, 6)
    """
    path = Path(path)
    fmt = _format(path)
    try:
        if fmt == "csv":
            df = pd.read_csv(path, dtype={"environment": str, "room": str, "image": str}, keep_default_na=False,
                             na_values=[""])
        else:
            import pyarrow.parquet as pq

            table = pq.read_table(path)
            lists = [c for c in LIST_COLUMNS if c in table.column_names]
            df = table.drop_columns(lists).to_pandas()
            for col in lists:  # as Python lists (pandas would give one numpy array per cell)
                df[col] = table.column(col).to_pylist()
            df = df[table.column_names]
    except FileNotFoundError:
        raise DataError(f"{path}: no such labelled-pair file") from None
    except pd.errors.EmptyDataError:
        raise DataError(f"{path}: the labelled-pair file is empty") from None
    except Exception as exc:  # parser errors of pandas and pyarrow
        raise DataError(f"{path}: cannot read the labelled-pair file ({type(exc).__name__}: {exc})") from None
    return validate_pairs(df, rooms=rooms, categories=categories, source=str(path))


def write_pairs(pairs: pd.DataFrame, path: str | os.PathLike) -> Path:
    """Validate and write a labelled-pair table (CSV or Parquet, by suffix), atomically.

    Parameters
    ----------
    pairs : pandas.DataFrame
        The table; it is validated first, so a bad table writes nothing.
    path : path-like
        A ``.csv`` or ``.parquet`` file.

    Returns
    -------
    pathlib.Path
        The path written.

    Raises
    ------
    DataError
        If the table does not follow the schema or the suffix is neither.
    OutputError
        If the file cannot be written.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> import chainsearch as cs
    >>> path = cs.write_pairs(cs.datasets.pairs("example"), pathlib.Path(tempfile.mkdtemp()) / "p.csv")
    >>> path.name, cs.read_pairs(path).equals(cs.datasets.pairs("example"))
    ('p.csv', True)
    """
    path = Path(path)
    fmt = _format(path)
    df = validate_pairs(pairs, source=str(path))
    cols = list(PAIR_COLUMNS) + [c for c in df.columns if c not in PAIR_COLUMNS]
    df = df[cols]
    buf = io.BytesIO()
    if fmt == "csv":
        out = df.copy()
        for col in LIST_COLUMNS:
            out[col] = [json.dumps(v) for v in out[col]]
        buf.write(out.to_csv(index=False).encode("utf-8"))
    else:
        df.to_parquet(buf, index=False)
    return atomic_write_bytes(path, buf.getvalue())
