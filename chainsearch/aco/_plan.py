"""The search-path planner's run: seeding (greedy path, warm start, beams, local search), the
colony's iterations, and the finishing moves (regrowing, polishing), over one problem's arrays.

``plan_search_path`` (in ``search_path``) checks the input, builds a `Planner` and calls
`Planner.seed`, `Planner.colony` and `Planner.finish` in turn.
"""

from __future__ import annotations

import time as _time

import numpy as np

from chainsearch.aco._beam import beam_path
from chainsearch.aco._common import ACOError
from chainsearch.aco._path_kernels import construct_paths, update_trails
from chainsearch.aco._path_moves import improve_path, perturb_path, relocate_path, reroute_path
from chainsearch.aco._plan_settings import PlanSettings
from chainsearch.aco._scoring import MASS_FLOOR, Objective, score_paths

__all__ = ["Planner"]

#: The greedy seed path follows value / time with this exponent (and no pheromone).
GREEDY_BETA = 8.0
#: Every this many iterations the best path so far deposits, else the iteration's best (MMAS).
BEST_SO_FAR_EVERY = 5
#: Rounds of the compiled local search, of re-routing, and of the final polish.
LOCAL_SEARCH_ROUNDS, REROUTE_ROUNDS, POLISH_ROUNDS = 50, 20, 20
#: Two scores closer than this are equal (a move must beat the best by more to be taken).
SCORE_TOLERANCE = 1e-15
#: The smallest quality the pheromone bounds are computed from.
QUALITY_FLOOR = 1e-12
#: Random draws one kick of the best path uses.
KICK_DRAWS = 8
#: Dinkelbach passes of the seeding beam: with a scout, without one, and for expected time.
SCOUT_PASSES, DINKELBACH_PASSES, EXPECTED_TIME_PASSES = 2, 3, 1
#: How beams rank partial paths: by value - q * time (the ratio objectives) or by the expected
#: time accrued so far; the codes the compiled beam knows.
RANK_GAIN, RANK_EXPECTED_TIME = 0, 2


