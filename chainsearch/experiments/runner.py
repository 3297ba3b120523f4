"""Trial runner: the same random starts and targets for every method, in parallel with joblib.

Any joblib backend runs the trials: the local processes by default, or a cluster through
``joblib.parallel_config(backend="dask")`` with a ``dask.distributed.Client`` (see
docs/tutorials/08-experiments.md). Long runs can keep a checkpoint: every finished trial is
appended to a JSON-lines file as it arrives, and a rerun with the same file skips the trials
already there.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from chainsearch._utils import atomic_write_text, check_output_path
from chainsearch.exceptions import DataError, OptionError
from chainsearch.experiments.checkpoint import CheckpointLock, _row_key, append_row, checkpoint_text, load_checkpoint
from chainsearch.experiments.tables import spl

__all__ = ["run", "rerun", "plan_trials", "trial_plan", "load_checkpoint", "COLUMNS", "PHASES", "TARGETS"]

#: The phases of a model-based replan whose compute seconds a result row carries.
PHASES = ("map", "model", "inference", "value", "plan")

#: The columns of a result table, in order (``SPL`` is added when the oracle ran). ``backend``
#: and ``versions`` record how each row was computed (`chainsearch.world.geometry.provenance`);
#: ``settings`` is a digest of everything besides the trial itself that decides its result: the
#: run's settings, then (after a dash) the house's content.
COLUMNS = ["house", "trial", "target", "start", "seed", "method", "found", "time_s", "area_m2", "path_length_m",
           "replans", "compute_s", *(f"{p}_s" for p in PHASES), "backend", "versions", "settings"]

#: The settings of ``chainsearch.search.run_trial`` that the checkpoint digest covers besides
#: the method options (their defaults, since an experiment does not change them).
_TRIAL_SETTINGS = ("robot_radius", "linear_speed", "angular_speed", "odometry_noise")


def _digest(doc) -> str:
    text = json.dumps(doc, sort_keys=True, default=repr, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def root_seed(seed) -> int:
    """An experiment's seed as a non-negative int: an int as is, a Generator's next draw, fresh
    entropy for None."""
    if isinstance(seed, (bool, np.bool_)) or not isinstance(seed, (int, np.integer, np.random.Generator, type(None))):
        raise OptionError(f"seed: expected a non-negative int, a numpy Generator or None, got {seed!r}")
    if isinstance(seed, np.random.Generator):
        return int(seed.integers(2**63))
    if seed is None:
        return int(np.random.SeedSequence().entropy % 2**63)
    if seed < 0:
        raise OptionError(f"seed: expected a non-negative int, got {seed}")
    return int(seed)


#: How an experiment picks each trial's target: the category of a random object (the paper's
#: way), or the house's categories in turn (each equally often, however many objects it has).
TARGETS = ("objects", "categories")


def trial_plan(house, trial: int, *, seed=0, targets: str = "objects") -> dict:
    """The start pose, target and simulation seed of trial number ``trial`` in ``house``.

    Derived from ``seed``, the house's name and the trial number alone, so a house's trials are
    the same whichever other houses are in the run and however many trials it has: trial 4 of
    ``eval-s3-05`` in the full experiment is trial 4 of that house run on its own. As in the
    paper, the start is a random free pose and the target the category of a random object;
    with ``targets="categories"`` trial k searches for the k-th of the house's categories in
    turn (sorted, from trial 0), so a house with forty books and one computer has as many
    searches for the computer as for a book. The start is the same either way.

    Parameters
    ----------
    house : chainsearch.world.House
        The house; its name is part of the trial's seed.
    trial : int
        The trial's number, from 0.
    seed : int, Generator or None
        The experiment's seed.
    targets : {"objects", "categories"}
        How the target is picked (see above).

    Returns
    -------
    dict
        ``house`` (name), ``trial``, ``target`` (a category), ``start`` (``[x, y, yaw]``) and
        ``seed`` (the simulation's).

    Raises
    ------
    DataError
        If the house has no objects.
    OptionError
        If ``trial`` or ``seed`` is not a non-negative int, or ``targets`` is not one of `TARGETS`.

    Examples
    --------
    >>> import chainsearch as cs
    >>> house = cs.world.generate_house(0, seed=1)
    >>> p = trial_plan(house, 3, seed=0)
    >>> p == trial_plan(house, 3, seed=0), p["target"] in house.categories, sorted(p)
    (True, True, ['house', 'seed', 'start', 'target', 'trial'])
    """
    from chainsearch.world.poses import sample_free_pose

    # the furniture a house made from a map adds of its own, and the second boxes of a listed
    # piece, are no targets of their own
    from chainsearch.world.from_map import is_listed

    listed = [o for o in house.objects if is_listed(o)]
    if not listed:
        raise DataError(f"house {house.name!r}: it has no objects to search for")
    if isinstance(trial, (bool, np.bool_)) or not isinstance(trial, (int, np.integer)) or trial < 0:
        raise OptionError(f"trial: expected a non-negative int, got {trial!r}")
    check_targets(targets)
    name_key = int.from_bytes(hashlib.sha256(house.name.encode()).digest()[:8], "little")
    rng = np.random.default_rng(np.random.SeedSequence([root_seed(seed), name_key, int(trial)]))
    target = listed[int(rng.integers(len(listed)))].category
    if targets == "categories":
        categories = sorted({o.category for o in listed})
        target = categories[int(trial) % len(categories)]
    start = sample_free_pose(house, rng)
    return {"house": house.name, "trial": int(trial), "target": target, "start": [float(v) for v in start],
            "seed": int(rng.integers(2**31))}


def check_targets(targets) -> str:
    """``targets``, checked: one of `TARGETS`, else an `OptionError` naming them."""
    if not isinstance(targets, str) or targets not in TARGETS:
        raise OptionError(f"targets: expected one of {', '.join(TARGETS)}, got {targets!r}")
    return targets


def plan_trials(houses, n_trials: int, seed, *, targets: str = "objects") -> list[dict]:
    """The [`trial_plan`][chainsearch.experiments.trial_plan] of trials ``0 .. n_trials - 1`` of every house.

    Every method of an experiment runs these same trials: the same starts and targets.

    Parameters
    ----------
    houses : sequence of House
        The houses, in order.
    n_trials : int
        Trials per house.
    seed : int, Generator or None
        The experiment's seed.
    targets : {"objects", "categories"}
        How each trial's target is picked ([`trial_plan`][chainsearch.experiments.trial_plan]).

    Returns
    -------
    list of dict
        One plan per trial, house by house.

    Examples
    --------
    >>> import chainsearch as cs
    >>> houses = [cs.datasets.house("eval-s0-00"), cs.datasets.house("eval-s1-00")]
    >>> plans = plan_trials(houses, 2, seed=0)
    >>> [(p["house"], p["trial"]) for p in plans]
    [('eval-s0-00', 0), ('eval-s0-00', 1), ('eval-s1-00', 0), ('eval-s1-00', 1)]
    >>> plans[2] == trial_plan(houses[1], 0, seed=0)
    True
    """
    root = root_seed(seed)
    return [trial_plan(house, k, seed=root, targets=targets) for house in houses for k in range(n_trials)]


def _settings(time_limit: float, options: dict, params, trial_settings: dict, targets: str = "objects") -> dict:
    from dataclasses import asdict

    from chainsearch.world.sensors import Camera, Lidar

    settings = {"time_limit": float(time_limit), "options": options,
                "params": params.digest()[:16],
                "robot": trial_settings, "lidar": asdict(Lidar()), "camera": asdict(Camera())}
    if targets != "objects":  # the paper's way leaves the digests of earlier runs as they were
        settings["targets"] = targets
    return settings


def _options_of(method: str, options: dict) -> dict:
    """The options of a run that ``method`` reads."""
    from chainsearch.search.policy import method_policy

    names = method_policy(method).Options.names()
    return {k: v for k, v in options.items() if k in names}


def _one(house_doc: dict, method: str, plan: dict, time_limit: float, options: dict, params, backend,
         settings: str) -> dict:
    from chainsearch.search.simulation import run_trial
    from chainsearch.world.geometry import provenance
    from chainsearch.world.house import House

    house = House.from_dict(house_doc)
    r = run_trial(house, target=plan["target"], start=plan["start"], method=method, seed=plan["seed"],
                  time_limit=time_limit, params=params, backend=backend, **_options_of(method, options))
    prov = provenance(r.backend)
    return {"house": house.name, "trial": plan["trial"], "target": plan["target"],
            "start": [float(v) for v in plan["start"]], "seed": plan["seed"], "method": method,
            "found": bool(r.found), "time_s": r.time_s, "area_m2": r.area_m2, "path_length_m": r.path_length_m,
            "replans": int(r.replans), "compute_s": r.compute_s,
            **{f"{p}_s": float(r.timings.get(p, 0.0)) for p in PHASES},
            "backend": prov.pop("backend"), "versions": ", ".join(f"{k} {v}" for k, v in prov.items()),
            "settings": settings}


def rerun(house, trial: int, *, method: str = "chain-graph", seed=0, time_limit: float = 600.0,
          targets: str = "objects", **kwargs):
    """Run trial number ``trial`` of ``house`` alone, as [`run`][chainsearch.experiments.run] with the same ``seed``
    runs it.

    A row of a published table (its house, trial number and method) is reproduced exactly:
    ``rerun(house, 4, method="chain-graph")`` gives the ``time_s`` of the row
    ``house == house.name, trial == 4``.

    Parameters
    ----------
    house : chainsearch.world.House
        The house of the row.
    trial : int
        The row's trial number.
    method : str
        The row's method.
    seed : int
        The experiment's seed.
    time_limit : float
        Simulated seconds, as in the experiment.
    targets : {"objects", "categories"}
        How the experiment picked its targets, as in it.
    **kwargs
        Passed to [`chainsearch.search.run_trial`][chainsearch.search.run_trial] (``params``, ``backend``, method
        options).

    Returns
    -------
    chainsearch.search.TrialResult
        What the trial did.

    Examples
    --------
    >>> import chainsearch as cs
    >>> house = cs.world.generate_house(0, seed=1)
    >>> df = cs.experiments.run([house], methods=["oracle"], n_trials=2, progress=False)
    >>> r = rerun(house, 1, method="oracle")
    >>> r.time_s == df.loc[df["trial"] == 1, "time_s"].item()
    True
    """
    from chainsearch.search.simulation import run_trial

    plan = trial_plan(house, trial, seed=seed, targets=targets)
    return run_trial(house, target=plan["target"], start=plan["start"], method=method, seed=plan["seed"],
                     time_limit=time_limit, **kwargs)


def run(
    houses: Sequence,
    *,
    methods: Sequence[str] = ("chain-graph", "coverage", "random"),
    n_trials: int = 10,
    seed=0,
    n_jobs: int = 1,
    time_limit: float = 600.0,
    progress: bool = True,
    checkpoint: str | os.PathLike | None = None,
    params=None,
    backend: str | None = None,
    on_start: Callable[[int], None] | None = None,
    targets: str = "objects",
    **options,
) -> pd.DataFrame:
    """Run ``n_trials`` per house and method; one row per trial.

    Parameters
    ----------
    houses : sequence of House
        The houses, with distinct names (a trial is keyed by its house's name).
    methods : sequence of str
        Names from [`chainsearch.search.methods`][chainsearch.search.methods].
    n_trials : int
        Trials per house; each has a random start and target, the same for every method.
    seed : int, Generator or None
        The experiment's seed; with the house's name and the trial number it decides each
        trial ([`trial_plan`][chainsearch.experiments.trial_plan]).
    n_jobs : int
        Parallel jobs (joblib); the active joblib backend decides where they run.
    time_limit : float
        Simulated seconds per trial.
    progress : bool
        A tqdm bar over finished trials.
    checkpoint : path, optional
        A JSON-lines file: finished trials are appended as they arrive, and trials already in
        it are not run again. Each row carries a digest of the run's settings (``settings``:
        time limit, method options, parameters, robot and sensor settings, and the house's
        content); a checkpoint with rows of other settings is refused, a repeated row counted
        once, a torn last line dropped.
    params : SearchParameters, optional
        The model's parameters (default: the shipped ones).
    backend : {'embree', 'numpy'}, optional
        The ray-cast backend (default: embree when it imports); both give the same rows.
    on_start : callable, optional
        Called with the number of trials left to run once every argument and the checkpoint
        have been checked, before the first trial (the command line prints its header there).
    targets : {"objects", "categories"}
        How each trial's target is picked: the category of a random object (the paper's way), or
        the house's categories in turn ([`trial_plan`][chainsearch.experiments.trial_plan]).
    **options
        Method options, each passed to [`run_trial`][chainsearch.search.run_trial] for every method
        of the run that reads it (``horizon=6`` reaches the paper's method, not coverage); a name
        no method of the run reads is refused.

    Returns
    -------
    pandas.DataFrame
        Columns `COLUMNS` (``map_s`` ... ``plan_s``: compute seconds by phase of the
        replans, zero for methods that do not replan), and ``SPL`` (success weighted by the oracle's path length over
        the path taken) when ``"oracle"`` is among the methods.

    Raises
    ------
    OptionError
        For unknown or repeated methods, an option no method of the run reads or a bad option
        value, a bad ``n_trials``, ``n_jobs``, ``time_limit``, ``seed`` or ``targets``.
    DataError
        For no houses or two of one name, or a checkpoint whose rows were computed with other
        settings (checked before any trial runs).
    OutputError
        If the checkpoint cannot be written.

    Examples
    --------
    >>> import chainsearch as cs
    >>> house = cs.world.generate_house(0, seed=1)
    >>> df = cs.experiments.run([house], methods=["oracle"], n_trials=1, progress=False)
    >>> df[["method", "found"]].to_dict("records")
    [{'method': 'oracle', 'found': True}]
    """
    import inspect

    from chainsearch.search.options import options_from
    from chainsearch.search.policy import method_policy
    from chainsearch.search.policy import methods as known
    from chainsearch.search.searcher import check_time_limit, default_parameters
    from chainsearch.search.simulation import run_trial

    methods = list(methods) if not isinstance(methods, str) else methods
    if isinstance(methods, str) or not methods:
        raise OptionError(f"methods: expected a non-empty sequence of method names, got {methods!r}")
    bad = [m for m in methods if m not in known()]
    if bad:
        raise OptionError(f"methods: unknown {bad}; expected names from {known()}")
    repeated = sorted({m for m in methods if methods.count(m) > 1})
    if repeated:
        raise OptionError(f"methods: each method once, got {repeated} more than once")
    # each option reaches the methods that read it; a misspelt one, read by none, fails here
    read = set().union(*(method_policy(m).Options.names() for m in methods))
    unread = sorted(set(options) - read)
    if unread:
        raise OptionError(f"option {unread[0]}: no method of the run reads it ({', '.join(methods)}); they read "
                          f"{', '.join(sorted(read)) or 'none'}")
    for m in methods:  # a bad value fails here, before any trial runs
        options_from(method_policy(m).Options, _options_of(m, options), method=m)
    if isinstance(n_trials, (bool, np.bool_)) or not isinstance(n_trials, (int, np.integer)) or n_trials < 1:
        raise OptionError(f"n_trials: expected an int of at least 1, got {n_trials!r}")
    if isinstance(n_jobs, (bool, np.bool_)) or not isinstance(n_jobs, (int, np.integer)) or n_jobs == 0 or n_jobs < -1:
        raise OptionError(f"n_jobs: expected a positive int or -1 (all cores), got {n_jobs!r}")
    check_time_limit(time_limit)
    check_targets(targets)
    from chainsearch.world.house import House

    if isinstance(houses, (str, bytes, House)) or not hasattr(houses, "__len__") or \
            not all(isinstance(h, House) for h in houses):
        raise DataError(f"houses: expected a sequence of chainsearch.world.House (cs.datasets.houses(kind)), got "
                        f"{houses!r:.60}")
    if not len(houses):
        raise DataError("houses: expected at least one house, got none")
    names = [h.name for h in houses]
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        raise DataError(f"houses: expected distinct house names (trials are keyed by them), got {twice} twice")
    if checkpoint is not None:
        check_output_path(checkpoint, what="checkpoint", append=True)
    params = params if params is not None else default_parameters()
    defaults = inspect.signature(run_trial).parameters
    base = _digest(_settings(time_limit, dict(options), params, {k: defaults[k].default for k in _TRIAL_SETTINGS},
                             targets))
    root = root_seed(seed)
    plans = plan_trials(houses, n_trials, root, targets=targets)
    docs = {h.name: h.to_dict() for h in houses}
    settings = {name: f"{base}-{_digest(doc)}" for name, doc in docs.items()}
    wanted = {_row_key({**p, "method": m}) for p in plans for m in methods}
    with CheckpointLock(checkpoint) if checkpoint is not None else contextlib.nullcontext():
        rows = _run_jobs(checkpoint, base, settings, wanted, plans, methods, docs, n_jobs, progress, on_start,
                         (time_limit, options, params, backend))
    df = pd.DataFrame(rows, columns=COLUMNS)
    order = {(n, m): k for k, (n, m) in enumerate((n, m) for n in names for m in methods)}  # noqa: C416
    df = df.assign(_k=[order.get((h, m), 0) for h, m in zip(df["house"], df["method"])])
    df = df.sort_values(["_k", "trial"], kind="stable").drop(columns="_k").reset_index(drop=True)
    df["found"] = df["found"].astype(bool)
    if "oracle" in set(methods):
        df["SPL"] = spl(df)
    return df


def _run_jobs(checkpoint, base, settings, wanted, plans, methods, docs, n_jobs, progress, on_start, trial) -> list:
    """The trials of a run that the checkpoint does not hold, run and appended to it; every row."""
    from joblib import Parallel, delayed
    from tqdm.auto import tqdm

    time_limit, options, params, backend = trial
    done = load_checkpoint(checkpoint) if checkpoint is not None else pd.DataFrame(columns=COLUMNS)
    # rows computed with other settings (time limit, options, parameters, robot, sensors) or in
    # a house of the same name with other content would mix two runs in one table: refuse the
    # file rather than guess which rows belong
    if len(done):
        run_part = done["settings"].astype(str).str.split("-").str[0]
        house_ok = [settings.get(h, s) == s for h, s in zip(done["house"], done["settings"])]
        foreign = done[(run_part != base).to_numpy() | ~np.array(house_ok)]
        if len(foreign):
            r = foreign.iloc[0]
            why = ("the house's content differs" if str(r["settings"]).split("-")[0] == base else
                   "time limit, method options, parameters, robot or sensors")
            raise DataError(f"checkpoint {checkpoint}: {len(foreign)} of its {len(done)} rows were computed with "
                            f"other settings than this run's ({why}; first: {r['house']} trial {r['trial']} "
                            f"{r['method']}); give this run a checkpoint file of its own")
    # a checkpoint may hold other trials (a larger run, another seed): keep only this run's
    rows = [r for r in done.to_dict("records") if _row_key(r) in wanted]
    have = {_row_key(r) for r in rows}
    jobs = [(docs[p["house"]], m, p) for p in plans for m in methods if _row_key({**p, "method": m}) not in have]
    if checkpoint is not None:
        kept = checkpoint_text(done.to_dict("records"))
        if not Path(checkpoint).exists() or Path(checkpoint).read_text(encoding="utf-8") != kept:
            # new, torn, an older format, a repeated record or blank lines: written whole before appending
            atomic_write_text(checkpoint, kept)
    if on_start is not None:   # every check has passed: a caller may print its header now
        on_start(len(jobs))
    bar = tqdm(total=len(jobs), desc="trials", disable=not progress)
    out = open(checkpoint, "a", encoding="utf-8") if checkpoint is not None else None
    try:
        results = Parallel(n_jobs=n_jobs, return_as="generator_unordered")(
            delayed(_one)(doc, m, p, time_limit, options, params, backend, settings[p["house"]])
            for doc, m, p in jobs)
        for row in results:
            rows.append(row)
            if out is not None:
                append_row(out, checkpoint, row)
            bar.update()
    finally:
        bar.close()
        if out is not None:
            out.close()
    return rows
