"""The search methods, by name, and :func:`run_trial`, which runs one in the simulation.

Every method runs through :func:`run_trial` in the same simulation (lidar mapping, the logical
camera, the paper's motion time, the confirmation rule: :mod:`chainsearch.search.simulation`):
the paper's method and its ablations (:mod:`~chainsearch.search.model_based`) and the
baselines (:mod:`~chainsearch.search.baselines`).
"""

from __future__ import annotations

import math
import time as _time
from collections.abc import Callable, Sequence

from chainsearch._utils import check_random_state, check_registration
from chainsearch.exceptions import OptionError, WorldError
from chainsearch.learning.search_parameters import SearchParameters
from chainsearch.search.baselines import _coverage, _oracle, _random
from chainsearch.search.model_based import _model_based
from chainsearch.search.simulation import TrialResult, _BoxedIn, _Sim, _number, check_start, check_time_limit
from chainsearch.world.geometry import BACKENDS
from chainsearch.world.poses import sample_free_pose

__all__ = ["TrialResult", "run_trial", "methods", "register_method", "default_parameters"]


_METHODS: dict[str, Callable] = {}
_METHOD_OPTIONS: dict[str, tuple[str, ...]] = {}


def register_method(name: str, fn: Callable, *, options: Sequence[str] = (), overwrite: bool = False) -> None:
    """Register a search method: ``fn(sim, options)`` drives ``sim`` until it ends.

    Like :func:`chainsearch.register_sampler`, a name is registered once unless ``overwrite``.

    Parameters
    ----------
    name : str
        The name :func:`run_trial` and the experiments will know it by.
    fn : callable
        ``fn(sim, options)``: drives the simulated robot until it reports or time runs out.
    options : sequence of str
        The method's own options, which :func:`run_trial` then accepts for it on top of
        :data:`OPTIONS`.
    overwrite : bool
        Replace a method already registered under ``name``.

    Raises
    ------
    OptionError
        If ``name`` is taken and ``overwrite`` is False, ``name`` is not a non-empty string, or
        ``fn`` is not callable.

    Examples
    --------
    The built-in methods are registered this way, each once:

    >>> from chainsearch.search import methods, register_method
    >>> methods()
    ['chain-graph', 'probability-only', 'greedy', 'coverage', 'random', 'oracle']
    >>> register_method("coverage", print)
    Traceback (most recent call last):
    ...
    chainsearch.exceptions.OptionError: method 'coverage' is already registered; pass overwrite=True to replace it
    """
    check_registration(_METHODS, name, fn, what="method", overwrite=overwrite)
    _METHODS[name] = fn
    _METHOD_OPTIONS[name] = tuple(options)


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


register_method("chain-graph", lambda sim, o: _model_based(sim, o, use_mi=True, use_aco=True))
register_method("probability-only", lambda sim, o: _model_based(sim, o, use_mi=False, use_aco=True))
register_method("greedy", lambda sim, o: _model_based(sim, o, use_mi=True, use_aco=False))
register_method("coverage", _coverage)
register_method("random", _random)
register_method("oracle", _oracle)


#: The method options :func:`run_trial` knows (each method reads the ones it uses).
OPTIONS = ("aco_beam", "aco_iterations", "aco_polish", "aco_regrow", "aco_relocate", "aco_reroute", "burn_in",
           "candidates", "chains", "commit", "evidence", "horizon", "leftover", "links", "n_samples", "novelty",
           "objective", "pairwise", "persist", "recount", "sampler", "step", "strength", "unknown", "wander",
           "warm_start")


def check_options(method: str, names) -> None:
    """Raise :class:`OptionError` naming the first of ``names`` that is not an option of
    ``method`` (:data:`OPTIONS`, and those it was registered with)."""
    known = OPTIONS + _METHOD_OPTIONS.get(method, ())
    unknown_names = sorted(set(names) - set(known))
    if unknown_names:
        raise OptionError(f"option {unknown_names[0]}: not an option of run_trial; expected one of {known}")


#: The methods that model the house with the parameters: their target must be one of its categories.
MODEL_BASED = ("chain-graph", "probability-only", "greedy")


