"""Errors and seeding for the standalone ant colony package.

Of chainsearch it imports only the exception base (``chainsearch.exceptions``, which imports
nothing), so ``except chainsearch.ChainsearchError`` catches the colony's errors too.
"""

from __future__ import annotations

import numpy as np

from chainsearch.exceptions import ChainsearchError

__all__ = ["ACOError", "check_seed"]


class ACOError(ChainsearchError, ValueError):
    """Bad input to the ant colony optimiser (a ``ValueError`` and a ``ChainsearchError``)."""


def check_seed(seed) -> np.random.Generator:
    """A ``numpy.random.Generator`` from None, an int, or a Generator (returned as is)."""
    if isinstance(seed, np.random.Generator):
        return seed
    if seed is None or (isinstance(seed, (int, np.integer)) and not isinstance(seed, bool)):
        return np.random.default_rng(seed)
    raise ACOError(f"seed: expected None, an int or a numpy.random.Generator, got {type(seed).__name__}")
