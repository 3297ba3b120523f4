"""Viewpoint values: the compiled ray march of view novelty against a plain numpy recount."""

from __future__ import annotations

import math

import numba as nb
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import chainsearch as cs
from chainsearch.maps import OccupancyGrid
from chainsearch.search.value import _cross_mi, _mi_joint, _room_counts, mutual_information_2x2, view_novelty


def novelty_by_numpy(poses, grid, seen, *, fov, range_m, near=0.0, n_rays=7, unknown="count"):
    """Every sample point of every ray at once; a ray's points count up to its first blocked cell
    (unknown cells block with ``"block"``, and count only with ``"count"``)."""
    ang = poses[:, 2, None] + np.linspace(-fov / 2, fov / 2, n_rays)[None, :]
    dist = np.arange(grid.resolution, range_m + 1e-9, grid.resolution)
    x = poses[:, 0, None, None] + np.cos(ang)[:, :, None] * dist
    y = poses[:, 1, None, None] + np.sin(ang)[:, :, None] * dist
    rc = grid.world_to_cell(np.stack([x.ravel(), y.ravel()], axis=1))
    rows, cols = rc[:, 0].reshape(x.shape), rc[:, 1].reshape(x.shape)
    inside = grid.contains(rc).reshape(x.shape)
    r, c = np.clip(rows, 0, grid.shape[0] - 1), np.clip(cols, 0, grid.shape[1] - 1)
    cell = grid.data[r, c]
    blocked = (cell >= 50) | ~inside | ((cell < 0) & (unknown == "block"))
    open_ = (np.cumsum(blocked, axis=2) == 0) & (dist >= near)
    if unknown != "count":
        open_ &= cell >= 0
    counted = open_.sum(axis=(1, 2))
    new = (open_ & ~seen[r, c]).sum(axis=(1, 2))
    return np.where(counted > 0, new / np.maximum(counted, 1), 0.0)


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), yaw=st.sampled_from([0.0, 0.4, -2.0]),
       near=st.floats(0.0, 1.5), walls=st.floats(0.0, 0.1), unknown=st.sampled_from(["count", "skip", "block"]))
def test_the_ray_march_counts_what_a_recount_of_every_point_counts(seed, yaw, near, walls, unknown):
    rng = np.random.default_rng(seed)
    data = np.where(rng.random((60, 80)) < walls, 100, 0).astype(np.int8)
    data[rng.random(data.shape) < 0.1] = -1
    grid = OccupancyGrid(data, 0.05, (-0.5, 0.25, yaw))
    seen = rng.random(grid.shape) < 0.5
    poses = np.column_stack([rng.uniform(-1, 4, 40), rng.uniform(-1, 4, 40), rng.uniform(-4, 4, 40)])
    got = view_novelty(poses, grid, seen, fov=0.8, range_m=2.0, near=near, unknown=unknown)
    want = novelty_by_numpy(poses, grid, seen, fov=0.8, range_m=2.0, near=near, unknown=unknown)
    np.testing.assert_array_equal(got, want)
    assert ((got >= 0) & (got <= 1)).all()


def test_unknown_cells_count_as_unseen_floor_pass_or_block_as_asked():
    """A fan toward a wall the lidar mapped with a gap, and unknown space behind it: counted as
    unseen floor, the unknown keeps the look valuable after every known cell has been seen."""
    data = np.zeros((60, 100), dtype=np.int8)
    data[:, 50:] = -1  # unknown beyond x = 2.5 m (inside furniture, or outside the house)
    data[:, 40] = 100  # a wall at x = 2 m ...
    data[25:35, 40] = -1  # ... with a gap the lidar never closed
    grid = OccupancyGrid(data, 0.05)
    seen = data == 0  # every known free cell seen
    pose = np.array([[1.0, 1.5, 0.0]])
    kw = dict(fov=0.8, range_m=4.0)
    assert view_novelty(pose, grid, seen, **kw, unknown="count")[0] > 0.2
    assert view_novelty(pose, grid, seen, **kw, unknown="skip")[0] == 0.0
    assert view_novelty(pose, grid, seen, **kw, unknown="block")[0] == 0.0
    seen[25:35, 41:50] = False  # known floor behind the gap, not seen yet
    assert view_novelty(pose, grid, seen, **kw, unknown="skip")[0] > 0.0  # reached through the gap
    assert view_novelty(pose, grid, seen, **kw, unknown="block")[0] == 0.0  # the gap stops the ray
    with pytest.raises(cs.MapError, match="unknown"):
        view_novelty(pose, grid, seen, **kw, unknown="ignore")


