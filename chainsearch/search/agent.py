"""The search: sense, map, model, value, plan, move, until the target is reported.

Every method runs through :func:`run_trial` in the same simulation (lidar mapping, the logical
camera, the paper's motion time). A sighting of the target is reported once two more frames from
the same pose name it, with one miss among them allowed (:func:`confirmed`): a false report takes
three of the camera's 1% false positives within four frames (three in a million per look, against
one in ten thousand with a single confirming frame, which misreported 3 of 600 experiment
trials), and a target in view is confirmed 99.3% of the time; a
trial succeeds only if the target is truly in view when it is reported, and ends unsuccessfully
at the time limit.
"""

from __future__ import annotations

import math
import time as _time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import networkx as nx
import numpy as np

from chainsearch import aco
from chainsearch._utils import check_number, check_random_state, check_registration
from chainsearch.exceptions import MapError, OptionError, WorldError
from chainsearch.inference.sampling import sample
from chainsearch.learning.search_parameters import SearchParameters
from chainsearch.maps.nodemap import build_node_map
from chainsearch.maps.views import HEADINGS, heading_index, viewpoint_id, viewpoints
from chainsearch.search.model import detection_evidence, environment_model
from chainsearch.search.value import NOVELTY_UNKNOWN, view_novelty, viewpoint_values
from chainsearch.world.geometry import BACKENDS
from chainsearch.world.robot import Robot
from chainsearch.world.sensors import Camera, Lidar, empty_grid, seen_floor, true_grid
from chainsearch.world.poses import clear_of_floor_objects, is_free, sample_free_pose

__all__ = ["TrialResult", "run_trial", "methods", "register_method", "default_parameters"]

_METHODS: dict[str, Callable] = {}
_METHOD_OPTIONS: dict[str, tuple[str, ...]] = {}

#: Frames after a sighting of the target that must name it too before the robot reports it ...
CONFIRM_FRAMES = 2
#: ... of which at most this many may miss it (see :func:`confirmed`).
CONFIRM_MISSES = 1


#: The turn between neighbouring viewpoints of a node (45 degrees).
HEADING_STEP = 2 * math.pi / HEADINGS


def confirmed(named: Callable[[], bool], *, frames: int = CONFIRM_FRAMES, misses: int = CONFIRM_MISSES) -> bool:
    """Whether a sighting of the target is confirmed: ``named()`` takes one more frame from the
    same pose and says whether it names the target; frames are taken until ``frames`` of them do
    (confirmed) or more than ``misses`` do not (not confirmed).

    With the camera's 5% misses a target in view is confirmed 99.3% of the time (two frames in a
    row: 90%), and with its 1% false positives a false sighting 0.03% of the time.

    >>> frames = iter([True, False, True])
    >>> confirmed(lambda: next(frames))
    True
    >>> frames = iter([False, True, False])
    >>> confirmed(lambda: next(frames))
    False
    """
    hit = miss = 0
    while hit < frames and miss <= misses:
        if named():
            hit += 1
        else:
            miss += 1
    return hit >= frames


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


@dataclass
class TrialResult:
    """What one search trial did (:func:`run_trial` returns one).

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


class _BoxedIn(Exception):
    """The robot's own map yields no node map around it: the trial cannot go on."""


