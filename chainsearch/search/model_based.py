"""The paper's method and its two ablations: sense, map, model, sample, value, plan, move."""

from __future__ import annotations

import math
import time as _time

import numpy as np

from chainsearch import aco
from chainsearch.exceptions import OptionError
from chainsearch.inference.sampling import sample
from chainsearch.learning.search_parameters import SearchParameters
from chainsearch.maps.views import HEADINGS, heading_index, viewpoint_id, viewpoints
from chainsearch.search.model import detection_evidence, environment_model
from chainsearch.search.simulation import HEADING_STEP, _Sim
from chainsearch.search.value import NOVELTY_UNKNOWN, view_novelty, viewpoint_values

__all__ = ["keep_to_plan", "DEFAULT_COMMIT", "DEFAULT_STRENGTH", "DEFAULT_LEFTOVER", "DEFAULT_PERSIST", "DEFAULT_WANDER",
           "DEFAULT_UNKNOWN", "DEFAULT_RECOUNT", "RECOUNT_BELOW"]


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
    params: SearchParameters = opts["params"]   # its categories hold the target (run_trial's check_trial)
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
