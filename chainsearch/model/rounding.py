"""Rows that sum to 1 within the rounding of the field's files, renormalised on reading.

The files of the Bayesian-network repositories carry probabilities with 6 to 8 decimals, and a
written row sums to 1 only within that rounding: in the bnlearn networks read here, within 1e-7
(alarm, hepar2: 0.9999999 and 1.00000001); pgmpy and pyAgrum read them as they are. `READ_TOLERANCE`
is 1e-5: a row of twenty states rounded to six decimals may be off by up to 1e-5, and a mistake
in a table (a digit dropped, 0.1 for 0.01) is off by 1e-3 or more. A row within it is divided by
its sum, and the reader says how many rows it changed with a `RenormalisedWarning` naming the file;
a row beyond it is left for the model to refuse, naming the CPD and the row.
"""

from __future__ import annotations

import warnings

import numpy as np

from chainsearch.exceptions import ChainsearchWarning
from chainsearch.model.chain_graph import CPD_TOLERANCE

__all__ = ["READ_TOLERANCE", "RenormalisedWarning", "renormalise_rows", "warn_renormalised"]

#: How far from 1 a row read from a file may sum and be renormalised (see the module's text).
READ_TOLERANCE = 1e-5


class RenormalisedWarning(ChainsearchWarning):
    """A reader divided rows of conditional tables by their sums (each within `READ_TOLERANCE`
    of 1, as the field's files are rounded); the message names the source and the count."""


def renormalise_rows(table, *, tolerance: float = READ_TOLERANCE) -> tuple[np.ndarray, int]:
    """``table`` (a CPD's, the child last) with each row that sums to within ``tolerance`` of 1
    (but further than ``CPD_TOLERANCE``, which the model takes as it is) divided by its sum, and
    how many rows that changed.

    Rows further off are left as they are (the model then refuses them, naming the row).

    Examples
    --------
    >>> t, n = renormalise_rows([[0.9999999, 0.0], [0.5, 0.5], [0.7, 0.2]])
    >>> t.tolist(), n
    ([[1.0, 0.0], [0.5, 0.5], [0.7, 0.2]], 1)
    """
    arr = np.array(table, dtype=np.float64)
    if arr.ndim == 0 or not np.isfinite(arr).all():
        return arr, 0
    sums = arr.sum(axis=-1, keepdims=True)
    off = np.abs(sums - 1.0)
    # rows the model takes as they are (within CPD_TOLERANCE: a float sum's own noise) stay untouched
    fix = (off > CPD_TOLERANCE) & (off <= tolerance) & (sums > 0)
    if not fix.any():
        return arr, 0
    arr = np.where(fix, arr / np.where(fix, sums, 1.0), arr)
    return arr, int(fix.sum())


def warn_renormalised(n_rows: int, n_tables: int, source: str) -> None:
    """Say that a reader renormalised ``n_rows`` rows of ``n_tables`` tables of ``source``."""
    if n_rows:
        warnings.warn(f"{source}: {n_rows} rows of {n_tables} conditional tables summed to 1 only within the file's "
                      f"rounding (at most {READ_TOLERANCE:g} off) and were divided by their sums",
                      RenormalisedWarning, stacklevel=3)
