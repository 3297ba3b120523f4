"""The search-path planner's settings: one frozen record, validated once, with the defaults that
depend on the objective filled in (see ``plan_search_path`` for what each setting does)."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from chainsearch.aco._common import ACOError, check_colony
from chainsearch.aco._scoring import OBJECTIVES, Objective, checked_leftover, finite_non_negative

__all__ = ["PlanSettings", "candidate_lists"]

#: Iterations when neither ``iterations`` nor ``time_limit`` is given.
DEFAULT_ITERATIONS = 100
#: The beam's width for "best-prefix" and "expected-time".
DEFAULT_BEAM = 256
#: For "ratio", the beam is RATIO_BEAM_BUDGET / (mean moves per viewpoint), within these bounds:
#: 1920 with up to 16 candidate moves per viewpoint, narrower with more, so a beam costs about the same.
RATIO_BEAM_MAX, RATIO_BEAM_MIN, RATIO_BEAM_BUDGET = 1920, 192, 30720
#: Partial paths per end viewpoint that survive a beam step.
DEFAULT_PER_END = 4
#: The key shares of "ratio" (the others: every viewpoint is a key, ``(None,)``).
RATIO_KEY_SHARES = (1.0, 0.5)
#: The scout beams' width for "ratio" (0, no scout, for the others).
RATIO_SCOUT = 192
#: The regrowing beam's width for "ratio" (0, off, for the others).
RATIO_REGROW = 96


def _checked_shares(key_shares) -> tuple:
    """``key_shares`` as a non-empty tuple of non-negative finite numbers or None, checked."""
    try:
        shares = tuple(key_shares)
    except TypeError:
        raise ACOError(f"key_shares: expected a sequence of shares (numbers of at least 0, or None), "
                       f"got {key_shares!r}") from None
    for share in shares:
        if share is not None and not finite_non_negative(share):
            raise ACOError(f"key_shares: expected numbers of at least 0 or None, got {key_shares!r}")
    if not shares:
        raise ACOError("key_shares: expected at least one share, got an empty sequence")
    return shares


@dataclass(frozen=True)
class PlanSettings:
    """Every setting of ``plan_search_path`` but the problem (values, times, start, neighbours,
    visited, seed, warm start), checked when it is made. ``None`` means "the objective's default"
    until `resolved` fills it in."""

    max_steps: int | None = None
    n_ants: int = 16
    iterations: int | None = None
    time_limit: float | None = None
    alpha: float = 1.0
    beta: float = 1.0
    rho: float = 0.1
    p_best: float = 0.05
    include_start: bool = True
    objective: str = "ratio"
    local_search: bool = True
    ls_ants: int = 4
    kicks: int = 1
    reroute: int = 3
    polish: int = 4
    beam: int | None = None
    per_end: int | None = None
    key_shares: tuple | None = None
    scout: int | None = None
    regrow: int | None = None
    relocate: bool | None = None
    leftover_time: float = 0.0

    def __post_init__(self) -> None:
        check_colony(n_ants=self.n_ants, iterations=self.iterations, time_limit=self.time_limit, alpha=self.alpha,
                     beta=self.beta, rho=self.rho, p_best=self.p_best)
        if self.objective not in OBJECTIVES:
            raise ACOError(f"objective: expected one of {OBJECTIVES}, got {self.objective!r}")
        ratio = self.objective == "ratio"
        # the settings whose defaults depend on the objective (the ratio's beam: once the moves are known)
        defaults = {"beam": None if ratio else DEFAULT_BEAM, "per_end": DEFAULT_PER_END,
                    "key_shares": RATIO_KEY_SHARES if ratio else (None,), "scout": RATIO_SCOUT if ratio else 0,
                    "regrow": RATIO_REGROW if ratio else 0, "relocate": ratio}
        for name, default in defaults.items():
            if getattr(self, name) is None:
                object.__setattr__(self, name, default)
        for name, least in (("reroute", 0), ("polish", 0), ("beam", 0), ("per_end", 1), ("scout", 0), ("regrow", 0)):
            setting = getattr(self, name)
            setting = 0 if name == "beam" and setting is None else setting
            if isinstance(setting, bool) or not isinstance(setting, (int, np.integer)) or setting < least:
                raise ACOError(f"{name}: expected an integer of at least {least}, got {setting!r}")
        object.__setattr__(self, "key_shares", _checked_shares(self.key_shares))
        object.__setattr__(self, "leftover_time", checked_leftover(self.leftover_time, self.objective))
        if not isinstance(self.relocate, (bool, np.bool_)):
            raise ACOError(f"relocate: expected True, False or None, got {self.relocate!r}")

    @property
    def code(self) -> Objective:
        """The objective's code for the compiled kernels."""
        return Objective(OBJECTIVES.index(self.objective))

    def resolved(self, n: int, n_moves: int) -> "PlanSettings":
        """The settings for a problem of ``n`` viewpoints and ``n_moves`` candidate moves: the
        horizon capped at ``n - 1``, the ratio's beam width and the iteration default."""
        beam = self.beam
        if beam is None:  # the ratio's: narrower with more candidate moves per viewpoint
            beam = int(min(RATIO_BEAM_MAX, max(RATIO_BEAM_MIN, RATIO_BEAM_BUDGET * n // max(1, n_moves))))
        iterations = DEFAULT_ITERATIONS if self.iterations is None and self.time_limit is None else self.iterations
        max_steps = n - 1 if self.max_steps is None else int(self.max_steps)
        if not 1 <= max_steps:
            raise ACOError(f"max_steps: expected at least 1, got {max_steps}")
        max_steps = min(max_steps, n - 1)
        return dataclasses.replace(self, beam=beam, iterations=iterations, max_steps=max_steps)


def candidate_lists(neighbours, n: int) -> tuple[np.ndarray, np.ndarray]:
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