class _Sim:
    """The simulated robot in a house: sensing, moving, reporting, the clock."""

    def __init__(self, house, target, start, seed, time_limit, robot_radius, linear_speed, angular_speed, odometry_noise,
                 backend=None):
        self.house, self.target, self.time_limit = house, target, time_limit
        self.rng = check_random_state(seed)
        self.world = house.world_for(backend)
        self.lidar, self.camera = Lidar(), Camera()
        self.grid = empty_grid(house)
        self.seen = np.zeros(self.grid.shape, dtype=bool)
        self.robot = Robot(start, linear_speed=linear_speed, angular_speed=angular_speed,
                           odometry_noise=odometry_noise, seed=self.rng)
        self.robot_radius = robot_radius
        self.vocab = sorted(house.categories)
        self.observations: list[tuple[tuple[float, float, float], frozenset]] = []
        self.done = False
        self.found = False
        self.reported = False
        self.replans = 0
        self.compute = 0.0  # seconds spent modelling and planning
        self.timings: dict[str, float] = {}  # the same, by phase of the replan
        self.last_node_map = None
        self.on_look = None
        self.stopped = ""  # why the trial ended early, if it did

    def lap(self, phase: str, since: float) -> float:
        """Charge the time since ``since`` to ``phase``; returns now."""
        now = _time.perf_counter()
        self.timings[phase] = self.timings.get(phase, 0.0) + now - since
        return now

    @property
    def over(self) -> bool:
        return self.done or self.robot.time_s >= self.time_limit

    def look(self) -> frozenset:
        """Scan, look, and report the target if a frame names it and more frames confirm it
        (:func:`confirmed`)."""
        pose = self.robot.pose
        self.lidar.update(self.grid, pose, self.lidar.scan(self.world, pose))
        seen_floor(self.world, pose, self.camera, self.grid, self.seen)
        det = self.camera.detect(self.world, pose, seed=self.rng, categories=self.vocab)
        self.observations.append((pose, det.categories))
        if self.on_look is not None:
            self.on_look(self, det)
        if self.target in det.categories and not self.done:
            frames = [det]

            def named() -> bool:
                frames.append(self.camera.detect(self.world, pose, seed=self.rng, categories=self.vocab))
                return self.target in frames[-1].categories

            if confirmed(named):
                self.done = self.reported = True
                self.found = any(self.target in f.visible_categories for f in frames)
        return det.categories

    def node_map(self):
        """The node map of the robot's map, cut to the robot's part, and the node nearest it."""
        try:
            nm = build_node_map(self.grid, robot_radius=self.robot_radius, waypoint_spacing=1.5)
            return robot_component(nm, self.robot.pose[:2])
        except MapError as exc:
            raise _BoxedIn(str(exc)) from exc

    def drive(self, waypoints, yaw: float) -> None:
        """Drive through ``waypoints`` to face ``yaw``, with the odometry noise kept off obstacles."""
        self.robot.move(np.asarray(waypoints), yaw, is_free=lambda x, y: is_free(self.house, x, y, 0.15))

    def retrace(self, nm) -> bool:
        """Drive back along the robot's own track to the nearest place of it that lies nearer
        another part of the node map than the robot's part ``nm`` (their places are
        ``nm.graph["elsewhere"]``, see :func:`robot_component`); whether there was one.

        The way out of a pocket: the robot can end up in a small part of the node map (a gap it
        drove through closes as the map fills in, or odometry noise puts it behind furniture),
        and once the pocket has nothing left to see, no plan leads out. The track it came by is
        free, so it drives back along it.
        """
        elsewhere = nm.graph.get("elsewhere", np.zeros((0, 2)))
        if not len(elsewhere):
            return False
        mine = np.array([xy for _, xy in nm.nodes(data="xy")], dtype=float).reshape(-1, 2)
        here = self.robot.pose[:2]
        back: list[tuple[float, float]] = []
        for x, y, _ in reversed(self.robot.trajectory[:-1]):
            if (x, y) == (back[-1] if back else here):
                continue
            back.append((x, y))
            p = np.array([x, y])
            if ((elsewhere - p) ** 2).sum(1).min() < ((mine - p) ** 2).sum(1).min():
                break
        else:
            return False
        (x0, y0), (x1, y1) = (back[-2] if len(back) > 1 else here), back[-1]
        self.drive(back, math.atan2(y1 - y0, x1 - x0))
        return True

    def cross(self, nm, here, reach: float = 3.0) -> bool:
        """Drive from the robot's part ``nm`` to the nearest place of another part (see
        :func:`robot_component`) that a node of it sees within ``reach`` metres along a straight
        line of free cells of the robot's map; whether there was one.

        A doorway the lidar saw through only from one side can leave the space beyond it a part
        of its own, joined to the robot's part by free cells too narrow for the node map's
        inflated obstacles. The straight line is the way through.
        """
        elsewhere = nm.graph.get("elsewhere", np.zeros((0, 2)))
        if not len(elsewhere):
            return False
        names = list(nm.nodes)
        mine = np.array([nm.nodes[n]["xy"] for n in names], dtype=float).reshape(-1, 2)
        d = np.sqrt(((mine[:, None, :] - elsewhere[None]) ** 2).sum(-1))  # (mine, elsewhere)
        free = self.grid.free()
        for k in np.argsort(d, axis=None, kind="stable"):
            i, j = np.unravel_index(k, d.shape)
            if d[i, j] > reach:
                break
            steps = max(2, int(math.ceil(d[i, j] / self.grid.resolution)) + 1)
            if not self.grid.segment_in(free, mine[i], elsewhere[j], steps):
                continue
            x0, y0 = mine[i]
            x1, y1 = elsewhere[j]
            yaw = math.atan2(y1 - y0, x1 - x0)
            self.go(nm, here, names[i], yaw)
            self.drive([(float(x1), float(y1))], yaw)
            return True
        return False

    def wander(self, nm, here, min_gap: float = 0.5) -> bool:
        """Drive to the node of the robot's part ``nm`` farthest from every place a look was taken
        from, if one lies more than ``min_gap`` metres from all of them; whether there was one.

        The way on when nothing is worth a move and there is no pocket to leave: a doorway the
        lidar has mapped only as a thin wedge from one place leaves no node beyond it, and turning
        in place scans it from that place again. Looks from the other places of the part can open
        it.
        """
        nodes = [n for n in nm.nodes if n != here]
        if not nodes or not self.observations:
            return False
        looks = np.array([pose[:2] for pose, _ in self.observations], dtype=float)
        xy = np.array([nm.nodes[n]["xy"] for n in nodes], dtype=float)
        gap = np.sqrt(((xy[:, None, :] - looks[None]) ** 2).sum(-1).min(1))
        far = int(np.argmax(gap))
        if gap[far] <= min_gap:
            return False
        x0, y0 = nm.nodes[here]["xy"]
        self.go(nm, here, nodes[far], math.atan2(xy[far, 1] - y0, xy[far, 0] - x0))
        return True

    def go(self, nm, start_node, node, yaw) -> None:
        """Drive along the node map from ``start_node`` to ``node`` and turn to ``yaw``."""
        path = nx.shortest_path(nm, start_node, node, weight="length")
        pts = [nm.nodes[n]["xy"] for n in path[1:]] if len(path) > 1 else [nm.nodes[node]["xy"]]
        self.drive(pts, yaw)

    def area(self) -> float:
        return float(self.seen.sum()) * self.grid.resolution**2