def check_trial(house, *, target: str, method: str, start=None, params: SearchParameters | None = None,
                clearance: float = 0.15) -> SearchParameters:
    """Check a trial's method, target, parameters and (when given) start, before anything runs.

    :func:`run_trial` calls it first; the command line calls it before it prints anything.

    Parameters
    ----------
    house : House
        The house to search.
    target : str
        The object category to find.
    method : str
        One of :func:`methods`.
    start : (x, y, yaw), optional
        A start pose to check (free, inside a room).
    params : SearchParameters, optional
        The model's parameters (default: the shipped ones).
    clearance : float
        Metres a start must keep from walls and furniture.

    Returns
    -------
    SearchParameters
        ``params``, or the shipped ones.

    Raises
    ------
    OptionError
        For an unknown method, or a target that is not a category of the parameters (for the
        methods that model the house, :data:`MODEL_BASED`).
    WorldError
        For a target that is not a non-empty string, or a start that is not free.

    Examples
    --------
    >>> import chainsearch as cs
    >>> from chainsearch.search.agent import check_trial
    >>> house = cs.datasets.house("eval-s1-00")
    >>> check_trial(house, target="unicorn", method="chain-graph")
    Traceback (most recent call last):
    ...
    chainsearch.exceptions.OptionError: target 'unicorn' is not a category of the parameters (40 categories, e.g. 'alarm clock', 'bathtub', 'bed')
    """
    if method not in _METHODS:
        raise OptionError(f"method: expected one of {methods()}, got {method!r}")
    if not isinstance(target, str) or not target:
        raise WorldError(f"target: expected an object category (a non-empty str), got {target!r}")
    params = params if params is not None else default_parameters()
    if method in MODEL_BASED and target not in params.categories:
        shown = ", ".join(repr(c) for c in params.categories[:3])
        raise OptionError(f"target {target!r} is not a category of the parameters "
                          f"({len(params.categories)} categories, e.g. {shown})")
    if start is not None:
        check_start(house, start, clearance=clearance)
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
    **options,
) -> TrialResult:
    """Search ``house`` for ``target`` with ``method``; see :func:`methods` for the names.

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
        One of :func:`methods`.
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
        Called as ``on_look(sim, detection)`` after every camera frame (for progress lines).
    **options
        Method options: ``sampler``, ``n_samples``, ``chains`` (2), ``links``, ``pairwise``, ``strength`` (the
        link potential's exponent, :data:`~chainsearch.search.model_based.DEFAULT_STRENGTH` by default), ``persist`` (each
        replan's chains go on from the last one's final states), ``evidence`` (``"likelihood"``,
        the default: each look is one potential on its room; ``"variables"``: ``E``/``O``
        variables with the detections as evidence, the same posterior), ``horizon``,
        ``objective``, ``leftover`` (with ``"expected-time"``: the seconds a plan's left-off mass
        is charged beyond the plan's own time, :data:`~chainsearch.search.model_based.DEFAULT_LEFTOVER`), ``commit``
        (hysteresis between plans, see :func:`keep_to_plan`), ``wander`` (with nothing worth a
        move, cross to another part of the node map or look from elsewhere in the robot's part
        before turning in place, :data:`~chainsearch.search.model_based.DEFAULT_WANDER`), ``novelty`` (weigh each value by the
        share of its view no look has seen, on by default), ``unknown`` (what the novelty makes
        of cells the map does not know, :data:`~chainsearch.search.model_based.DEFAULT_UNKNOWN`), ``recount`` (once no look would
        add anything, count the unknown cells as floor, :data:`~chainsearch.search.model_based.DEFAULT_RECOUNT`),
        ``aco_iterations``, and ``aco_beam``, ``aco_reroute``, ``aco_polish``, ``aco_regrow``,
        ``aco_relocate`` (the planner's settings of the same names; 0 or off by default),
        ``burn_in`` (the sampler's, 20), ``candidates`` (the moves a plan considers from each
        viewpoint, 16), ``warm_start`` (each plan starts from the last one's rest), and for
        ``"random"``, ``step`` (metres per forward move, 0.5). :data:`OPTIONS` lists them; any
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
    chainsearch.exceptions.OptionError: option horizon_s: not an option of run_trial; expected one of (...)
    """
    params = check_trial(house, target=target, method=method, params=params)
    check_options(method, options)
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
    start = check_start(house, start, clearance=min(robot_radius, 0.15))
    sim = _Sim(house, target, start, rng, time_limit, robot_radius, linear_speed,
               angular_speed, odometry_noise, backend)
    sim.on_look = on_look
    opts = dict(options)
    opts["params"] = params
    t0 = _time.perf_counter()
    try:
        _METHODS[method](sim, opts)
    except _BoxedIn as exc:
        # the robot's own map left it no node map (boxed in by odometry noise): the trial fails,
        # and says why; any other error is the caller's and propagates
        sim.stopped = f"boxed in: {exc}"
    wall = _time.perf_counter() - t0
    return TrialResult(
        method=method,
        target=target,
        start=tuple(start),
        found=sim.found,
        reported=sim.reported,
        time_s=float(min(sim.robot.time_s, time_limit) if not sim.found else sim.robot.time_s),
        area_m2=float(sim.area()),
        path_length_m=float(sim.robot.path_length_m),
        path=list(sim.robot.trajectory),
        replans=sim.replans,
        compute_s=sim.compute if sim.compute else wall,
        timings=dict(sim.timings),
        detections=list(sim.observations),
        grid=sim.grid,
        node_map=sim.last_node_map,
        backend=sim.world.backend,
        stopped=sim.stopped or ("reported" if sim.reported else "time limit" if sim.robot.time_s >= time_limit
                                else "exhausted"),
    )
