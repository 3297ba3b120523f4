"""Search paths: an open path over viewpoints that maximises value per unit time (paper eq. 3-6)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from chainsearch.aco._common import ACOError, check_memory, check_seed
from chainsearch.aco._plan import Planner
from chainsearch.aco._plan_settings import PlanSettings, candidate_lists
from chainsearch.aco._scoring import OBJECTIVES, checked_leftover, score_paths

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


def path_quality(path: Sequence[int], values, times, *, include_start: bool = True, objective: str = "ratio",
                 leftover_time: float = 0.0) -> float:
    """A path's score, as [`plan_search_path`][chainsearch.aco.plan_search_path] scores paths.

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
    leftover = checked_leftover(leftover_time, objective)
    p = np.asarray(path, dtype=np.int64)
    v = np.asarray(values, dtype=np.float64)
    t = np.asarray(times, dtype=np.float64)
    if p.size < 2:
        return 0.0
    if objective != "ratio":
        return float(score_paths(p[None], v, t, include_start, objective, leftover)[0][0])
    seen = p if include_start else p[1:]
    total_time = float(t[p[:-1], p[1:]].sum())
    value = float(v[np.unique(seen)].sum())
    return value / total_time if total_time > 0 else np.inf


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
    if v.ndim == 1:
        check_memory(4 * 8 * v.size * v.size, f"values: a path over {v.size} viewpoints")  # the colony's n x n arrays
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
    off = ~np.eye(n, dtype=bool)
    if n > 1 and not t[off].any():
        raise ACOError("times: every move takes 0 s (a path's quality, value over time, would be infinite); "
                       "expected positive times between distinct viewpoints")
    settings = PlanSettings(
        max_steps=max_steps, n_ants=n_ants, iterations=iterations, time_limit=time_limit, alpha=alpha, beta=beta,
        rho=rho, p_best=p_best, include_start=include_start, objective=objective, local_search=local_search,
        ls_ants=ls_ants, kicks=kicks, reroute=reroute, polish=polish, beam=beam, per_end=per_end,
        key_shares=key_shares, scout=scout, regrow=regrow, relocate=relocate, leftover_time=leftover_time)
    if isinstance(start, bool) or not isinstance(start, (int, np.integer)) or not 0 <= start < n:
        raise ACOError(f"start: expected an index in [0, {n}), got {start!r}")
    if n == 1:
        return PathPlan(np.array([start]), 0.0, np.zeros((1, 1)), 0)
    if neighbours is None:  # every other viewpoint
        cand_ptr = np.arange(n + 1, dtype=np.int64) * (n - 1)
        grid = np.broadcast_to(np.arange(n), (n, n))
        cand = grid[~np.eye(n, dtype=bool)].astype(np.int64)  # row i: every j != i
    else:
        cand_ptr, cand = candidate_lists(neighbours, n)
    settings = settings.resolved(n, cand.size)
    seen0 = np.zeros(n, dtype=np.bool_)
    value = v.copy()
    if visited is not None:
        idx = np.asarray(list(visited), dtype=np.int64)
        if idx.size and (idx.min() < 0 or idx.max() >= n):
            raise ACOError(f"visited: expected indices in [0, {n})")
        value[idx] = 0.0
        seen0[idx] = True
        seen0[start] = False
    planner = Planner(value, t, int(start), cand_ptr, cand, seen0, settings, check_seed(seed))
    planner.seed(warm_start)
    planner.colony()
    planner.finish()
    return PathPlan(planner.best_path, planner.best_q, planner.tau, planner.iterations_run)