def robot_component(nm: nx.Graph, xy) -> tuple[nx.Graph, object]:
    """The part of node map ``nm`` the robot at ``xy`` is in (in place), and the node nearest it.

    The places of the nodes cut off are kept as ``nm.graph["elsewhere"]`` ((k, 2) metres), the
    way out of a pocket (:meth:`_Sim.retrace`). The nodes keep their order in ``nm``. (``nm.subgraph(component).copy()`` would not: when the
    component is under half the graph, networkx copies it in the order of the component's set,
    which for string nodes changes with Python's hash seed, and so would a search's course.)

    >>> nm = nx.Graph([("c", "b"), ("x", "y"), ("y", "z"), ("z", "w"), ("w", "v")])
    >>> nx.set_node_attributes(nm, {n: (float(i), 0.0) for i, n in enumerate(nm)}, "xy")
    >>> part, near = robot_component(nm, (0.2, 0.0))
    >>> list(part), near, part.graph["elsewhere"][:, 0].tolist()
    (['c', 'b'], 'c', [2.0, 3.0, 4.0, 5.0, 6.0])
    """
    nodes = list(nm.nodes)
    pts = np.array([nm.nodes[n]["xy"] for n in nodes], dtype=float).reshape(-1, 2)
    near = nodes[int(np.argmin(((pts - np.asarray(xy, dtype=float)) ** 2).sum(1)))]
    keep = nx.node_connected_component(nm, near)
    cut = np.array([n not in keep for n in nodes], dtype=bool)
    nm.graph["elsewhere"] = pts[cut]
    if cut.any():
        nm.remove_nodes_from([n for n, c in zip(nodes, cut) if c])
    return nm, near


