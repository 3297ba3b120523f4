"""The online searcher: a robot (or the simulator) calls [`Searcher.update`][chainsearch.search.Searcher.update]
once per camera
frame with its map, its pose and what the camera reported, and drives to the goal it returns.

A [`Searcher`][chainsearch.search.Searcher] keeps what a search needs between frames: the floor the camera has seen
(from the grid, the poses and the camera model, or from the robot's own floor segmentation), the
looks it has taken, the robot's track, the confirmation of a sighting, and what its method keeps
(warm chains, the last plan). Every method is a subclass, registered by name
([`register_method`][chainsearch.search.register_method]); ``Searcher(method=name, ...)`` makes the registered one.
"""

from __future__ import annotations

import inspect
import math
import time as _time
from collections.abc import Iterable, Mapping
from typing import ClassVar

import numpy as np

from chainsearch._utils import check_random_state, check_registration
from chainsearch.exceptions import MapError, OptionError, SearchError
from chainsearch.learning.search_parameters import SearchParameters
from chainsearch.maps.grid import OccupancyGrid
from chainsearch.search.decision import Decision, SearcherState
from chainsearch.search.floor import camera_floor
from chainsearch.search.options import RobotModel, SearchOptions, options_from
from chainsearch.world.sensors import Camera

__all__ = ["Searcher", "register_method", "methods", "searcher_docstring", "CONFIRM_FRAMES", "CONFIRM_MISSES"]


#: Frames after a sighting of the target that must name it too before the searcher reports it ...
CONFIRM_FRAMES = 2


#: ... of which at most this many may miss it. A false report then takes three of the camera's
#: 1% false positives within four frames (three in a million per look), and a target in view is
#: confirmed 99.3% of the time.
CONFIRM_MISSES = 1


_METHODS: dict[str, type] = {}


def register_method(name: str, searcher: type, *, overwrite: bool = False) -> None:
    """Register a search method: a subclass of [`Searcher`][chainsearch.search.Searcher] that implements ``decide``.

    Like [`chainsearch.register_sampler`][chainsearch.register_sampler], a name is registered once unless ``overwrite``.
    The class's ``Options`` (a frozen dataclass, [`SearchOptions`][chainsearch.search.SearchOptions] by default) are the
    options ``run_trial`` and ``Searcher`` accept for it.

    Parameters
    ----------
    name : str
        The name [`Searcher`][chainsearch.search.Searcher], ``run_trial`` and the experiments will know it by.
    searcher : type
        A subclass of [`Searcher`][chainsearch.search.Searcher].
    overwrite : bool
        Replace a method already registered under ``name``.

    Raises
    ------
    OptionError
        If ``name`` is taken and ``overwrite`` is False, ``name`` is not a non-empty string, or
        ``searcher`` is not a subclass of [`Searcher`][chainsearch.search.Searcher].

    Examples
    --------
    >>> from chainsearch.search import methods, register_method
    >>> methods()
    ['chain-graph', 'probability-only', 'greedy', 'coverage', 'random', 'oracle']
    >>> register_method("coverage", print)
    Traceback (most recent call last):
    ...
    chainsearch.exceptions.OptionError: method 'coverage' is already registered; pass overwrite=True to replace it
    """
    check_registration(_METHODS, name, searcher, what="method", overwrite=overwrite)
    if not (isinstance(searcher, type) and issubclass(searcher, Searcher)) or searcher is Searcher:
        raise OptionError(f"method {name!r}: expected a subclass of chainsearch.search.Searcher, got {searcher!r}")
    _METHODS[name] = searcher


def methods() -> list[str]:
    """Names of the search methods, in the order they were registered.

    Returns
    -------
    list of str
        The paper's method (``"chain-graph"``), its two ablations, and the baselines.

    Examples
    --------
    >>> import chainsearch as cs
    >>> cs.search.methods()
    ['chain-graph', 'probability-only', 'greedy', 'coverage', 'random', 'oracle']
    """
    return list(_METHODS)


