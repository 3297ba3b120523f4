"""What a searcher answers after a frame ([`Decision`][chainsearch.search.Decision], its route as
[`Leg`][chainsearch.search.Leg] s) and what a
picture of a search needs ([`SearcherState`][chainsearch.search.SearcherState])."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from chainsearch.maps.grid import OccupancyGrid

__all__ = ["Decision", "Leg", "SearcherState", "STATUSES"]


#: What `Decision.status` can be.
STATUSES = ("searching", "found", "exhausted", "timed out")


@dataclass(frozen=True)
class Leg:
    """One move: drive through ``waypoints`` (metres, map frame) and end facing ``yaw``.

    No waypoints is a turn in place. A robot that follows the legs of a [`Decision`][chainsearch.search.Decision] in
    order drives what the searcher planned (the simulator does, with
    [`chainsearch.world.Robot.move`][chainsearch.world.Robot.move]).

    Parameters
    ----------
    waypoints : tuple of (x, y)
        The points to drive through, the last one the leg's end.
    yaw : float
        The heading at the end, radians.

    Examples
    --------
    >>> from chainsearch.search import Leg
    >>> Leg(((1.0, 2.0), (3.0, 2.0)), 0.0).end((0.0, 0.0, 1.0))
    (3.0, 2.0, 0.0)
    """

    waypoints: tuple[tuple[float, float], ...]
    yaw: float

    def end(self, pose) -> tuple[float, float, float]:
        """The pose the leg ends at, starting from ``pose`` (x, y, yaw).

        Parameters
        ----------
        pose : (x, y, yaw)
            Where the robot starts the leg.

        Returns
        -------
        (x, y, yaw)
            The last waypoint (or ``pose``'s place, for a turn) facing `yaw`.
        """
        x, y = self.waypoints[-1] if self.waypoints else pose[:2]
        return float(x), float(y), float(self.yaw)


def _leg(waypoints, yaw) -> Leg:
    pts = np.asarray(waypoints, dtype=float).reshape(-1, 2)
    return Leg(tuple((float(x), float(y)) for x, y in pts), float(yaw))


@dataclass(frozen=True)
class Decision:
    """What a searcher decided after a frame ([`Searcher.update`][chainsearch.search.Searcher.update] returns one).

    Parameters
    ----------
    status : {'searching', 'found', 'exhausted', 'timed out'}
        ``"found"``: a sighting of a target was confirmed; ``"exhausted"``: nothing is left to
        look at (or the robot's map leaves it nowhere to go, see `reason`); ``"timed
        out"``: the searcher's time limit has passed.
    goal : (x, y, yaw) or None
        Where to drive next (None once the search has ended). With the goal at the robot's pose,
        the robot stays and takes another frame (confirming a sighting).
    legs : tuple of Leg
        The route to the goal, as the searcher planned it.
    reason : str
        Why this goal: ``"plan"``, ``"confirm"``, ``"turn"``, ``"retrace"``, ``"back up"``,
        ``"cross"``, ``"wander"``, ``"cover"``, ``"random"``, ``"oracle"``, or the end's cause.
    plan : tuple of (x, y, yaw)
        The looks planned from here, the goal first (model-based methods).
    viewpoint_ids : tuple of str
        The viewpoints of the current model (model-based methods).
    viewpoint_poses : (N, 3) ndarray
        Their poses.
    probability : (N,) ndarray
        The target's probability at each viewpoint (for display).
    value : (N,) ndarray
        The value of a look from each viewpoint.
    sighting : int
        Frames of the current sighting of a target (0 if none).
    timings : dict
        Seconds of computing in this update, by phase.
    goal_id : int
        The goal's number in this search: it changes only when the goal does (a replan to the same
        goal keeps it), so a navigation client preempts only then. The searcher numbers its decisions.

    Examples
    --------
    >>> import chainsearch as cs
    >>> searcher = cs.search.Searcher(target="bed", method="coverage", seed=0)
    >>> grid = cs.OccupancyGrid(np.zeros((60, 60), dtype=np.int8), 0.05)
    >>> d = searcher.update(grid, (1.5, 1.5, 0.0), {"bed"}, time_s=0.0)
    >>> d.status, d.reason, d.goal == (1.5, 1.5, 0.0), d.sighting
    ('searching', 'confirm', True, 1)
    """

    status: str
    goal: tuple[float, float, float] | None
    legs: tuple[Leg, ...] = ()
    reason: str = ""
    plan: tuple[tuple[float, float, float], ...] = ()
    viewpoint_ids: tuple[str, ...] = ()
    viewpoint_poses: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)), repr=False)
    probability: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)
    value: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)
    sighting: int = 0
    timings: dict = field(default_factory=dict, repr=False)
    goal_id: int = 0


@dataclass(frozen=True)
class SearcherState:
    """What a plot of a search needs ([`Searcher.state`][chainsearch.search.Searcher.state]).

    Parameters
    ----------
    targets : tuple of str
        The categories searched for.
    method : str
        The searcher's method.
    grid : OccupancyGrid or None
        The last grid given.
    seen : ndarray of bool or None
        The floor cells the camera has seen, on ``grid``.
    track : (K, 2) ndarray
        The places the robot went through.
    looks : list of ((x, y, yaw), frozenset)
        Each look's pose and what it reported.
    node_map : networkx.Graph or None
        The last node map (model-based methods and coverage).
    decision : Decision or None
        The last decision.
    time_s : float or None
        The last frame's time.
    modelled : Decision or None
        The last decision that carried the model's viewpoints and probabilities (model-based
        methods).

    Examples
    --------
    >>> import numpy as np
    >>> import chainsearch as cs
    >>> s = cs.search.Searcher(target="bed", method="coverage", seed=0)
    >>> _ = s.update(cs.OccupancyGrid(np.zeros((40, 40), dtype=np.int8), 0.05), (1.0, 1.0, 0.0), {"sofa"}, time_s=0.0)
    >>> state = s.state()
    >>> state.track.tolist(), state.looks, state.decision.reason
    ([[1.0, 1.0]], [((1.0, 1.0, 0.0), frozenset({'sofa'}))], 'turn')
    """

    targets: tuple[str, ...]
    method: str
    grid: OccupancyGrid | None
    seen: np.ndarray | None
    track: np.ndarray
    looks: list
    node_map: object
    decision: Decision | None
    time_s: float | None
    modelled: Decision | None = None
