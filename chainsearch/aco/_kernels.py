"""Compiled inner loops of the max-min ant system: construction, pheromone update, local search.

Random numbers come in as arrays drawn from a ``numpy.random.Generator`` by the caller, so no
global random state is touched and a seed reproduces a run exactly.
"""

from __future__ import annotations

import numba as nb
import numpy as np

__all__ = [
    "construct_tours",
    "tour_lengths",
    "deposit_tour",
    "choice_info",
    "two_opt",
    "or_opt",
    "construct_paths",
    "branching_factor",
]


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
def improve_path(path, length, values, times, cand_ptr, cand, allowed, blocked, objective, include_start, mass,
                 leftover, max_rounds):
    """Local search on one path, in place: replace a viewpoint by an unused one, swap two, or
    reverse a segment.

    ``allowed[i, j]`` says whether the move i -> j is possible; ``blocked`` marks viewpoints
    that may not be used. Position 0 (the start) never changes. Returns the final score.
    """
    n = values.shape[0]
    used = np.zeros(n, dtype=np.bool_)
    for k in range(length):
        used[path[k]] = True
    best = path_score(path, length, values, times, objective, include_start, mass, leftover)
    for _ in range(max_rounds):
        improved = False
        # replacements
        for i in range(1, length):
            prev = path[i - 1]
            nxt = path[i + 1] if i + 1 < length else -1
            old = path[i]
            for kk in range(cand_ptr[prev], cand_ptr[prev + 1]):
                j = cand[kk]
                if used[j] or blocked[j]:
                    continue
                if nxt >= 0 and not allowed[j, nxt]:
                    continue
                path[i] = j
                s = path_score(path, length, values, times, objective, include_start, mass, leftover)
                if s > best + 1e-12:
                    best = s
                    used[old] = False
                    used[j] = True
                    old = j
                    improved = True
                else:
                    path[i] = old
        # swaps
        for i in range(1, length):
            for j in range(i + 1, length):
                a, b = path[i], path[j]
                path[i], path[j] = b, a
                ok = True
                for k in (i, j):
                    if not allowed[path[k - 1], path[k]]:
                        ok = False
                    if k + 1 < length and not allowed[path[k], path[k + 1]]:
                        ok = False
                s = path_score(path, length, values, times, objective, include_start, mass, leftover) if ok else -np.inf
                if s > best + 1e-12:
                    best = s
                    improved = True
                else:
                    path[i], path[j] = a, b
        # reversals of a segment (2-opt on an open path)
        for i in range(1, length - 1):
            for j in range(i + 1, length):
                _flip(path, i, j)
                ok = allowed[path[i - 1], path[i]] and (j + 1 >= length or allowed[path[j], path[j + 1]])
                if ok:
                    for k in range(i, j):
                        if not allowed[path[k], path[k + 1]]:
                            ok = False
                            break
                s = path_score(path, length, values, times, objective, include_start, mass, leftover) if ok else -np.inf
                if s > best + 1e-12:
                    best = s
                    improved = True
                else:
                    _flip(path, i, j)
        if not improved:
            break
    return best


@nb.njit(cache=True)
def _drop_insert(path, length, i, j, w, out):
    """``out[:length]``: ``path[:length]`` without position ``i``, with ``w`` inserted before
    position ``j`` of what is left (``j = length - 1``: appended)."""
    r = 0
    for k in range(length):
        if k == i:
            continue
        if r == j:
            out[r] = w
            r += 1
        out[r] = path[k]
        r += 1
    if r == j:
        out[r] = w


