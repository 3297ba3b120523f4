"""Compiled inner loops of the max-min ant system for tours: candidate lists, tour construction,
pheromone update, 2-opt and Or-opt.

Random numbers come in as arrays drawn from a ``numpy.random.Generator`` by the caller, so no
global random state is touched and a seed reproduces a run exactly.
"""

from __future__ import annotations

import numba as nb
import numpy as np

__all__ = ["nearest", "choice_info", "construct_tours", "tour_lengths", "deposit_tour", "branching_factor", "two_opt", "or_opt"]


@nb.njit(cache=True)
def nearest(dist, k):  # pragma: no cover - compiled
    """(n, k): each row's k smallest off-diagonal entries' columns, smallest first, ties by index
    (a stable argsort's first k), by insertion into a sorted list of k."""
    n = dist.shape[0]
    out = np.empty((n, k), dtype=np.int64)
    best = np.empty(k)
    for i in range(n):
        m = 0
        for j in range(n):
            if j == i:
                continue
            d = dist[i, j]
            if m == k and not d < best[k - 1]:
                continue
            p = m if m < k else k - 1
            while p > 0 and best[p - 1] > d:  # after every entry equal to d: stable
                if p < k:
                    best[p] = best[p - 1]
                    out[i, p] = out[i, p - 1]
                p -= 1
            best[p] = d
            out[i, p] = j
            if m < k:
                m += 1
    return out


@nb.njit(cache=True)
def choice_info(tau, eta_beta, alpha):
    """``tau ** alpha * eta ** beta`` for every edge (``eta_beta`` already raised to beta)."""
    n = tau.shape[0]
    out = np.empty_like(tau)
    for i in range(n):
        for j in range(n):
            out[i, j] = (tau[i, j] ** alpha if alpha != 1.0 else tau[i, j]) * eta_beta[i, j]
    return out


@nb.njit(cache=True)
def construct_tours(total, nn_list, starts, u):
    """Build one closed tour per ant (rows of the result, length n + 1, ending at the start).

    Each step picks among the unvisited candidates of the current city with probability
    proportional to ``total``; when every candidate is visited it takes the unvisited city of
    largest ``total`` (as ACOTSP's ``choose_best_next``). ``u`` is (ants, n) uniforms.
    """
    m = starts.shape[0]
    n = total.shape[0]
    nn = nn_list.shape[1]
    tours = np.empty((m, n + 1), dtype=np.int64)
    visited = np.zeros(n, dtype=np.bool_)
    probs = np.empty(nn)
    for a in range(m):
        visited[:] = False
        cur = starts[a]
        tours[a, 0] = cur
        visited[cur] = True
        for step in range(1, n):
            s = 0.0
            for k in range(nn):
                j = nn_list[cur, k]
                if visited[j]:
                    probs[k] = 0.0
                else:
                    probs[k] = total[cur, j]
                    s += probs[k]
            nxt = -1
            if s > 0.0:
                r = u[a, step] * s
                acc = 0.0
                for k in range(nn):
                    acc += probs[k]
                    if probs[k] > 0.0 and r < acc:
                        nxt = nn_list[cur, k]
                        break
                if nxt < 0:  # rounding at the end of the wheel
                    for k in range(nn - 1, -1, -1):
                        if probs[k] > 0.0:
                            nxt = nn_list[cur, k]
                            break
            else:
                best = -1.0
                for j in range(n):
                    if not visited[j] and total[cur, j] > best:
                        best = total[cur, j]
                        nxt = j
            tours[a, step] = nxt
            visited[nxt] = True
            cur = nxt
        tours[a, n] = tours[a, 0]
    return tours


@nb.njit(cache=True)
def tour_lengths(tours, dist):
    m = tours.shape[0]
    out = np.empty(m, dtype=dist.dtype)
    for a in range(m):
        s = dist.dtype.type(0)
        for k in range(tours.shape[1] - 1):
            s += dist[tours[a, k], tours[a, k + 1]]
        out[a] = s
    return out


@nb.njit(cache=True)
def deposit_tour(tau, tour, amount, rho, tau_min, tau_max):
    """Evaporate every trail by ``rho``, add ``amount`` along ``tour`` (both ways), clamp."""
    n = tau.shape[0]
    for i in range(n):
        for j in range(n):
            tau[i, j] *= 1.0 - rho
    for k in range(tour.shape[0] - 1):
        i, j = tour[k], tour[k + 1]
        tau[i, j] += amount
        tau[j, i] = tau[i, j]
    for i in range(n):
        for j in range(n):
            if tau[i, j] < tau_min:
                tau[i, j] = tau_min
            elif tau[i, j] > tau_max:
                tau[i, j] = tau_max


@nb.njit(cache=True)
def branching_factor(tau, nn_list, lam):
    """Mean lambda-branching factor over the candidate lists (stagnation when near 1)."""
    n, nn = nn_list.shape
    total = 0.0
    for i in range(n):
        lo = tau[i, nn_list[i, 0]]
        hi = lo
        for k in range(1, nn):
            t = tau[i, nn_list[i, k]]
            if t < lo:
                lo = t
            if t > hi:
                hi = t
        cut = lo + lam * (hi - lo)
        for k in range(nn):
            if tau[i, nn_list[i, k]] >= cut:
                total += 1.0
    return total / n


