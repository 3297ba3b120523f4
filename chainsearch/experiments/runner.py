"""Trial runner: the same random starts and targets for every method, in parallel with joblib."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd

from chainsearch._utils import check_random_state

__all__ = ["run", "summary", "plan_trials"]


def plan_trials(houses, n_trials: int, seed) -> list[dict]:
    """Random (start, target) per trial and house, drawn once so every method gets the same ones."""
    from chainsearch.world.training import sample_free_pose

    rng = check_random_state(seed)
    out = []
    for h_index, house in enumerate(houses):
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
    return {"house": house.name, "trial": plan["trial"], "target": plan["target"], "start": plan["start"],
            "method": method, "found": r.found, "time_s": r.time_s, "area_m2": r.area_m2,
            "path_length_m": r.path_length_m, "replans": r.replans, "compute_s": r.compute_s}


def run(
    houses: Sequence,
    *,
    methods: Sequence[str] = ("chain-graph", "coverage", "random"),
    n_trials: int = 10,
    seed=0,
    n_jobs: int = 1,
    time_limit: float = 600.0,
    progress: bool = True,
    **options,
) -> pd.DataFrame:
    """Run ``n_trials`` per house and method; one row per trial.

    Columns: house, trial, target, start, method, found, time_s, area_m2, path_length_m, replans,
    compute_s, and SPL (success weighted by the oracle's path length over the path taken, when
    ``"oracle"`` is among the methods).
    """
    from joblib import Parallel, delayed
    from tqdm.auto import tqdm

    plans = plan_trials(houses, n_trials, seed)
    docs = [h.to_dict() for h in houses]
    jobs = [(docs[p["house"]], m, p) for p in plans for m in methods]
    it = tqdm(jobs, desc="trials", disable=not progress)
    rows = Parallel(n_jobs=n_jobs)(delayed(_one)(doc, m, p, time_limit, options) for doc, m, p in it)
    df = pd.DataFrame(rows)
    if "oracle" in set(methods):
        best = df[df["method"] == "oracle"].set_index(["house", "trial"])["path_length_m"]
        shortest = df.set_index(["house", "trial"]).index.map(best.to_dict())
        longest = np.maximum(df["path_length_m"].to_numpy(), np.asarray(shortest, dtype=float))
        with np.errstate(invalid="ignore", divide="ignore"):
            df["SPL"] = np.where(df["found"], np.where(longest > 0, np.asarray(shortest, dtype=float) / longest, 1.0), 0.0)
    return df


def summary(df: pd.DataFrame) -> pd.DataFrame:
    """The paper's Tables 1-2 per method: mean and SD of search time and area, success rate (SPL)."""
    g = df.groupby("method")
    out = pd.DataFrame({
        "time mean (s)": g["time_s"].mean(), "time SD": g["time_s"].std(),
        "area mean (m2)": g["area_m2"].mean(), "area SD": g["area_m2"].std(),
        "success": g["found"].mean(), "compute mean (s)": g["compute_s"].mean(),
    })
    if "SPL" in df:
        out["SPL"] = g["SPL"].mean()
    return out