def test_once_all_known_floor_is_seen_the_unknown_can_be_counted_again():
    """``recount_below``: when no look would add anything, the novelty counts the unknown."""
    data = np.zeros((60, 100), dtype=np.int8)
    data[:, 50:] = -1  # unknown beyond x = 2.5 m (past a bed the lidar could not see over)
    grid = OccupancyGrid(data, 0.05)
    seen = data == 0
    poses = np.array([[1.0, 1.5, 0.0], [1.0, 1.5, np.pi]])  # toward the unknown, and away
    kw = dict(fov=0.8, range_m=4.0, unknown="block")
    counted = view_novelty(poses, grid, seen, fov=0.8, range_m=4.0, unknown="count")
    assert (view_novelty(poses, grid, seen, **kw) == 0).all()
    np.testing.assert_array_equal(view_novelty(poses, grid, seen, **kw, recount_below=0.01), counted)
    assert counted[0] > 0.2 and counted[1] == 0.0
    seen[25:35, 5:15] = False  # some known floor behind the robot still unseen: no recount
    before = view_novelty(poses, grid, seen, **kw)
    assert before.max() >= 0.01
    np.testing.assert_array_equal(view_novelty(poses, grid, seen, **kw, recount_below=0.01), before)
    with pytest.raises(cs.MapError, match=r"recount_below: expected a share in \[0, 1\], got 2"):
        view_novelty(poses, grid, seen, **kw, recount_below=2)


def test_a_seen_mask_of_another_shape_is_named():
    grid = OccupancyGrid(np.zeros((10, 10), dtype=np.int8), 0.05)
    with pytest.raises(cs.MapError, match="seen"):
        view_novelty(np.zeros((1, 3)), grid, np.zeros((10, 11), dtype=bool), fov=0.8, range_m=1.0)


def _libm_log(x):
    """The C library's logarithm, element by element: numpy's own ``np.log`` takes a SIMD path on
    CPUs with AVX-512 whose last bits differ from the C library's (which compiled code calls)."""
    out = np.empty(np.shape(x))
    for k, v in np.ndenumerate(x):
        out[k] = math.log(v) if v > 0 else (-math.inf if v == 0 else math.nan)
    return out


def mi_by_where(p11, p10, p01, p00):
    """The plain form: ``p log(p / (a b))`` for each cell with ``p > 0``, NaN and infinities mapped."""
    pe1, pe0, po1, po0 = p11 + p10, p01 + p00, p11 + p01, p10 + p00
    out = np.zeros(np.shape(p11))
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        for p, a, b in ((p11, pe1, po1), (p10, pe1, po0), (p01, pe0, po1), (p00, pe0, po0)):
            out += np.nan_to_num(np.where(p > 0, p * _libm_log(p / (a * b)), 0.0))
    return np.maximum(out, 0.0)


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 10_000), zeros=st.floats(0, 0.5))
def test_mutual_information_in_place_is_the_plain_form_bit_for_bit(seed, zeros):
    rng = np.random.default_rng(seed)
    cells = rng.dirichlet(np.ones(4), size=(30, 7)) * (rng.random((30, 7, 4)) >= zeros)
    cells[0, 0, 1] = -1e-18  # rounding noise below zero
    cells[1, 1, 2] = 1e-310  # subnormal
    args = [cells[..., k] for k in range(4)]
    np.testing.assert_array_equal(mutual_information_2x2(*args), mi_by_where(*args))
    assert (mutual_information_2x2(*args) >= 0).all()


def test_room_counts_are_the_bincounts():
    rng = np.random.default_rng(4)
    R, draws = 5, rng.integers(0, 5, size=(40, 9))
    want_m = np.stack([np.bincount(draws[:, i], minlength=R) for i in range(9)])
    np.testing.assert_array_equal(_room_counts(draws, R), want_m)


@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 2**32 - 1))
def test_the_compiled_cross_term_is_the_mutual_information_of_the_pairs_joint_frequencies(seed):
    """_cross_mi, one pass per pair, against the joint room frequencies written out in numpy."""
    rng = np.random.default_rng(seed)
    R, C, S, N = 4, 6, int(rng.integers(1, 60)), 7
    draws = rng.integers(0, R, size=(S, N))
    pairs = rng.integers(0, N, size=(int(rng.integers(0, 12)), 2))
    pe = rng.random((R, C))
    q, g = pe[:, 0], (1 - pe) * 0.05 + pe * 0.8
    codes = draws[:, pairs[:, 0]] * R + draws[:, pairs[:, 1]] + np.arange(len(pairs)) * R * R
    J = np.bincount(codes.ravel(), minlength=len(pairs) * R * R).reshape(len(pairs), R, R) / S
    a = np.einsum("r,prs->ps", q, J)
    p11, pE, pO = a @ g, a.sum(1, keepdims=True), J.sum(1) @ g
    want = mutual_information_2x2(p11, pE - p11, pO - p11, 1 - pE - pO + p11).sum(1)
    got = _cross_mi(draws, pairs.astype(np.int64), q, np.ascontiguousarray(g), R)
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-15)
    assert (got >= 0).all() and got.shape == (len(pairs),)