@nb.njit(cache=True)
def relocate_path(path, length, values, times, cand_ptr, cand, allowed, blocked, objective, include_start, mass,
                  leftover, max_rounds):
    """Drop-and-insert local search on one path, in place: remove one viewpoint and insert one
    (the same one elsewhere, or an unused one) at any position, so the path keeps its length.
    Best improvement per round; returns the final score.

    At a fixed horizon this is the move that shifts cheap "filler" moves (turns in place) from
    one end of the path to the other, which replacements, swaps and reversals cannot. The ratio
    objective is scored in O(1) per move from the path's totals, the others on a scratch copy.
    """
    n = values.shape[0]
    used = np.zeros(n, dtype=np.bool_)
    for k in range(length):
        used[path[k]] = True
    best = path_score(path, length, values, times, objective, include_start, mass, leftover)
    if length < 3:
        return best
    m = length - 1  # the length of the path with one viewpoint dropped
    scratch = np.empty(length, dtype=np.int64)
    for _ in range(max_rounds):
        total_v = values[path[0]] if include_start else 0.0
        total_t = 0.0
        for k in range(1, length):
            total_v += values[path[k]]
            total_t += times[path[k - 1], path[k]]
        b_s, b_i, b_j, b_w = best, -1, -1, -1
        for i in range(1, length):
            a, x = path[i - 1], path[i]
            bridged = True  # whether the path without x may move a -> c
            if i + 1 < length:
                c = path[i + 1]
                bridged = allowed[a, c]
                t_drop = total_t + times[a, c] - times[a, x] - times[x, c]
            else:
                t_drop = total_t - times[a, x]
            v_drop = total_v - values[x]
            used[x] = False
            for j in range(1, m + 1):  # insert before the reduced path's position j (j = m: append)
                if j != i and not bridged:
                    continue  # only an insertion between a and c mends the gap
                prev = path[j - 1] if j - 1 < i else path[j]
                nxt = -1
                if j < m:
                    nxt = path[j] if j < i else path[j + 1]
                t_base = t_drop - (times[prev, nxt] if nxt >= 0 else 0.0)
                for kk in range(cand_ptr[prev], cand_ptr[prev + 1]):
                    w = cand[kk]
                    if used[w] or blocked[w] or (nxt >= 0 and not allowed[w, nxt]):
                        continue
                    if objective == 0:
                        t_new = t_base + times[prev, w] + (times[w, nxt] if nxt >= 0 else 0.0)
                        s = (v_drop + values[w]) / t_new if t_new > 0 else np.inf
                    else:
                        _drop_insert(path, length, i, j, w, scratch)
                        s = path_score(scratch, length, values, times, objective, include_start, mass, leftover)
                    if s > b_s + 1e-12:
                        b_s, b_i, b_j, b_w = s, i, j, w
            used[x] = True
        if b_i < 0:
            break
        _drop_insert(path, length, b_i, b_j, b_w, scratch)
        used[path[b_i]] = False
        used[b_w] = True
        for k in range(length):
            path[k] = scratch[k]
        best = b_s
    return best


@nb.njit(cache=True)
def _flip(path, i, j):
    while i < j:
        path[i], path[j] = path[j], path[i]
        i += 1
        j -= 1


@nb.njit(cache=True)
def perturb_path(path, length, allowed, blocked, u):
    """Replace up to two viewpoints of ``path[1:length]`` by random unused, allowed ones, in place."""
    n = allowed.shape[0]
    used = np.zeros(n, dtype=np.bool_)
    for k in range(length):
        used[path[k]] = True
    for r in range(2):
        i = 1 + int(u[2 * r] * (length - 1))
        if i >= length:
            i = length - 1
        prev = path[i - 1]
        nxt = path[i + 1] if i + 1 < length else -1
        count = 0
        for j in range(n):
            if not used[j] and not blocked[j] and allowed[prev, j] and (nxt < 0 or allowed[j, nxt]):
                count += 1
        if count == 0:
            continue
        pick = int(u[2 * r + 1] * count)
        for j in range(n):
            if not used[j] and not blocked[j] and allowed[prev, j] and (nxt < 0 or allowed[j, nxt]):
                if pick == 0:
                    used[path[i]] = False
                    path[i] = j
                    used[j] = True
                    break
                pick -= 1


@nb.njit(cache=True)
def _window_score(objective, total, e_total, c_end_old, c_end_new, dt_rest, p_rest, d_mass, d_pc, leftover):
    """The ratio (0) or expected-time (2) score after a window of a path changes.

    ``total``: the path's value (ratio) or probability mass (expected time), ``e_total`` its
    expected time; ``d_mass`` and ``d_pc``: the window's change in value or mass and in the sum of
    probability x arrival time; ``dt_rest``: how much later the viewpoints after the window are
    reached (``p_rest`` their mass); ``c_end_old``, ``c_end_new``: the path's total time.
    """
    if objective == 0:
        return (total + d_mass) / c_end_new if c_end_new > 0 else np.inf
    e = e_total + d_pc + dt_rest * p_rest + (1.0 - total - d_mass) * c_end_new - (1.0 - total) * c_end_old
    e -= leftover * d_mass  # the mass the window adds is no longer charged the leftover time
    return 1.0 / e if e > 0 else np.inf


