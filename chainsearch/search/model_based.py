"""The paper's method and its two ablations as searchers: map, model, sample, value, plan.

After each look, [`ChainGraphSearcher`][chainsearch.search.ChainGraphSearcher] builds the node map of the robot's
map and its
viewpoints, the chain graph over them with every look as evidence, samples its rooms, values each
viewpoint (the target's probability plus the mean mutual information, weighed by the share of its
view no look has seen) and plans a path of looks with the ant colony; it drives to the first.
"""

from __future__ import annotations

import math
import time as _time

import numpy as np

from chainsearch import aco
from chainsearch.exceptions import ChainsearchError, MapError, OptionError
from chainsearch.inference.sampling import sample
from chainsearch.maps.nodemap import build_node_map
from chainsearch.maps.views import HEADINGS, heading_index, viewpoint_id, viewpoints
from chainsearch.search.incremental import IncrementalModel
from chainsearch.search.model import compiled_environment, detection_evidence, environment_model
from chainsearch.search.moves import cross, nearest_part, retrace, robot_component, route, wander
from chainsearch.search.options import SearchOptions
from chainsearch.search.decision import Decision, _leg
from chainsearch.search.searcher import Searcher, register_method, searcher_docstring
from chainsearch.search.value import view_novelty, viewpoint_values

__all__ = ["ChainGraphSearcher", "ProbabilityOnlySearcher", "GreedySearcher", "keep_to_plan", "region_box", "HEADING_STEP", "DEFAULT_COMMIT", "DEFAULT_STRENGTH", "DEFAULT_LEFTOVER", "DEFAULT_PERSIST", "DEFAULT_WANDER",
           "DEFAULT_UNKNOWN", "DEFAULT_RECOUNT", "RECOUNT_BELOW"]


#: Hysteresis between plans (option ``commit``, see `keep_to_plan`): off, as measured.
DEFAULT_COMMIT = SearchOptions.commit


#: The link potential's exponent (option ``strength``): the counted potential as it is. Held-out
#: prediction prefers a weaker one but the experiments searched slower with it; the figures are in
#: docs/design-decisions.md ("Link strength by held-out prediction").
DEFAULT_STRENGTH = SearchOptions.strength


#: The seconds a plan's left-off mass is charged beyond the plan's time (option ``leftover``).
DEFAULT_LEFTOVER = SearchOptions.leftover


#: Whether each replan's chains start from the last replan's final states (option ``persist``).
DEFAULT_PERSIST = SearchOptions.persist


#: Whether a robot with nothing worth a move and no pocket to leave crosses to another part of
#: the node map along free cells, or else drives to its part's place farthest from every look,
#: before it turns in place (option ``wander``; `cross`, `wander`); what it
#: changed is in docs/design-decisions.md.
DEFAULT_WANDER = SearchOptions.wander


#: What the novelty's rays make of cells the robot's map does not know (option ``unknown``, see
#: `view_novelty`): an obstacle. Counted as unseen floor, the
#: unknown inside furniture and past gaps in the lidar's walls kept looks toward them valuable
#: however often they were taken (docs/design-decisions.md).
DEFAULT_UNKNOWN = SearchOptions.unknown


#: Whether, once no look would add `RECOUNT_BELOW` of its view under the ``unknown`` rule,
#: the novelty counts unknown cells as unseen floor (option ``recount``; ``recount_below`` of
#: `view_novelty`): the camera, above the lidar, may see floor
#: the lidar never mapped (behind a bed). It changes only searches that have seen all they can.
DEFAULT_RECOUNT = SearchOptions.recount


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




def load_link_potentials(path: str, params):
    """The learned link potentials of option ``link_potentials`` (empty: the shipped ones), over
    ``params``' rooms; an unreadable file or another set of rooms is an [`OptionError`][chainsearch.OptionError]."""
    from chainsearch._datasets import dataset_path
    from chainsearch.learning.link_potentials import LinkPotentials

    try:
        lp = LinkPotentials.load(path or dataset_path("params", "links.json"))
        return lp.for_rooms(params.rooms)
    except ChainsearchError as exc:
        raise OptionError(f"option link_potentials: {exc}") from None