def _observed_viewpoints(sim: _Sim, vp) -> dict[str, frozenset]:
    """Each past look, attached to the viewpoint of the nearest node with the nearest heading."""
    nodes = list(dict.fromkeys(vp.nodes))
    xy = np.array([vp.node_map.nodes[n]["xy"] for n in nodes])
    out: dict[str, frozenset] = {}
    n_head = vp.per_node
    for pose, cats in sim.observations:
        d = ((xy - np.array(pose[:2])) ** 2).sum(1)
        i = int(np.argmin(d))
        if d[i] > 1.0:
            continue
        out[viewpoint_id(nodes[i], heading_index(pose[2], n=n_head))] = cats
    return out


#: Hysteresis between plans (option ``commit``, see :func:`keep_to_plan`): off, as measured.
DEFAULT_COMMIT = 0.0

#: The link potential's exponent (option ``strength``): the counted potential as it is. Held-out
#: prediction prefers a weaker one but the experiments searched slower with it; the figures are in
#: docs/design-decisions.md ("Link strength by held-out prediction").
DEFAULT_STRENGTH = 1.0

#: The seconds a plan's left-off mass is charged beyond the plan's time (option ``leftover``).
DEFAULT_LEFTOVER = 0.0

#: Whether each replan's chains start from the last replan's final states (option ``persist``).
DEFAULT_PERSIST = False

#: Whether a robot with nothing worth a move and no pocket to leave crosses to another part of
#: the node map along free cells, or else drives to its part's place farthest from every look,
#: before it turns in place (option ``wander``; :meth:`_Sim.cross`, :meth:`_Sim.wander`); what it
#: changed is in docs/design-decisions.md.
DEFAULT_WANDER = True


#: What the novelty's rays make of cells the robot's map does not know (option ``unknown``, see
#: :func:`~chainsearch.search.value.view_novelty`): an obstacle. Counted as unseen floor, the
#: unknown inside furniture and past gaps in the lidar's walls kept looks toward them valuable
#: however often they were taken (docs/design-decisions.md).
DEFAULT_UNKNOWN = "block"

#: Whether, once no look would add :data:`RECOUNT_BELOW` of its view under the ``unknown`` rule,
#: the novelty counts unknown cells as unseen floor (option ``recount``; ``recount_below`` of
#: :func:`~chainsearch.search.value.view_novelty`): the camera, above the lidar, may see floor
#: the lidar never mapped (behind a bed). It changes only searches that have seen all they can.
DEFAULT_RECOUNT = True
RECOUNT_BELOW = 0.01


