"""Viewpoint values (paper eq. 1-2): P(target at v) plus the mean mutual information between the
target's presence at viewpoints and the observations a look from v would give.

The N_V^2 N_C mutual-information terms are budgeted: a look from viewpoint ``i`` is informative
about the target at ``i`` itself and at the viewpoints linked to ``i`` in the model (the same node
and connected nodes); farther terms are taken as zero. The joints come from the posterior draws of
the room variables (pairwise histograms over linked pairs) and the fitted tables, all vectorised.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numba as nb
import numpy as np

from chainsearch._utils import ordered_dot
from chainsearch.exceptions import MapError
from chainsearch.learning.search_parameters import SearchParameters

__all__ = ["viewpoint_values", "mutual_information_2x2", "view_novelty", "NOVELTY_UNKNOWN"]

#: What `view_novelty`'s rays can make of a cell the map does not know (its ``unknown``).
NOVELTY_UNKNOWN = ("count", "skip", "block")


def mutual_information_2x2(p11, p10, p01, p00) -> np.ndarray:
    """Mutual information (nats) of 2 x 2 joints given entrywise.

    Parameters
    ----------
    p11, p10, p01, p00 : array_like
        The joint's four entries, ``P(E = 1, O = 1)`` and so on; broadcast together.

    Returns
    -------
    ndarray
        The mutual information of each joint, in nats, never negative (0 where a marginal is 0).

    Examples
    --------
    >>> import numpy as np
    >>> from chainsearch.search import mutual_information_2x2
    >>> mutual_information_2x2([0.5, 0.25], [0.0, 0.25], [0.0, 0.25], [0.5, 0.25]).round(4)
    array([0.6931, 0.    ])
    """
    arrays = np.broadcast_arrays(p11, p10, p01, p00)
    shape = arrays[0].shape
    flat = [np.ascontiguousarray(x, dtype=np.float64).ravel() for x in arrays]
    return _mi_2x2(*flat).reshape(shape)


@nb.njit(cache=True)
def _mi_term(p, a, b):
    """``p log(p / (a b))`` for ``p > 0`` (else 0), NaN as 0 and infinities as the largest floats
    (numpy's ``nan_to_num``), so that no degenerate entry poisons a sum."""
    if not p > 0.0:
        return 0.0
    q = a * b
    t = p * np.log(p / q) if q != 0.0 else np.inf
    if t != t:
        return 0.0
    if t == np.inf:
        return 1.7976931348623157e308
    if t == -np.inf:
        return -1.7976931348623157e308
    return t


@nb.njit(cache=True)
def _mi_joint(x11, x10, x01, x00):
    """The MI of one 2 x 2 joint: the sum of `_mi_term` over its entries in the order
    (11, 10, 01, 00), floored at 0."""
    pe1, pe0, po1, po0 = x11 + x10, x01 + x00, x11 + x01, x10 + x00
    s = _mi_term(x11, pe1, po1) + _mi_term(x10, pe1, po0) + _mi_term(x01, pe0, po1) + _mi_term(x00, pe0, po0)
    return s if s > 0.0 else 0.0


@nb.njit(cache=True)
def _mi_2x2(p11, p10, p01, p00):
    """The MI of each joint (`_mi_joint`); one pass, no temporaries."""
    out = np.empty(p11.size)
    for k in range(p11.size):
        out[k] = _mi_joint(p11[k], p10[k], p01[k], p00[k])
    return out


@nb.njit(cache=True, nogil=True)
def _pair_joints(draws, pairs, R):  # pragma: no cover - compiled
    """For each pair ``(v, i)``: how many of the draws (S, N) put ``v`` in room ``r`` and ``i``
    in room ``s``, at ``r * R + s`` of a (P, R * R) table; and each row's 64-bit FNV-1a hash."""
    S = draws.shape[0]
    P = pairs.shape[0]
    out = np.zeros((P, R * R), dtype=np.int32)
    h = np.empty(P, dtype=np.uint64)
    for k in range(P):
        v, i = pairs[k, 0], pairs[k, 1]
        for s in range(S):
            out[k, draws[s, v] * R + draws[s, i]] += 1
        x = np.uint64(14695981039346656037)
        for j in range(R * R):
            x = (x ^ np.uint64(out[k, j])) * np.uint64(1099511628211)
        h[k] = x
    return out, h


@nb.njit(cache=True, nogil=True)
def _joint_mi(joints, k, S, q, g, R, a, b):  # pragma: no cover - compiled
    """For joint ``k`` of `_pair_joints`: the sum over categories ``c`` of the MI between
    the target's ``E`` at ``v`` and ``O_c`` at ``i``, in a fixed order of operations (no BLAS:
    the same bits on any CPU); ``a`` and ``b`` are scratch of ``R``."""
    C = g.shape[1]
    pEv = 0.0
    for s_ in range(R):
        a[s_] = 0.0
        b[s_] = 0.0
        for r in range(R):
            f = joints[k, r * R + s_] / S
            a[s_] += q[r] * f  # P(E_t,v = 1, V_i = s)
            b[s_] += f  # P(V_i = s)
        pEv += a[s_]
    total = 0.0
    for c in range(C):
        p11 = 0.0
        pOi = 0.0
        for s_ in range(R):
            p11 += a[s_] * g[s_, c]
            pOi += b[s_] * g[s_, c]
        total += _mi_joint(p11, pEv - p11, pOi - p11, 1.0 - pEv - pOi + p11)
    return total


@nb.njit(cache=True, nogil=True)
def _cross_mi(draws, pairs, q, g, R):  # pragma: no cover - compiled
    """For each pair ``(v, i)``: the sum over categories ``c`` of the MI between the target's
    ``E`` at ``v`` and ``O_c`` at ``i``, from the rooms' joint frequencies in the draws (S, N).

    The sum is a function of the pair's joint counts alone, and most pairs share theirs (two
    viewpoints whose rooms the draws agree on): the pairs are sorted by their joint's hash and
    the sum is computed once for each run of equal joints (some twenty times fewer than pairs
    late in a floor search), with the same bits as one pass per pair.
    """
    P = pairs.shape[0]
    out = np.zeros(P)
    if P == 0:
        return out
    joints, h = _pair_joints(draws, pairs, R)
    order = np.argsort(h, kind="mergesort")
    a = np.zeros(R)
    b = np.zeros(R)
    S = draws.shape[0]
    rep = -1
    for n in range(P):
        k = order[n]
        same = rep >= 0 and h[k] == h[rep]
        if same:
            for j in range(R * R):
                if joints[k, j] != joints[rep, j]:
                    same = False
                    break
        if same:
            out[k] = out[rep]
        else:
            out[k] = _joint_mi(joints, k, S, q, g, R, a, b)
            rep = k
    return out


@nb.njit(cache=True)
def _room_counts(draws, R):
    """``m[i, r]``: how many of the draws (S, N) have viewpoint ``i`` in room ``r``."""
    S, N = draws.shape
    m = np.zeros((N, R))
    for s in range(S):
        for i in range(N):
            m[i, draws[s, i]] += 1.0
    return m


def viewpoint_values(
    result,
    viewpoint_ids: Sequence[str],
    links: Sequence[tuple[int, int]],
    params: SearchParameters,
    target: str | Sequence[str],
    *,
    observed: Sequence[str] = (),
    mutual_information: bool = True,
    skip: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Value of looking from each viewpoint.

    Parameters
    ----------
    result : SampleResult
        Posterior of the environment model (room variables sampled).
    viewpoint_ids, links
        As given to [`environment_model`][chainsearch.search.environment_model].
    params : SearchParameters
        The parameters the model was built with.
    target : str or sequence of str
        The target category, or several (any of them ends the search): then ``p_target`` is the
        probability that at least one of them is at the viewpoint (from the sampled rooms; the
        presences are independent given the room) and ``mi`` the mean of their MI terms. The model
        may have been built for any one of them.
    observed : sequence of str
        Viewpoints already looked from: their value is 0.
    mutual_information : bool
        Include the MI term (False gives the "probability-only" ablation).
    skip : ndarray of bool, optional
        Viewpoints whose value the caller will not use (the searcher's, where a look would see
        nothing new): the MI of looking from them is not computed (their ``mi`` holds only the
        same-viewpoint term). ``p_target`` is computed everywhere.

    Returns
    -------
    value, p_target, mi : ndarray (N,)
        ``value = p_target + mi``; all three are zero at observed viewpoints.

    Examples
    --------
    >>> import chainsearch as cs
    >>> from chainsearch.search import default_parameters, environment_model, viewpoint_values
    >>> params = default_parameters()
    >>> ids, links = ["a#0", "a#1", "b#0", "b#1"], [(0, 1), (1, 2), (2, 3), (0, 2)]
    >>> g = environment_model(ids, links, params, target="towel", detections={"a#0": {"toilet"}})
    >>> r = cs.sample(g, n_samples=2000, n_chains=4, seed=0)
    >>> value, p, mi = viewpoint_values(r, ids, links, params, "towel", observed=["a#0"])
    >>> float(value[0]), bool((value[1:] > 0).all()), bool(np.allclose(value, p + mi))
    (0.0, True, True)
    """
    ids = list(viewpoint_ids)
    n = len(ids)
    several = not isinstance(target, str)
    targets = list(target) if several else [target]
    seen = np.isin(ids, list(observed))
    p_target = np.zeros(n)
    draws = None
    if several or (mutual_information and n):
        kpos = {v: k for k, v in enumerate(result.kept_variables)}
        cols = np.array([kpos[f"V[{v}]"] for v in ids], dtype=np.int64)
        draws = result.kept_draws[:, :, cols].reshape(-1, n).astype(np.int64)  # (S, N)
    if several:
        idx = [params.categories.index(t) for t in targets]
        q_any = 1.0 - np.prod(1.0 - params.object_given_room[:, idx], axis=1)  # P(any target | room)
        m = _room_counts(draws, len(params.rooms)) / max(draws.shape[0], 1)
        p_target[~seen] = ordered_dot(m, q_any[:, None])[~seen, 0]
    else:
        # the target's E at the viewpoints not looked from (a model built with ``detections=`` has
        # none at the others)
        names = [f"E[{target},{v}]" for v, s in zip(ids, seen) if not s]
        marg = result.marginals(names)
        p_target[~seen] = [marg[nm][1] for nm in names]
    mi = np.zeros(n)
    if mutual_information and n:
        unwanted = seen if skip is None else seen | np.asarray(skip, dtype=bool)
        for t in targets:
            mi += _mutual_information(draws, links, params, params.categories.index(t), unwanted)
        mi /= len(targets)
    value = np.where(seen, 0.0, p_target + mi)
    return value, p_target, np.where(seen, 0.0, mi)


def _mutual_information(draws, links, params: SearchParameters, t: int, unwanted) -> np.ndarray:
    """The mean MI term of each viewpoint for target category index ``t`` (see the module docstring);
    the pairs whose look site is ``unwanted`` (looked from already, or not asked for) are skipped."""
    S, n = draws.shape
    mi = np.zeros(n)
    R = len(params.rooms)
    pe = params.object_given_room  # (R, C) P(E_c = 1 | r)
    det = params.detection  # [e, o]
    q = pe[:, t]  # P(E_t = 1 | r)
    g = (1 - pe) * det[0, 1] + pe * det[1, 1]  # P(O_c = 1 | r)
    m = _room_counts(draws, R) / S  # (N, R)
    # same viewpoint: E_t and O_c share V (and, for c = t, E itself)
    gc = np.ascontiguousarray(g)
    p11 = ordered_dot(m * q, gc)  # (N, C)
    p11[:, t] = (m * q).sum(1) * det[1, 1]
    pE = (m * q).sum(1, keepdims=True)
    pO = ordered_dot(m, gc)
    pO[:, t] = pE[:, 0] * det[1, 1] + (1 - pE[:, 0]) * det[0, 1]
    same = mutual_information_2x2(p11, pE - p11, pO - p11, 1 - pE - pO + p11).sum(1)
    mi += same
    if len(links):
        pairs = np.asarray(links, dtype=np.int64).reshape(-1, 2)
        both = np.vstack([pairs, pairs[:, ::-1]])  # (v = target site, i = look site)
        both = both[~unwanted[both[:, 1]]]
        cross = _cross_mi(draws, np.ascontiguousarray(both), q, gc, R)
        np.add.at(mi, both[:, 1], cross)
    return mi / (n * len(params.categories))


def view_novelty(
    poses: np.ndarray,
    grid,
    seen: np.ndarray,
    *,
    fov: float,
    range_m: float,
    near: float = 0.0,
    n_rays: int = 7,
    step: float | None = None,
    unknown: str = "count",
    recount_below: float = 0.0,
) -> np.ndarray:
    """The fraction of the floor a look from each pose would see that no look has seen yet.

    Rays fan out over the camera's field of view on the occupancy grid and stop at the first
    occupied cell (or the grid's edge); their sample points before it count, and the novelty is
    the share of them outside ``seen``. A pose whose fan is all seen has novelty 0. The rays are
    marched in a compiled loop that stops at the first occupied cell.

    Parameters
    ----------
    poses : ndarray (N, 3)
        ``(x, y, yaw)`` of each viewpoint.
    grid : OccupancyGrid
        The robot's map (occupied cells block the rays).
    seen : ndarray of bool, grid-shaped
        Floor cells already in view of a past look.
    fov, range_m : float
        The camera's field of view (radians) and range (metres).
    near : float
        The nearest floor distance in view (the camera's lowest elevation hides the floor
        closer than this).
    n_rays, step
        The fan's rays and the spacing of their sample points (default: the grid's
        resolution, so that no wall one cell thick is stepped over).
    unknown : {'count', 'skip', 'block'}
        What a ray makes of a cell the map does not know: unseen floor (``"count"``), nothing
        (``"skip"``: it goes on through it), or an obstacle (``"block"``).
    recount_below : float
        If no pose's novelty reaches this under ``unknown`` (all the known floor in reach has
        been seen), the novelties counted with ``unknown="count"`` instead: the camera, higher
        than the lidar, may see floor the map does not know (behind a bed). 0 (the default)
        never recounts.

    Examples
    --------
    A corridor 2 m wide, its walls mapped, and unknown space past its end at x = 3 m:

    >>> from chainsearch.maps import OccupancyGrid
    >>> data = np.zeros((40, 100), dtype=np.int8)
    >>> data[[0, -1], :] = 100
    >>> data[:, 60:] = -1
    >>> grid = OccupancyGrid(data, 0.05)
    >>> seen = data == 0  # all the known floor has been seen
    >>> pose = [[1.0, 1.0, 0.0]]
    >>> [round(float(view_novelty(pose, grid, seen, fov=0.8, range_m=4.0, unknown=u)[0]), 2)
    ...  for u in ("count", "skip", "block")]
    [0.42, 0.0, 0.0]
    >>> round(float(view_novelty(pose, grid, seen, fov=0.8, range_m=4.0, unknown="block", recount_below=0.01)[0]), 2)
    0.42
    """
    if unknown not in NOVELTY_UNKNOWN:
        raise MapError(f"unknown: expected one of {NOVELTY_UNKNOWN}, got {unknown!r}")
    if not (isinstance(recount_below, (int, float, np.integer, np.floating)) and not isinstance(recount_below, bool)
            and 0.0 <= recount_below <= 1.0):
        raise MapError(f"recount_below: expected a share in [0, 1], got {recount_below!r}")
    poses = np.asarray(poses, dtype=float).reshape(-1, 3)
    seen = np.asarray(seen)
    if seen.shape != grid.shape:
        raise MapError(f"seen: expected a mask of the grid's shape {grid.shape}, got shape {seen.shape}")
    if not len(poses):
        return np.zeros(0)
    ang = poses[:, 2, None] + np.linspace(-fov / 2, fov / 2, n_rays)[None, :]  # (N, A)
    step = grid.resolution if step is None else step
    dist = np.arange(step, range_m + 1e-9, step)  # (D,): the rays start at the camera
    ox, oy, yaw = (float(v) for v in grid.origin)
    args = (poses[:, 0].copy(), poses[:, 1].copy(), np.cos(ang), np.sin(ang), dist, float(near), ox, oy, yaw,
            float(grid.resolution), np.ascontiguousarray(grid.data >= 50), np.ascontiguousarray(grid.data < 0))
    seen = np.ascontiguousarray(seen, dtype=np.bool_)
    out = _novelty(*args, NOVELTY_UNKNOWN.index(unknown), seen)
    if unknown != "count" and out.max() < recount_below:
        out = _novelty(*args, NOVELTY_UNKNOWN.index("count"), seen)
    return out


@nb.njit(cache=True, nogil=True)
def _novelty(x0, y0, cos_a, sin_a, dist, near, ox, oy, yaw, res, occupied, unknown, mode, seen):  # pragma: no cover - compiled
    # Marches each ray point by point (as OccupancyGrid.world_to_cell maps points to cells) and
    # stops at the first occupied cell or the grid's edge. Unknown cells: mode 0 counts them as
    # floor, 1 skips them, 2 stops there.
    n, n_rays = cos_a.shape
    h, w = occupied.shape
    c, s = math.cos(yaw), math.sin(yaw)
    out = np.zeros(n)
    for i in range(n):
        counted = 0
        new = 0
        for a in range(n_rays):
            for d in dist:
                dx = x0[i] + cos_a[i, a] * d - ox
                dy = y0[i] + sin_a[i, a] * d - oy
                if yaw != 0.0:
                    dx, dy = dx * c + dy * s, -dx * s + dy * c
                row = int(math.floor(dy / res))
                col = int(math.floor(dx / res))
                if row < 0 or row >= h or col < 0 or col >= w or occupied[row, col]:
                    break
                if mode != 0 and unknown[row, col]:
                    if mode == 2:
                        break
                    continue
                if d >= near:
                    counted += 1
                    if not seen[row, col]:
                        new += 1
        if counted > 0:
            out[i] = new / counted
    return out