def region_box(grid, pose, side: float) -> tuple[int, int, int, int] | None:
    """``(row, col, height, width)`` of the square of ``side`` metres centred on ``pose``, cut
    to the grid; None when that is the whole grid (option ``region``).

    >>> import numpy as np
    >>> import chainsearch as cs
    >>> grid = cs.OccupancyGrid(np.zeros((400, 600), dtype=np.int8), 0.05)
    >>> region_box(grid, (2.0, 10.0, 0.0), 8.0), region_box(grid, (15.0, 10.0, 0.0), 40.0)
    ((120, 0, 160, 120), None)
    """
    (r, c), = grid.world_to_cell([pose[:2]])
    half = int(math.ceil(side / 2 / grid.resolution))
    H, W = grid.shape
    r0, c0 = max(0, int(r) - half), max(0, int(c) - half)
    r1, c1 = min(H, int(r) + half), min(W, int(c) + half)
    if (r0, c0, r1, c1) == (0, 0, H, W):
        return None
    return r0, c0, r1 - r0, c1 - c0


#: The turn between neighbouring viewpoints of a node (45 degrees).
HEADING_STEP = 2 * math.pi / HEADINGS


@searcher_docstring
class ChainGraphSearcher(Searcher):
    """The paper's method (``"chain-graph"``): value each viewpoint with the chain graph's
    posterior and plan the looks with the ant colony.

    Made by ``Searcher(method="chain-graph", ...)``; the parameters are [`Searcher`][chainsearch.search.Searcher]'s.
    With
    nothing worth a move it backs out of a pocket along its track, crosses to another part of
    the node map, looks from its part's place farthest from every look (option ``wander``), or
    turns to the next heading; after a full turn in place with nothing worth a move the search
    is ``"exhausted"``.

    Examples
    --------
    >>> import numpy as np
    >>> import chainsearch as cs
    >>> d = np.zeros((80, 120), dtype=np.int8)
    >>> d[[0, -1], :] = d[:, [0, -1]] = 100
    >>> s = cs.search.Searcher(target="mug", method="chain-graph", seed=0)
    >>> type(s).__name__, s.update(cs.OccupancyGrid(d, 0.05), (1.0, 2.0, 0.0), set(), time_s=0.0).reason
    ('ChainGraphSearcher', 'plan')
    """

    model_based = True
    use_mi = True
    use_aco = True

    def _start(self) -> None:
        self._potentials = None
        if self.options.pairwise == "learned":
            self._potentials = load_link_potentials(self.options.link_potentials, self.params)
        cam = self.camera
        self._near = cam.height / math.tan(-cam.vertical[0]) if cam.vertical[0] < 0 else 0.0
        self._plan_ids: list[str] = []  # the rest of the last plan, by viewpoint id
        self._last_sample = None  # with ``persist``, the last replan's sample
        self._turns = 0  # turns in place in a row with nothing worth a move
        self._models: dict[bool, IncrementalModel] = {}  # option ``incremental``: by ``local``
        #: with option ``incremental``, the environment model of the last decision (its square's
        #: or the whole map's), an ``IncrementalModel``
        self.model: IncrementalModel | None = None

    def _observed(self, vp) -> dict[str, frozenset]:
        """Each look, attached to the viewpoint of the nearest node with the nearest heading."""
        nodes = list(dict.fromkeys(vp.nodes))
        xy = np.array([vp.node_map.nodes[n]["xy"] for n in nodes])
        out: dict[str, frozenset] = {}
        for pose, cats in self.looks:
            d = ((xy - np.array(pose[:2])) ** 2).sum(1)
            i = int(np.argmin(d))
            if d[i] > 1.0:
                continue
            out[viewpoint_id(nodes[i], heading_index(pose[2], n=vp.per_node))] = cats
        return out

    def decide(self, grid, pose) -> Decision:
        timings: dict[str, float] = {}
        if self.options.region > 0:
            # the square around the robot first (option ``region``); the whole map only if
            # nothing in it is worth a move
            box = region_box(grid, pose, self.options.region)
            if box is not None:
                r0, c0, h, w = box
                local = self._decide(grid.crop(r0, c0, h, w), self.seen[r0:r0 + h, c0:c0 + w], pose, timings,
                                     local=True)
                if local is not None:
                    return local
        return self._decide(grid, self.seen, pose, timings)

    def _decide(self, grid, seen, pose, timings, *, local: bool = False) -> Decision | None:
        """The decision on ``grid`` (the whole map, or with ``local`` the square of option
        ``region``, when it returns None for nothing worth a move there)."""
        o = self.options
        t = _time.perf_counter()
        try:
            nm = build_node_map(grid, robot_radius=self.robot.radius, waypoint_spacing=1.5, waypoints=o.waypoints)
        except MapError as exc:
            if local:
                return None
            # the robot's own map leaves it no node map (boxed in by odometry noise)
            return Decision("exhausted", None, (), f"boxed in: {exc}", timings=timings)
        nm, here = robot_component(nm, pose[:2])
        # option ``max_viewpoints``: the square's decision on the nodes nearest the robot only
        part = nearest_part(nm, here, o.max_viewpoints // HEADINGS) if local and o.max_viewpoints else nm
        vp = viewpoints(part, n=HEADINGS)
        links = vp.links(o.links)
        learned = dict(potentials=self._potentials, link_kinds=vp.link_kinds(grid, o.links)) \
            if self._potentials is not None else {}
        obs = self._observed(vp)
        t = self.lap(timings, "map", t)
        # each look enters as the likelihood of what it saw (the same posterior as E/O variables
        # with evidence on O, some 80 fewer variables per look); option ``evidence="variables"``
        # builds the E/O form instead
        as_variables = o.evidence == "variables"
        target = self.targets[0] if len(self.targets) == 1 else self.targets
        if as_variables:
            g = environment_model(vp.ids, links, self.params, target=self.targets[0], observed=list(obs),
                                  pairwise=o.pairwise, strength=o.strength, **learned)
            ev = detection_evidence(obs, self.params.categories)
        elif o.incremental:  # the last decision's model (of the square or of the whole map), updated
            model = self._models.get(local)
            if model is None:
                model = self._models[local] = IncrementalModel(
                    self.params, target=self.targets[0], pairwise=o.pairwise, strength=o.strength,
                    potentials=self._potentials, graph=False)
            model.update(vp.ids, links, obs, link_kinds=learned.get("link_kinds"))
            g, ev, self.model = model.compiled(), None, model
        else:  # the same compiled model as compile_model(environment_model(...)), from arrays
            g = compiled_environment(vp.ids, links, self.params, target=self.targets[0], detections=obs,
                                     pairwise=o.pairwise, strength=o.strength, **learned)
            ev = None
        t = self.lap(timings, "model", t)
        # with ``persist``, the chains go on from the last replan's final states (by variable
        # name: the viewpoints that are still there keep their rooms)
        last = self._last_sample
        r = sample(g, ev, sampler=o.sampler, n_samples=o.n_samples, n_chains=o.chains, burn_in=o.burn_in,
                   seed=self.rng, initial=last.last_states() if last is not None else None)
        self._last_sample = r if o.persist else None
        t = self.lap(timings, "inference", t)
        cam = self.camera
        novelty = None
        if o.novelty:
            # what a look would add: the share of its view no look has covered yet
            # (with ``recount``, once every known cell in reach has been seen, the unknown counts
            # as floor: the camera may see what the lidar did not, behind a bed)
            novelty = view_novelty(vp.poses, grid, seen, fov=cam.fov, range_m=cam.range_m, near=self._near,
                                   unknown=o.unknown, recount_below=RECOUNT_BELOW if o.recount else 0.0)
        # a look that would add nothing is worth nothing whatever its information: not computed
        value, p_target, _ = viewpoint_values(r, vp.ids, links, self.params, target, observed=list(obs),
                                              mutual_information=self.use_mi,
                                              skip=None if novelty is None else novelty == 0)
        if novelty is not None:
            value = value * novelty
        if o.explored == "stop" and not local and not any(f for _, f in nm.nodes(data="frontier")):
            known = view_novelty(vp.poses, grid, seen, fov=cam.fov, range_m=cam.range_m, near=self._near,
                                 unknown="block")
            if known.max(initial=0.0) < RECOUNT_BELOW:
                self.node_map = nm
                return Decision("exhausted", None, (), "explored", viewpoint_ids=tuple(vp.ids),
                                viewpoint_poses=vp.poses, probability=p_target, value=value, timings=timings)
        times = vp.travel_times(linear_speed=self.robot.linear_speed, angular_speed=self.robot.angular_speed)
        start = vp.index[viewpoint_id(here, heading_index(pose[2], n=vp.per_node))]
        # from the robot's own viewpoint every move costs at least a little
        value[start] = 0.0
        t = self.lap(timings, "value", t)
        path = None
        if self.use_aco:
            k_nb = min(o.candidates, len(value) - 1)
            # the planner's moves: the quickest viewpoints, and every valuable one from the start
            nb = list(aco.nearest_neighbours(times, k_nb))
            nb[start] = np.flatnonzero((value > 0) & (np.arange(len(value)) != start))
            # the last plan's rest competes with the new plans, so the robot keeps to its course
            # unless the new posterior offers a better one
            warm = None
            plan_ids = self._plan_ids
            if o.warm_start and plan_ids and plan_ids[0] == vp.ids[start]:
                warm = [vp.index[v] for v in plan_ids if v in vp.index]
            plan = aco.plan_search_path(value, times, start=start, neighbours=nb,
                                        max_steps=min(o.horizon, len(value) - 1),
                                        seed=self.rng, iterations=o.aco_iterations,
                                        objective=o.objective, warm_start=warm,
                                        # the planner's beam seed and re-routing: off unless asked
                                        # for (why: docs/design-decisions.md, "Ant colony")
                                        beam=o.aco_beam, reroute=o.aco_reroute,
                                        polish=o.aco_polish, regrow=o.aco_regrow,
                                        relocate=o.aco_relocate, leftover_time=o.leftover)
            path = plan.path
            if o.commit > 0 and plan_ids and plan_ids[0] == vp.ids[start]:
                rest = []  # the last plan's rest, as far as its viewpoints still exist
                for v in plan_ids:
                    if v not in vp.index:
                        break
                    rest.append(vp.index[v])
                path = keep_to_plan(rest, path, value, times, commit=o.commit, objective=o.objective)
            nxt = int(path[1]) if len(path) > 1 else start
            plan_rest = [vp.ids[i] for i in path[1:]]
        else:
            with np.errstate(divide="ignore", invalid="ignore"):
                score = np.where(times[start] > 0, value / times[start], 0.0)
            score[start] = -1
            nxt = int(np.argmax(score))
        self.lap(timings, "plan", t)
        if local and (nxt == start or value.max() <= 0):
            return None  # nothing worth a move in the square: the whole map decides, and counts
        if self.use_aco:
            self._plan_ids = plan_rest
        self.replans += 1
        self.node_map = nm
        shown = dict(viewpoint_ids=tuple(vp.ids), viewpoint_poses=vp.poses, probability=p_target, value=value,
                     timings=timings,
                     plan=tuple(tuple(float(v) for v in vp.poses[i]) for i in (path[1:] if path is not None else [nxt])
                                if i != start))
        if nxt == start or value.max() <= 0:
            # nothing worth a move here: out of a pocket by the way the robot came, if it is
            # in one, else across free cells to another part, else to the part's place farthest
            # from every look (option ``wander``), else turn to the next heading
            back = retrace(self.track, nm)
            if back is not None:
                return self._move((back,), "retrace", pose, shown)
            if o.wander:
                over = cross(nm, here, grid)
                if over is not None:
                    return self._move(over, "cross", pose, shown)
                far = wander(nm, here, [p for p, _ in self.looks])
                if far is not None:
                    return self._move((far,), "wander", pose, shown)
            self._turns += 1
            if self._turns > HEADINGS:
                return Decision("exhausted", None, (), "nothing left to look at", **shown)
            return self._move((_leg((), pose[2] + HEADING_STEP),), "turn", pose, shown, turning=True)
        node, yaw = vp.nodes[nxt], vp.poses[nxt, 2]
        return self._move((route(nm, here, node, yaw),), "plan", pose, shown)

    def _move(self, legs, reason, pose, shown, *, turning: bool = False) -> Decision:
        if not turning:
            self._turns = 0
        goal = pose
        for leg in legs:
            goal = leg.end(goal)
        return Decision("searching", goal, tuple(legs), reason, **shown)


@searcher_docstring
class ProbabilityOnlySearcher(ChainGraphSearcher):
    """The ablation without the mutual-information term (``"probability-only"``).

    Examples
    --------
    >>> import chainsearch as cs
    >>> type(cs.search.Searcher(target="mug", method="probability-only")).__name__
    'ProbabilityOnlySearcher'
    """

    use_mi = False


@searcher_docstring
class GreedySearcher(ChainGraphSearcher):
    """The ablation without the ant colony (``"greedy"``): the best value per second of travel.

    Examples
    --------
    >>> import chainsearch as cs
    >>> type(cs.search.Searcher(target="mug", method="greedy")).__name__
    'GreedySearcher'
    """

    use_aco = False


register_method("chain-graph", ChainGraphSearcher)
register_method("probability-only", ProbabilityOnlySearcher)
register_method("greedy", GreedySearcher)
