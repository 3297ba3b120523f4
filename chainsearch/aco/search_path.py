"""Search paths: an open path over viewpoints that maximises value per unit time (paper eq. 3-6)."""

from __future__ import annotations

import time as _time
from collections.abc import Sequence

import numpy as np

from chainsearch.aco import _kernels as K
from chainsearch.aco._common import ACOError, check_seed

__all__ = ["plan_search_path", "path_quality", "PathPlan"]


class PathPlan(tuple):
    """``(path, quality)``, unpackable as a pair, with the colony's state as attributes.

    Parameters
    ----------
    path : ndarray of int
        Viewpoints from ``start`` (included), each visited once.
    quality : float
        The path's score under the plan's objective (eq. 6 for ``"ratio"``).
    pheromone : ndarray (n, n)
        The final trails, to pass as ``warm_start`` to the next plan.
    iterations : int
        Colony iterations run.

    Examples
    --------
    >>> from chainsearch import aco
    >>> times = np.array([[0, 1, 2], [1, 0, 1], [2, 1, 0]], float)
    >>> plan = aco.plan_search_path([0.0, 0.2, 0.6], times, start=0, max_steps=2, seed=0)
    >>> path, quality = plan
    >>> path.tolist(), quality, plan.pheromone.shape
    ([0, 1, 2], 0.4, (3, 3))
    """

    def __new__(cls, path, quality, pheromone, iterations):
        obj = super().__new__(cls, (path, quality))
        obj.path, obj.quality, obj.pheromone, obj.iterations = path, quality, pheromone, iterations
        return obj

    def __init__(self, path, quality, pheromone, iterations) -> None:  # noqa: D107  (set in __new__)
        super().__init__()


OBJECTIVES = ("ratio", "best-prefix", "expected-time")  # codes 0, 1, 2 of the compiled scorer


def _finite_non_negative(x) -> bool:
    """Whether ``x`` is a finite number of at least 0 (not a bool)."""
    return not isinstance(x, bool) and isinstance(x, (int, float, np.integer, np.floating)) \
        and bool(np.isfinite(x) and x >= 0)


def _checked_leftover(leftover_time, objective: str) -> float:
    """``leftover_time`` as a float, checked: finite, at least 0, and only with "expected-time"."""
    if not _finite_non_negative(leftover_time):
        raise ACOError(f"leftover_time: expected a finite number of seconds of at least 0, got {leftover_time!r}")
    if leftover_time and objective != "expected-time":
        raise ACOError(f'leftover_time: applies to objective "expected-time" only, got objective {objective!r}')
    return float(leftover_time)


def path_quality(path: Sequence[int], values, times, *, include_start: bool = True, objective: str = "ratio",
                 leftover_time: float = 0.0) -> float:
    """A path's score, as :func:`plan_search_path` scores paths.

    Parameters
    ----------
    path : sequence of int
        Viewpoint indices, the start first.
    values : (n,) array_like
        Each viewpoint's value.
    times : (n, n) array_like
        Move times between viewpoints, in seconds.
    include_start : bool
        Whether the start's own value counts.
    objective : {"ratio", "best-prefix", "expected-time"}
        Eq. 6 (the sum of the path's values, each once, over the sum of its move times), its best
        prefix's eq. 6, or one over the expected time to find the target (the values read as the
        chances of finding it at each viewpoint).
    leftover_time : float
        For ``"expected-time"``: the seconds charged beyond the path to the value left off it.

    Returns
    -------
    float
        The score; larger is better (``inf`` for a ratio over zero time, 0 for a path of one
        viewpoint).

    Raises
    ------
    ACOError
        For an unknown objective or a negative or non-finite ``leftover_time``.

    Examples
    --------
    >>> times = np.array([[0, 1, 2], [1, 0, 1], [2, 1, 0]], float)
    >>> values = [0.0, 0.2, 0.6]
    >>> path_quality([0, 1, 2], values, times), path_quality([0, 1, 2], values, times, objective="best-prefix")
    (0.4, 0.4)
    """
    if objective not in OBJECTIVES:
        raise ACOError(f"objective: expected one of {OBJECTIVES}, got {objective!r}")
    leftover = _checked_leftover(leftover_time, objective)
    p = np.asarray(path, dtype=np.int64)
    v = np.asarray(values, dtype=np.float64)
    t = np.asarray(times, dtype=np.float64)
    if p.size < 2:
        return 0.0
    if objective != "ratio":
        return float(_score(p[None], v, t, include_start, objective, leftover)[0][0])
    seen = p if include_start else p[1:]
    total_time = float(t[p[:-1], p[1:]].sum())
    value = float(v[np.unique(seen)].sum())
    return value / total_time if total_time > 0 else np.inf


