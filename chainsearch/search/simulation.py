"""The simulated search: [`run_trial`][chainsearch.search.run_trial] drives a
[`Searcher`][chainsearch.search.Searcher] with the
world's sensors, frame by frame, and says what the trial did ([`TrialResult`][chainsearch.search.TrialResult]).

Each frame: the lidar scans and maps, the camera's floor in view is ray cast, the camera reports
(with its misses and false reports), the searcher updates, and the robot drives the legs of its
decision (the paper's motion time, odometry noise kept off obstacles). A trial succeeds only if a
target is truly in view in a frame of the confirmed sighting, and ends unsuccessfully at the time
limit; a trial that ends without finding the target counts at the time limit.
"""

from __future__ import annotations

import math
import time as _time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from chainsearch._utils import check_number, check_random_state
from chainsearch.exceptions import WorldError
from chainsearch.learning.search_parameters import SearchParameters
from chainsearch.search.options import RobotModel, options_from
from chainsearch.search.searcher import Searcher, check_category, default_parameters, method_class
from chainsearch.world.geometry import BACKENDS
from chainsearch.world.poses import clear_of_floor_objects, is_free, sample_free_pose
from chainsearch.world.robot import Robot
from chainsearch.world.sensors import Camera, Lidar, empty_grid, seen_floor

__all__ = ["TrialResult", "run_trial", "simulate", "Simulated", "check_trial", "check_time_limit", "check_start",
           "MODEL_BASED"]


@dataclass
class TrialResult:
    """What one search trial did ([`run_trial`][chainsearch.search.run_trial] returns one).

    Parameters
    ----------
    method, target : str
        The method and the target category.
    start : (x, y, yaw)
        The start pose.
    found : bool
        The target was reported and truly in view.
    reported : bool
        The method reported the target (a report of a target not in view is a false report).
    time_s : float
        Simulated seconds until the report or the end.
    area_m2 : float
        Floor area the camera saw.
    path_length_m : float
        Distance driven.
    path : list of (x, y, yaw)
        The poses the robot went through.
    replans : int
        Model-based replans (0 for methods that do not replan).
    compute_s : float
        Seconds of computing.
    timings : dict
        Compute seconds by phase (``map``, ``model``, ``inference``, ``value``, ``plan``).
    detections : list
        Each camera frame's reported categories.
    grid : OccupancyGrid
        The map built.
    node_map : networkx.Graph
        The last node map.
    backend : str
        The ray-cast backend used.
    stopped : str
        Why it ended: ``"reported"``, ``"time limit"``, ``"exhausted"`` (the method gave up) or
        ``"boxed in: ..."``.

    Examples
    --------
    >>> import chainsearch as cs
    >>> r = cs.search.run_trial(cs.datasets.house("eval-s1-00"), target="bed", start=(2.0, 2.0, 0.0),
    ...                         method="coverage", seed=0)
    >>> r.method, r.found, round(r.time_s, 1), r.backend in ("embree", "numpy")
    ('coverage', True, 28.5, True)
    """

    method: str
    target: str
    start: tuple[float, float, float]
    found: bool
    reported: bool
    time_s: float
    area_m2: float
    path_length_m: float
    path: list = field(repr=False)
    replans: int
    compute_s: float
    timings: dict = field(repr=False, default_factory=dict)
    detections: list = field(repr=False, default_factory=list)
    grid: object = field(repr=False, default=None)
    node_map: object = field(repr=False, default=None)
    backend: str = ""
    stopped: str = ""  # "reported", "time limit", "exhausted" (the method gave up) or "boxed in: ..."


#: Metres: the clearance the simulator keeps a robot at from walls and furniture (its odometry
#: noise never takes it closer, and a start must have as much).
MOVE_CLEARANCE = 0.15

#: The built-in methods that model the house with the parameters: their target must be one of its
#: categories (a registered searcher says so with its ``model_based``).
MODEL_BASED = ("chain-graph", "probability-only", "greedy")


