"""Errors and seeding for the standalone ant colony package (no other chainsearch imports)."""

from __future__ import annotations

import numpy as np

__all__ = ["ACOError", "check_seed"]


class ACOError(ValueError):
    """Bad input to the ant colony optimiser. chainsearch registers it under ``ChainsearchError``."""


def check_seed(seed) -> np.random.Generator:
    """A ``numpy.random.Generator`` from None, an int, or a Generator (returned as is)."""
    if isinstance(seed, np.random.Generator):
        return seed
    if seed is None or (isinstance(seed, (int, np.integer)) and not isinstance(seed, bool)):
        return np.random.default_rng(seed)
    raise ACOError(f"seed: expected None, an int or a numpy.random.Generator, got {type(seed).__name__}")