def keep_to_plan(rest, new, values, times, *, commit: float, objective: str = "expected-time") -> np.ndarray:
    """Hysteresis between plans: the last plan's ``rest`` (from the robot's viewpoint on) unless
    the ``new`` plan, over as many moves, scores more than ``1 + commit`` times as well under the
    new ``values``; ``commit = 0`` always takes the new plan.

    Without it the robot dithers: sampling noise and each look's news reorder similar viewpoints,
    and successive plans send it back and forth between rooms.

    >>> times = np.array([[0, 1, 1], [1, 0, 1], [1, 1, 0]], float)
    >>> keep_to_plan([0, 1], np.array([0, 2]), [0.0, 1.0, 1.2], times, commit=0.5, objective="ratio").tolist()
    [0, 1]
    >>> keep_to_plan([0, 1], np.array([0, 2]), [0.0, 1.0, 2.0], times, commit=0.5, objective="ratio").tolist()
    [0, 2]
    """
    new = np.asarray(new)
    if commit <= 0 or len(rest) < 2 or len(new) < 2 or rest[0] != new[0]:
        return new
    q_rest = aco.path_quality(rest, values, times, objective=objective)
    q_new = aco.path_quality(new[: len(rest)], values, times, objective=objective)
    return np.asarray(rest, dtype=new.dtype) if q_rest * (1 + commit) >= q_new else new