def check_trial(house, *, target: str, method: str, start=None, params: SearchParameters | None = None,
                clearance: float = MOVE_CLEARANCE, options=None) -> SearchParameters:
    """Check a trial's method, target, parameters and (when given) start and options, before
    anything runs.

    [`run_trial`][chainsearch.search.run_trial] calls it first; the command line calls it before it prints anything.

    Parameters
    ----------
    house : House
        The house to search.
    target : str
        The object category to find.
    method : str
        One of [`methods`][chainsearch.search.methods].
    start : (x, y, yaw), optional
        A start pose to check (free, inside a room).
    params : SearchParameters, optional
        The model's parameters (default: the shipped ones).
    clearance : float
        Metres a start must keep from walls and furniture.
    options : mapping, optional
        Method options to check (see [`run_trial`][chainsearch.search.run_trial]).

    Returns
    -------
    SearchParameters
        ``params``, or the shipped ones.

    Raises
    ------
    OptionError
        For an unknown method or option, a bad option value, or a target that is not a category
        of the parameters (for the methods that model the house: `MODEL_BASED` and any
        searcher with ``model_based``).
    WorldError
        For a target that is not a non-empty string, or a start that is not free.

    Examples
    --------
    >>> import chainsearch as cs
    >>> from chainsearch.search.simulation import check_trial
    >>> house = cs.datasets.house("eval-s1-00")
    >>> check_trial(house, target="unicorn", method="chain-graph")
    Traceback (most recent call last):
    ...
    chainsearch.exceptions.OptionError: target 'unicorn' is not a category of the parameters (40 categories, e.g. 'alarm clock', 'bathtub', 'bed')
    """
    cls = method_class(method)
    if not isinstance(target, str) or not target:
        raise WorldError(f"target: expected an object category (a non-empty str), got {target!r}")
    params = params if params is not None else default_parameters()
    if cls.model_based:
        check_category(target, params)
    if start is not None:
        check_start(house, start, clearance=clearance)
    if options is not None:
        options_from(cls.Options, options, method=method)
    return params


