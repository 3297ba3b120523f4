"""The simulated search: [`run_trial`][chainsearch.search.run_trial] sets a trial up (the house, the
target, the start, the robot, its sensors and the seeds: [`trial_setup`][chainsearch.search.simulation.trial_setup],
which [`record`][chainsearch.search.record] shares), drives a [`Searcher`][chainsearch.search.Searcher]
with the world's sensors frame by frame ([`simulate`][chainsearch.search.simulate]), and says what the
trial did ([`TrialResult`][chainsearch.search.TrialResult]).

A trial succeeds only if a target is truly in view in a frame of the confirmed sighting, and ends
unsuccessfully at the time limit; a trial that ends without finding the target counts at the time
limit.
"""

from __future__ import annotations

import dataclasses
import math
import time as _time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from chainsearch._utils import check_number, check_random_state
from chainsearch.exceptions import OptionError, WorldError
from chainsearch.learning.search_parameters import SearchParameters
from chainsearch.search.loop import MOVE_CLEARANCE, Simulated, as_recorded, check_start, simulate
from chainsearch.search.options import RobotModel, options_from
from chainsearch.search.policy import method_policy
from chainsearch.search.searcher import Searcher, check_targets, check_time_limit, default_parameters
from chainsearch.world.geometry import BACKENDS
from chainsearch.world.poses import sample_free_pose
from chainsearch.world.robot import Robot
from chainsearch.world.sensors import Camera

__all__ = ["TrialResult", "TrialSetup", "trial_setup", "run_trial", "run_setup", "check_trial", "simulate",
           "Simulated", "check_start", "MOVE_CLEARANCE", "ODOMETRY_NOISE", "SEED_BITS"]

#: Relative error of each simulated move (the paper's 5 cm per metre).
ODOMETRY_NOISE = 0.05

#: A replayable trial's searcher seed is an int below 2 ** SEED_BITS, drawn from the trial's stream.
SEED_BITS = 63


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
    frames : int
        Camera frames the searcher was given.

    Examples
    --------
    >>> import chainsearch as cs
    >>> r = cs.search.run_trial(cs.datasets.house("eval-s1-00"), target="bed", start=(2.0, 2.0, 0.0),
    ...                         method="coverage", seed=0)
    >>> r.method, r.found, round(r.time_s, 1), r.backend in ("embree", "numpy")
    ('coverage', True, 34.3, True)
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
    frames: int = 0


@dataclass(frozen=True)
class TrialSetup:
    """Everything a simulated trial starts from, checked: made by `trial_setup`, run by
    `run_setup` (``run_trial`` and ``record`` both).

    Parameters
    ----------
    house : House
        The house searched.
    method, target : str
        The method and the target category.
    params : SearchParameters
        The parameters.
    options : the method's Options
        Its options, checked.
    start : (x, y, yaw)
        The start pose, checked free.
    time_limit : float
        Simulated seconds.
    robot : chainsearch.world.Robot
        The simulated robot (its clock, pose and odometry noise), drawing from ``rng``.
    searcher : Searcher
        The searcher, made.
    world : World
        The ray-cast world.
    rng : numpy.random.Generator
        The world's stream (the camera, the odometry; the searcher's too unless ``replayable``).
    searcher_seed : int or None
        With ``replayable``, the searcher's own seed (kept in a bag).
    replayable : bool
        The trial is run as a recording is (see ``run_trial``).
    """

    house: object
    method: str
    target: str
    params: SearchParameters
    options: object
    start: tuple
    time_limit: float
    robot: Robot
    searcher: Searcher
    world: object
    rng: np.random.Generator
    searcher_seed: int | None
    replayable: bool


def _number(value, name: str, *, strict: bool = True) -> float:
    return check_number(value, name, low=0.0, strict=strict)


def trial_setup(house, *, target: str, start=None, method: str = "chain-graph", params: SearchParameters | None = None,
                seed=0, time_limit: float = 600.0, robot_radius: float = 0.2, linear_speed: float = 1.0,
                angular_speed: float = math.radians(45), odometry_noise: float = ODOMETRY_NOISE,
                backend: str | None = None, options=None, replayable: bool = False, **more_options) -> TrialSetup:
    """A trial set up and checked, before anything runs: the arguments of
    [`run_trial`][chainsearch.search.run_trial] (which see), each checked once, here.

    Returns
    -------
    TrialSetup
        The trial, ready for `run_setup`.

    Raises
    ------
    OptionError
        For a bad method, target, option, time limit, speed, radius, noise, backend or seed.
    WorldError
        For a start pose that is not free.

    Examples
    --------
    >>> import chainsearch as cs
    >>> from chainsearch.search.simulation import trial_setup
    >>> setup = trial_setup(cs.datasets.house("eval-s1-00"), target="bed", method="coverage", seed=0)
    >>> setup.searcher.method, setup.start == setup.robot.pose
    ('coverage', True)
    """
    from chainsearch.world.house import House

    if not isinstance(house, House):
        raise WorldError(f"house: expected a chainsearch.world.House (cs.datasets.house(name), "
                         f"cs.world.generate_house, House.from_ros_map), got {type(house).__name__}")
    policy = method_policy(method)
    params = params if params is not None else default_parameters()
    check_targets(target, params, policy)
    if not isinstance(target, str):
        raise OptionError(f"target: expected an object category (a non-empty str), got {target!r}")
    if more_options:
        options = {**dataclasses.asdict(options_from(policy.Options, options, method=method)), **more_options}
    options = options_from(policy.Options, options, method=method)
    time_limit = check_time_limit(time_limit)
    robot_model = RobotModel(_number(robot_radius, "robot_radius"), _number(linear_speed, "linear_speed"),
                             _number(angular_speed, "angular_speed"))
    odometry_noise = _number(odometry_noise, "odometry_noise", strict=False)
    if backend is not None and backend not in BACKENDS:
        raise OptionError(f"backend: expected one of {BACKENDS} or None, got {backend!r}")
    if not isinstance(replayable, bool):
        raise OptionError(f"replayable: expected True or False, got {replayable!r}")
    rng = check_random_state(seed)
    start = check_start(house, start if start is not None else sample_free_pose(house, rng),
                        clearance=min(robot_model.radius, MOVE_CLEARANCE))
    # one random stream for the world (camera, odometry) and, unless replayable, the searcher,
    # in the order they draw
    robot = Robot(start, linear_speed=robot_model.linear_speed, angular_speed=robot_model.angular_speed,
                  odometry_noise=odometry_noise, seed=rng)
    searcher_seed = int(rng.integers(2 ** SEED_BITS)) if replayable else None
    searcher = Searcher(target, params, method, camera=Camera(), robot=robot_model,
                        seed=searcher_seed if replayable else rng, options=options, time_limit=time_limit,
                        truth=house if policy.takes_truth else None)
    return TrialSetup(house, method, target, params, options, start, time_limit, robot, searcher,
                      house.world_for(backend), rng, searcher_seed, replayable)