def _model_based(sim: _Sim, opts: dict, *, use_mi: bool, use_aco: bool) -> None:
    params: SearchParameters = opts["params"]
    if sim.target not in params.categories:
        raise OptionError(f"target {sim.target!r} is not a category of the parameters")
    # each look enters as the likelihood of what it saw (the same posterior as E/O variables
    # with evidence on O, some 80 fewer variables per look); option ``evidence="variables"``
    # builds the E/O form instead
    evidence = opts.get("evidence", "likelihood")
    if evidence not in ("likelihood", "variables"):
        raise OptionError(f'option evidence: expected "likelihood" or "variables", got {evidence!r}')
    as_variables = evidence == "variables"
    unknown = opts.get("unknown", DEFAULT_UNKNOWN)
    if unknown not in NOVELTY_UNKNOWN:
        raise OptionError(f"option unknown: expected one of {NOVELTY_UNKNOWN}, got {unknown!r}")
    persist = opts.get("persist", DEFAULT_PERSIST)
    wander = opts.get("wander", DEFAULT_WANDER)
    recount = opts.get("recount", DEFAULT_RECOUNT)
    for name, setting in (("persist", persist), ("wander", wander), ("recount", recount)):
        if not isinstance(setting, (bool, np.bool_)):
            raise OptionError(f"option {name}: expected True or False, got {setting!r}")
    cam = sim.camera
    near = cam.height / math.tan(-cam.vertical[0]) if cam.vertical[0] < 0 else 0.0
    sim.look()
    plan_ids: list[str] = []  # the rest of the last plan, by viewpoint id
    last = None  # with ``persist``, the last replan's sample
    while not sim.over:
        t0 = t = _time.perf_counter()
        nm, here = sim.node_map()
        vp = viewpoints(nm, n=HEADINGS)
        links = vp.links(opts.get("links", "aligned"))
        obs = _observed_viewpoints(sim, vp)
        t = sim.lap("map", t)
        g = environment_model(vp.ids, links, params, target=sim.target,
                              observed=list(obs) if as_variables else (),
                              detections=None if as_variables else obs,
                              pairwise=opts.get("pairwise", "ratio"),
                              strength=opts.get("strength", DEFAULT_STRENGTH))
        ev = detection_evidence(obs, params.categories) if as_variables else {}
        t = sim.lap("model", t)
        # with ``persist``, the chains go on from the last replan's final states (by variable
        # name: the viewpoints that are still there keep their rooms)
        r = sample(g, ev, sampler=opts.get("sampler", "suwa-todo"), n_samples=opts.get("n_samples", 60),
                   n_chains=opts.get("chains", 2), burn_in=opts.get("burn_in", 20), seed=sim.rng,
                   initial=last.last_states() if last is not None else None)
        last = r if persist else None
        t = sim.lap("inference", t)
        value, _, _ = viewpoint_values(r, vp.ids, links, params, sim.target, observed=list(obs), mutual_information=use_mi)
        if opts.get("novelty", True):
            # what a look would add: the share of its view no look has covered yet
            # (with ``recount``, once every known cell in reach has been seen, the unknown counts
            # as floor: the camera may see what the lidar did not, behind a bed)
            value = value * view_novelty(vp.poses, sim.grid, sim.seen, fov=cam.fov, range_m=cam.range_m, near=near,
                                         unknown=unknown, recount_below=RECOUNT_BELOW if recount else 0.0)
        times = vp.travel_times(linear_speed=sim.robot.linear_speed, angular_speed=sim.robot.angular_speed)
        start = vp.index[viewpoint_id(here, heading_index(sim.robot.pose[2], n=vp.per_node))]
        # from the robot's own viewpoint every move costs at least a little
        value[start] = 0.0
        t = sim.lap("value", t)
        if use_aco:
            k_nb = min(opts.get("candidates", 16), len(value) - 1)
            # the planner's moves: the quickest viewpoints, and every valuable one from the start
            nb = list(aco.nearest_neighbours(times, k_nb))
            nb[start] = np.flatnonzero((value > 0) & (np.arange(len(value)) != start))
            # the last plan's rest competes with the new plans, so the robot keeps to its course
            # unless the new posterior offers a better one
            warm = None
            if opts.get("warm_start", False) and plan_ids and plan_ids[0] == vp.ids[start]:
                warm = [vp.index[v] for v in plan_ids if v in vp.index]
            objective = opts.get("objective", "expected-time")
            plan = aco.plan_search_path(value, times, start=start, neighbours=nb,
                                        max_steps=min(opts.get("horizon", 12), len(value) - 1),
                                        seed=sim.rng, iterations=opts.get("aco_iterations", 40),
                                        objective=objective, warm_start=warm,
                                        # the planner's beam seed and re-routing: off unless asked
                                        # for (why: docs/design-decisions.md, "Ant colony")
                                        beam=opts.get("aco_beam", 0), reroute=opts.get("aco_reroute", 0),
                                        polish=opts.get("aco_polish", 0), regrow=opts.get("aco_regrow", 0),
                                        relocate=opts.get("aco_relocate", False),
                                        leftover_time=opts.get("leftover", DEFAULT_LEFTOVER))
            path = plan.path
            commit = opts.get("commit", DEFAULT_COMMIT)
            if commit > 0 and plan_ids and plan_ids[0] == vp.ids[start]:
                rest = []  # the last plan's rest, as far as its viewpoints still exist
                for v in plan_ids:
                    if v not in vp.index:
                        break
                    rest.append(vp.index[v])
                path = keep_to_plan(rest, path, value, times, commit=commit, objective=objective)
            nxt = int(path[1]) if len(path) > 1 else start
            plan_ids = [vp.ids[i] for i in path[1:]]
        else:
            with np.errstate(divide="ignore", invalid="ignore"):
                score = np.where(times[start] > 0, value / times[start], 0.0)
            score[start] = -1
            nxt = int(np.argmax(score))
        sim.lap("plan", t)
        sim.compute += _time.perf_counter() - t0
        sim.replans += 1
        if nxt == start or value.max() <= 0:
            # nothing worth a move here: out of a pocket by the way the robot came, if it is
            # in one, else across free cells to another part, else to the part's place farthest
            # from every look (option ``wander``), else turn to the next heading
            if not sim.retrace(nm) and not (wander and (sim.cross(nm, here) or sim.wander(nm, here))):
                sim.robot.turn(sim.robot.pose[2] + HEADING_STEP)
        else:
            node, yaw = vp.nodes[nxt], vp.poses[nxt, 2]
            sim.go(nm, here, node, yaw)
        sim.last_node_map = nm
        sim.look()