@nb.njit(cache=True)
def _reverse(tour, pos, i, j, n):
    # Reverse the cyclic segment tour[pos i .. pos j] (inclusive), choosing the shorter side.
    inside = (j - i) % n + 1
    if inside * 2 > n:  # reverse the complement instead: same cycle, fewer swaps
        i, j = (j + 1) % n, (i - 1) % n
        inside = n - inside
    for _ in range(inside // 2):
        a, b = tour[i], tour[j]
        tour[i], tour[j] = b, a
        pos[b], pos[a] = i, j
        i = (i + 1) % n
        j = (j - 1) % n


@nb.njit(cache=True)
def two_opt(tour, dist, nn_list):
    """2-opt with candidate lists and don't-look bits on an open-array tour (length n), in place.

    Returns the number of improving moves made.
    """
    n = tour.shape[0]
    pos = np.empty(n, dtype=np.int64)
    for k in range(n):
        pos[tour[k]] = k
    dlb = np.zeros(n, dtype=np.bool_)
    moves = 0
    improved = True
    while improved:
        improved = False
        for start in range(n):
            c1 = tour[start]
            if dlb[c1]:
                continue
            found = False
            for direction in range(2):
                p1 = pos[c1]
                if direction == 0:
                    s1 = tour[(p1 + 1) % n]  # successor
                else:
                    s1 = tour[(p1 - 1) % n]  # predecessor
                d1 = dist[c1, s1]
                for k in range(nn_list.shape[1]):
                    c2 = nn_list[c1, k]
                    g1 = dist[c1, c2]
                    if g1 >= d1:
                        break
                    p2 = pos[c2]
                    if direction == 0:
                        s2 = tour[(p2 + 1) % n]
                    else:
                        s2 = tour[(p2 - 1) % n]
                    if s2 == c1 or c2 == s1:
                        continue
                    gain = d1 + dist[c2, s2] - g1 - dist[s1, s2]
                    if gain > 0:
                        if direction == 0:  # edges (c1,s1),(c2,s2) -> (c1,c2),(s1,s2)
                            _reverse(tour, pos, (pos[c1] + 1) % n, pos[c2], n)
                        else:  # edges (s1,c1),(s2,c2) -> (c2,c1),(s2,s1)
                            _reverse(tour, pos, pos[c2], (pos[c1] - 1) % n, n)
                        dlb[c1] = dlb[s1] = dlb[c2] = dlb[s2] = False
                        moves += 1
                        improved = True
                        found = True
                        break
                if found:
                    break
            if not found:
                dlb[c1] = True
    return moves


@nb.njit(cache=True)
def or_opt(tour, dist, nn_list, max_segment):
    """Or-opt: move segments of 1..max_segment cities next to a candidate neighbour, in place.

    Segments may be inserted reversed. Returns the number of improving moves.
    """
    n = tour.shape[0]
    moves = 0
    improved = True
    buf = np.empty(n, dtype=np.int64)
    while improved:
        improved = False
        for seg in range(1, max_segment + 1):
            if seg >= n - 2:
                break
            i = 0
            while i < n:
                # segment tour[i .. i+seg-1] (cyclic), between prev and nxt
                a = tour[(i - 1) % n]
                s0 = tour[i]
                s1 = tour[(i + seg - 1) % n]
                b = tour[(i + seg) % n]
                remove_gain = dist[a, s0] + dist[s1, b] - dist[a, b]
                best_gain = 0
                best_j = -1
                best_rev = False
                for end in range(2):
                    c = s0 if end == 0 else s1
                    for k in range(nn_list.shape[1]):
                        t = nn_list[c, k]
                        # t must be outside the segment
                        inside = False
                        for q in range(seg):
                            if tour[(i + q) % n] == t:
                                inside = True
                                break
                        if inside:
                            continue
                        if dist[c, t] >= remove_gain:
                            break
                        # find t's position, try inserting between t and its successor / predecessor
                        pt = 0
                        for q in range(n):
                            if tour[q] == t:
                                pt = q
                                break
                        for side in range(2):
                            u = tour[(pt + 1) % n] if side == 0 else tour[(pt - 1) % n]
                            if u == s0 or u == s1:
                                continue
                            inside_u = False
                            for q in range(seg):
                                if tour[(i + q) % n] == u:
                                    inside_u = True
                                    break
                            if inside_u:
                                continue
                            # the segment goes between t and u, with c next to t
                            other = s1 if c == s0 else s0
                            add = dist[t, c] + dist[other, u] - dist[t, u]
                            gain = remove_gain - add
                            if gain > best_gain:
                                best_gain = gain
                                best_j = pt if side == 0 else (pt - 1) % n  # insert after position best_j
                                # orientation: after tour[best_j] comes t-side or u-side
                                first_after = tour[best_j]
                                best_rev = (first_after == t) != (c == s0)
                if best_j >= 0:
                    # rebuild the tour: remove the segment, insert after city tour[best_j]
                    anchor = tour[best_j]
                    segment = np.empty(seg, dtype=np.int64)
                    for q in range(seg):
                        segment[q] = tour[(i + q) % n]
                    if best_rev:
                        segment = segment[::-1].copy()
                    m = 0
                    for q in range(n):
                        city = tour[(i + seg + q) % n]
                        if q >= n - seg:
                            break
                        buf[m] = city
                        m += 1
                        if city == anchor:
                            for r in range(seg):
                                buf[m] = segment[r]
                                m += 1
                    for q in range(n):
                        tour[q] = buf[q]
                    moves += 1
                    improved = True
                i += 1
    return moves
