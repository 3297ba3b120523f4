"""Compiled local moves on search paths: re-routing of stretches, drop-and-insert, perturbation.

Random numbers come in as arrays drawn from a ``numpy.random.Generator`` by the caller, so no
global random state is touched and a seed reproduces a run exactly.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from chainsearch.aco._path_kernels import path_score

#: A move is taken only if it improves the path's score by more than this: rounding is no improvement
#: (and a tie never moves the path).
IMPROVEMENT = 1e-12

__all__ = ["improve_path", "relocate_path", "perturb_path", "reroute_path"]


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
                if s > best + IMPROVEMENT:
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
                if s > best + IMPROVEMENT:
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
                if s > best + IMPROVEMENT:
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
                    if s > b_s + IMPROVEMENT:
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
                        if s > best_here + IMPROVEMENT:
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