def run_trial(
    house,
    *,
    target: str,
    start=None,
    method: str = "chain-graph",
    params: SearchParameters | None = None,
    seed=0,
    time_limit: float = 600.0,
    robot_radius: float = 0.2,
    linear_speed: float = 1.0,
    angular_speed: float = math.radians(45),
    odometry_noise: float = 0.05,
    backend: str | None = None,
    on_look: Callable | None = None,
    options=None,
    **more_options,
) -> TrialResult:
    """Search ``house`` for ``target`` with ``method``; see [`methods`][chainsearch.search.methods] for the names.

    Parameters
    ----------
    house : House
        The house to search (``cs.datasets.house(name)``, ``cs.world.generate_house``,
        ``House.from_ros_map``).
    target : str
        An object category (absent from the house: the trial ends, not found, at the time limit).
    start : (x, y, yaw), optional
        A random free pose by default.
    method : str
        One of [`methods`][chainsearch.search.methods].
    params : SearchParameters, optional
        The model's parameters (default: the shipped ones).
    seed : int, Generator or None
        The same seed reproduces the trial exactly.
    time_limit : float
        Simulated seconds.
    robot_radius : float
        Metres; the node map keeps the robot this far from obstacles.
    linear_speed, angular_speed : float
        Metres and radians per second (the paper's simulated robot: 1 m/s, 45 deg/s).
    odometry_noise : float
        Relative error of each move (the paper's 5 cm per metre).
    backend : {'embree', 'numpy'}, optional
        The ray-cast backend (default: embree when it imports). Both give the same trial.
    on_look : callable, optional
        Called as ``on_look(robot, searcher, detection)`` after every look (a frame that is not
        confirming a sighting), for progress lines.
    options : SearchOptions or mapping, optional
        The method's options ([`SearchOptions`][chainsearch.search.SearchOptions] for the built-in
        methods, a registered searcher's ``Options``).
    **more_options
        More options by name, on top of ``options``: ``sampler``, ``n_samples``, ``chains`` (2), ``links``, ``pairwise``, ``strength`` (the
        link potential's exponent, `DEFAULT_STRENGTH` by default), ``persist`` (each
        replan's chains go on from the last one's final states), ``evidence`` (``"likelihood"``,
        the default: each look is one potential on its room; ``"variables"``: ``E``/``O``
        variables with the detections as evidence, the same posterior), ``horizon``,
        ``objective``, ``leftover`` (with ``"expected-time"``: the seconds a plan's left-off mass
        is charged beyond the plan's own time, `DEFAULT_LEFTOVER`), ``commit``
        (hysteresis between plans, see `keep_to_plan`), ``wander`` (with nothing worth a
        move, cross to another part of the node map or look from elsewhere in the robot's part
        before turning in place, `DEFAULT_WANDER`), ``novelty`` (weigh each value by the
        share of its view no look has seen, on by default), ``unknown`` (what the novelty makes
        of cells the map does not know, `DEFAULT_UNKNOWN`), ``recount`` (once no look would
        add anything, count the unknown cells as floor, `DEFAULT_RECOUNT`),
        ``aco_iterations``, and ``aco_beam``, ``aco_reroute``, ``aco_polish``, ``aco_regrow``,
        ``aco_relocate`` (the planner's settings of the same names; 0 or off by default),
        ``burn_in`` (the sampler's, 20), ``candidates`` (the moves a plan considers from each
        viewpoint, 16), ``warm_start`` (each plan starts from the last one's rest), and for
        ``"random"``, ``step`` (metres per forward move, 0.5).
        [`SearchOptions.names`][chainsearch.search.SearchOptions.names] lists them; any
        other name is refused.

    Returns
    -------
    TrialResult
        Whether the target was found, the simulated time, floor area seen, path, replans and
        compute by phase.

    Raises
    ------
    OptionError
        For an unknown method or option, or a bad option value (the message lists the known
        names).
    WorldError
        For a bad target, time limit, speed, radius or backend, or a start pose that is not
        free.

    Examples
    --------
    >>> import chainsearch as cs
    >>> house = cs.datasets.house("eval-s1-00")
    >>> r = cs.search.run_trial(house, target="bed", start=(2.0, 2.0, 0.0), method="oracle", seed=0)
    >>> r.found, round(r.time_s, 1), r.stopped
    (True, 2.6, 'reported')
    >>> cs.search.run_trial(house, target="bed", method="chain-graph", horizon_s=30)
    Traceback (most recent call last):
    ...
    chainsearch.exceptions.OptionError: option horizon_s: not an option of run_trial or Searcher for method 'chain-graph'; expected one of (...)
    """
    params = check_trial(house, target=target, method=method, params=params)
    cls = method_class(method)
    if more_options:
        base = options_from(cls.Options, options, method=method)
        import dataclasses

        options = {**dataclasses.asdict(base), **more_options}
    options = options_from(cls.Options, options, method=method)
    time_limit = check_time_limit(time_limit)
    robot_radius = _number(robot_radius, "robot_radius")
    linear_speed = _number(linear_speed, "linear_speed")
    angular_speed = _number(angular_speed, "angular_speed")
    odometry_noise = _number(odometry_noise, "odometry_noise", strict=False)
    if backend is not None and backend not in BACKENDS:
        raise WorldError(f"backend: expected one of {BACKENDS} or None, got {backend!r}")
    rng = check_random_state(seed)
    if start is None:
        start = sample_free_pose(house, rng)
    start = check_start(house, start, clearance=min(robot_radius, MOVE_CLEARANCE))
    t0 = _time.perf_counter()
    # one random stream for the world (camera, odometry) and the searcher, in the order they draw
    robot = Robot(start, linear_speed=linear_speed, angular_speed=angular_speed, odometry_noise=odometry_noise,
                  seed=rng)
    searcher = Searcher(target, params, method, camera=Camera(), robot=RobotModel(robot_radius, linear_speed, angular_speed),
                        seed=rng, options=options, time_limit=time_limit, truth=house if cls.takes_truth else None)
    world = house.world_for(backend)
    run = simulate(house, searcher, robot, world=world, seed=rng, on_look=on_look)
    decision, grid, seen, sighting = run.decision, run.grid, run.seen, run.sighting
    wall = _time.perf_counter() - t0
    reported = decision.status == "found"
    found = reported and any(target in f.visible_categories for f in sighting)
    if decision.status == "found":
        stopped = "reported"
    elif decision.status == "timed out":
        stopped = "time limit"
    else:
        stopped = decision.reason if decision.reason.startswith("boxed in") else "exhausted"
    if found:
        time_s = robot.time_s
    elif stopped == "exhausted":  # it gave up: counts at the limit, as a trial that ran out of time
        time_s = time_limit
    else:
        time_s = min(robot.time_s, time_limit)
    return TrialResult(
        method=method,
        target=target,
        start=tuple(start),
        found=found,
        reported=reported,
        time_s=float(time_s),
        area_m2=float(seen.sum()) * grid.resolution ** 2,
        path_length_m=float(robot.path_length_m),
        path=list(robot.trajectory),
        replans=searcher.replans,
        compute_s=searcher.compute_s if searcher.compute_s else wall,
        timings=dict(searcher.timings),
        detections=list(searcher.looks),
        grid=grid,
        node_map=searcher.node_map,
        backend=world.backend,
        stopped=stopped,
    )


@dataclass
class Simulated:
    """What `simulate` ends with: the last decision, the map, the floor seen, and the frames
    of the last sighting (for the truth of a report)."""

    decision: object
    grid: object
    seen: np.ndarray
    sighting: list


