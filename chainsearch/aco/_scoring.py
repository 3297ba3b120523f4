"""How search paths are scored: eq. 6 (``"ratio"``), its best prefix, and one over the expected
time to find the target; the same rules the compiled kernels follow."""

from __future__ import annotations

from enum import IntEnum

import numpy as np

from chainsearch.aco._common import ACOError
from chainsearch.aco._path_kernels import score_padded

__all__ = ["Objective", "OBJECTIVES", "MASS_FLOOR", "score_paths", "checked_leftover", "finite_non_negative"]


class Objective(IntEnum):
    """The objectives, with the codes the compiled kernels know them by."""

    RATIO = 0           #: eq. 6 at a fixed horizon
    BEST_PREFIX = 1     #: eq. 6 of the best prefix: paths of any length compete
    EXPECTED_TIME = 2   #: one over the expected time to find the target


#: The objectives' names, in code order.
OBJECTIVES = ("ratio", "best-prefix", "expected-time")
#: The smallest total value a path's probabilities are normalised by (values that sum to zero).
MASS_FLOOR = 1e-300


def finite_non_negative(x) -> bool:
    """Whether ``x`` is a finite number of at least 0 (not a bool)."""
    return not isinstance(x, bool) and isinstance(x, (int, float, np.integer, np.floating)) \
        and bool(np.isfinite(x) and x >= 0)


def checked_leftover(leftover_time, objective: str) -> float:
    """``leftover_time`` as a float, checked: finite, at least 0, and only with "expected-time"."""
    if not finite_non_negative(leftover_time):
        raise ACOError(f"leftover_time: expected a finite number of seconds of at least 0, got {leftover_time!r}")
    if leftover_time and objective != "expected-time":
        raise ACOError(f'leftover_time: applies to objective "expected-time" only, got objective {objective!r}')
    return float(leftover_time)


def _path_arrays(paths: np.ndarray, values: np.ndarray, times: np.ndarray, include_start: bool):
    """For -1-padded paths (ants, L): which entries are real, their values, and cumulative times."""
    valid = paths >= 0
    safe = np.where(valid, paths, 0)
    vals = np.where(valid, values[safe], 0.0)
    if not include_start:
        vals[:, 0] = 0.0
    step_t = np.where(valid[:, 1:], times[safe[:, :-1], safe[:, 1:]], 0.0)
    cum_t = np.concatenate([np.zeros((len(paths), 1)), np.cumsum(step_t, axis=1)], axis=1)
    return valid, vals, cum_t




def score_paths(paths: np.ndarray, values: np.ndarray, times: np.ndarray, include_start: bool, objective: str,
           leftover: float = 0.0):
    """Each ant's score (higher is better) and the length of the path it stands for."""
    if objective == "best-prefix":
        return _best_prefixes(paths, values, times, include_start)
    if objective in ("ratio", "expected-time") and paths.ndim == 2 and 1 <= paths.shape[1] <= 128:
        # compiled, one path at a time, in the order of additions of the array form below
        # (equal to the bit: tests/aco/test_scoring.py); the planner scores every iteration
        mass = max(float(values.sum()), MASS_FLOOR) if objective == "expected-time" else 1.0
        return score_padded(np.ascontiguousarray(paths, dtype=np.int64), np.ascontiguousarray(values, dtype=np.float64),
                            np.ascontiguousarray(times, dtype=np.float64), bool(include_start),
                            objective == "expected-time", mass, float(leftover))
    return _array_scores(paths, values, times, include_start, objective, leftover)


def _array_scores(paths, values, times, include_start: bool, objective: str, leftover: float = 0.0):
    """`score_paths` by array operations (the compiled kernel's reference)."""
    valid, vals, cum_t = _path_arrays(paths, values, times, include_start)
    m = paths.shape[0]
    length = valid.sum(axis=1)
    if objective == "ratio":
        total_t = cum_t[np.arange(m), length - 1]
        with np.errstate(divide="ignore", invalid="ignore"):
            q = np.where(total_t > 0, vals.sum(axis=1) / np.where(total_t > 0, total_t, 1.0), np.inf)
        q = np.where(length > 1, q, -np.inf)
        return q, length
    if objective == "expected-time":
        mass = max(float(values.sum()), MASS_FLOOR)
        p = vals / mass
        t_end = cum_t[np.arange(m), length - 1]
        expected = (p * cum_t).sum(axis=1) + (1.0 - p.sum(axis=1)) * (t_end + leftover)
        with np.errstate(divide="ignore"):
            q = np.where(expected > 0, 1.0 / np.where(expected > 0, expected, 1.0), np.inf)
        return np.where(length > 1, q, -np.inf), length
    raise ACOError(f"objective: expected one of {OBJECTIVES}, got {objective!r}")


def _best_prefixes(paths: np.ndarray, values: np.ndarray, times: np.ndarray, include_start: bool):
    """For each ant's path: the best eq. 6 quality over its prefixes, and that prefix's length."""
    m, L = paths.shape
    valid, vals, cum_t = _path_arrays(paths, values, times, include_start)
    cum_v = np.cumsum(vals, axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        q = np.where(valid & (np.arange(L) > 0)[None, :], cum_v / np.where(cum_t > 0, cum_t, np.nan), -np.inf)
    q = np.where(np.isnan(q), np.inf, q)  # zero-time moves with value: as good as it gets
    k = np.argmax(q, axis=1)
    return q[np.arange(m), k], k + 1
