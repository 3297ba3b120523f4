"""Helpers for the benchmark scripts: median timings of repeated runs, method options from the command line."""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable


def timed(fn: Callable[[], object], *, repeats: int = 5, warmup: int = 1) -> tuple[float, object]:
    """Median wall time (seconds) of ``repeats`` calls of ``fn`` after ``warmup`` calls, and the
    last call's result."""
    for _ in range(warmup):
        fn()
    times = []
    out = None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out


def median_time(fn: Callable[[], object], *, repeats: int = 5, warmup: int = 1) -> float:
    """Median wall time (seconds) of ``repeats`` calls of ``fn`` after ``warmup`` calls."""
    return timed(fn, repeats=repeats, warmup=warmup)[0]


def parse_options(items) -> dict:
    """``["strength=0.5", "pairwise=learned"]`` as ``{"strength": 0.5, "pairwise": "learned"}``
    (:func:`chainsearch.search.options.option_from_text` on each)."""
    from chainsearch.search.options import option_from_text

    return dict(map(option_from_text, items))