def simulate(house, searcher: Searcher, robot: Robot, *, world=None, seed=None, on_look: Callable | None = None,
             update: Callable | None = None, own_floor: bool = False) -> Simulated:
    """Drive ``searcher`` with ``robot`` in ``house`` until it ends: each frame the lidar maps,
    the camera reports, the searcher updates and the robot drives its decision's legs.

    The loop of [`run_trial`][chainsearch.search.run_trial] (and of ``chainsearch record``), for a searcher and
    robot made
    by the caller.

    Parameters
    ----------
    house : House
        The world.
    searcher : Searcher
        The searcher to drive.
    robot : chainsearch.world.Robot
        The robot (its clock, pose and odometry noise).
    world : World, optional
        The ray-cast world (default ``house.world``).
    seed : int, Generator or None
        The camera's random stream.
    on_look : callable, optional
        ``on_look(robot, searcher, detection)`` after each look.
    update : callable, optional
        ``update(grid, pose, detections, time_s, floor)`` instead of ``searcher.update`` (to record
        or transform the frames); it returns the decision.
    own_floor : bool
        Leave the floor seen to the searcher ([`camera_floor`][chainsearch.search.camera_floor]) rather
        than the world's ray cast ([`chainsearch.world.seen_floor`][chainsearch.world.seen_floor]).

    Returns
    -------
    Simulated
        The last decision, the map, the floor the world's camera saw, the last sighting's frames.
    """
    world = world if world is not None else house.world
    rng = check_random_state(seed)
    lidar, camera = Lidar(), searcher.camera
    grid = empty_grid(house)
    seen = np.zeros(grid.shape, dtype=bool)
    vocab = sorted(c for c in house.categories if c in searcher.params.categories or c in searcher.targets)
    sighting: list = []  # the frames of the current sighting
    if update is None:
        def update(grid, pose, detections, time_s, floor):
            return searcher.update(grid, pose, detections, time_s=time_s, floor=floor)

    def free(x: float, y: float) -> bool:  # odometry noise never puts the robot in a wall
        return is_free(house, x, y, MOVE_CLEARANCE)

    while True:
        pose = robot.pose
        lidar.update(grid, pose, lidar.scan(world, pose))
        floor = seen_floor(world, pose, camera, grid, np.zeros(grid.shape, dtype=bool))
        seen |= floor
        frame = camera.detect(world, pose, seed=rng, categories=vocab)
        looks = len(searcher.looks)
        decision = update(grid, pose, frame.categories, robot.time_s, None if own_floor else floor)
        sighting = [*sighting, frame][-decision.sighting:] if decision.sighting else []
        if on_look is not None and len(searcher.looks) > looks:
            on_look(robot, searcher, frame)
        if decision.status != "searching":
            return Simulated(decision, grid, seen, sighting)
        for leg in decision.legs:
            robot.move(leg.waypoints, leg.yaw, is_free=free)


def _number(value, name: str, *, low: float = 0.0, strict: bool = True) -> float:
    """``value`` as a finite float above ``low`` (or at least, without ``strict``), else a WorldError."""
    return check_number(value, name, WorldError, low=low, strict=strict)


def check_time_limit(time_limit) -> float:
    """``time_limit`` (simulated seconds) as a finite positive float, else a [`WorldError`][chainsearch.WorldError]."""
    return _number(time_limit, "time_limit")


def check_start(house, start, *, clearance: float) -> tuple[float, float, float]:
    """A start pose ``(x, y, yaw)`` as floats, refused unless finite, inside a room of ``house``
    and with a robot of radius ``clearance`` clear of walls, furniture and floor objects there."""
    try:
        x, y, yaw = (float(v) for v in start)
    except (TypeError, ValueError):
        raise WorldError(f"start: expected (x, y, yaw) in metres and radians, got {start!r}") from None
    if not all(math.isfinite(v) for v in (x, y, yaw)):
        raise WorldError(f"start: expected finite (x, y, yaw), got {start!r}")
    if house.room_at((x, y)) < 0:
        raise WorldError(f"start: ({x:g}, {y:g}) is outside every room of {house.name!r} (bounds {house.bounds()})")
    if not (is_free(house, x, y, clearance) and clear_of_floor_objects(house, x, y, clearance)):
        raise WorldError(f"start: a robot of radius {clearance:g} m does not fit at ({x:g}, {y:g}) in {house.name!r} "
                         "(a wall, furniture or an object on the floor is in the way)")
    return x, y, yaw
