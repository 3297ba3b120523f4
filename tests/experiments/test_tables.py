"""Tables from trials: paired comparisons of methods."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from scipy import stats

import chainsearch as cs
from chainsearch.experiments import paired


def test_paired_differences_match_a_direct_computation_and_bad_input_is_named():
    rng = np.random.default_rng(0)
    base = rng.exponential(40, size=50)
    rows = [{"house": f"h{i // 10}", "trial": i % 10, "method": m, "time_s": t}
            for m, times in (("full", base), ("cheap", base + rng.normal(3, 5, 50)), ("greedy", base * 1.2))
            for i, t in enumerate(times)]
    df = pd.DataFrame(rows).drop(index=3)  # one trial the full method did not run
    out = paired(df, "full").set_index("method")
    assert list(out.index) == ["cheap", "greedy"] and out.loc["cheap", "trials"] == 49
    d = np.delete(base + 0, 3)
    cheap = pd.DataFrame(rows)[lambda x: x.method == "cheap"]["time_s"].to_numpy()
    diff = np.delete(cheap, 3) - d
    lo, hi = stats.t.interval(0.95, len(diff) - 1, loc=diff.mean(), scale=stats.sem(diff))
    assert out.loc["cheap", "diff"] == pytest.approx(diff.mean())
    assert (out.loc["cheap", "low"], out.loc["cheap", "high"]) == pytest.approx((lo, hi))
    assert out.loc["greedy", "faster"] == 0.0
    with pytest.raises(cs.DataError, match="method 'oracle' is not in the table"):
        paired(df, "oracle")
    with pytest.raises(cs.DataError, match="one row per method and trial"):
        paired(pd.concat([df, df.head(1)]), "full")
    with pytest.raises(cs.DataError, match="level"):
        paired(df, "full", level=95)


def test_the_mean_ratio_and_its_paired_bootstrap_interval():
    from chainsearch.experiments import mean_ratio

    rng = np.random.default_rng(1)
    slow = rng.exponential(600, size=100)
    fast = 0.2 * slow * rng.lognormal(0, 0.3, 100)  # paired: fast where slow is fast
    rows = [{"house": f"h{i // 10}", "trial": i % 10, "method": m, "time_s": t}
            for m, times in (("cg", fast), ("coverage", slow)) for i, t in enumerate(times)]
    df = pd.DataFrame(rows).drop(index=0)  # a trial chain-graph did not run: not paired
    r = mean_ratio(df, "cg", "coverage", resamples=2000)
    assert r["trials"] == 99 and r["ratio"] == pytest.approx(fast[1:].mean() / slow[1:].mean())
    assert r["low"] < r["ratio"] < r["high"] and 0.1 < r["low"] and r["high"] < 0.3
    assert mean_ratio(df, "cg", "coverage", resamples=2000) == r  # the same seed, the same interval
    wide = mean_ratio(df, "cg", "coverage", resamples=2000, level=0.99)
    assert wide["low"] < r["low"] and wide["high"] > r["high"]
    # pairing narrows the interval: the same values shuffled between trials give a wider one
    shuffled = df.copy()
    pick = shuffled.method == "cg"
    shuffled.loc[pick, "time_s"] = rng.permutation(shuffled.loc[pick, "time_s"].to_numpy())
    loose = mean_ratio(shuffled, "cg", "coverage", resamples=2000)
    assert loose["high"] - loose["low"] > r["high"] - r["low"]
    with pytest.raises(cs.DataError, match="method 'oracle' is not in the table"):
        mean_ratio(df, "oracle", "coverage")
    with pytest.raises(cs.DataError, match="resamples"):
        mean_ratio(df, "cg", "coverage", resamples=10)
    with pytest.raises(cs.DataError, match="at least two trials"):
        mean_ratio(df[(df.house == "h0") & (df.trial == 1)], "cg", "coverage")
    with pytest.raises(cs.DataError, match="positive"):
        mean_ratio(df.assign(time_s=0.0), "cg", "coverage")
