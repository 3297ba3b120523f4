"""The compiled beam search that seeds the search-path colony.

Random numbers come in as arrays drawn from a ``numpy.random.Generator`` by the caller, so no
global random state is touched and a seed reproduces a run exactly.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from chainsearch.aco._path_kernels import path_score

__all__ = ["beam_path"]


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
