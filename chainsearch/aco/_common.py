"""Errors and seeding for the standalone ant colony package.

Of chainsearch it imports only the exception base (``chainsearch.exceptions``, which imports
nothing), so ``except chainsearch.ChainsearchError`` catches the colony's errors too.
"""

from __future__ import annotations

import math
import os

import numpy as np

from chainsearch.exceptions import ChainsearchError

__all__ = ["ACOError", "check_seed", "check_colony", "check_memory", "MEMORY_SHARE"]


class ACOError(ChainsearchError, ValueError):
    """Bad input to the ant colony optimiser (a ``ValueError`` and a ``ChainsearchError``)."""


def check_seed(seed) -> np.random.Generator:
    """A ``numpy.random.Generator`` from None, an int, or a Generator (returned as is)."""
    if isinstance(seed, np.random.Generator):
        return seed
    if seed is None or (isinstance(seed, (int, np.integer)) and not isinstance(seed, bool)):
        if seed is not None and seed < 0:
            raise ACOError(f"seed: expected None, an int of at least 0 or a numpy.random.Generator, got {seed!r}")
        return np.random.default_rng(seed)
    raise ACOError(f"seed: expected None, an int or a numpy.random.Generator, got {type(seed).__name__}")


def _count(value, what: str, least: int) -> None:
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)) or value < least:
        raise ACOError(f"{what}: expected an integer of at least {least}, got {value!r}")


def _finite(value) -> bool:
    return not isinstance(value, (bool, np.bool_)) and isinstance(value, (int, float, np.integer, np.floating)) \
        and math.isfinite(value)


def _real(value, what: str) -> float:
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)) \
            or not math.isfinite(value):
        raise ACOError(f"{what}: expected a finite number, got {value!r}")
    return float(value)


def check_colony(*, n_ants=None, iterations=None, time_limit=None, alpha=1.0, beta=1.0, rho=None, p_best=0.05,
                 candidates=None) -> None:
    """The settings every colony shares, checked (None: the caller's default).

    Raises
    ------
    ACOError
        For ``n_ants`` or ``candidates`` that is not an integer of at least 1, ``iterations`` not one of
        at least 0, a
        ``time_limit`` that is not a finite number > 0, ``alpha`` or ``beta`` not finite and at least
        0, ``rho`` outside (0, 1], ``p_best`` outside (0, 1).
    """
    for what, value, least in (("n_ants", n_ants, 1), ("iterations", iterations, 0), ("candidates", candidates, 1)):
        if value is not None:   # (no iterations: the seed path or tour, and the local search alone)
            _count(value, what, least)
    if time_limit is not None and not (_finite(time_limit) and time_limit > 0):
        raise ACOError(f"time_limit: expected a finite number of seconds > 0, got {time_limit!r}")
    for what, value in (("alpha", alpha), ("beta", beta)):
        if _real(value, what) < 0:
            raise ACOError(f"{what}: expected a finite number of at least 0, got {value!r}")
    if rho is not None and not 0 < _real(rho, "rho") <= 1:
        raise ACOError(f"rho: expected 0 < rho <= 1 (the share of pheromone that evaporates), got {rho!r}")
    if not 0 < _real(p_best, "p_best") < 1:
        raise ACOError(f"p_best: expected 0 < p_best < 1 (MMAS's chance of building the best tour), got {p_best!r}")


#: The share of the memory available now that one colony may take.
MEMORY_SHARE = 0.5


def _available_bytes() -> int | None:
    # the same as chainsearch._utils.available_memory: the colony stands alone, importing of
    # chainsearch nothing but its exception base (an import contract), so it keeps its own copy
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    try:
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return None


def check_memory(n_bytes: int, what: str) -> None:
    """Refuse, before allocating, a problem whose arrays would take more than `MEMORY_SHARE` of
    the memory available now, saying how much it would need."""
    available = _available_bytes()
    if available is not None and n_bytes > MEMORY_SHARE * available:
        raise ACOError(f"{what}: would need {n_bytes / 2**30:.1f} GiB for its arrays, more than half of the "
                       f"{available / 2**30:.1f} GiB available; split the problem or free memory")
