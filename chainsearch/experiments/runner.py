"""Trial runner: the same random starts and targets for every method, in parallel with joblib.

Any joblib backend runs the trials: the local processes by default, or a cluster through
``joblib.parallel_config(backend="dask")`` with a ``dask.distributed.Client`` (see
docs/tutorials/08-experiments.md). Long runs can keep a checkpoint: every finished trial is
appended to a JSON-lines file as it arrives, and a rerun with the same file skips the trials
already there.
"""

from __future__ import annotations

import json
import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from chainsearch._utils import atomic_write_text, check_random_state
from chainsearch.exceptions import DataError

__all__ = ["run", "summary", "plan_trials", "load_checkpoint", "spl", "plot_times", "COLUMNS", "PHASES"]

#: The phases of a model-based replan whose compute seconds a result row carries.
PHASES = ("map", "model", "inference", "value", "plan")

#: The columns of a result table, in order (``SPL`` is added when the oracle ran).
COLUMNS = ["house", "trial", "target", "start", "method", "found", "time_s", "area_m2", "path_length_m",
           "replans", "compute_s", *(f"{p}_s" for p in PHASES)]


def plan_trials(houses, n_trials: int, seed) -> list[dict]:
    """Random (start, target) per trial and house, drawn once so every method gets the same ones.

    As in the paper, the start is a random free pose and the target the category of a random
    object of the house.
    """
    from chainsearch.world.training import sample_free_pose

    rng = check_random_state(seed)
    out = []
    for h_index, house in enumerate(houses):
        if not house.objects:
            raise DataError(f"house {house.name!r}: it has no objects to search for")
        for k in range(n_trials):
            target = house.objects[int(rng.integers(len(house.objects)))].category
            out.append({"house": h_index, "trial": k, "target": target, "start": sample_free_pose(house, rng),
                        "seed": int(rng.integers(2**31))})
    return out


def _one(house_doc: dict, method: str, plan: dict, time_limit: float, options: dict) -> dict:
    from chainsearch.search.agent import run_trial
    from chainsearch.world.house import House

    house = House.from_dict(house_doc)
    r = run_trial(house, target=plan["target"], start=plan["start"], method=method, seed=plan["seed"],
                  time_limit=time_limit, **options)
    return {"house": house.name, "trial": plan["trial"], "target": plan["target"],
            "start": [float(v) for v in plan["start"]], "method": method, "found": bool(r.found),
            "time_s": r.time_s, "area_m2": r.area_m2, "path_length_m": r.path_length_m, "replans": int(r.replans),
            "compute_s": r.compute_s, **{f"{p}_s": float(r.timings.get(p, 0.0)) for p in PHASES}}


def load_checkpoint(path: str | os.PathLike) -> pd.DataFrame:
    """The trials recorded in a checkpoint file (JSON lines); a torn last line is ignored."""
    rows = []
    path = Path(path)
    if not path.exists():
        return pd.DataFrame(columns=COLUMNS)
    lines = path.read_text().splitlines()
    for k, line in enumerate(lines):
        try:
            rows.append(json.loads(line))
        except json.JSONDecodeError:
            if k == len(lines) - 1:
                break  # the run stopped while writing it
            raise DataError(f"{path}: line {k + 1} is not a JSON record: {line[:60]!r}") from None
    return pd.DataFrame(rows, columns=COLUMNS)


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
    **options,
) -> pd.DataFrame:
    """Run ``n_trials`` per house and method; one row per trial.

    Parameters
    ----------
    houses : sequence of House
    methods : sequence of str
        Names from :func:`chainsearch.search.methods`.
    n_trials : int
        Trials per house; each has a random start and target, the same for every method.
    seed : int, Generator or None
    n_jobs : int
        Parallel jobs (joblib); the active joblib backend decides where they run.
    time_limit : float
        Simulated seconds per trial.
    progress : bool
        A tqdm bar over finished trials.
    checkpoint : path, optional
        A JSON-lines file: finished trials are appended as they arrive, and trials already in
        it are not run again.
    options
        Passed to :func:`chainsearch.search.run_trial` (method options).

    Returns
    -------
    pandas.DataFrame
        Columns :data:`COLUMNS` (``map_s`` ... ``plan_s``: compute seconds by phase of the
        replans, zero for methods that do not replan), and ``SPL`` (success weighted by the oracle's path length over
        the path taken) when ``"oracle"`` is among the methods.

    Examples
    --------
    >>> import chainsearch as cs
    >>> house = cs.world.generate_house(0, seed=1)
    >>> df = cs.experiments.run([house], methods=["oracle"], n_trials=1, progress=False)
    >>> df[["method", "found"]].to_dict("records")
    [{'method': 'oracle', 'found': True}]
    """
    from joblib import Parallel, delayed
    from tqdm.auto import tqdm

    from chainsearch.search.agent import check_options
    from chainsearch.search.agent import methods as known

    bad = [m for m in methods if m not in known()]
    if bad:
        raise DataError(f"methods: unknown {bad}; expected names from {known()}")
    for m in methods:  # a misspelt option fails here, before any trial runs
        check_options(m, options)
    if n_trials < 1:
        raise DataError(f"n_trials: expected at least 1, got {n_trials}")
    if not len(houses):
        raise DataError("houses: expected at least one house, got none")
    plans = plan_trials(houses, n_trials, seed)
    docs = [h.to_dict() for h in houses]
    names = [h.name for h in houses]
    def key(house, trial, method, target, start):
        return house, trial, method, target, tuple(round(float(v), 9) for v in start)

    wanted = {key(names[p["house"]], p["trial"], m, p["target"], p["start"]) for p in plans for m in methods}
    done = load_checkpoint(checkpoint) if checkpoint is not None else pd.DataFrame(columns=COLUMNS)
    # a checkpoint may hold other trials (a larger run, another seed): keep only this run's
    rows = [r for r in done.to_dict("records")
            if key(r["house"], r["trial"], r["method"], r["target"], r["start"]) in wanted]
    have = {key(r["house"], r["trial"], r["method"], r["target"], r["start"]) for r in rows}
    jobs = [(docs[p["house"]], m, p) for p in plans for m in methods
            if key(names[p["house"]], p["trial"], m, p["target"], p["start"]) not in have]
    bar = tqdm(total=len(jobs), desc="trials", disable=not progress)
    if checkpoint is not None and Path(checkpoint).exists():
        text = Path(checkpoint).read_text()
        if text and not text.endswith("\n"):  # drop the torn last record before appending
            atomic_write_text(checkpoint, text[: text.rfind("\n") + 1])
    out = open(checkpoint, "a") if checkpoint is not None else None
    try:
        results = Parallel(n_jobs=n_jobs, return_as="generator_unordered")(
            delayed(_one)(doc, m, p, time_limit, options) for doc, m, p in jobs)
        for row in results:
            rows.append(row)
            if out is not None:
                out.write(json.dumps(row) + "\n")
                out.flush()
            bar.update()
    finally:
        bar.close()
        if out is not None:
            out.close()
    df = pd.DataFrame(rows, columns=COLUMNS)
    order = {(n, m): k for k, (n, m) in enumerate((n, m) for n in names for m in methods)}
    df = df.assign(_k=[order.get((h, m), 0) for h, m in zip(df["house"], df["method"])])
    df = df.sort_values(["_k", "trial"], kind="stable").drop(columns="_k").reset_index(drop=True)
    df["found"] = df["found"].astype(bool)
    if "oracle" in set(methods):
        df["SPL"] = spl(df)
    return df