def _path_arrays(paths: np.ndarray, values: np.ndarray, times: np.ndarray, include_start: bool):
    """For -1-padded paths (ants, L): which entries are real, their values, and cumulative times."""
    valid = paths >= 0
    safe = np.where(valid, paths, 0)
    vals = np.where(valid, values[safe], 0.0)
    if not include_start:
        vals[:, 0] = 0.0
    step_t = np.where(valid[:, 1:], times[safe[:, :-1], safe[:, 1:]], 0.0)
    cum_t = np.concatenate([np.zeros((len(paths), 1)), np.cumsum(step_t, axis=1)], axis=1)
    return valid, vals, cum_t




def _score(paths: np.ndarray, values: np.ndarray, times: np.ndarray, include_start: bool, objective: str,
           leftover: float = 0.0):
    """Each ant's score (higher is better) and the length of the path it stands for."""
    if objective == "best-prefix":
        return _best_prefixes(paths, values, times, include_start)
    valid, vals, cum_t = _path_arrays(paths, values, times, include_start)
    m = paths.shape[0]
    length = valid.sum(axis=1)
    if objective == "ratio":
        total_t = cum_t[np.arange(m), length - 1]
        with np.errstate(divide="ignore", invalid="ignore"):
            q = np.where(total_t > 0, vals.sum(axis=1) / np.where(total_t > 0, total_t, 1.0), np.inf)
        q = np.where(length > 1, q, -np.inf)
        return q, length
    if objective == "expected-time":
        mass = max(float(values.sum()), 1e-300)
        p = vals / mass
        t_end = cum_t[np.arange(m), length - 1]
        expected = (p * cum_t).sum(axis=1) + (1.0 - p.sum(axis=1)) * (t_end + leftover)
        with np.errstate(divide="ignore"):
            q = np.where(expected > 0, 1.0 / np.where(expected > 0, expected, 1.0), np.inf)
        return np.where(length > 1, q, -np.inf), length
    raise ACOError(f"objective: expected one of {OBJECTIVES}, got {objective!r}")