def _coverage(sim: _Sim, opts: dict) -> None:
    """Frontier exploration with 360-degree looks (after Yamauchi, and Shubina & Tsotsos)."""
    visited: set[str] = set()
    while not sim.over:
        for _ in range(HEADINGS):
            sim.look()
            if sim.over:
                return
            sim.robot.turn(sim.robot.pose[2] + HEADING_STEP)
        t0 = _time.perf_counter()
        nm, here = sim.node_map()
        visited.add(here)
        dist = nx.single_source_dijkstra_path_length(nm, here, weight="length")
        frontier = [n for n, f in nm.nodes(data="frontier") if f and n not in visited]
        pool = frontier or [n for n in nm.nodes if n not in visited]
        sim.compute += _time.perf_counter() - t0
        sim.replans += 1
        if not pool:
            visited.clear()
            continue
        goal = min(pool, key=lambda n: (dist.get(n, np.inf), n))
        x0, y0 = nm.nodes[here]["xy"]
        x1, y1 = nm.nodes[goal]["xy"]
        sim.go(nm, here, goal, math.atan2(y1 - y0, x1 - x0))
        sim.last_node_map = nm
        visited.add(goal)


def _random(sim: _Sim, opts: dict) -> None:
    """Random turn-left / turn-right / forward actions, looking after each (the paper's baseline)."""
    step = opts.get("step", 0.5)
    sim.look()
    while not sim.over:
        a = int(sim.rng.integers(3))
        x, y, yaw = sim.robot.pose
        if a == 2:
            nx_, ny_ = x + step * math.cos(yaw), y + step * math.sin(yaw)
            if is_free(sim.house, nx_, ny_, 0.2):
                sim.robot.move([(nx_, ny_)], yaw)
            else:
                sim.robot.turn(yaw + HEADING_STEP)
        else:
            sim.robot.turn(yaw + (HEADING_STEP if a == 0 else -HEADING_STEP))
        sim.look()


def _oracle(sim: _Sim, opts: dict) -> None:
    """Knows the house: the quickest way to a pose that sees the target (a lower bound).

    Candidate places are the nodes of the true map's node map and the free points of a 0.25 m
    lattice within 3 m that the robot reaches in a straight line (the place it stands on
    included); at each, the headings that see a target object (facing it, turned just enough to
    bring it to either edge of the view, or not turned at all). The quickest candidate under the
    robot's time model wins. If the noisy move lost the object, the robot faces it from where it
    really is; if it is hidden from there too, the next quickest candidate is tried.
    """
    truth = Camera(false_negative=0.0, false_positive=0.0)
    sim.look()
    if sim.over:
        return
    targets = sim.house.objects_of(sim.target)
    if not targets:
        sim.robot.time_s = sim.time_limit
        return
    grid = true_grid(sim.house, sim.grid)
    nm = build_node_map(grid, robot_radius=sim.robot_radius, waypoint_spacing=0.75)
    nodes = list(nm.nodes)
    xy = np.array([nm.nodes[n]["xy"] for n in nodes])
    from skimage.morphology import isotropic_dilation

    blocked = isotropic_dilation(grid.data != 0, radius=sim.robot_radius / grid.resolution)

    def facing(p, o):
        return math.atan2(o.y - p[1], o.x - p[0])

    def sees(pose):
        return sim.target in truth.detect(sim.world, pose, seed=0).visible_categories

    def reachable(a, b) -> bool:
        n = max(2, int(math.hypot(b[0] - a[0], b[1] - a[1]) / (grid.resolution / 2)) + 1)
        pts = np.linspace(a, b, n)
        rc = grid.world_to_cell(pts)
        ok = grid.contains(rc)
        return bool(ok.all() and not blocked[rc[:, 0], rc[:, 1]].any())

    def seeing(places):
        # per place, the headings that see a target: facing it, turned to either edge of the
        # field of view (the least turn that brings it in), and the robot's own heading
        out = []
        edge = 0.45 * truth.fov
        for p in places:
            for o in targets:
                if math.hypot(o.x - p[0], o.y - p[1]) > truth.range_m + 0.5:
                    continue
                f = facing(p, o)
                for yaw in (f, f - edge, f + edge, sim.robot.pose[2]):
                    if sees((*p, yaw)):
                        out.append((tuple(p), yaw))
        return out

    node_cand = [(n, yaw) for n, p in zip(nodes, xy) for (_, yaw) in seeing([p])]
    tried: set = set()
    while not sim.over:
        here_xy = np.array(sim.robot.pose[:2])
        here = nodes[int(np.argmin(((xy - here_xy) ** 2).sum(1)))]
        _, routes = nx.single_source_dijkstra(nm, here, weight="length")
        options = []  # (seconds, waypoints, yaw, key)
        for n, yaw in node_cand:
            if (n, yaw) in tried or n not in routes:
                continue
            pts = [nm.nodes[m]["xy"] for m in routes[n][1:]] or [nm.nodes[n]["xy"]]  # as sim.go drives
            options.append((sim.robot.move_time(pts, yaw)[0], pts, yaw, (n, yaw)))
        g = np.arange(-3.0, 3.0 + 1e-9, 0.25)
        lattice = [here_xy + (dx, dy) for dx in g for dy in g if dx * dx + dy * dy <= 9.0]
        lattice = [p for p in [here_xy, *lattice] if reachable(here_xy, p)]
        for p, yaw in seeing(lattice):
            key = ("direct", round(p[0], 3), round(p[1], 3), round(yaw, 3))
            if key not in tried:
                options.append((sim.robot.move_time([p], yaw)[0], [p], yaw, key))
        if not options:
            sim.robot.time_s = sim.time_limit
            return
        _, pts, yaw, key = min(options, key=lambda o: o[0])
        tried.add(key)
        sim.drive(pts, yaw)
        if not sees(sim.robot.pose):  # the noisy move lost it: face the nearest target
            aim = min(targets, key=lambda o: math.hypot(o.x - sim.robot.pose[0], o.y - sim.robot.pose[1]))
            sim.robot.turn(facing(sim.robot.pose, aim))
        for _ in range(20):  # a miss by the noisy camera: look again
            if not sees(sim.robot.pose):
                break
            sim.look()
            if sim.over:
                return
            sim.robot.time_s += 0.5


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