@nb.njit(cache=True)
def reroute_path(path, length, values, times, cand_ptr, cand, allowed, blocked, objective, include_start,
                 mass, leftover, width, max_rounds):
    """Re-route windows of a path, in place: for every stretch of ``width`` moves, the best
    replacement through unused viewpoints with the same end points (the last stretch with a free
    end), found by exhaustive search over the candidate lists. Returns the final score.

    The ratio and expected-time objectives are scored in O(width) per replacement from the path's
    prefix sums; the best-prefix objective is scored on a scratch copy.
    """
    n = values.shape[0]
    used = np.zeros(n, dtype=np.bool_)
    for k in range(length):
        used[path[k]] = True
    best = path_score(path, length, values, times, objective, include_start, mass, leftover)
    if length < 3 or width < 2:
        return best
    cum = np.zeros(length)
    pv = np.zeros(length)  # each position's value (ratio) or probability (expected time)
    scratch = path.copy()
    node = np.empty(width + 1, dtype=np.int64)
    idx = np.empty(width + 1, dtype=np.int64)
    ct = np.empty(width + 1)
    av = np.empty(width + 1)
    apc = np.empty(width + 1)
    seg = np.empty(width + 1, dtype=np.int64)
    scale = 1.0 if objective == 0 else 1.0 / mass
    stale = True
    v_total = 0.0
    e_total = 0.0
    c_end = 0.0
    for _ in range(max_rounds):
        improved = False
        for i in range(0, length - 2):
            if stale:  # prefix sums of the current path, again only after it changed
                for k in range(1, length):
                    cum[k] = cum[k - 1] + times[path[k - 1], path[k]]
                for k in range(length):
                    pv[k] = values[path[k]] * scale
                if not include_start:
                    pv[0] = 0.0
                v_total = 0.0
                e_total = 0.0
                for k in range(length):
                    v_total += pv[k]
                    e_total += pv[k] * cum[k]
                c_end = cum[length - 1]
                e_total += (1.0 - v_total) * (c_end + leftover)
                stale = False
            j = i + width
            tail = j >= length - 1
            if tail:
                j = length - 1
                free = length - 1 - i  # positions i+1 .. length-1, the end free
            else:
                free = width - 1  # positions i+1 .. j-1
            old_v = 0.0
            old_pc = 0.0
            for k in range(i + 1, i + 1 + free):
                old_v += pv[k]
                old_pc += pv[k] * cum[k]
                used[path[k]] = False
            p_rest = 0.0
            if not tail:
                for k in range(j, length):
                    p_rest += pv[k]
            found = False
            best_here = best
            node[0] = path[i]
            idx[0] = cand_ptr[path[i]]
            ct[0] = cum[i]
            av[0] = 0.0
            apc[0] = 0.0
            depth = 0
            while depth >= 0:
                if depth == free:
                    ok = True
                    c_new = ct[depth]
                    if not tail:
                        ok = allowed[node[depth], path[j]]
                        if ok:
                            c_new = ct[depth] + times[node[depth], path[j]]
                    if ok:
                        if objective == 1:
                            for k in range(1, free + 1):
                                scratch[i + k] = node[k]
                            s = path_score(scratch, length, values, times, objective, include_start, mass, leftover)
                        else:
                            dt = c_new - cum[j] if not tail else 0.0
                            c_end_new = c_end + dt if not tail else c_new
                            s = _window_score(objective, v_total, e_total, c_end, c_end_new, dt, p_rest,
                                              av[depth] - old_v, apc[depth] - old_pc, leftover)
                        if s > best_here + 1e-12:
                            best_here = s
                            found = True
                            for k in range(1, free + 1):
                                seg[k] = node[k]
                    used[node[depth]] = False
                    depth -= 1
                    continue
                u = node[depth]
                k = idx[depth]
                if k >= cand_ptr[u + 1]:
                    if depth > 0:
                        used[u] = False
                    depth -= 1
                    continue
                idx[depth] = k + 1
                x = cand[k]
                if used[x] or blocked[x]:
                    continue
                used[x] = True
                depth += 1
                node[depth] = x
                idx[depth] = cand_ptr[x]
                ct[depth] = ct[depth - 1] + times[u, x]
                av[depth] = av[depth - 1] + values[x] * scale
                apc[depth] = apc[depth - 1] + values[x] * scale * ct[depth]
            if found:
                for k in range(1, free + 1):
                    path[i + k] = seg[k]
                best = best_here
                improved = True
                stale = True
            for k in range(i + 1, i + 1 + free):
                used[path[k]] = True
                scratch[k] = path[k]
        if not improved:
            break
    return best



