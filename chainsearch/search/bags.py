"""A search in ROS 2 bags: [`record`][chainsearch.search.record] writes a simulated search as a bag a real robot would
have written, [`replay`][chainsearch.search.replay] feeds a bag's frames to a searcher and keeps its decisions.

A recorded bag replays to the same decisions: the recording's searcher sees each frame as the bag
holds it (the map, the pose and the time through their messages), draws from a stream of its own
(its seed is kept in the bag), and computes the floor it has seen from the map and the camera
model, as it would on a robot.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from chainsearch._utils import check_output_path
from chainsearch.exceptions import DataError, MapError, OptionError, OutputError, SearchError
from chainsearch.interop.rosbag import BagWriter, read_search_bag
from chainsearch.learning.search_parameters import SearchParameters
from chainsearch.maps.ros import grid_from_msg, grid_to_msg, pose_from_msg, pose_to_msg, seconds, stamp, typestore
from chainsearch.search.options import RobotModel, options_from
from chainsearch.search.searcher import Searcher, method_class
from chainsearch.search.simulation import check_start, check_time_limit, check_trial, simulate
from chainsearch.world.poses import sample_free_pose
from chainsearch.world.robot import Robot
from chainsearch.world.sensors import Camera

__all__ = ["record", "replay", "Replay", "decision_table"]


def _seeds(seed) -> tuple[np.random.Generator, int]:
    """The world's stream and the searcher's seed (an int, kept in the bag) from ``seed``."""
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise OptionError(f"seed: expected a non-negative int (the bag keeps the searcher's), got {seed!r}")
    world, mine = np.random.SeedSequence(int(seed)).spawn(2)
    return np.random.default_rng(world), int(mine.generate_state(1)[0])


def record(house, path, *, target: str, method: str = "chain-graph", seed: int = 0, time_limit: float = 600.0,
           start=None, params: SearchParameters | None = None, options=None, backend: str | None = None) -> dict:
    """Search ``house`` in the simulator and write the search as a ROS 2 bag at ``path``.

    Each frame writes ``/map`` (when it changed), ``/pose`` and ``/detections``, and the
    searcher's answer ``/search/status``, ``/goal_pose`` and ``/plan``
    (`chainsearch.interop.TOPICS`). The bag keeps the settings (``custom_data``), so
    [`replay`][chainsearch.search.replay] needs only the path.

    Parameters
    ----------
    house : House
        The house to search.
    path : str or PathLike
        The bag directory to create (it must not exist); written atomically.
    target : str
        The category to find.
    method : str
        One of [`methods`][chainsearch.search.methods].
    seed : int
        The world's and the searcher's streams are drawn from it.
    time_limit : float
        Simulated seconds.
    start : (x, y, yaw), optional
        A random free pose by default.
    params : SearchParameters, optional
        Default: the shipped ones.
    options : SearchOptions or mapping, optional
        The method's options.
    backend : {'embree', 'numpy'}, optional
        The ray-cast backend.

    Returns
    -------
    dict
        The settings kept in the bag, and ``frames``, ``status``, ``time_s``.

    Raises
    ------
    OptionError, WorldError
        For a bad method, target, option or start (before anything is written).
    OutputError
        If ``path`` exists or cannot be written.

    Examples
    --------
    >>> import os, tempfile
    >>> import chainsearch as cs
    >>> path = os.path.join(tempfile.mkdtemp(), "search")
    >>> info = cs.search.record(cs.datasets.house("eval-s1-00"), path, target="bed", method="coverage",
    ...                         start=(2.0, 2.0, 0.0), time_limit=60)
    >>> info["status"], info["frames"]
    ('found', 19)
    """
    params = check_trial(house, target=target, method=method, params=params)
    cls = method_class(method)
    options = options_from(cls.Options, options, method=method)
    time_limit = check_time_limit(time_limit)
    rng, searcher_seed = _seeds(seed)
    start = check_start(house, start if start is not None else sample_free_pose(house, rng), clearance=0.15)
    check_output_path(path, what="bag")
    camera, robot_model = Camera(), RobotModel()
    settings = {"house": house.name, "target": target, "method": method, "seed": int(seed),
                "searcher_seed": searcher_seed, "time_limit": float(time_limit), "start": list(start),
                "options": asdict(options), "camera": {k: (list(v) if isinstance(v, tuple) else v)
                                                       for k, v in asdict(camera).items()},
                "robot": asdict(robot_model), "params": params.digest()[:16]}
    robot = Robot(start, linear_speed=robot_model.linear_speed, angular_speed=robot_model.angular_speed,
                  odometry_noise=0.05, seed=rng)
    searcher = Searcher(target, params, method, camera=camera, robot=robot_model, seed=searcher_seed, options=options,
                        time_limit=time_limit, truth=house if cls.takes_truth else None)
    store = typestore()
    frames = 0
    with BagWriter(path, metadata=settings) as bag:
        def update(grid, pose, detections, time_s, floor):
            nonlocal frames
            # the searcher sees the frame as the bag holds it, so that a replay sees the same
            t = seconds(stamp(time_s, store))
            seen_grid = grid_from_msg(grid_to_msg(grid, time_s=t, store=store))
            seen_pose = pose_from_msg(pose_to_msg(pose, time_s=t, store=store))
            bag.frame(t, seen_grid, seen_pose, detections)
            decision = searcher.update(seen_grid, seen_pose, detections, time_s=t)
            bag.decision(t, decision)
            frames += 1
            return decision

        run = simulate(house, searcher, robot, world=house.world_for(backend), seed=rng, update=update,
                       own_floor=True)
    return {**settings, "frames": frames, "status": run.decision.status, "time_s": robot.time_s}


@dataclass(frozen=True)
class Replay:
    """What [`replay`][chainsearch.search.replay] did: each frame's decision, and the searcher at the end.

    Parameters
    ----------
    decisions : list of Decision
        One per frame fed, in order.
    times : list of float
        Each frame's time, seconds.
    poses : list of (x, y, yaw)
        Each frame's pose.
    detections : list of dict
        Each frame's detections.
    searcher : Searcher
        The searcher, after the last frame (``searcher.state()`` for a picture).
    settings : dict
        The settings the bag was recorded with, and those of the replay.

    Examples
    --------
    See [`replay`][chainsearch.search.replay], which makes one; ``r.table()`` gives one row per frame.
    """

    decisions: list
    times: list
    poses: list
    detections: list
    searcher: Searcher = field(repr=False)
    settings: dict = field(default_factory=dict)

    def table(self) -> pd.DataFrame:
        """One row per frame: time, pose, detections, status, reason and goal.

        Returns
        -------
        pandas.DataFrame
            See `decision_table`.
        """
        return decision_table(self)


def decision_table(result: Replay) -> pd.DataFrame:
    """The decisions of a [`Replay`][chainsearch.search.Replay] as a table, one row per frame.

    Parameters
    ----------
    result : Replay
        What [`replay`][chainsearch.search.replay] returned.

    Returns
    -------
    pandas.DataFrame
        ``frame``, ``time_s``, ``x``, ``y``, ``yaw``, ``detections`` (comma-separated), ``status``,
        ``reason``, ``goal_x``, ``goal_y``, ``goal_yaw`` (NaN without a goal), ``planned`` (looks
        planned) and ``p_max`` (the highest target probability over the viewpoints).
    """
    rows = []
    for k, (d, t, pose, det) in enumerate(zip(result.decisions, result.times, result.poses, result.detections)):
        goal = d.goal if d.goal is not None else (math.nan,) * 3
        rows.append({"frame": k, "time_s": t, "x": pose[0], "y": pose[1], "yaw": pose[2],
                     "detections": ", ".join(sorted(det)), "status": d.status, "reason": d.reason,
                     "goal_x": goal[0], "goal_y": goal[1], "goal_yaw": goal[2], "planned": len(d.plan),
                     "p_max": float(d.probability.max()) if len(d.probability) else math.nan})
    return pd.DataFrame(rows)


def replay(path, *, target: str | None = None, method: str | None = None, seed: int | None = None,
           params: SearchParameters | None = None, options=None, time_limit: float | None = None,
           output: str | Path | None = None, table: str | Path | None = None, plot: str | Path | None = None
           ) -> Replay:
    """Feed the frames of the ROS 2 bag at ``path`` to a searcher, and keep its decisions.

    By default the searcher is the one the bag was recorded with ([`record`][chainsearch.search.record] keeps its
    settings); a bag from elsewhere needs ``target``. The frames after the search ended are not
    fed.

    Parameters
    ----------
    path : str or PathLike
        The bag (``/map``, ``/pose`` and ``/detections``; see
        [`chainsearch.interop.read_search_bag`][chainsearch.interop.read_search_bag]).
    target : str, optional
        The category to find (default: the recorded one).
    method : str, optional
        Default: the recorded one, else ``"chain-graph"``.
    seed : int, optional
        The searcher's seed (default: the recorded searcher's, else 0).
    params : SearchParameters, optional
        Default: the shipped ones.
    options : SearchOptions or mapping, optional
        Default: the recorded ones.
    time_limit : float, optional
        Default: the recorded one, else none.
    output : str or PathLike, optional
        Write the frames and the new decisions as a bag here.
    table : str or PathLike, optional
        Write `decision_table` here (``.csv``).
    plot : str or PathLike, optional
        Draw the search's end ([`plot_searcher`][chainsearch.search.plot_searcher]) here.

    Returns
    -------
    Replay
        The decisions and the searcher.

    Raises
    ------
    FormatError
        For a path that is not a search bag.
    DataError
        For a bag from elsewhere without ``target``, or with no frame.
    OptionError, SearchError, MapError
        For bad settings, or a frame the searcher refuses (the message names it).
    OutputError
        For an output that cannot be written (checked before the replay).

    Examples
    --------
    >>> import os, tempfile
    >>> import chainsearch as cs
    >>> path = os.path.join(tempfile.mkdtemp(), "search")
    >>> _ = cs.search.record(cs.datasets.house("eval-s1-00"), path, target="bed", method="coverage",
    ...                      start=(2.0, 2.0, 0.0), time_limit=60)
    >>> r = cs.search.replay(path)
    >>> [d.status for d in r.decisions][-1], len(r.decisions)
    ('found', 19)
    """
    for out, what in ((table, "table"), (plot, "figure")):
        if out is not None:
            check_output_path(out, what=what)
    if output is not None and Path(output).exists():
        raise OutputError(f"bag {output}: exists already; give the new bag a path of its own")
    bag = read_search_bag(path)
    rec = bag.metadata
    target = target if target is not None else rec.get("target")
    if target is None:
        raise DataError(f"bag {path}: it does not say what was searched for; pass target=")
    if not bag.frames:
        raise DataError(f"bag {path}: no frames on /detections")
    method = method if method is not None else rec.get("method", "chain-graph")
    cls = method_class(method)
    if options is None and rec.get("method") == method and "options" in rec:
        options = rec["options"]
    options = options_from(cls.Options, options, method=method)
    seed = seed if seed is not None else rec.get("searcher_seed", 0)
    time_limit = time_limit if time_limit is not None else rec.get("time_limit")
    camera = Camera(**{k: (tuple(v) if isinstance(v, list) else v) for k, v in rec["camera"].items()}) \
        if "camera" in rec else Camera()
    robot = RobotModel(**rec["robot"]) if "robot" in rec else RobotModel()
    if cls.takes_truth:
        raise OptionError(f"method {method!r} knows the house; a bag holds only what the robot sensed")
    searcher = Searcher(target, params, method, camera=camera, robot=robot, seed=int(seed),
                        options=options, time_limit=time_limit)
    decisions, times, poses, dets = [], [], [], []
    for k, f in enumerate(bag.frames):
        try:
            d = searcher.update(f.grid, f.pose, f.detections, time_s=f.time_s)
        except (SearchError, MapError) as exc:
            raise type(exc)(f"bag {path}: frame {k} at {f.time_s:g} s: {exc}") from None
        decisions.append(d)
        times.append(f.time_s)
        poses.append(f.pose)
        dets.append(f.detections)
        if d.status != "searching":
            break
    settings = {"recorded": rec, "target": target, "method": method, "seed": int(seed), "time_limit": time_limit}
    result = Replay(decisions, times, poses, dets, searcher, settings)
    if output is not None:
        with BagWriter(output, metadata={**rec, "replayed": {k: v for k, v in settings.items() if k != "recorded"}}) as out:
            for f, d in zip(bag.frames, decisions):
                out.frame(f.time_s, f.grid, f.pose, f.detections)
                out.decision(f.time_s, d)
    if table is not None:
        from chainsearch._utils import atomic_write_text

        atomic_write_text(table, decision_table(result).to_csv(index=False))
    if plot is not None:
        from chainsearch.search.plot import plot_searcher

        plot_searcher(searcher.state(), path=plot, title=f"replay of {Path(path).name}: {target!r} with {method!r}")
    return result

