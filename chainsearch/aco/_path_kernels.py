"""Compiled inner loops of the search-path colony: path construction, trail update and scoring
(eq. 3-6 and the expected-time objective).

Random numbers come in as arrays drawn from a ``numpy.random.Generator`` by the caller, so no
global random state is touched and a seed reproduces a run exactly.
"""

from __future__ import annotations

import numba as nb
import numpy as np

__all__ = ["update_trails", "construct_paths", "path_score"]


@nb.njit(cache=True)
def update_trails(tau, cand_ptr, cand, dep, amount, rho, tau_min, tau_max):
    """Eq. 5 on the candidate moves, in place: evaporate each, deposit ``amount`` on the moves of
    path ``dep`` (any move of it), then clamp each to ``[tau_min, tau_max]`` (as ``np.clip``)."""
    keep = 1.0 - rho
    n = cand_ptr.shape[0] - 1
    for i in range(n):
        for k in range(cand_ptr[i], cand_ptr[i + 1]):
            tau[i, cand[k]] *= keep
    for s in range(dep.shape[0] - 1):
        tau[dep[s], dep[s + 1]] += amount
    for i in range(n):
        for k in range(cand_ptr[i], cand_ptr[i + 1]):
            x = tau[i, cand[k]]
            x = max(x, tau_min)
            tau[i, cand[k]] = min(x, tau_max)


@nb.njit(cache=True)
def construct_paths(values, times, cand_ptr, cand, tau, alpha, beta, start, max_steps, u, visited_init):
    """Open search paths from ``start``, one per ant: (ants, max_steps + 1), -1 padded.

    Candidates of viewpoint ``i`` are ``cand[cand_ptr[i]:cand_ptr[i+1]]``; the attractiveness of a
    move is ``tau[i, j] ** alpha * (values[j] / times[i, j]) ** beta`` (paper eq. 3 and 4).
    Viewpoints already visited are not candidates. A path stops early when no candidate is left.
    """
    m = u.shape[0]
    n = values.shape[0]
    paths = np.full((m, max_steps + 1), -1, dtype=np.int64)
    visited = np.zeros(n, dtype=np.bool_)
    width = 0
    for i in range(n):
        w = cand_ptr[i + 1] - cand_ptr[i]
        if w > width:
            width = w
    probs = np.empty(max(width, 1))
    first = np.empty(max(width, 1))  # the first move's weights: the same for every ant
    s_first = -1.0
    plain = alpha == 1.0 and beta == 1.0  # x ** 1.0 is x: skip the powers
    for a in range(m):
        for i in range(n):
            visited[i] = visited_init[i]
        cur = start
        paths[a, 0] = cur
        visited[cur] = True
        for step in range(1, max_steps + 1):
            lo, hi = cand_ptr[cur], cand_ptr[cur + 1]
            w = first if step == 1 else probs
            if step == 1 and s_first >= 0.0:
                s = s_first
            else:
                s = 0.0
                for k in range(lo, hi):
                    j = cand[k]
                    p = 0.0
                    if not visited[j]:
                        t = times[cur, j]
                        eta = values[j] / t if t > 0 else values[j] * 1e9
                        if eta > 0:
                            p = tau[cur, j] * eta if plain else (tau[cur, j] ** alpha) * (eta ** beta)
                        else:
                            p = 1e-300  # a worthless viewpoint may still be passed through
                    w[k - lo] = p
                    s += p
                if step == 1:
                    s_first = s
            if s <= 0.0:
                break
            r = u[a, step - 1] * s
            acc = 0.0
            nxt = -1
            for k in range(lo, hi):
                acc += w[k - lo]
                if w[k - lo] > 0 and r < acc:
                    nxt = cand[k]
                    break
            if nxt < 0:
                for k in range(hi - 1, lo - 1, -1):
                    if w[k - lo] > 0:
                        nxt = cand[k]
                        break
            paths[a, step] = nxt
            visited[nxt] = True
            cur = nxt
    return paths


@nb.njit(cache=True)
def path_score(path, length, values, times, objective, include_start, mass, leftover):
    """Score of ``path[:length]`` (higher is better): 0 eq. 6 ratio, 1 best prefix, 2 1 / E[time]."""
    if length < 2:
        return -np.inf
    v = values[path[0]] if include_start else 0.0
    t = 0.0
    best = -np.inf
    expected = 0.0
    seen_p = (values[path[0]] / mass) if include_start else 0.0
    for k in range(1, length):
        t += times[path[k - 1], path[k]]
        v += values[path[k]]
        if objective == 1:
            r = v / t if t > 0 else np.inf
            if r > best:
                best = r
        elif objective == 2:
            p = values[path[k]] / mass
            expected += p * t
            seen_p += p
    if objective == 0:
        return v / t if t > 0 else np.inf
    if objective == 1:
        return best
    expected += (1.0 - seen_p) * (t + leftover)
    return 1.0 / expected if expected > 0 else np.inf