def default_parameters() -> SearchParameters:
    """The shipped default parameters (fitted on the training houses).

    Returns
    -------
    SearchParameters
        The same as ``cs.datasets.default_parameters()``.

    Examples
    --------
    >>> import chainsearch as cs
    >>> cs.search.default_parameters()
    <SearchParameters: 7 rooms, 40 categories, 6000 pairs, pseudocount 1>
    """
    from chainsearch._datasets import dataset_path

    return SearchParameters.load(dataset_path("params", "default.json"))


def check_category(target: str, params: SearchParameters) -> None:
    """Raise [`OptionError`][chainsearch.OptionError] unless ``target`` is a category of ``params`` (what a method
    that models the house needs of its targets)."""
    if target not in params.categories:
        shown = ", ".join(repr(c) for c in params.categories[:3])
        raise OptionError(f"target {target!r} is not a category of the parameters "
                          f"({len(params.categories)} categories, e.g. {shown})")


def method_class(method: str) -> type:
    """The registered [`Searcher`][chainsearch.search.Searcher] subclass of ``method``, or an
    [`OptionError`][chainsearch.OptionError]."""
    try:
        return _METHODS[method]
    except (KeyError, TypeError):
        raise OptionError(f"method: expected one of {methods()}, got {method!r}") from None


def _finite_pose(pose) -> tuple[float, float, float]:
    try:
        x, y, yaw = (float(v) for v in pose)
    except (TypeError, ValueError):
        raise SearchError(f"pose: expected (x, y, yaw) in metres and radians, got {pose!r}") from None
    if not all(math.isfinite(v) for v in (x, y, yaw)):
        raise SearchError(f"pose: expected finite (x, y, yaw), got {pose!r}")
    return x, y, yaw