def _best_prefixes(paths: np.ndarray, values: np.ndarray, times: np.ndarray, include_start: bool):
    """For each ant's path: the best eq. 6 quality over its prefixes, and that prefix's length."""
    m, L = paths.shape
    valid, vals, cum_t = _path_arrays(paths, values, times, include_start)
    cum_v = np.cumsum(vals, axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        q = np.where(valid & (np.arange(L) > 0)[None, :], cum_v / np.where(cum_t > 0, cum_t, np.nan), -np.inf)
    q = np.where(np.isnan(q), np.inf, q)  # zero-time moves with value: as good as it gets
    k = np.argmax(q, axis=1)
    return q[np.arange(m), k], k + 1


def _checked_shares(key_shares) -> tuple:
    """``key_shares`` as a non-empty tuple of non-negative finite numbers or None, checked."""
    try:
        shares = tuple(key_shares)
    except TypeError:
        raise ACOError(f"key_shares: expected a sequence of shares (numbers of at least 0, or None), "
                       f"got {key_shares!r}") from None
    for share in shares:
        if share is not None and not _finite_non_negative(share):
            raise ACOError(f"key_shares: expected numbers of at least 0 or None, got {key_shares!r}")
    if not shares:
        raise ACOError("key_shares: expected at least one share, got an empty sequence")
    return shares


def _candidate_lists(neighbours, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Validated adjacency lists as CSR arrays ``(ptr, flat)``: each row without its own index
    and without repeats (the first of each kept, in the given order)."""
    if len(neighbours) != n:
        raise ACOError(f"neighbours: expected {n} adjacency lists, got {len(neighbours)}")
    rows = [nb if isinstance(nb, np.ndarray) else list(nb) for nb in neighbours]
    try:
        lists = [np.asarray(nb, dtype=np.int64).reshape(-1) for nb in rows]
    except (TypeError, ValueError) as exc:
        raise ACOError(f"neighbours: expected sequences of integer indices ({exc})") from None
    sizes = np.array([a.size for a in lists], dtype=np.int64)
    flat = np.concatenate(lists) if lists else np.zeros(0, dtype=np.int64)
    row = np.repeat(np.arange(n, dtype=np.int64), sizes)
    bad = (flat < 0) | (flat >= n)
    if bad.any():
        i = int(row[np.argmax(bad)])
        raise ACOError(f"neighbours[{i}]: expected indices in [0, {n}), got {lists[i].tolist()}")
    keep = flat != row
    _, first = np.unique(row * n + flat, return_index=True)
    once = np.zeros(flat.size, dtype=bool)
    once[first] = True
    keep &= once
    ptr = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(np.bincount(row[keep], minlength=n), out=ptr[1:])
    return ptr, flat[keep]


def plan_search_path(
    values,
    times,
    *,
    start: int,
    neighbours: Sequence[Sequence[int]] | None = None,
    max_steps: int | None = None,
    seed: int | np.random.Generator | None = None,
    n_ants: int = 16,
    iterations: int | None = None,
    time_limit: float | None = None,
    alpha: float = 1.0,
    beta: float = 1.0,
    rho: float = 0.1,
    p_best: float = 0.05,
    visited: Sequence[int] | None = None,
    include_start: bool = True,
    objective: str = "ratio",
    local_search: bool = True,
    ls_ants: int = 4,
    kicks: int = 1,
    reroute: int = 3,
    polish: int = 4,
    beam: int | None = None,
    per_end: int | None = None,
    key_shares: Sequence[float | None] | None = None,
    scout: int | None = None,
    regrow: int | None = None,
    relocate: bool | None = None,
    warm_start=None,
    leftover_time: float = 0.0,
) -> PathPlan:
    """Plan an open search path from ``start`` with a max-min ant system (paper section 5).

    The colony starts from the best of a greedy path and beam searches (``beam`` partial paths
    kept per step), and its local search re-routes stretches of the paths exhaustively, so a
    plan over hundreds of viewpoints converges in a few dozen iterations (for ``"ratio"`` at a
    fixed horizon, where the wide beams do most of the work, in a few).

    The problem: among simple paths from ``start`` of ``max_steps`` moves (each move to a
    neighbour, when ``neighbours`` is given; a path cut short by a dead end ranks below every
    full-length one), maximise eq. 6,
    the sum of the visited viewpoints' values over the sum of the move times. Ants choose moves
    with probability proportional to ``tau ** alpha * (value / time) ** beta`` (eq. 3, 4); the
    iteration's best (and, every fifth iteration, the best so far) deposits pheromone in
    proportion to its quality, with evaporation ``rho`` and trails clamped to ``[tau_min,
    tau_max]`` (eq. 5).

    Eq. 6 alone rewards short paths (one move to a valuable neighbour often beats any longer
    path), which is why the horizon is fixed. Two other objectives are offered:
    ``"best-prefix"`` scores every path by its best prefix (paths of 1 to ``max_steps`` moves
    compete), and ``"expected-time"`` reads the values as the probabilities of finding the target
    at each viewpoint and maximises ``1 / E[time to find]``, charging the mass left off the path
    the path's full time.

    Parameters
    ----------
    values : (n,) array_like
        Non-negative viewpoint values.
    times : (n, n) array_like
        Non-negative travel times; ``times[i, j]`` for moving from ``i`` to ``j``.
    start : int
    neighbours : sequence of sequences of int, optional
        Allowed moves from each viewpoint; by default any other viewpoint.
    max_steps : int, optional
        The horizon in moves; by default ``n - 1`` (a complete path).
    seed : int, Generator or None
    n_ants, iterations, time_limit, alpha, beta, rho, p_best
        Colony settings; without ``iterations`` or ``time_limit``, 100 iterations. ``beta = 1``
        (not the TSP's 2) measured best on search paths: eq. 4's value / time is a weaker
        guide than 1 / distance is for tours.
    visited : sequence of int, optional
        Viewpoints already seen: they may not be revisited and add no value.
    include_start : bool
        Whether the start's own value counts in eq. 6 (the paper's sum runs over the whole path).
    objective : {'ratio', 'best-prefix', 'expected-time'}
    leftover_time : float
        With ``"expected-time"``: the seconds the mass a path leaves off is charged on top of the
        path's own time (the time still needed to find it after the path). 0, the default,
        charges only the path's time, which makes paths that find little prefer to be short.
    local_search : bool
        Improve the iteration's ``ls_ants`` best paths by replacing a viewpoint with an unused
        one, swapping two or reversing a segment, until no such move helps.
    ls_ants : int
    kicks : int
        Iterated-local-search kicks of the best path per iteration (with ``local_search``).
    reroute : int
        With ``local_search``: each iteration's best path has every stretch of ``reroute`` moves
        replaced by the best one through unused viewpoints between the same end points (the
        last stretch with a free end); exhaustive over the neighbour lists, so its cost grows
        as ``degree ** (reroute - 1)``. 0 turns it off.
    polish : int
        The same re-routing, with stretches of ``polish`` moves, alternated with the local search
        on the final best path until neither helps. 0 turns it off.
    beam : int, optional
        Width of the beam search that seeds the colony: partial paths ranked by the expected
        time accrued so far (``"expected-time"``) or by ``value - q * time`` with ``q`` the best
        eq. 6 quality known (the others: Dinkelbach passes, each at the best ``q`` so far);
        partial paths ending at the same viewpoint with the same set of keyed viewpoints
        visited (see ``key_shares``) are kept once, the best of them. 0 turns it off. By
        default 256, and for ``"ratio"`` 1920 with up to 16 candidate moves per viewpoint (30720
        over the mean number of moves with more, at least 192, so a beam costs about the same).
    per_end : int, optional
        At most this many partial paths per end viewpoint survive a beam step, so the beam keeps
        distinct routes rather than variations of one. By default 4.
    key_shares : sequence of float or None, optional
        Which viewpoints tell two partial paths' sets apart, one beam per entry (the first
        ``beam`` wide, the others half that): with a share ``s``, the viewpoints whose value is
        at least ``s * q * m``, ``m`` the median candidate move time (those worth a move of
        their own); with ``None``, every viewpoint. Paths that differ only in cheap viewpoints
        are then variations of one route, and the beam's places go to different routes. The
        ratio objectives only; by default ``(1.0, 0.5)`` for ``"ratio"`` and ``(None,)`` for the
        others.
    scout : int, optional
        With the ratio objectives: the width of two narrow Dinkelbach passes (two paths per end,
        the first key share) that find ``q`` before the wide beams run at it; 0 runs up to
        three passes at the full width instead. By default 192 for ``"ratio"``, 0 for the
        others.
    regrow : int, optional
        After the colony, every second prefix of the best path is completed again by a beam of
        this width (two paths per end, the first key share; a large-neighbourhood move),
        keeping each completion that helps. By default 96 for ``"ratio"``, where it pays, and
        off for the others, where it measured no gain.
    relocate : bool, optional
        With ``local_search``: the iteration's best path and the final one also get
        drop-and-insert moves (one viewpoint out, the same or an unused one in elsewhere, the
        length kept), which at a fixed horizon shift cheap moves from one end of the path to the
        other. By default on for ``"ratio"``, where it pays (O(1) per move), and off for the
        others, where it measured no gain at O(path length) per move.
    warm_start : PathPlan, (n, n) array or sequence of int, optional
        The previous plan (its pheromone), a pheromone matrix, or a path to reinforce first.

    Returns
    -------
    PathPlan
        ``(path, quality)`` with ``.pheromone`` for the next call's ``warm_start``.

    Raises
    ------
    ACOError
        On a non-square or negative time matrix, NaN or negative values, a start out of range,
        an empty problem, or malformed neighbour lists.

    Examples
    --------
    >>> values = np.array([0.0, 1.0, 0.2, 3.0])
    >>> times = np.array([[0, 1, 2, 2], [1, 0, 1, 3], [2, 1, 0, 1], [2, 3, 1, 0]], float)
    >>> plan = plan_search_path(values, times, start=0, max_steps=2, seed=0)
    >>> plan.path.tolist(), round(plan.quality, 3)
    ([0, 3, 2], 1.067)
    >>> plan_search_path(values, times, start=0, max_steps=2, seed=0, objective="best-prefix").path.tolist()
    [0, 3]
    """
    v = np.asarray(values, dtype=np.float64)
    t = np.asarray(times, dtype=np.float64)
    if v.ndim != 1 or v.size == 0:
        raise ACOError(f"values: expected a non-empty 1-d array, got shape {v.shape}")
    n = v.size
    if not np.isfinite(v).all():
        raise ACOError("values: expected finite numbers, got NaN or infinity")
    if (v < 0).any():
        raise ACOError(f"values: expected non-negative values, got {v.min()}")
    if t.shape != (n, n):
        raise ACOError(f"times: expected a square ({n}, {n}) matrix matching values, got shape {t.shape}")
    if not np.isfinite(t).all() or (t < 0).any():
        raise ACOError("times: expected finite, non-negative times")
    if objective not in OBJECTIVES:
        raise ACOError(f"objective: expected one of {OBJECTIVES}, got {objective!r}")
    # the settings whose defaults depend on the objective (see the parameters)
    ratio = objective == "ratio"
    beam = (None if ratio else 256) if beam is None else beam  # the ratio's: once the moves are known
    per_end = 4 if per_end is None else per_end
    key_shares = ((1.0, 0.5) if ratio else (None,)) if key_shares is None else key_shares
    scout = (192 if ratio else 0) if scout is None else scout
    regrow = (96 if ratio else 0) if regrow is None else regrow
    relocate = ratio if relocate is None else relocate
    for name, setting, least in (("reroute", reroute, 0), ("polish", polish, 0),
                                 ("beam", 0 if beam is None else beam, 0), ("per_end", per_end, 1),
                                 ("scout", scout, 0), ("regrow", regrow, 0)):
        if isinstance(setting, bool) or not isinstance(setting, (int, np.integer)) or setting < least:
            raise ACOError(f"{name}: expected an integer of at least {least}, got {setting!r}")
    key_shares = _checked_shares(key_shares)
    leftover = _checked_leftover(leftover_time, objective)
    if not isinstance(relocate, (bool, np.bool_)):
        raise ACOError(f"relocate: expected True, False or None, got {relocate!r}")
    if isinstance(start, bool) or not isinstance(start, (int, np.integer)) or not 0 <= start < n:
        raise ACOError(f"start: expected an index in [0, {n}), got {start!r}")
    if n == 1:
        return PathPlan(np.array([start]), 0.0, np.zeros((1, 1)), 0)
    max_steps = n - 1 if max_steps is None else int(max_steps)
    if not 1 <= max_steps:
        raise ACOError(f"max_steps: expected at least 1, got {max_steps}")
    max_steps = min(max_steps, n - 1)
    # candidate lists
    if neighbours is None:
        cand_ptr = np.arange(n + 1, dtype=np.int64) * (n - 1)
        grid = np.broadcast_to(np.arange(n), (n, n))
        cand = grid[~np.eye(n, dtype=bool)].astype(np.int64)  # row i: every j != i
    else:
        cand_ptr, cand = _candidate_lists(neighbours, n)
    if beam is None:  # the ratio's: 1920 with up to 16 moves per viewpoint, narrower with more
        beam = int(min(1920, max(192, 30720 * n // max(1, cand.size))))
    seen0 = np.zeros(n, dtype=np.bool_)
    value = v.copy()
    if visited is not None:
        idx = np.asarray(list(visited), dtype=np.int64)
        if idx.size and (idx.min() < 0 or idx.max() >= n):
            raise ACOError(f"visited: expected indices in [0, {n})")
        value[idx] = 0.0
        seen0[idx] = True
        seen0[start] = False
    rng = check_seed(seed)
    if iterations is None and time_limit is None:
        iterations = 100
    p_x = np.exp(np.log(p_best) / max(2, max_steps))
    avg = max(1.0, (np.diff(cand_ptr).mean() + 1) / 2)

    def bounds(q):
        t_max = max(q, 1e-12) / rho
        return t_max * (1 - p_x) / (p_x * avg), t_max

    code = OBJECTIVES.index(objective)

    def scored(padded):  # a -1-padded path's (score, length), as the colony scores it
        q, k = _score(padded[None], value, t, include_start, objective, leftover)
        return float(q[0]), int(k[0])

    def better(q1, k1, q0, k0):
        """Whether a path of ``k1`` viewpoints scoring ``q1`` beats the best (``k0``, ``q0``): at
        a fixed horizon a longer path (one not cut short by a dead end) wins first."""
        if code != 1 and k1 != k0:
            return k1 > k0
        return q1 > q0 + 1e-15

    # initial best: the greedy path on value / time
    greedy = K.construct_paths(value, t, cand_ptr, cand, np.ones((n, n)), 0.0, 8.0, start, max_steps,
                               np.zeros((1, max_steps)), seen0)
    best_q, gk = scored(greedy[0])
    best_path = greedy[0, :gk].copy()
    tau_min, tau_max = bounds(best_q)
    if isinstance(warm_start, PathPlan):
        warm_start = warm_start.pheromone
    if warm_start is not None and np.ndim(warm_start) == 2:
        tau = np.clip(np.array(warm_start, dtype=np.float64), tau_min, tau_max)
        if tau.shape != (n, n):
            raise ACOError(f"warm_start: expected a ({n}, {n}) pheromone matrix, got {tau.shape}")
    else:
        tau = np.full((n, n), tau_max)
        if warm_start is not None:
            wp = np.asarray(warm_start, dtype=np.int64)
            if wp.size >= 2 and wp[0] == start and wp.max() < n and wp.min() >= 0:
                padded = np.full((1, max_steps + 1), -1, dtype=np.int64)
                padded[0, : min(wp.size, max_steps + 1)] = wp[: max_steps + 1]
                q, k = scored(padded[0])
                if better(q, k, best_q, best_path.size):
                    best_q, best_path = q, wp[:k].copy()
    cand_rows = np.repeat(np.arange(n), np.diff(cand_ptr))
    mass = max(float(value.sum()), 1e-300)
    allowed = np.zeros((n, n), dtype=np.bool_)
    allowed[cand_rows, cand] = True

    by_index = cand[np.lexsort((cand, cand_rows))]  # each row's candidates in index order

    def improve(path, length):  # the local search, in place; returns the new score
        return K.improve_path(path, length, value, t, cand_ptr, by_index, allowed, seen0, code, include_start, mass,
                              leftover, 50)

    def relocate_(path, length):  # drop-and-insert moves, in place
        return K.relocate_path(path, length, value, t, cand_ptr, cand, allowed, seen0, code, include_start, mass, leftover, 50)

    def reroute_(path, length, width):  # exhaustive re-routing of stretches, in place
        return K.reroute_path(path, length, value, t, cand_ptr, cand, allowed, seen0, code, include_start, mass,
                              leftover, width, 20)

    # beams rank partial paths by accrued expected time (2) or by value - q * time (0)
    rank = 2 if code == 2 else 0
    zobrist = rng.integers(0, 2**62, n, dtype=np.int64) if beam > 0 or regrow else None
    t_move = []  # the median candidate move time, computed the first time a key share needs it

    def grown(prefix, width, ends, share, lam):  # a beam's completion of ``prefix`` and its (score, length)
        keys = zobrist
        if share is not None and rank == 0:  # only viewpoints worth a move tell sets apart
            if not t_move:
                t_move.append(float(np.median(t[cand_rows, cand])) if cand.size else 0.0)
            keys = np.where(value >= share * lam * t_move[0], zobrist, 0)
        bp = K.beam_path(value, t, cand_ptr, cand, seen0, prefix, max_steps, int(width), ends, code, rank, lam,
                         include_start, mass, leftover, keys)
        return bp, *scored(bp)

    def lam_now():
        return best_q if np.isfinite(best_q) else 0.0

    if beam > 0:
        # Dinkelbach: each pass ranks by the best q so far (with a scout, narrow passes find q);
        # then, for the ratio objectives, one wide beam per key share not yet run, at that q
        scouting = scout > 0 and rank == 0
        width, ends = (scout, 2) if scouting else (beam, per_end)
        for _ in range(2 if scouting else 1 if rank == 2 else 3):
            bp, bq, bk = grown(np.array([start]), width, ends, key_shares[0], lam_now())
            if not better(bq, bk, best_q, best_path.size):
                break
            best_q, best_path = bq, bp[:bk].copy()
        wide = [] if rank == 2 else list(enumerate(key_shares))[0 if scouting else 1:]
        lam = lam_now()
        for i, share in wide:  # the first share's beam is ``beam`` wide, the others half that
            bp, bq, bk = grown(np.array([start]), beam if i == 0 else max(1, beam // 2), per_end, share, lam)
            if better(bq, bk, best_q, best_path.size):
                best_q, best_path = bq, bp[:bk].copy()
        tau_min, tau_max = bounds(best_q)
    if local_search and best_path.size > 1:
        padded = np.full(max_steps + 1, -1, dtype=np.int64)
        padded[: best_path.size] = best_path
        best_q = float(improve(padded, best_path.size))
        best_path = padded[: best_path.size].copy()
        tau_min, tau_max = bounds(best_q)
    np.clip(tau, tau_min, tau_max, out=tau)  # the seed may have moved the bounds either way
    t0 = _time.perf_counter()
    it = 0
    while True:
        if iterations is not None and it >= iterations:
            break
        if time_limit is not None and _time.perf_counter() - t0 >= time_limit:
            break
        it += 1
        u = rng.random((n_ants, max_steps))
        paths = K.construct_paths(value, t, cand_ptr, cand, tau, alpha, beta, start, max_steps, u, seen0)
        q, k = _score(paths, value, t, include_start, objective, leftover)
        full = (k == k.max()) | (code == 1)  # a path cut short by a dead end ranks below full ones
        if local_search:
            order = np.argsort(-q) if full.all() else np.lexsort((-q, ~full))
            for a in order[:ls_ants]:
                if k[a] > 1:
                    q[a] = improve(paths[a], int(k[a]))
        ib = int(np.argmax(np.where(full, q, -np.inf)))
        if local_search and reroute >= 2 and k[ib] > 2:
            q[ib] = reroute_(paths[ib], int(k[ib]), int(reroute))
        if local_search and relocate and k[ib] > 2:
            q[ib] = relocate_(paths[ib], int(k[ib]))
        for _ in range(kicks if local_search and best_path.size > 2 else 0):
            # iterated-local-search kicks of the best path: replace two random viewpoints by
            # random allowed ones, re-optimise, keep it if it is better
            trial = np.full(max_steps + 1, -1, dtype=np.int64)
            trial[: best_path.size] = best_path
            K.perturb_path(trial, best_path.size, allowed, seen0, rng.random(8))
            tq = improve(trial, best_path.size)
            if tq > best_q + 1e-15:
                best_q, best_path = float(tq), trial[: best_path.size].copy()
                tau_min, tau_max = bounds(best_q)
        if better(float(q[ib]), int(k[ib]), best_q, best_path.size):
            best_q, best_path = float(q[ib]), paths[ib, : k[ib]].copy()
            tau_min, tau_max = bounds(best_q)
        dep = best_path if it % 5 == 0 else paths[ib, : k[ib]]
        dep_q = best_q if it % 5 == 0 else float(q[ib])
        # only candidate moves carry trails: evaporate, deposit and clamp just those
        K.update_trails(tau, cand_ptr, cand, dep, dep_q, rho, tau_min, tau_max)
    if regrow > 0 and best_path.size > 2:
        # large-neighbourhood moves: keep a prefix (every second one), let a beam grow the rest again
        for cut in range(1, best_path.size - 1, 2):
            bp, bq, bk = grown(best_path[: cut + 1].copy(), regrow, 2, key_shares[0], lam_now())
            if better(bq, bk, best_q, best_path.size):
                best_q, best_path = bq, bp[:bk].copy()
    if local_search and (polish >= 2 or relocate) and best_path.size > 2:
        padded = np.full(max_steps + 1, -1, dtype=np.int64)
        padded[: best_path.size] = best_path
        for _ in range(20):
            if polish >= 2:
                reroute_(padded, best_path.size, int(polish))
            if relocate:
                relocate_(padded, best_path.size)
            q2 = improve(padded, best_path.size)
            if q2 <= best_q + 1e-15:
                break
            best_q = float(q2)
        best_path = padded[: best_path.size].copy()
    # trails off the candidate lists, and all of them when a longer path scored less, follow
    # the final bounds
    tau_min, tau_max = bounds(best_q)
    np.clip(tau, tau_min, tau_max, out=tau)
    return PathPlan(best_path, best_q, tau, it)