class Planner:
    """One planning run: the problem's arrays, the settings, the colony's trails and the best path."""

    def __init__(self, value: np.ndarray, t: np.ndarray, start: int, cand_ptr: np.ndarray, cand: np.ndarray,
                 seen0: np.ndarray, settings: PlanSettings, rng: np.random.Generator) -> None:
        self.value, self.t, self.start, self.cand_ptr, self.cand, self.seen0 = value, t, start, cand_ptr, cand, seen0
        # a plain int for the compiled kernels (numba would type, and dispatch on, the enum member)
        self.s, self.rng, self.code = settings, rng, int(settings.code)
        n = value.size
        self.n = n
        self.p_x = np.exp(np.log(settings.p_best) / max(2, settings.max_steps))
        self.avg = max(1.0, (np.diff(cand_ptr).mean() + 1) / 2)
        self.cand_rows = np.repeat(np.arange(n), np.diff(cand_ptr))
        self.mass = max(float(value.sum()), MASS_FLOOR)
        self.allowed = np.zeros((n, n), dtype=np.bool_)
        self.allowed[self.cand_rows, cand] = True
        self.by_index = cand[np.lexsort((cand, self.cand_rows))]  # each row's candidates in index order
        self.rank = RANK_EXPECTED_TIME if self.code == Objective.EXPECTED_TIME else RANK_GAIN
        self.zobrist = rng.integers(0, 2**62, n, dtype=np.int64) if settings.beam > 0 or settings.regrow else None
        self._t_move: list[float] = []  # the median candidate move time, the first time a key share needs it
        self.iterations_run = 0

    # --- scores and bounds

    def bounds(self, q: float) -> tuple[float, float]:
        """The MMAS pheromone bounds for the best quality ``q`` (eq. 5's clamp)."""
        t_max = max(q, QUALITY_FLOOR) / self.s.rho
        return t_max * (1 - self.p_x) / (self.p_x * self.avg), t_max

    def scored(self, padded: np.ndarray) -> tuple[float, int]:
        """A -1-padded path's (score, length), as the colony scores it."""
        q, k = score_paths(padded[None], self.value, self.t, self.s.include_start, self.s.objective,
                           self.s.leftover_time)
        return float(q[0]), int(k[0])

    def better(self, q1: float, k1: int, q0: float, k0: int) -> bool:
        """Whether a path of ``k1`` viewpoints scoring ``q1`` beats the best (``k0``, ``q0``): at
        a fixed horizon a longer path (one not cut short by a dead end) wins first."""
        if self.code != Objective.BEST_PREFIX and k1 != k0:
            return k1 > k0
        return q1 > q0 + SCORE_TOLERANCE

    def _take(self, q: float, path: np.ndarray) -> None:
        self.best_q, self.best_path = q, path

    def _lam(self) -> float:
        return self.best_q if np.isfinite(self.best_q) else 0.0

    # --- the compiled moves, in place on a -1-padded path

    def improve(self, path: np.ndarray, length: int) -> float:
        s = self.s
        return improve_path(path, length, self.value, self.t, self.cand_ptr, self.by_index, self.allowed, self.seen0,
                            self.code, s.include_start, self.mass, s.leftover_time, LOCAL_SEARCH_ROUNDS)

    def relocate(self, path: np.ndarray, length: int) -> float:
        s = self.s
        return relocate_path(path, length, self.value, self.t, self.cand_ptr, self.cand, self.allowed, self.seen0,
                             self.code, s.include_start, self.mass, s.leftover_time, LOCAL_SEARCH_ROUNDS)

    def reroute(self, path: np.ndarray, length: int, width: int) -> float:
        s = self.s
        return reroute_path(path, length, self.value, self.t, self.cand_ptr, self.cand, self.allowed, self.seen0,
                            self.code, s.include_start, self.mass, s.leftover_time, width, REROUTE_ROUNDS)

    def grown(self, prefix: np.ndarray, width: int, ends: int, share, lam: float):
        """A beam's completion of ``prefix`` and its (score, length)."""
        keys = self.zobrist
        if share is not None and self.rank == RANK_GAIN:  # only viewpoints worth a move tell sets apart
            if not self._t_move:
                self._t_move.append(float(np.median(self.t[self.cand_rows, self.cand])) if self.cand.size else 0.0)
            keys = np.where(self.value >= share * lam * self._t_move[0], self.zobrist, 0)
        s = self.s
        bp = beam_path(self.value, self.t, self.cand_ptr, self.cand, self.seen0, prefix, s.max_steps, int(width),
                       ends, self.code, self.rank, lam, s.include_start, self.mass, s.leftover_time, keys)
        return bp, *self.scored(bp)

    def _padded(self) -> np.ndarray:
        padded = np.full(self.s.max_steps + 1, -1, dtype=np.int64)
        padded[: self.best_path.size] = self.best_path
        return padded

    # --- the three stages

    def seed(self, warm_start) -> None:
        """The first best path and the trails: the greedy path, a warm start, the beams, a local search."""
        s, n, start = self.s, self.n, self.start
        greedy = construct_paths(self.value, self.t, self.cand_ptr, self.cand, np.ones((n, n)), 0.0, GREEDY_BETA,
                                 start, s.max_steps, np.zeros((1, s.max_steps)), self.seen0)
        q, gk = self.scored(greedy[0])
        self._take(q, greedy[0, :gk].copy())
        tau_min, tau_max = self.bounds(self.best_q)
        if hasattr(warm_start, "pheromone"):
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
                    padded = np.full((1, s.max_steps + 1), -1, dtype=np.int64)
                    padded[0, : min(wp.size, s.max_steps + 1)] = wp[: s.max_steps + 1]
                    q, k = self.scored(padded[0])
                    if self.better(q, k, self.best_q, self.best_path.size):
                        self._take(q, wp[:k].copy())
        self.tau = tau
        if s.beam > 0:
            self._seed_beams()
            tau_min, tau_max = self.bounds(self.best_q)
        if s.local_search and self.best_path.size > 1:
            padded = self._padded()
            self.best_q = float(self.improve(padded, self.best_path.size))
            self.best_path = padded[: self.best_path.size].copy()
            tau_min, tau_max = self.bounds(self.best_q)
        # (a warm path that beats the greedy one moves the bounds only through the stages after it)
        self.tau_min, self.tau_max = tau_min, tau_max
        np.clip(self.tau, self.tau_min, self.tau_max, out=self.tau)  # the seed may have moved the bounds either way

    def _seed_beams(self) -> None:
        # Dinkelbach: each pass ranks by the best q so far (with a scout, narrow passes find q);
        # then, for the ratio objectives, one wide beam per key share not yet run, at that q
        s, start = self.s, np.array([self.start])
        scouting = s.scout > 0 and self.rank == RANK_GAIN
        width, ends = (s.scout, 2) if scouting else (s.beam, s.per_end)
        passes = SCOUT_PASSES if scouting else EXPECTED_TIME_PASSES if self.rank == RANK_EXPECTED_TIME \
            else DINKELBACH_PASSES
        for _ in range(passes):
            bp, bq, bk = self.grown(start, width, ends, s.key_shares[0], self._lam())
            if not self.better(bq, bk, self.best_q, self.best_path.size):
                break
            self._take(bq, bp[:bk].copy())
        wide = [] if self.rank == RANK_EXPECTED_TIME else list(enumerate(s.key_shares))[0 if scouting else 1:]
        lam = self._lam()
        for i, share in wide:  # the first share's beam is ``beam`` wide, the others half that
            bp, bq, bk = self.grown(start, s.beam if i == 0 else max(1, s.beam // 2), s.per_end, share, lam)
            if self.better(bq, bk, self.best_q, self.best_path.size):
                self._take(bq, bp[:bk].copy())

    def colony(self) -> None:
        """The max-min ant system's iterations (eq. 3-5), each with its local search."""
        s, rng, tau = self.s, self.rng, self.tau
        t0 = _time.perf_counter()
        it = 0
        while True:
            if s.iterations is not None and it >= s.iterations:
                break
            if s.time_limit is not None and _time.perf_counter() - t0 >= s.time_limit:
                break
            it += 1
            u = rng.random((s.n_ants, s.max_steps))
            paths = construct_paths(self.value, self.t, self.cand_ptr, self.cand, tau, s.alpha, s.beta, self.start,
                                    s.max_steps, u, self.seen0)
            q, k = score_paths(paths, self.value, self.t, s.include_start, s.objective, s.leftover_time)
            # a path cut short by a dead end ranks below full ones
            full = (k == k.max()) | (self.code == Objective.BEST_PREFIX)
            if s.local_search:
                # ants of equal score in index order on every machine (a stable sort)
                order = np.argsort(-q, kind="stable") if full.all() else np.lexsort((-q, ~full))
                for a in order[: s.ls_ants]:
                    if k[a] > 1:
                        q[a] = self.improve(paths[a], int(k[a]))
            ib = int(np.argmax(np.where(full, q, -np.inf)))
            if s.local_search and s.reroute >= 2 and k[ib] > 2:
                q[ib] = self.reroute(paths[ib], int(k[ib]), int(s.reroute))
            if s.local_search and s.relocate and k[ib] > 2:
                q[ib] = self.relocate(paths[ib], int(k[ib]))
            for _ in range(s.kicks if s.local_search and self.best_path.size > 2 else 0):
                # iterated-local-search kicks of the best path: replace two random viewpoints by
                # random allowed ones, re-optimise, keep it if it is better
                trial = self._padded()
                perturb_path(trial, self.best_path.size, self.allowed, self.seen0, rng.random(KICK_DRAWS))
                tq = self.improve(trial, self.best_path.size)
                if tq > self.best_q + SCORE_TOLERANCE:
                    self._take(float(tq), trial[: self.best_path.size].copy())
                    self.tau_min, self.tau_max = self.bounds(self.best_q)
            if self.better(float(q[ib]), int(k[ib]), self.best_q, self.best_path.size):
                self._take(float(q[ib]), paths[ib, : k[ib]].copy())
                self.tau_min, self.tau_max = self.bounds(self.best_q)
            elite = it % BEST_SO_FAR_EVERY == 0
            dep = self.best_path if elite else paths[ib, : k[ib]]
            dep_q = self.best_q if elite else float(q[ib])
            # only candidate moves carry trails: evaporate, deposit and clamp just those
            update_trails(tau, self.cand_ptr, self.cand, dep, dep_q, s.rho, self.tau_min, self.tau_max)
        self.iterations_run = it

    def finish(self) -> None:
        """Regrow the best path's second prefixes by beams, then polish it until nothing helps."""
        s = self.s
        if s.regrow > 0 and self.best_path.size > 2:
            # large-neighbourhood moves: keep a prefix (every second one), let a beam grow the rest again
            for cut in range(1, self.best_path.size - 1, 2):
                bp, bq, bk = self.grown(self.best_path[: cut + 1].copy(), s.regrow, 2, s.key_shares[0], self._lam())
                if self.better(bq, bk, self.best_q, self.best_path.size):
                    self._take(bq, bp[:bk].copy())
        if s.local_search and (s.polish >= 2 or s.relocate) and self.best_path.size > 2:
            padded = self._padded()
            for _ in range(POLISH_ROUNDS):
                if s.polish >= 2:
                    self.reroute(padded, self.best_path.size, int(s.polish))
                if s.relocate:
                    self.relocate(padded, self.best_path.size)
                q2 = self.improve(padded, self.best_path.size)
                if q2 <= self.best_q + SCORE_TOLERANCE:
                    break
                self.best_q = float(q2)
            self.best_path = padded[: self.best_path.size].copy()
        # trails off the candidate lists, and all of them when a longer path scored less, follow
        # the final bounds
        self.tau_min, self.tau_max = self.bounds(self.best_q)
        np.clip(self.tau, self.tau_min, self.tau_max, out=self.tau)