def _number(value, name: str, *, low: float = 0.0, strict: bool = True) -> float:
    """``value`` as a finite float above ``low`` (or at least, without ``strict``), else a WorldError."""
    return check_number(value, name, WorldError, low=low, strict=strict)


def check_time_limit(time_limit) -> float:
    """``time_limit`` (simulated seconds) as a finite positive float, else a :class:`WorldError`."""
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
        link potential's exponent, :data:`DEFAULT_STRENGTH` by default), ``persist`` (each
        replan's chains go on from the last one's final states), ``evidence`` (``"likelihood"``,
        the default: each look is one potential on its room; ``"variables"``: ``E``/``O``
        variables with the detections as evidence, the same posterior), ``horizon``,
        ``objective``, ``leftover`` (with ``"expected-time"``: the seconds a plan's left-off mass
        is charged beyond the plan's own time, :data:`DEFAULT_LEFTOVER`), ``commit``
        (hysteresis between plans, see :func:`keep_to_plan`), ``wander`` (with nothing worth a
        move, cross to another part of the node map or look from elsewhere in the robot's part
        before turning in place, :data:`DEFAULT_WANDER`), ``novelty`` (weigh each value by the
        share of its view no look has seen, on by default), ``unknown`` (what the novelty makes
        of cells the map does not know, :data:`DEFAULT_UNKNOWN`), ``recount`` (once no look would
        add anything, count the unknown cells as floor, :data:`DEFAULT_RECOUNT`),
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
    if method not in _METHODS:
        raise OptionError(f"method: expected one of {methods()}, got {method!r}")
    check_options(method, options)
    if not isinstance(target, str) or not target:
        raise WorldError(f"target: expected an object category (a non-empty str), got {target!r}")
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
    opts["params"] = params if params is not None else default_parameters()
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
