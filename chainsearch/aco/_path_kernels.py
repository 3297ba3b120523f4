"""Compiled inner loops of the search-path colony: path construction, trail update and scoring
(eq. 3-6 and the expected-time objective).

Random numbers come in as arrays drawn from a ``numpy.random.Generator`` by the caller, so no
global random state is touched and a seed reproduces a run exactly.
"""

from __future__ import annotations

import numba as nb
import numpy as np

__all__ = ["update_trails", "construct_paths", "path_score", "pairwise_sum", "score_padded"]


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


@nb.njit(cache=True)
def pairwise_sum(a, lo, n):  # pragma: no cover - compiled
    """``a[lo:lo + n].sum()`` for ``n <= 128`` in numpy's order of additions (its pairwise
    summation's block: eight running sums), so the bits are numpy's. Above 128 numpy splits
    the sum in halves, which a compiled and cached function cannot recurse into safely; the
    callers keep to 128."""
    if n < 8:
        res = 0.0
        for i in range(n):
            res += a[lo + i]
        return res
    r0, r1, r2, r3 = a[lo], a[lo + 1], a[lo + 2], a[lo + 3]
    r4, r5, r6, r7 = a[lo + 4], a[lo + 5], a[lo + 6], a[lo + 7]
    i = 8
    while i < n - (n % 8):
        r0 += a[lo + i]
        r1 += a[lo + i + 1]
        r2 += a[lo + i + 2]
        r3 += a[lo + i + 3]
        r4 += a[lo + i + 4]
        r5 += a[lo + i + 5]
        r6 += a[lo + i + 6]
        r7 += a[lo + i + 7]
        i += 8
    res = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    while i < n:
        res += a[lo + i]
        i += 1
    return res


@nb.njit(cache=True)
def score_padded(paths, values, times, include_start, expected_time, mass, leftover):  # pragma: no cover - compiled
    """Each -1-padded path's score (eq. 6's ratio, or with ``expected_time`` one over the
    expected time, ``mass`` the values' total) and length: the same operations in the same
    order as the array form of ``_scoring.score_paths``, one path at a time (paths of at most
    128 entries: `pairwise_sum`)."""
    m, L = paths.shape
    q = np.empty(m)
    length = np.empty(m, dtype=np.int64)
    vals = np.empty(L)
    cum = np.empty(L)
    p = np.empty(L)
    pc = np.empty(L)
    for a in range(m):
        n = 0
        for j in range(L):
            k = paths[a, j]
            if k >= 0:
                n += 1
                vals[j] = values[k]
            else:
                vals[j] = 0.0
        if not include_start:
            vals[0] = 0.0
        cum[0] = 0.0
        for j in range(1, L):
            k0, k1 = paths[a, j - 1], paths[a, j]
            step = times[k0 if k0 >= 0 else 0, k1] if k1 >= 0 else 0.0
            cum[j] = step if j == 1 else cum[j - 1] + step
        t_end = cum[n - 1] if n >= 1 else cum[L - 1]
        if expected_time:
            for j in range(L):
                p[j] = vals[j] / mass
                pc[j] = p[j] * cum[j]
            e = pairwise_sum(pc, 0, L) + (1.0 - pairwise_sum(p, 0, L)) * (t_end + leftover)
            r = 1.0 / e if e > 0 else np.inf
        else:
            r = pairwise_sum(vals, 0, L) / t_end if t_end > 0 else np.inf
        q[a] = r if n > 1 else -np.inf
        length[a] = n
    return q, length