@nb.njit(cache=True)
def beam_path(values, times, cand_ptr, cand, blocked, prefix, max_steps, width, per_end, objective, rank, lam,
              include_start, mass, leftover, zobrist):
    """A beam search for a search path: the ``width`` best partial paths of each length survive.

    Partial paths are ranked by ``value - lam * time`` (objectives 0 and 1: for the optimal
    ratio ``lam`` this ranks complete paths exactly as eq. 6 does) or by the expected time
    accrued so far (objective 2: mass found x arrival time, the rest charged the time so far).
    Of the children of a step, taken best first (ties: the earlier child, children in the order
    of their parents and of the neighbour lists), a child is kept unless a kept one ends at the
    same viewpoint having visited the same keyed viewpoints (sets hashed with the ``zobrist``
    keys; a viewpoint whose key is 0 is left out of the comparison, though never revisited),
    ``per_end`` kept ones end at the same viewpoint, or ``width`` are kept. The paths grow from
    ``prefix`` (the start alone, or a path to complete). Returns the best complete path, -1
    padded to ``max_steps + 1``, shorter only where no move was left.

    Each end's survivors are kept while the children stream in (a child displaces the kept one
    with its set, if it is better, or else the end's worst), which gives the same survivors as
    sorting all children first, without storing the children that cannot enter; the records
    live in a pool of at most ``width`` x the largest degree, whatever ``per_end``.
    """
    n = values.shape[0]
    deg = 1
    for i in range(n):
        d = cand_ptr[i + 1] - cand_ptr[i]
        if d > deg:
            deg = d
    per_end = min(per_end, width)  # more per end than the beam holds changes nothing
    par = np.full((max_steps + 1, width), -1, dtype=np.int64)
    nodes = np.full((max_steps + 1, width), -1, dtype=np.int64)
    V = np.zeros(width)
    T = np.zeros(width)
    S = np.zeros(width)
    P = np.zeros(width)
    H = np.zeros(width, dtype=np.int64)
    nV = np.zeros(width)
    nT = np.zeros(width)
    nS = np.zeros(width)
    nP = np.zeros(width)
    nH = np.zeros(width, dtype=np.int64)
    words = (n + 63) // 64  # each partial path's viewpoints as a bit set, for O(1) membership
    bits = np.zeros((width, words), dtype=np.int64)
    nbits = np.zeros((width, words), dtype=np.int64)
    # each end's survivors so far, a list of records in a pool no larger than a step's children
    # (parent slot, end, sums, set hash, score, arrival, next record of the end)
    m = min(width * deg, n * per_end)  # records are added only to ends with room left
    bB = np.empty(m, dtype=np.int64)
    bX = np.empty(m, dtype=np.int64)
    bV = np.empty(m)
    bT = np.empty(m)
    bS = np.zeros(m)
    bP = np.zeros(m)
    bH = np.empty(m, dtype=np.int64)
    bs = np.empty(m)
    bq = np.empty(m, dtype=np.int64)
    bN = np.empty(m, dtype=np.int64)
    ends = np.empty(n, dtype=np.int64)
    surv = np.empty(m, dtype=np.int64)
    ss = np.empty(m)
    sq = np.empty(m, dtype=np.int64)
    end_stamp = np.zeros(n, dtype=np.int64)
    end_head = np.zeros(n, dtype=np.int64)
    end_count = np.zeros(n, dtype=np.int64)
    end_worst = np.zeros(n, dtype=np.int64)
    gate = np.zeros(n)  # a full end's worst score (else -inf): a child must beat it
    plen = prefix.shape[0]
    t0 = 0.0
    s0 = 0.0
    v0 = values[prefix[0]] if include_start else 0.0
    h0 = zobrist[prefix[0]]
    nodes[0, 0] = prefix[0]
    bits[0, prefix[0] >> 6] |= np.int64(1) << (prefix[0] & 63)
    for x in range(n):  # blocked viewpoints count as visited
        if blocked[x]:
            bits[0, x >> 6] |= np.int64(1) << (x & 63)
    for k in range(1, plen):
        nodes[k, 0] = prefix[k]
        bits[0, prefix[k] >> 6] |= np.int64(1) << (prefix[k] & 63)
        par[k, 0] = 0
        t0 += times[prefix[k - 1], prefix[k]]
        v0 += values[prefix[k]]
        s0 += values[prefix[k]] / mass * t0
        h0 ^= zobrist[prefix[k]]
    V[0] = v0
    T[0] = t0
    S[0] = s0
    P[0] = v0 / mass
    H[0] = h0
    count = 1
    level = plen - 1
    for step in range(plen, max_steps + 1):
        seq = 0  # the children's order of arrival
        ne = 0
        used = 0  # records of the pool taken this step
        for b in range(count):
            u = nodes[step - 1, b]
            for k in range(cand_ptr[u], cand_ptr[u + 1]):
                x = cand[k]
                if (bits[b, x >> 6] >> (x & 63)) & 1:  # visited or blocked
                    continue
                seq += 1
                t = T[b] + times[u, x]
                p = 0.0
                if rank == 2:
                    p = values[x] / mass
                    sc = -(S[b] + p * t + (1.0 - (P[b] + p)) * (t + leftover))
                else:
                    sc = V[b] + values[x] - lam * t
                if end_stamp[x] != step:
                    end_stamp[x] = step
                    end_head[x] = -1
                    end_count[x] = 0
                    gate[x] = -np.inf
                    ends[ne] = x
                    ne += 1
                if sc <= gate[x]:  # later children lose ties
                    continue
                h = H[b] ^ zobrist[x]
                rec = end_head[x]
                while rec >= 0 and bH[rec] != h:
                    rec = bN[rec]
                if rec >= 0:  # the same set: only a better child replaces the kept one
                    if sc <= bs[rec]:
                        continue
                elif end_count[x] < per_end:
                    rec = used
                    used += 1
                    bN[rec] = end_head[x]
                    end_head[x] = rec
                    bX[rec] = x
                    end_count[x] += 1
                else:  # a new set at a full end displaces the end's worst
                    rec = end_worst[x]
                bB[rec] = b
                bV[rec] = V[b] + values[x]
                bT[rec] = t
                if rank == 2:
                    bS[rec] = S[b] + p * t
                    bP[rec] = P[b] + p
                bH[rec] = h
                bs[rec] = sc
                bq[rec] = seq
                if end_count[x] == per_end:
                    w = end_head[x]
                    r = bN[w]
                    while r >= 0:
                        if bs[r] < bs[w] or (bs[r] == bs[w] and bq[r] > bq[w]):
                            w = r
                        r = bN[r]
                    end_worst[x] = w
                    gate[x] = bs[w]
        if ne == 0:
            break
        ns = 0
        for e in range(ne):
            r = end_head[ends[e]]
            while r >= 0:
                surv[ns] = r
                ss[ns] = -bs[r]
                sq[ns] = bq[r]
                ns += 1
                r = bN[r]
        by_arrival = np.argsort(sq[:ns])  # so that the stable sort by score breaks ties by arrival
        order = by_arrival[np.argsort(ss[:ns][by_arrival], kind="mergesort")]
        kept = min(width, ns)
        for b in range(kept):  # the survivors' sums and bit sets, in their new slots
            r = surv[order[b]]
            x = bX[r]
            pb = bB[r]
            par[step, b] = pb
            nodes[step, b] = x
            nV[b] = bV[r]
            nT[b] = bT[r]
            nS[b] = bS[r]
            nP[b] = bP[r]
            nH[b] = bH[r]
            for w in range(words):
                nbits[b, w] = bits[pb, w]
            nbits[b, x >> 6] |= np.int64(1) << (x & 63)
        V, nV = nV, V
        T, nT = nT, T
        S, nS = nS, S
        P, nP = nP, P
        H, nH = nH, H
        bits, nbits = nbits, bits
        count = kept
        level = step
    out = np.full(max_steps + 1, -1, dtype=np.int64)
    best = -np.inf
    path = np.empty(level + 1, dtype=np.int64)
    for b in range(count):
        bb = b
        for s in range(level, -1, -1):
            path[s] = nodes[s, bb]
            bb = par[s, bb]
        sc = path_score(path, level + 1, values, times, objective, include_start, mass, leftover)
        if sc > best:
            best = sc
            for s in range(level + 1):
                out[s] = path[s]
    return out
