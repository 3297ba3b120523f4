"""The package's compiled sums: numpy's bits, in one pass."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from chainsearch._utils import pairwise_sum, polyline_length


@settings(max_examples=300, deadline=None)
@given(st.one_of(st.integers(0, 300), st.integers(300, 20_000)), st.integers(0, 2**32 - 1))
def test_the_pairwise_sum_has_numpys_bits(n, seed):
    rng = np.random.default_rng(seed)
    a = rng.standard_normal(n) * 10.0 ** rng.uniform(-8, 8, n)
    assert pairwise_sum(a) == a.sum()


@settings(max_examples=200, deadline=None)
@given(st.integers(0, 2_000), st.integers(0, 2**32 - 1), st.booleans())
def test_a_polyline_length_has_numpys_bits(n, seed, cells):
    rng = np.random.default_rng(seed)
    step = rng.integers(-1, 2, (n, 2)).astype(np.float64) if cells else rng.standard_normal((n, 2)) * 3
    pts = np.cumsum(step, axis=0) + rng.uniform(-50, 50, 2)
    want = float(np.sqrt((np.diff(pts, axis=0) ** 2).sum(axis=1)).sum()) if n >= 2 else 0.0
    assert polyline_length(pts) == want
    assert polyline_length(pts[::-1]) == float(np.sqrt((np.diff(pts[::-1], axis=0) ** 2).sum(axis=1)).sum()) \
        if n >= 2 else True
