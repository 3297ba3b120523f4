"""Gibbs sampling (heat bath): draw each variable from its full conditional."""

from __future__ import annotations

import numba as nb

from typing import TYPE_CHECKING

from chainsearch.inference.compile import CompiledModel

if TYPE_CHECKING:
    from chainsearch.inference.sweep import SweepKernel

__all__ = ["select", "build_kernel"]


@nb.njit(cache=True)
def select(w, card, cur, u):
    """Heat-bath choice: state ``s`` with probability ``w[s] / sum(w)``, from one uniform ``u``."""
    total = 0.0
    for s in range(card):
        total += w[s]
    t = u * total
    acc = 0.0
    for s in range(card - 1):
        acc += w[s]
        if t < acc:
            return s
    return card - 1


def build_kernel(model: CompiledModel) -> "SweepKernel":
    """The Gibbs kernel over a compiled model."""
    from chainsearch.inference.sweep import SweepKernel  # the sweep imports this module

    return SweepKernel(model, "gibbs")