class Searcher:
    """An object search, one camera frame at a time: ``update`` after each frame, drive to the goal.

    ``Searcher(method=name, ...)`` makes the searcher registered under ``name`` (see
    [`methods`][chainsearch.search.methods]); each is a subclass that decides where to look next from what the base
    class keeps.

    Parameters
    ----------
    target : str or sequence of str
        The category to find, or several: a confirmed sighting of any of them ends the search.
    params : SearchParameters, optional
        The fitted parameters (default: the shipped ones, ``cs.datasets.default_parameters()``).
        Targets and reported categories must be among their categories.
    method : str
        One of [`methods`][chainsearch.search.methods] (default ``"chain-graph"``, the paper's method).
    camera : chainsearch.world.Camera, optional
        The camera model: field of view, range, height and vertical view (default ``Camera()``:
        45 degrees, 4 m, at 1.105 m).
    robot : RobotModel, optional
        Radius and speeds (default: the paper's simulated robot).
    seed : int, Generator or None
        The same seed and the same frames give the same decisions.
    options : SearchOptions or mapping, optional
        The method's options (its ``Options`` dataclass, [`SearchOptions`][chainsearch.search.SearchOptions] for the
        built-in
        methods); a name that is not an option is refused.
    time_limit : float, optional
        Seconds of the robot's clock after which the search ends ``"timed out"`` (a sighting
        being confirmed is finished first). None: no limit.
    truth : House, optional
        Only for methods that know the house (``"oracle"``).
    confirm_frames, confirm_misses : int
        The confirmation rule: after a frame names a target, the robot stays for more frames until
        ``confirm_frames`` of them name it too (found) or more than ``confirm_misses`` do not.
    min_confidence : float
        With detections given as ``{category: confidence}``, the confidence at which a
        category counts as reported.

    Raises
    ------
    OptionError
        For an unknown method or option, a target that is not a category of the parameters (for
        the methods that model the house), or ``truth`` given to a method that takes none (or
        missing for one that needs it).

    Examples
    --------
    One frame in an empty room: the searcher wants a look elsewhere.

    >>> import numpy as np
    >>> import chainsearch as cs
    >>> d = np.zeros((80, 120), dtype=np.int8)
    >>> d[[0, -1], :] = d[:, [0, -1]] = 100
    >>> grid = cs.OccupancyGrid(d, 0.05)
    >>> searcher = cs.search.Searcher(target="mug", method="chain-graph", seed=0)
    >>> decision = searcher.update(grid, (1.0, 2.0, 0.0), {"sofa"}, time_s=0.0)
    >>> decision.status, decision.reason, len(decision.goal)
    ('searching', 'plan', 3)
    >>> searcher.update(grid, (1.0, 2.0, 0.0), {"sofa"}, time_s=-1.0)
    Traceback (most recent call last):
    ...
    chainsearch.exceptions.SearchError: time_s: expected at least the last frame's 0 s (time goes forward), got -1.0
    """

    #: The options this method accepts (a frozen dataclass).
    Options: ClassVar[type] = SearchOptions

    #: Whether the method needs the house itself (``truth=``), as the oracle does.
    takes_truth: ClassVar[bool] = False

    #: Whether the method models the house with the parameters (its targets must be categories).
    model_based: ClassVar[bool] = False

    def __new__(cls, *args, **kwargs):
        if cls is Searcher:
            cls = method_class(kwargs.get("method", args[2] if len(args) > 2 else "chain-graph"))
        return super().__new__(cls)

    def __init__(self, target, params: SearchParameters | None = None, method: str | None = None, *,
                 camera: Camera | None = None, robot: RobotModel | None = None, seed=None, options=None,
                 time_limit: float | None = None, truth=None, confirm_frames: int = CONFIRM_FRAMES,
                 confirm_misses: int = CONFIRM_MISSES, min_confidence: float = 0.5) -> None:
        registered = [n for n, c in _METHODS.items() if c is type(self)]
        if method is None:
            method = registered[0] if registered else type(self).__name__
        elif method not in registered:
            method_class(method)  # an unknown name is an OptionError
            raise OptionError(f"method: {type(self).__name__} is not method {method!r}")
        self.method = method
        params = params if params is not None else default_parameters()
        if not isinstance(params, SearchParameters):
            raise OptionError(f"params: expected SearchParameters, got {type(params).__name__}")
        self.params = params
        targets = (target,) if isinstance(target, str) else tuple(target) if isinstance(target, Iterable) else (target,)
        if not targets or not all(isinstance(t, str) and t for t in targets):
            raise OptionError(f"target: expected an object category or a sequence of them, got {target!r}")
        if self.model_based:
            for t in targets:
                check_category(t, params)
        self.targets = targets
        self._known = frozenset(params.categories) | frozenset(targets)  # what a frame may name
        self.camera = camera if camera is not None else Camera()
        if not isinstance(self.camera, Camera):
            raise OptionError(f"camera: expected a chainsearch.world.Camera, got {type(self.camera).__name__}")
        self.robot = robot if robot is not None else RobotModel()
        if not isinstance(self.robot, RobotModel):
            raise OptionError(f"robot: expected a RobotModel, got {type(self.robot).__name__}")
        self.options = options_from(self.Options, options, method=method)
        if time_limit is not None and (isinstance(time_limit, bool) or not isinstance(time_limit, (int, float))
                                       or not math.isfinite(time_limit) or time_limit <= 0):
            raise OptionError(f"time_limit: expected a finite number of seconds > 0 or None, got {time_limit!r}")
        self.time_limit = time_limit
        if self.takes_truth and truth is None:
            raise OptionError(f"method {method!r} knows the house: pass it as truth=")
        if truth is not None and not self.takes_truth:
            raise OptionError(f"truth: method {method!r} does not take the house (only the oracle does)")
        self.truth = truth
        for name, v, low in (("confirm_frames", confirm_frames, 1), ("confirm_misses", confirm_misses, 0)):
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < low:
                raise OptionError(f"{name}: expected an int of at least {low}, got {v!r}")
        if isinstance(min_confidence, bool) or not isinstance(min_confidence, (int, float)) \
                or not 0 <= min_confidence <= 1:
            raise OptionError(f"min_confidence: expected a number in [0, 1], got {min_confidence!r}")
        self.confirm_frames, self.confirm_misses = int(confirm_frames), int(confirm_misses)
        self.min_confidence = float(min_confidence)
        self.rng = check_random_state(seed)
        # what the base class keeps between frames
        self.grid: OccupancyGrid | None = None
        self.seen: np.ndarray | None = None
        self.track: list[tuple[float, float]] = []
        self.looks: list[tuple[tuple[float, float, float], frozenset]] = []
        self.time_s: float | None = None
        self.last: Decision | None = None
        self.modelled: Decision | None = None
        self.node_map = None
        self.replans = 0
        self.compute_s = 0.0
        self.timings: dict[str, float] = {}
        self._sighting = 0   # frames of the current sighting, the first one included
        self._hits = self._misses = 0
        self._ended: Decision | None = None
        self._start()

    def _start(self) -> None:
        """Set up what the method keeps between frames (a method's own state; the base keeps none).

        Called once at the end of ``__init__``, after every argument is checked, so that a method
        keeps the searcher's one signature instead of overriding ``__init__``.
        """

    def __repr__(self) -> str:
        return (f"<Searcher {self.method!r} for {', '.join(map(repr, self.targets))}: {len(self.looks)} looks, "
                f"{self.replans} replans>")

    # ------------------------------------------------------------------ what update checks
    def _check_grid(self, grid) -> tuple[int, int] | None:
        """The (row, col) offset of ``grid``'s cell (0, 0) in the last grid's cells, or None for
        the first grid; a MapError for a grid in another frame."""
        if not isinstance(grid, OccupancyGrid):
            raise MapError(f"grid: expected a chainsearch.OccupancyGrid, got {type(grid).__name__}")
        if self.grid is None:
            return None
        old = self.grid
        if not math.isclose(grid.resolution, old.resolution, rel_tol=1e-9) or \
                not math.isclose(grid.origin[2], old.origin[2], abs_tol=1e-9):
            raise MapError(f"grid: expected the frame of the earlier grids (resolution {old.resolution:g} m, "
                           f"origin yaw {old.origin[2]:g}), got resolution {grid.resolution:g} m, "
                           f"origin yaw {grid.origin[2]:g}")
        rel = np.array([[grid.origin[0], grid.origin[1]]]) - np.array(old.origin[:2])
        yaw = old.origin[2]
        if yaw:
            c, s = math.cos(yaw), math.sin(yaw)
            rel = rel @ np.array([[c, -s], [s, c]])
        cells = rel[0, ::-1] / old.resolution
        off = np.round(cells)
        if not np.allclose(cells, off, atol=1e-6):
            raise MapError(f"grid: its origin {grid.origin[:2]} is not on the cell lattice of the earlier grids "
                           f"(origin {old.origin[:2]}, {old.resolution:g} m cells); a grown map keeps its cells")
        return int(off[0]), int(off[1])

    def _check_detections(self, detections) -> frozenset:
        if isinstance(detections, str) or detections is None:
            raise SearchError(f"detections: expected a set of category names or a mapping of them to "
                              f"confidences, got {detections!r}")
        if isinstance(detections, Mapping):
            names = []
            for c, conf in detections.items():
                if isinstance(conf, bool) or not isinstance(conf, (int, float, np.integer, np.floating)) \
                        or not 0 <= conf <= 1:
                    raise SearchError(f"detections: confidence of {c!r}: expected a number in [0, 1], got {conf!r}")
                if conf >= self.min_confidence:
                    names.append(c)
            given = list(detections)
        else:
            try:
                given = names = list(detections)
            except TypeError:
                raise SearchError(f"detections: expected a set of category names, got {detections!r}") from None
        for c in given:
            if not isinstance(c, str) or c not in self._known:
                raise SearchError(f"detections: {c!r} is not a category of the parameters "
                                  f"({len(self.params.categories)} categories) nor a target")
        return frozenset(names)

    # ------------------------------------------------------------------ the frame
    def update(self, grid: OccupancyGrid, pose, detections, *, time_s: float, floor: np.ndarray | None = None
               ) -> Decision:
        """Take one camera frame into account and decide where to look next.

        Parameters
        ----------
        grid : OccupancyGrid
            The robot's map now: any size and origin, growing between calls, but in the same
            frame (resolution, orientation and cell lattice) as the earlier ones.
        pose : (x, y, yaw)
            The robot's (and camera's) pose in the map frame when the frame was taken; inside
            ``grid``.
        detections : set of str, or mapping of str to float
            The categories the camera reported in this frame, or each with its confidence (those
            of at least ``min_confidence`` count).
        time_s : float
            The robot's clock (seconds, never going back).
        floor : (H, W) ndarray of bool, optional
            The floor cells of ``grid`` this frame saw, if the robot knows them (a depth camera's
            floor segmentation, or the simulator's ray cast); by default
            [`camera_floor`][chainsearch.search.camera_floor].

        Returns
        -------
        Decision
            The status, the goal and its route, and what the method's model says.

        Raises
        ------
        MapError
            For a grid in another frame than the earlier ones.
        SearchError
            For a pose that is not finite or not inside ``grid``, a category that is neither a
            category of the parameters nor a target, a bad ``floor``, or a time before the last
            frame's. The searcher is unchanged and can go on.

        Examples
        --------
        >>> import numpy as np
        >>> import chainsearch as cs
        >>> grid = cs.OccupancyGrid(np.zeros((60, 60), dtype=np.int8), 0.05)
        >>> s = cs.search.Searcher(target="bed", method="coverage", seed=0)
        >>> [s.update(grid, (1.5, 1.5, 0.0), cats, time_s=0.0).status for cats in ({"bed"}, {"bed"}, {"bed"})]
        ['searching', 'searching', 'found']
        """
        # every check first: a refused frame leaves the searcher as it was
        offset = self._check_grid(grid)
        pose = _finite_pose(pose)
        here = grid.world_to_cell([pose[:2]])
        if not grid.contains(here).all():
            xmin, xmax, ymin, ymax = grid.extent
            raise SearchError(f"pose: ({pose[0]:g}, {pose[1]:g}) is outside the grid "
                              f"(x {xmin:g}..{xmax:g}, y {ymin:g}..{ymax:g} m)")
        cats = self._check_detections(detections)
        if isinstance(time_s, bool) or not isinstance(time_s, (int, float, np.integer, np.floating)) \
                or not math.isfinite(time_s):
            raise SearchError(f"time_s: expected a finite number of seconds, got {time_s!r}")
        if self.time_s is not None and time_s < self.time_s:
            raise SearchError(f"time_s: expected at least the last frame's {self.time_s:g} s (time goes forward), "
                              f"got {time_s!r}")
        if floor is not None:
            floor = np.asarray(floor)
            if floor.shape != grid.shape or floor.dtype != bool:
                raise SearchError(f"floor: expected a bool array of the grid's shape {grid.shape}, got "
                                  f"{floor.dtype} {floor.shape}")
        if self._ended is not None:
            return self._ended
        # the frame
        self._follow(grid, offset)
        self.time_s = float(time_s)
        self._record_track(pose)
        seen_now = floor if floor is not None else camera_floor(grid, pose, self.camera)
        self.seen |= seen_now
        named = bool(cats & set(self.targets))
        if self._sighting:
            # a frame confirming (or not) the sighting: not a look of its own
            self._sighting += 1
            if named:
                self._hits += 1
            else:
                self._misses += 1
            if self._hits >= self.confirm_frames:
                return self._end("found", "confirmed")
            if self._misses <= self.confirm_misses:
                return self._decided(Decision("searching", pose, (), "confirm", sighting=self._sighting))
            self._sighting = self._hits = self._misses = 0
        else:
            self.looks.append((pose, cats))
            if named:
                self._sighting, self._hits, self._misses = 1, 0, 0
                return self._decided(Decision("searching", pose, (), "confirm", sighting=1))
        if self.time_limit is not None and self.time_s >= self.time_limit:
            return self._end("timed out", "time limit")
        t0 = _time.perf_counter()
        decision = self.decide(grid, pose)
        spent = _time.perf_counter() - t0
        self.compute_s += spent
        if decision.status != "searching":
            self._ended = decision
        return self._decided(decision)

    def _end(self, status: str, reason: str) -> Decision:
        self._ended = Decision(status, None, (), reason, sighting=self._sighting)
        return self._decided(self._ended)

    def _decided(self, decision: Decision) -> Decision:
        self.last = decision
        if len(decision.viewpoint_ids):
            self.modelled = decision
        return decision

    def _follow(self, grid: OccupancyGrid, offset) -> None:
        """Carry the seen floor over to ``grid`` (a grown map: the cells keep their places)."""
        if self.seen is None or offset is None:
            self.seen = np.zeros(grid.shape, dtype=bool) if self.seen is None else self.seen
        elif offset != (0, 0) or self.seen.shape != grid.shape:
            new = np.zeros(grid.shape, dtype=bool)
            r0, c0 = offset  # the new grid's cell (0, 0) in the old grid's cells
            h, w = self.seen.shape
            rs, cs_ = max(r0, 0), max(c0, 0)
            re, ce = min(r0 + grid.shape[0], h), min(c0 + grid.shape[1], w)
            if re > rs and ce > cs_:
                new[rs - r0:re - r0, cs_ - c0:ce - c0] = self.seen[rs:re, cs_:ce]
            self.seen = new
        self.grid = grid

    def _record_track(self, pose) -> None:
        """The robot's track: the route of the last decision's legs, then where it is now."""
        if self.last is not None:
            legs = self.last.legs
            for k, leg in enumerate(legs):
                pts = list(leg.waypoints)
                self.track.extend(pts[:-1])
                if k < len(legs) - 1:  # where a leg before the last ended, as planned
                    self.track.append(pts[-1] if pts else self.track[-1])
        self.track.append((pose[0], pose[1]))

    def lap(self, timings: dict, phase: str, since: float) -> float:
        """Charge the seconds since ``since`` to ``phase`` (in ``timings`` and the searcher's
        totals); returns now.

        Parameters
        ----------
        timings : dict
            This update's phases.
        phase : str
            The phase's name (``map``, ``model``, ``inference``, ``value``, ``plan``).
        since : float
            A ``time.perf_counter()`` reading.

        Returns
        -------
        float
            ``time.perf_counter()`` now.
        """
        now = _time.perf_counter()
        timings[phase] = timings.get(phase, 0.0) + now - since
        self.timings[phase] = self.timings.get(phase, 0.0) + now - since
        return now

    # ------------------------------------------------------------------ what a method implements
    def decide(self, grid: OccupancyGrid, pose) -> Decision:
        """Where to look next after a look from ``pose`` (a method overrides it).

        Parameters
        ----------
        grid : OccupancyGrid
            The robot's map.
        pose : (x, y, yaw)
            Where the look was taken.

        Returns
        -------
        Decision
            The method's decision.

        Raises
        ------
        NotImplementedError
            On the base class.
        """
        raise NotImplementedError(f"{type(self).__name__} does not implement decide")

    def state(self) -> SearcherState:
        """What a plot of the search needs: the grid, the floor seen, the track, the looks, the
        last node map and decision.

        Returns
        -------
        SearcherState
            A snapshot (the arrays are copies).

        Examples
        --------
        >>> import chainsearch as cs
        >>> cs.search.Searcher(target="bed", method="random", seed=0).state().looks
        []
        """
        return SearcherState(self.targets, self.method, self.grid, None if self.seen is None else self.seen.copy(),
                             np.array(self.track, dtype=float).reshape(-1, 2), list(self.looks), self.node_map,
                             self.last, self.time_s, self.modelled)

    @property
    def seen_area_m2(self) -> float:
        """Square metres of floor the camera has seen."""
        return 0.0 if self.seen is None else float(self.seen.sum()) * self.grid.resolution ** 2


# ``Searcher(...)`` dispatches in ``__new__``; its signature is ``__init__``'s
Searcher.__signature__ = inspect.signature(Searcher.__init__).replace(
    parameters=list(inspect.signature(Searcher.__init__).parameters.values())[1:])


def _parameters_section() -> str:
    """The Parameters and Raises sections of [`Searcher`][chainsearch.search.Searcher]'s docstring."""
    doc = Searcher.__doc__
    return doc[doc.index("    Parameters\n"):doc.index("    Examples\n")]


def searcher_docstring(cls: type) -> type:
    """Give the docstring of a [`Searcher`][chainsearch.search.Searcher] subclass the base class's Parameters (a class
    decorator for methods that take the same parameters).

    Parameters
    ----------
    cls : type
        A subclass of [`Searcher`][chainsearch.search.Searcher] whose docstring has an Examples section.

    Returns
    -------
    type
        ``cls``, its docstring completed.
    """
    doc = cls.__doc__ or ""
    at = doc.find("    Examples\n")
    at = at if at >= 0 else len(doc)
    cls.__doc__ = doc[:at] + _parameters_section() + doc[at:]
    return cls

