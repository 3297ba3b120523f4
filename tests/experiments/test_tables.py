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