def spl(df: pd.DataFrame) -> np.ndarray:
    """Success weighted by path length: found * oracle length / max(length, oracle length)."""
    best = df[df["method"] == "oracle"].set_index(["house", "trial"])["path_length_m"].to_dict()
    shortest = np.array([best.get(k, np.nan) for k in zip(df["house"], df["trial"])], dtype=float)
    taken = df["path_length_m"].to_numpy(dtype=float)
    longest = np.maximum(taken, shortest)
    with np.errstate(invalid="ignore", divide="ignore"):
        ratio = np.where(longest > 0, shortest / longest, 1.0)
    return np.where(df["found"].to_numpy(dtype=bool), ratio, 0.0)


def summary(df: pd.DataFrame) -> pd.DataFrame:
    """The paper's Tables 1-2 per method: mean and SD of search time and area, success, SPL.

    Also the mean time over the oracle's on the same trials (``x oracle``) when the oracle ran,
    and the mean compute per trial.
    """
    g = df.groupby("method", sort=False)
    out = pd.DataFrame({
        "time mean (s)": g["time_s"].mean(), "time SD": g["time_s"].std(),
        "area mean (m2)": g["area_m2"].mean(), "area SD": g["area_m2"].std(),
        "success": g["found"].mean(), "compute mean (s)": g["compute_s"].mean(), "trials": g.size(),
    })
    if "SPL" in df:
        out["SPL"] = g["SPL"].mean()
    if (df["method"] == "oracle").any():
        out["x oracle"] = out["time mean (s)"] / out.loc["oracle", "time mean (s)"]
    return out


def plot_times(df: pd.DataFrame, *, path=None, methods: Sequence[str] | None = None, time_limit: float | None = None):
    """The paper's Fig. 4: frequency histograms of the search time, one panel per method.

    Saved atomically to ``path`` (PNG) when given. Returns the figure.
    """
    import io

    import matplotlib

    if path is not None:
        matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    from chainsearch._utils import atomic_write_bytes

    methods = list(methods or dict.fromkeys(df["method"]))
    top = float(time_limit if time_limit is not None else df["time_s"].max())
    bins = np.linspace(0.0, max(top, 1.0), 31)
    fig, axes = plt.subplots(1, len(methods), figsize=(3.6 * len(methods), 3.2), sharey=True, squeeze=False)
    for ax, m in zip(axes[0], methods):
        d = df[df["method"] == m]
        ax.hist(d.loc[d["found"], "time_s"], bins=bins, color="tab:blue", label="found")
        ax.hist(d.loc[~d["found"], "time_s"], bins=bins, color="tab:red", label="not found")
        ax.set_title(f"{m}: mean {d['time_s'].mean():.1f} s")
        ax.set_xlabel("search time (s)")
    axes[0][0].set_ylabel("trials")
    axes[0][-1].legend()
    fig.tight_layout()
    if path is not None:
        buf = io.BytesIO()
        fig.savefig(buf, format="png", dpi=110)
        atomic_write_bytes(path, buf.getvalue())
        plt.close(fig)
    return fig