def check_trial(house, *, target: str, method: str, start=None, params: SearchParameters | None = None,
                options=None) -> SearchParameters:
    """Check a trial's method, target, parameters and (when given) start and options, before anything
    runs (the command line, before it prints anything); the same checks as `trial_setup`.

    Returns
    -------
    SearchParameters
        ``params``, or the shipped ones.

    Raises
    ------
    OptionError
        For an unknown method or option, a bad option value or target.
    WorldError
        For a start that is not free.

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
    policy = method_policy(method)
    params = params if params is not None else default_parameters()
    check_targets(target, params, policy)
    if not isinstance(target, str):
        raise OptionError(f"target: expected an object category (a non-empty str), got {target!r}")
    if start is not None:
        check_start(house, start, clearance=MOVE_CLEARANCE)
    options_from(policy.Options, options, method=method)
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
    odometry_noise: float = ODOMETRY_NOISE,
    backend: str | None = None,
    on_look: Callable | None = None,
    options=None,
    replayable: bool = False,
    on_frame: Callable | None = None,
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
    options : the method's Options, or mapping, optional
        The method's options (its policy's ``Options``:
        [`ChainGraphOptions`][chainsearch.search.ChainGraphOptions] for ``"chain-graph"``).
    replayable : bool
        Run the trial as [`record`][chainsearch.search.record] does, so that a bag of it replays to
        the same decisions: the searcher draws from a stream of its own (an int drawn from the
        trial's), computes the floor it has seen from the map and the camera model, and sees each
        frame as a ROS 2 message carries it (needs the ``ros`` extra). Off, the searcher shares the
        trial's stream and is given the floor the world's camera saw (the experiments' trials).
    on_frame : callable, optional
        Called as ``on_frame(time_s, grid, pose, detections, decision)`` after each frame, with
        the frame as the searcher saw it (what ``record`` writes).
    **more_options
        More options by name, on top of ``options``: any field of the method's options
        (``ChainGraphOptions.names()`` for the paper's method); any other name is refused.

    Returns
    -------
    TrialResult
        Whether the target was found, the simulated time, floor area seen, path, replans and
        compute by phase.

    Raises
    ------
    OptionError
        For an unknown method, an option the method does not read or a bad option value (the
        message lists the method's options), a bad target, time limit, speed, radius, noise,
        backend or seed.
    WorldError
        For a start pose that is not free.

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
    chainsearch.exceptions.OptionError: option horizon_s: not an option of method 'chain-graph', which reads ...
    """
    setup = trial_setup(house, target=target, start=start, method=method, params=params, seed=seed,
                        time_limit=time_limit, robot_radius=robot_radius, linear_speed=linear_speed,
                        angular_speed=angular_speed, odometry_noise=odometry_noise, backend=backend,
                        options=options, replayable=replayable, **more_options)
    return run_setup(setup, on_look=on_look, on_frame=on_frame)


def run_setup(setup: TrialSetup, *, on_look: Callable | None = None, on_frame: Callable | None = None) -> TrialResult:
    """Run a trial set up by `trial_setup` and say what it did (``run_trial`` is the two).

    Parameters
    ----------
    setup : TrialSetup
        The trial.
    on_look, on_frame : callable, optional
        As for [`run_trial`][chainsearch.search.run_trial].

    Returns
    -------
    TrialResult
        What the trial did.
    """
    house, searcher, robot, target = setup.house, setup.searcher, setup.robot, setup.target
    frames = 0
    store = None
    if setup.replayable:
        from chainsearch.maps.ros import typestore

        store = typestore()

    def update(grid, pose, detections, time_s, floor):
        nonlocal frames
        if store is not None:  # the frame as a bag holds it, which is what a replay sees
            grid, pose, time_s = as_recorded(grid, pose, time_s, store)
            floor = None
        decision = searcher.update(grid, pose, detections, time_s=time_s, floor=floor)
        frames += 1
        if on_frame is not None:
            on_frame(time_s, grid, pose, detections, decision)
        return decision

    t0 = _time.perf_counter()
    run = simulate(house, searcher, robot, world=setup.world, seed=setup.rng, on_look=on_look, update=update,
                   own_floor=setup.replayable)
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
        time_s = setup.time_limit
    else:
        time_s = min(robot.time_s, setup.time_limit)
    return TrialResult(
        method=setup.method,
        target=target,
        start=tuple(setup.start),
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
        backend=setup.world.backend,
        stopped=stopped,
        frames=frames,
    )