@nb.njit
def _per_pair(draws, pairs, q, g, R):  # pragma: no cover - compiled
    """The cross term one pass per pair, as it was computed before the joints were shared: the
    reference the shared form must equal to the bit."""
    S = draws.shape[0]
    P = pairs.shape[0]
    C = g.shape[1]
    out = np.zeros(P)
    J = np.zeros((R, R))
    a = np.zeros(R)
    b = np.zeros(R)
    for k in range(P):
        J[:, :] = 0.0
        v, i = pairs[k, 0], pairs[k, 1]
        for s in range(S):
            J[draws[s, v], draws[s, i]] += 1.0
        pEv = 0.0
        for s_ in range(R):
            a[s_] = 0.0
            b[s_] = 0.0
            for r in range(R):
                f = J[r, s_] / S
                a[s_] += q[r] * f  # P(E_t,v = 1, V_i = s)
                b[s_] += f  # P(V_i = s)
            pEv += a[s_]
        total = 0.0
        for c in range(C):
            p11 = 0.0
            pOi = 0.0
            for s_ in range(R):
                p11 += a[s_] * g[s_, c]
                pOi += b[s_] * g[s_, c]
            total += _mi_joint(p11, pEv - p11, pOi - p11, 1.0 - pEv - pOi + p11)
        out[k] = total
    return out
@nb.njit(cache=True, nogil=True)
def _novelty(x0, y0, cos_a, sin_a, dist, near, ox, oy, yaw, res, occupied, unknown, mode, seen):  # pragma: no cover - compiled
    # Marches each ray point by point (as OccupancyGrid.world_to_cell maps points to cells) and
    # stops at the first occupied cell or the grid's edge. Unknown cells: mode 0 counts them as
    # floor, 1 skips them, 2 stops there.
    n, n_rays = cos_a.shape
    h, w = occupied.shape
    c, s = math.cos(yaw), math.sin(yaw)
    out = np.zeros(n)


@settings(max_examples=100, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), settled=st.floats(0, 1))
def test_the_cross_term_is_the_same_to_the_bit_as_one_pass_per_pair(seed, settled):
    """Computed once per distinct joint, the cross term equals the per-pair pass bit for bit,
    with draws where many viewpoints' rooms are settled (joints repeat) or none are."""
    rng = np.random.default_rng(seed)
    R, C, S, N = 8, 39, 120, int(rng.integers(2, 60))
    draws = rng.integers(0, R, size=(S, N))
    fixed = rng.random(N) < settled
    draws[:, fixed] = rng.integers(0, R, size=fixed.sum())  # one room in every draw
    pairs = rng.integers(0, N, size=(int(rng.integers(0, 300)), 2))
    pe = rng.random((R, C)) ** 3
    q, g = np.ascontiguousarray(pe[:, 5]), np.ascontiguousarray((1 - pe) * 0.05 + pe * 0.8)
    got = _cross_mi(draws, pairs.astype(np.int64), q, g, R)
    want = _per_pair(draws, pairs.astype(np.int64), q, g, R)
    assert got.shape == want.shape == (len(pairs),)
    np.testing.assert_array_equal(got, want)


def test_skipped_viewpoints_leave_the_others_values_and_every_probability_unchanged():
    """viewpoint_values(skip=): the looks the caller will not use get no mutual information
    computed; every other viewpoint's value, and every p_target, are the same bits."""
    from chainsearch.search import default_parameters, environment_model, viewpoint_values

    params = default_parameters()
    ids = [f"n{i}#{k}" for i in range(4) for k in range(2)]
    links = [(0, 1), (2, 3), (4, 5), (6, 7), (0, 2), (1, 3), (2, 4), (3, 5), (4, 6), (5, 7)]
    g = environment_model(ids, links, params, target="towel", detections={"n0#0": {"toilet"}})
    r = cs.sample(g, n_samples=300, n_chains=2, seed=3)
    skip = np.array([False, False, True, False, True, True, False, False])
    full = viewpoint_values(r, ids, links, params, "towel", observed=["n0#0"])
    part = viewpoint_values(r, ids, links, params, "towel", observed=["n0#0"], skip=skip)
    np.testing.assert_array_equal(part[0][~skip], full[0][~skip])
    np.testing.assert_array_equal(part[1], full[1])
    assert (part[2][skip] <= full[2][skip]).all()  # only the same-viewpoint term is left there
