"""The Suwa-Todo kernel: a rejection-minimising, non-reversible single-site update.

Suwa & Todo (Phys. Rev. Lett. 105, 120603, 2010) allocate the weights of a variable's
conditional like landfill: order the states with the largest weight first, lay their weights end
to end on a circle of circumference ``S = sum(w)``, and move the flow of state ``i`` to the
states whose boxes lie under box ``i`` *shifted by the largest weight*. Global balance holds by
construction, and a state is kept only when ``2 w_max > S``, with overall probability
``max(0, 2 w_max - S) / S`` - the least possible.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from typing import TYPE_CHECKING

from chainsearch.inference.compile import CompiledModel

if TYPE_CHECKING:
    from chainsearch.inference.sweep import SweepKernel

__all__ = ["select", "build_kernel", "transition_matrix"]


@nb.njit(cache=True)
def select(w, card, cur, u):
    """Suwa-Todo choice from current state ``cur`` with one uniform ``u``.

    The states are ordered ``(m, 0, 1, ..., m-1, m+1, ...)`` with ``m`` the largest weight; the
    box of ``cur``, shifted by ``w[m]``, is laid over the boxes on the circle of length
    ``sum(w)``, and ``u`` picks a point in it.
    """
    m = 0
    total = w[0]
    below = 0.0  # sum of w[s] for s < cur
    for s in range(1, card):
        ws = w[s]
        total += ws
        if ws > w[m]:
            m = s
        if s == cur:
            below = total - ws
    if cur == m:
        start = 0.0
    else:
        start = w[m] + below - (w[m] if m < cur else 0.0)
    target = start + w[m] + u * w[cur]
    if target >= total:
        target -= total
        if target >= total:  # rounding at the very end of the circle
            target = 0.0
    acc = w[m]
    if target < acc:
        return m
    last = m
    for s in range(card):
        if s == m:
            continue
        acc += w[s]
        last = s
        if target < acc:
            return s
    return last


def transition_matrix(w: np.ndarray) -> np.ndarray:
    """The Suwa-Todo transition matrix ``P[i, j]`` for weights ``w`` (states in their own order).

    ``v_ij = max(0, min(D_ij, w_i + w_j - D_ij, w_i, w_j))`` with ``D_ij = S_i - S_{j-1} + w_1``
    in the max-first order (and its periodic image), and ``P = v / w[:, None]``.

    Examples
    --------
    >>> P = transition_matrix(np.array([1.0, 2.0, 3.0]))
    >>> np.allclose(np.array([1.0, 2.0, 3.0]) @ P, [1.0, 2.0, 3.0]), np.allclose(P.sum(axis=1), 1)
    (True, True)
    """
    w = np.asarray(w, dtype=float)
    n = w.size
    m = int(np.argmax(w))
    order = [m] + [s for s in range(n) if s != m]
    ws = w[order]
    S = ws.sum()
    cum = np.concatenate([[0.0], np.cumsum(ws)])
    v = np.zeros((n, n))
    for a in range(n):  # shifted box of a: [cum[a] + w_max, cum[a+1] + w_max) on the circle
        lo, hi = cum[a] + ws[0], cum[a + 1] + ws[0]
        for b in range(n):
            for shift in (0.0, S, -S):
                blo, bhi = cum[b] + shift, cum[b + 1] + shift
                v[a, b] += max(0.0, min(hi, bhi) - max(lo, blo))
    P = np.zeros((n, n))
    inv = np.argsort(order, kind="stable")
    vv = v[np.ix_(inv, inv)]
    with np.errstate(invalid="ignore", divide="ignore"):
        P = np.where(w[:, None] > 0, vv / w[:, None], np.eye(n))
    return P


def build_kernel(model: CompiledModel) -> "SweepKernel":
    """The Suwa-Todo kernel over a compiled model."""
    from chainsearch.inference.sweep import SweepKernel  # the sweep imports this module

    return SweepKernel(model, "suwa-todo")
