"""Single-site Metropolis with a uniform proposal over the other states (a reference kernel)."""

from __future__ import annotations

import numba as nb

from typing import TYPE_CHECKING

from chainsearch.inference.compile import CompiledModel

if TYPE_CHECKING:
    from chainsearch.inference.sweep import SweepKernel

__all__ = ["select", "build_kernel"]


@nb.njit(cache=True)
def select(w, card, cur, u):
    """Propose another state uniformly and accept with ``min(1, w_new / w_cur)``.

    One uniform serves both: its integer part (scaled) picks the proposal, its fractional part,
    independent of the integer part, decides acceptance.
    """
    if card == 1:
        return cur
    scaled = u * (card - 1)
    k = int(scaled)
    if k >= card - 1:
        k = card - 2
    frac = scaled - k
    new = k if k < cur else k + 1
    if w[cur] <= 0.0 or frac * w[cur] < w[new]:
        return new
    return cur


def build_kernel(model: CompiledModel) -> "SweepKernel":
    """The Metropolis kernel over a compiled model."""
    from chainsearch.inference.sweep import SweepKernel  # the sweep imports this module

    return SweepKernel(model, "metropolis")
