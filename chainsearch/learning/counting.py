"""Parameter learning by counting, for any chain graph and fully observed data."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd

from chainsearch._utils import check_number
from chainsearch.exceptions import DataError
from chainsearch.model.chain_graph import ChainGraph

__all__ = ["fit_counts", "count_table"]


def _codes(g: ChainGraph, data: pd.DataFrame, names: Sequence[str], who: str = "fit_counts") -> dict[str, np.ndarray]:
    out = {}
    for v in names:
        if v not in data.columns:
            raise DataError(f"{who}: the data has no column for variable {v!r}; columns are {list(data.columns)}")
        states = list(g.states(v))
        col = data[v]
        codes = pd.Index(states, dtype=object).get_indexer(col.astype(object)).astype(np.int64)
        bad = codes < 0
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            raise DataError(
                f"{who}: row {i + 1}, column {v!r}: state {col.iloc[i]!r} is not one of {states} "
                "(the data must be complete and use the model's state labels)"
            )
        out[v] = codes
    return out


def _weights(data: pd.DataFrame, weights, who: str) -> np.ndarray:
    """Per-row weights from ``None`` (ones), a column name or an array, checked."""
    if weights is None:
        w = np.ones(len(data))
    elif isinstance(weights, str):
        if weights not in data.columns:
            raise DataError(f"{who}: weights column {weights!r} not in the data")
        w = pd.to_numeric(data[weights], errors="coerce").to_numpy(dtype=np.float64)
    else:
        w = np.asarray(weights, dtype=np.float64)
        if w.shape != (len(data),):
            raise DataError(f"{who}: expected {len(data)} weights, got shape {w.shape}")
    if not np.isfinite(w).all() or (w < 0).any():
        i = int(np.flatnonzero(~np.isfinite(w) | (w < 0))[0])
        raise DataError(f"{who}: row {i + 1}: weights must be finite and non-negative, got {w[i]!r}")
    return w


def count_table(codes: dict[str, np.ndarray], cards: dict[str, int], variables: Sequence[str], weights: np.ndarray) -> np.ndarray:
    """Weighted counts of the joint configurations of ``variables``: an array over their states."""
    shape = tuple(cards[v] for v in variables)
    flat = np.ravel_multi_index(tuple(codes[v] for v in variables), shape) if variables else np.zeros(len(weights), dtype=np.int64)
    return np.bincount(flat, weights=weights, minlength=int(np.prod(shape, dtype=np.int64))).reshape(shape)


def fit_counts(
    g: ChainGraph,
    data: pd.DataFrame,
    *,
    pseudocount: float = 0.0,
    weights: str | Sequence[float] | np.ndarray | None = None,
) -> ChainGraph:
    """A new model of ``g``'s structure with every table counted from complete data.

    CPDs become the conditional frequencies ``(n(x, pa) + a) / (n(pa) + a * card)`` (uniform for
    parent configurations never seen, as pgmpy does); potentials become the empirical joints of
    their variables, ``(n(x_scope) + a) / (N + a * size)``. This is the counting estimator of the
    paper: for a Bayesian network it is maximum likelihood (with ``a = 0``) or the Dirichlet
    posterior mean; for components with several potentials it is not the likelihood maximum.

    Parameters
    ----------
    g : ChainGraph
        The structure; its tables are ignored.
    data : DataFrame
        One column per variable, values are state labels; other columns are ignored.
    pseudocount : float
        Added to every count.
    weights : str or array, optional
        A column name or per-row weights: aggregated rows with a count column count as repeated
        rows.

    Returns
    -------
    ChainGraph
        A new model with the same variables and factors; ``g`` is left as it was.

    Raises
    ------
    DataError
        On a missing column, an unknown or missing state, bad weights, or an empty table.

    Examples
    --------
    >>> import pandas as pd
    >>> g = ChainGraph()
    >>> g.add_variable("rain", ["no", "yes"])
    >>> g.add_variable("wet", ["no", "yes"])
    >>> g.add_cpd("rain", table=[0.5, 0.5])
    <CPD P(rain) shape=(2,)>
    >>> g.add_cpd("wet", parents=["rain"], table=[[0.5, 0.5], [0.5, 0.5]])
    <CPD P(wet | rain) shape=(2, 2)>
    >>> df = pd.DataFrame({"rain": ["no", "yes", "yes"], "wet": ["no", "yes", "no"], "n": [6, 3, 1]})
    >>> fit_counts(g, df, weights="n").cpd("wet").table
    array([[1.  , 0.  ],
           [0.25, 0.75]])
    """
    if not isinstance(data, pd.DataFrame):
        raise DataError(f"fit_counts: expected a pandas DataFrame, got {type(data).__name__}")
    if len(data) == 0:
        raise DataError("fit_counts: the data table is empty")
    pseudocount = check_number(pseudocount, "fit_counts: pseudocount")
    w = _weights(data, weights, "fit_counts")
    codes = _codes(g, data, g.variables)
    cards = {v: g.cardinality(v) for v in g.variables}
    tables = []
    for f in g.factors():
        n = count_table(codes, cards, f.variables, w) + pseudocount
        if f.kind == "cpd":
            tot = n.sum(axis=-1, keepdims=True)
            t = np.where(tot > 0, n / np.where(tot > 0, tot, 1.0), 1.0 / n.shape[-1])
        else:
            total = n.sum()
            t = n / total if total > 0 else np.full(n.shape, 1.0 / n.size)
        tables.append(t)
    return g.with_tables(tables)
