"""Fitting search parameters from 100,000 labelled pairs (40 categories, 7 rooms).

Prints the median time of `fit_search_parameters` (validation included) on a DataFrame and on a
Parquet file, beside a plain pandas reference (explode + crosstab) that counts the same tables,
and checks that both count the same objects.
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parent))

import chainsearch as cs  # noqa: E402
from _common import timed  # noqa: E402

ROOMS = [f"room{i}" for i in range(7)]
CATS = [f"cat{i:02d}" for i in range(40)]


def make_pairs(n_pairs: int, seed: int = 0) -> pd.DataFrame:
    rng = np.random.default_rng(seed)
    p = rng.beta(0.3, 4.0, size=(7, 40))
    rooms0 = rng.integers(0, 7, n_pairs)
    rooms1 = np.where(rng.random(n_pairs) < 0.75, rooms0, rng.integers(0, 7, n_pairs))
    room = np.stack([rooms0, rooms1], axis=1).ravel()
    present = rng.random((2 * n_pairs, 40)) < p[room]
    reported = np.where(present, rng.random(present.shape) < 0.95, rng.random(present.shape) < 0.01)
    cats = np.array(CATS, dtype=object)
    return pd.DataFrame({
        "pair": np.repeat(np.arange(n_pairs), 2),
        "view": np.tile([0, 1], n_pairs),
        "environment": "bench",
        "room": np.array(ROOMS, dtype=object)[room],
        "objects": [list(cats[row]) for row in present],
        "detections": [list(cats[row]) for row in reported],
    })


def reference(df: pd.DataFrame) -> pd.DataFrame:
    """Object counts per room the plain pandas way."""
    ex = df[["room", "objects"]].explode("objects").dropna()
    return pd.crosstab(ex["room"], ex["objects"])


def main() -> None:
    df = make_pairs(100_000)
    print(f"{len(df) // 2:,} pairs, {len(df):,} images, {len(CATS)} categories, {len(ROOMS)} rooms, "
          f"{int(df['objects'].map(len).sum()):,} object labels")
    t_fit, params = timed(lambda: cs.fit_search_parameters(df, rooms=ROOMS, categories=CATS))
    t_ref, ref = timed(lambda: reference(df))
    with tempfile.TemporaryDirectory() as tmp:
        path = cs.write_pairs(df, Path(tmp) / "pairs.parquet")
        t_file, _ = timed(lambda: cs.fit_search_parameters(path, rooms=ROOMS, categories=CATS))
    same = np.array_equal(params.counts["object"], ref.reindex(index=ROOMS, columns=CATS, fill_value=0).to_numpy())
    print(f"fit_search_parameters (DataFrame, validated): {t_fit * 1e3:8.1f} ms")
    print(f"fit_search_parameters (Parquet file):         {t_file * 1e3:8.1f} ms")
    print(f"pandas explode + crosstab (object counts only): {t_ref * 1e3:6.1f} ms")
    print(f"object counts identical to the reference: {same}")


if __name__ == "__main__":
    main()
