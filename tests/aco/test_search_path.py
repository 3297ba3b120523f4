import itertools
from types import SimpleNamespace

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from chainsearch import aco
from chainsearch.aco import _beam, _path_kernels, _path_moves

# the compiled kernels of the three modules under one name, as the planner sees them
K = SimpleNamespace(**{n: getattr(m, n) for m in (_beam, _path_kernels, _path_moves) for n in m.__all__})
from chainsearch.aco._plan_settings import candidate_lists as _candidate_lists
from chainsearch.aco._scoring import OBJECTIVES
from chainsearch.aco._scoring import score_paths as _score


def instance(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(4, 10))
    xy = rng.random((n, 2)) * 10
    times = np.linalg.norm(xy[:, None] - xy[None], axis=-1) + 0.5
    np.fill_diagonal(times, 0)
    return rng.random(n) ** 2, times, int(rng.integers(2, n))


def optimum(values, times, start, steps, objective, leftover=0.0):
    others = [i for i in range(len(values)) if i != start]
    lengths = range(1, steps + 1) if objective == "best-prefix" else [steps]
    best = -np.inf
    for length in lengths:
        perms = np.array(list(itertools.permutations(others, length)), dtype=np.int64)
        paths = np.hstack([np.full((len(perms), 1), start), perms])
        score = "ratio" if objective == "best-prefix" else objective
        best = max(best, float(_score(paths, values, times, True, score, leftover)[0].max()))
    return best


@pytest.mark.parametrize("objective", ["ratio", "best-prefix", "expected-time"])
def test_planner_finds_the_enumerated_optimum_in_most_seeds(objective):
    hits = 0
    for seed in range(40):
        values, times, steps = instance(seed)
        plan = aco.plan_search_path(values, times, start=0, max_steps=steps, seed=seed, objective=objective)
        hits += plan.quality >= optimum(values, times, 0, steps, objective) - 1e-9
    assert hits >= 38  # >= 95%


def test_planner_finds_the_enumerated_optimum_with_a_leftover_time():
    hits = 0
    for seed in range(40):
        values, times, steps = instance(seed)
        plan = aco.plan_search_path(values, times, start=0, max_steps=steps, seed=seed, objective="expected-time",
                                    leftover_time=25.0)
        assert plan.quality == pytest.approx(aco.path_quality(plan.path, values, times, objective="expected-time",
                                                              leftover_time=25.0))
        hits += plan.quality >= optimum(values, times, 0, steps, "expected-time", 25.0) - 1e-9
    assert hits >= 38


def test_a_leftover_time_makes_a_path_that_finds_little_worth_less_than_a_longer_one_that_finds_more():
    # from 0: viewpoint 1 is a second away and nearly worthless; 2 is ten seconds away and holds
    # a third of the mass (3, elsewhere, the rest). Charged only its own time, the quick move
    # wins; charged 60 s more for the mass it leaves, the long move does.
    values = np.array([0.0, 0.01, 0.33, 0.66])
    times = np.array([[0, 1, 10, 50], [1, 0, 10, 50], [10, 10, 0, 50], [50, 50, 50, 0]], float)
    quick = aco.plan_search_path(values, times, start=0, max_steps=1, seed=0, objective="expected-time")
    far = aco.plan_search_path(values, times, start=0, max_steps=1, seed=0, objective="expected-time",
                               leftover_time=60.0)
    assert quick.path.tolist() == [0, 1] and far.path.tolist() == [0, 2]
    # E[time] = p * t + (1 - p) * (t + leftover), with p the share of the mass found
    assert 1 / far.quality == pytest.approx(10 + (1 - 0.33) * 60)


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 10_000), k=st.integers(2, 5), steps=st.integers(1, 12))
def test_paths_respect_adjacency_visit_once_and_reproduce(seed, k, steps):
    rng = np.random.default_rng(seed)
    n = 15
    times = rng.random((n, n)) * 5 + 0.1
    values = rng.random(n)
    nb = [rng.choice([j for j in range(n) if j != i], size=k, replace=False) for i in range(n)]
    a = aco.plan_search_path(values, times, start=3, neighbours=nb, max_steps=steps, seed=seed, iterations=15)
    b = aco.plan_search_path(values, times, start=3, neighbours=nb, max_steps=steps, seed=seed, iterations=15)
    np.testing.assert_array_equal(a.path, b.path)
    assert a.path[0] == 3 and len(set(a.path.tolist())) == len(a.path) <= steps + 1
    for i, j in zip(a.path[:-1], a.path[1:]):
        assert j in nb[i]
    if len(a.path) > 1:
        assert a.quality == pytest.approx(aco.path_quality(a.path, values, times))
    # pheromone trails stay within the bounds implied by the best quality
    assert (a.pheromone > 0).all() and np.isfinite(a.pheromone).all()
    assert a.pheromone.max() <= a.quality / 0.1 * (1 + 1e-9)


def kernel_instance(seed, n, steps, k):
    """Random values, times, ``k`` neighbours per viewpoint (lists, pointers, candidates, the
    allowed matrix) and one ant's path from viewpoint 0, for the compiled kernels."""
    rng = np.random.default_rng(seed)
    times = rng.random((n, n)) * 4 + 0.1
    values = rng.random(n) ** 3
    nb = [np.sort(rng.choice([j for j in range(n) if j != i], size=k, replace=False)) for i in range(n)]
    ptr = np.concatenate([[0], np.cumsum([len(a) for a in nb])]).astype(np.int64)
    cand = np.concatenate(nb).astype(np.int64)
    allowed = np.zeros((n, n), dtype=bool)
    for i, a in enumerate(nb):
        allowed[i, a] = True
    path = K.construct_paths(values, times, ptr, cand, np.ones((n, n)), 1.0, 1.0, 0, steps,
                             rng.random((1, steps)), np.zeros(n, dtype=bool))[0]
    return rng, values, times, nb, ptr, cand, allowed, path


def block_unused(rng, n, path):
    """Two viewpoints the path does not use, blocked (they may not be moved to)."""
    blocked = np.zeros(n, dtype=bool)
    free = np.setdiff1d(np.arange(n), path)
    blocked[rng.choice(free, min(2, free.size), replace=False)] = True
    return blocked


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 10_000), code=st.sampled_from([0, 1, 2]), width=st.integers(2, 4),
       include_start=st.booleans(), leftover=st.sampled_from([0.0, 7.5]))
def test_rerouting_scores_match_a_rescore_and_never_break_the_path(seed, code, width, include_start, leftover):
    n = 14
    rng, values, times, nb, ptr, cand, allowed, path = kernel_instance(seed, n, 8, 5)
    blocked = block_unused(rng, n, path)
    mass = values.sum()
    length = int((path >= 0).sum())
    before = K.path_score(path, length, values, times, code, include_start, mass, leftover)
    after = K.reroute_path(path, length, values, times, ptr, cand, allowed, blocked, code, include_start, mass, leftover,
                           width, 20)
    # the O(width) incremental scores agree with scoring the final path from scratch
    assert after == pytest.approx(K.path_score(path, length, values, times, code, include_start, mass, leftover), rel=1e-9)
    assert after >= before - 1e-12
    p = path[:length]
    assert p[0] == 0 and len(set(p.tolist())) == length and not blocked[p].any()
    assert all(allowed[i, j] for i, j in zip(p[:-1], p[1:]))


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 10_000), code=st.sampled_from([0, 1, 2]), include_start=st.booleans(),
       leftover=st.sampled_from([0.0, 7.5]))
def test_drop_and_insert_ends_where_no_such_move_helps(seed, code, include_start, leftover):
    n = 12
    rng, values, times, nb, ptr, cand, allowed, path = kernel_instance(seed, n, 7, 4)
    blocked = block_unused(rng, n, path)
    mass = values.sum()
    length = int((path >= 0).sum())
    before = K.path_score(path, length, values, times, code, include_start, mass, leftover)
    after = K.relocate_path(path, length, values, times, ptr, cand, allowed, blocked, code, include_start, mass, leftover,
                            50)
    p = path[:length].tolist()
    assert after == pytest.approx(K.path_score(path, length, values, times, code, include_start, mass, leftover), rel=1e-9)
    assert after >= before - 1e-12
    assert p[0] == 0 and len(set(p)) == length and not blocked[p].any()
    assert all(allowed[i, j] for i, j in zip(p[:-1], p[1:]))
    # every drop-and-insert move, enumerated: none improves the result
    for i in range(1, length):
        rest = p[:i] + p[i + 1 :]
        for j in range(1, length):
            for w in range(n):
                moved = rest[:j] + [w] + rest[j:]
                if w in rest or blocked[w] or not all(allowed[a, b] for a, b in zip(moved[:-1], moved[1:])):
                    continue
                s = K.path_score(np.array(moved), length, values, times, code, include_start, mass, leftover)
                assert s <= after + 1e-9


@pytest.mark.parametrize(("objective", "leftover"), [("ratio", 0.0), ("expected-time", 0.0), ("expected-time", 20.0)])
def test_a_wide_beam_is_exact(objective, leftover):
    # Partial paths with the same visited set and end differ in the final score by a constant
    # (the accrued expected time, or value - q * time), so keeping the best of each is the
    # dynamic programme over subsets: a beam wider than the number of such states is exact.
    hits = 0
    for seed in range(20):
        values, times, steps = instance(seed)
        n = len(values)
        zob = np.random.default_rng(seed).integers(0, 2**62, n, dtype=np.int64)
        code = OBJECTIVES.index(objective)
        q = optimum(values, times, 0, steps, objective, leftover)
        # for the ratio, rank by value - q * time at the optimal q (Dinkelbach)
        bp = K.beam_path(values, times, np.arange(n + 1, dtype=np.int64) * (n - 1),
                         np.array([j for i in range(n) for j in range(n) if j != i], dtype=np.int64),
                         np.zeros(n, dtype=bool), np.array([0]), steps, 4096, 4096, code, 2 if code == 2 else 0, q, True,
                         values.sum(), leftover, zob)
        hits += _score(bp[None], values, times, True, objective, leftover)[0][0] >= q - 1e-9
    assert hits == 20


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 10_000), cut=st.integers(0, 6), rank=st.sampled_from([0, 2]))
def test_a_beam_completes_a_prefix_into_a_valid_path(seed, cut, rank):
    n, steps = 16, 9
    rng, values, times, nb, ptr, cand, allowed, base = kernel_instance(seed, n, steps, 4)
    blocked = np.zeros(n, dtype=bool)
    zob = rng.integers(0, 2**62, n, dtype=np.int64)
    prefix = base[: min(cut, int((base >= 0).sum()) - 1) + 1].copy()
    out = K.beam_path(values, times, ptr, cand, blocked, prefix, steps, 8, 2, rank, rank, 0.1, True, values.sum(), 0.0, zob)
    p = out[out >= 0]
    np.testing.assert_array_equal(p[: prefix.size], prefix)
    assert len(set(p.tolist())) == p.size <= steps + 1
    assert all(allowed[i, j] for i, j in zip(p[:-1], p[1:]))
    # it stops early only at a dead end
    if p.size < steps + 1:
        assert all(j in set(p.tolist()) for j in nb[p[-1]])


def reference_beam(values, times, nb, blocked, prefix, steps, width, per_end, objective, rank, lam, leftover, zob):
    """The beam of :func:`K.beam_path` as its docstring states it, in plain Python: children in
    the order of their parents and neighbour lists, a stable sort by rank, one partial path per
    (set of keyed viewpoints visited, end), at most ``per_end`` per end, ``width`` kept. Returns
    the complete paths that score best, within a relative 1e-9: with tied values and times, equally
    good paths' scores differ only in rounding, which the kernel's and numpy's sums order
    differently."""
    mass = values.sum()
    p = list(prefix)
    t = sum(times[a, b] for a, b in zip(p[:-1], p[1:]))
    acc = sum(values[x] / mass * sum(times[a, b] for a, b in zip(p[:k], p[1 : k + 1])) for k, x in enumerate(p[1:], 1))
    beam = [(p, values[p].sum(), t, acc, values[p].sum() / mass)]
    for _ in range(len(p), steps + 1):
        kids = []
        for path, v, t, acc, pm in beam:
            for x in nb[path[-1]]:
                if blocked[x] or x in path:
                    continue
                t2 = t + times[path[-1], x]
                pm2 = pm + values[x] / mass
                acc2 = acc + values[x] / mass * t2
                score = -(acc2 + (1 - pm2) * (t2 + leftover)) if rank == 2 else v + values[x] - lam * t2
                kids.append((score, (path + [int(x)], v + values[x], t2, acc2, pm2)))
        if not kids:
            break
        kids.sort(key=lambda kid: -kid[0])  # stable: ties keep their order
        beam, states, per = [], set(), {}
        for _, kid in kids:
            key = (frozenset(x for x in kid[0] if zob[x] != 0), kid[0][-1])
            if key in states or per.get(kid[0][-1], 0) >= per_end:
                continue
            states.add(key)
            per[kid[0][-1]] = per.get(kid[0][-1], 0) + 1
            beam.append(kid)
            if len(beam) == width:
                break
    scores = np.array([_score(np.array([b[0]]), values, times, True, objective, leftover)[0][0] for b in beam])
    top = scores.max()
    return [b[0] for b, sc in zip(beam, scores) if sc >= top - 1e-9 * max(1.0, abs(top))]


@example(seed=0, n=97, width=7, per_end=1, rank=2, cut=0, unkeyed=0.0, ties=True)  # paths tied up to rounding
@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 10_000), n=st.integers(60, 140), width=st.integers(1, 24), per_end=st.integers(1, 4),
       rank=st.sampled_from([0, 2]), cut=st.integers(0, 3), unkeyed=st.sampled_from([0.0, 0.5, 0.9]),
       ties=st.booleans())
def test_the_compiled_beam_is_the_plain_beam(seed, n, width, per_end, rank, cut, unkeyed, ties):
    # viewpoint sets of one to three 64-bit words, some viewpoints left out of the sets' keys,
    # and (with ``ties``) many equal scores; the kernel's streaming buckets and bit sets must
    # give exactly the beam that sorts every child and searches the paths
    steps = 10
    rng, values, times, nb, ptr, cand, allowed, base = kernel_instance(seed, n, steps, 6)
    if ties:
        values = rng.integers(0, 3, n) / 2.0
        times = rng.integers(1, 3, (n, n)).astype(float)
    blocked = block_unused(rng, n, base)
    prefix = base[: cut + 1].copy()
    zob = rng.integers(1, 2**62, n, dtype=np.int64)
    zob[rng.random(n) < unkeyed] = 0
    objective = "expected-time" if rank == 2 else "ratio"
    out = K.beam_path(values, times, ptr, cand, blocked, prefix, steps, width, per_end, OBJECTIVES.index(objective),
                      rank, 0.5, True, values.sum(), 3.0, zob)
    want = reference_beam(values, times, nb, blocked, prefix.tolist(), steps, width, per_end, objective, rank, 0.5,
                          3.0, zob)
    assert out[out >= 0].tolist() in want


@pytest.mark.parametrize("objective", ["ratio", "best-prefix", "expected-time"])
def test_path_quality_scores_a_plan_as_the_planner_did(objective):
    for seed in range(5):
        values, times, steps = instance(seed)
        plan = aco.plan_search_path(values, times, start=0, max_steps=steps, seed=seed, objective=objective)
        assert aco.path_quality(plan.path, values, times, objective=objective) == pytest.approx(plan.quality)
    with pytest.raises(aco.ACOError, match="objective"):
        aco.path_quality([0, 1], values, times, objective="fastest")


def test_visited_viewpoints_are_skipped_and_warm_start_is_accepted():
    values, times, steps = instance(1)
    first = aco.plan_search_path(values, times, start=0, max_steps=steps, seed=0)
    again = aco.plan_search_path(values, times, start=0, max_steps=steps, seed=1, warm_start=first, iterations=5)
    assert again.quality >= first.quality - 1e-12
    skip = aco.plan_search_path(values, times, start=0, max_steps=2, seed=0, visited=[int(first.path[1])])
    assert int(first.path[1]) not in skip.path.tolist()


def test_path_quality_checks_its_leftover_time():
    times = np.ones((3, 3))
    with pytest.raises(aco.ACOError, match="leftover_time: expected a finite number"):
        aco.path_quality([0, 1], [0.0, 1.0, 1.0], times, objective="expected-time", leftover_time=-2.0)
    with pytest.raises(aco.ACOError, match="applies to objective"):
        aco.path_quality([0, 1], [0.0, 1.0, 1.0], times, leftover_time=2.0)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(values=[1.0, np.nan], times=np.ones((2, 2))), "finite"),
        (dict(values=[1.0, 2.0], times=np.ones((2, 3))), "square"),
        (dict(values=[1.0, 2.0], times=-np.ones((2, 2))), "non-negative"),
        (dict(values=[], times=np.ones((0, 0))), "non-empty"),
        (dict(values=[1.0, 2.0], times=np.ones((2, 2)), start=5), r"start: expected an index in \[0, 2\), got 5"),
        (dict(values=[1.0, 2.0], times=np.ones((2, 2)), objective="fast"), "objective"),
        (dict(values=[1.0, 2.0], times=np.ones((2, 2)), per_end=0), "per_end: expected an integer of at least 1, got 0"),
        (dict(values=[1.0, 2.0], times=np.ones((2, 2)), beam=-1), "beam: expected an integer of at least 0"),
        (dict(values=[1.0, 2.0], times=np.ones((2, 2)), reroute=2.5), "reroute: expected an integer"),
        (dict(values=[1.0, 2.0], times=np.ones((2, 2)), scout=-1), "scout: expected an integer of at least 0, got -1"),
        (dict(values=[1.0, 2.0], times=np.ones((2, 2)), key_shares=[1.0, -0.5]),
         r"key_shares: expected numbers of at least 0 or None, got \[1.0, -0.5\]"),
        (dict(values=[1.0, 2.0], times=np.ones((2, 2)), key_shares=[np.nan]), "key_shares: expected numbers"),
        (dict(values=[1.0, 2.0], times=np.ones((2, 2)), key_shares=()), "key_shares: expected at least one share"),
        (dict(values=[1.0, 2.0], times=np.ones((2, 2)), key_shares=0.5), "key_shares: expected a sequence of shares"),
        (dict(values=[1.0, 2.0], times=np.ones((2, 2)), relocate="yes"), "relocate: expected True, False or None"),
        (dict(values=[1.0, 2.0], times=np.ones((2, 2)), objective="expected-time", leftover_time=-1.0),
         "leftover_time: expected a finite number of seconds of at least 0, got -1.0"),
        (dict(values=[1.0, 2.0], times=np.ones((2, 2)), objective="expected-time", leftover_time=np.inf), "leftover_time"),
        (dict(values=[1.0, 2.0], times=np.ones((2, 2)), leftover_time=5.0),
         "leftover_time: applies to objective \"expected-time\" only, got objective 'ratio'"),
        (dict(values=[1.0, 2.0], times=np.ones((2, 2)), neighbours=[[1]]), "neighbours: expected 2 adjacency lists, got 1"),
        (dict(values=[1.0, 2.0], times=np.ones((2, 2)), neighbours=[[1], [3]]), r"neighbours\[1\]: expected indices in \[0, 2\), got \[3\]"),
        (dict(values=[1.0, 2.0], times=np.ones((2, 2)), neighbours=[["b"], [0]]), "neighbours: expected sequences of integer indices"),
    ],
)
def test_bad_inputs(kwargs, match):
    kwargs.setdefault("start", 0)
    with pytest.raises(aco.ACOError, match=match):
        aco.plan_search_path(seed=0, **kwargs)


def test_candidate_lists_drop_self_moves_and_repeats_and_keep_the_order():
    ptr, cand = _candidate_lists([[2, 0, 2, 1], np.array([1, 0]), [], (0, 1, 0)], 4)
    rows = [cand[ptr[i]:ptr[i + 1]].tolist() for i in range(4)]
    assert rows == [[2, 1], [0], [], [0, 1]]


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 10_000), k=st.integers(1, 6), steps=st.integers(1, 8))
def test_the_compiled_trail_update_is_eq5_on_the_candidates(seed, k, steps):
    # the same numbers as evaporating, depositing and clamping the candidate trails with numpy
    rng = np.random.default_rng(seed)
    n = 12
    ptr, cand = _candidate_lists([rng.choice(n, size=k, replace=False) for _ in range(n)], n)
    rows = np.repeat(np.arange(n), np.diff(ptr))
    tau = rng.random((n, n)) * 2
    dep = rng.permutation(n)[: steps + 1]
    lo, hi = sorted(rng.random(2) * 1.5)
    want = tau.copy()
    want[rows, cand] *= 1.0 - 0.1
    want[dep[:-1], dep[1:]] += 0.7
    want[rows, cand] = np.clip(want[rows, cand], lo, hi)
    K.update_trails(tau, ptr, cand, dep, 0.7, 0.1, lo, hi)
    np.testing.assert_array_equal(tau, want)


def construct_reference(values, times, ptr, cand, tau, alpha, beta, start, steps, u, visited_init):
    """Eq. 3-4 read plainly, one ant and one move at a time (the compiled kernel's reference)."""
    paths = np.full((len(u), steps + 1), -1, dtype=np.int64)
    for a in range(len(u)):
        visited = visited_init.copy()
        cur = start
        paths[a, 0] = cur
        visited[cur] = True
        for step in range(1, steps + 1):
            moves = cand[ptr[cur]:ptr[cur + 1]]
            w = []
            for j in moves:
                eta = values[j] / times[cur, j] if times[cur, j] > 0 else values[j] * 1e9
                w.append(0.0 if visited[j] else (tau[cur, j] ** alpha) * (eta ** beta) if eta > 0 else 1e-300)
            if sum(w) <= 0:
                break
            r, acc, nxt = u[a, step - 1] * sum(w), 0.0, -1
            for j, p in zip(moves, w):
                acc += p
                if p > 0 and r < acc:
                    nxt = j
                    break
            if nxt < 0:
                nxt = [j for j, p in zip(moves, w) if p > 0][-1]
            paths[a, step] = nxt
            visited[nxt] = True
            cur = nxt
    return paths


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 10_000), plain=st.booleans())
def test_ants_choose_their_moves_as_eq_3_and_4_say(seed, plain):
    # the kernel reuses the first move's weights for every ant and skips the powers at
    # alpha = beta = 1: the same paths as computing every weight afresh, draw for draw
    rng = np.random.default_rng(seed)
    n, steps = int(rng.integers(3, 25)), int(rng.integers(1, 8))
    rng_, values, times, nb, ptr, cand, allowed, _ = kernel_instance(seed, n, steps, min(n - 1, 4))
    values[rng.random(n) < 0.3] = 0.0
    times[rng.random((n, n)) < 0.05] = 0.0
    tau = rng.random((n, n)) + 0.01
    alpha, beta = (1.0, 1.0) if plain else (float(rng.random() * 2), float(rng.random() * 3))
    u = rng.random((6, steps))
    vis = rng.random(n) < 0.2
    vis[0] = False
    got = K.construct_paths(values, times, ptr, cand, tau, alpha, beta, 0, steps, u, vis)
    np.testing.assert_array_equal(got, construct_reference(values, times, ptr, cand, tau, alpha, beta, 0, steps, u, vis))


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 10_000), scout=st.sampled_from([0, 8]), share=st.sampled_from([None, 0.5, 2.0]))
def test_each_key_share_adds_a_beam_that_can_only_help(seed, scout, share):
    # with nothing after the beams, a further key share is one more beam whose path is kept
    # only if it is better, whether a scout found q first or not
    n, steps = 40, 8
    rng, values, times, nb, *_ = kernel_instance(seed, n, steps, 6)
    kw = dict(start=0, neighbours=nb, max_steps=steps, seed=seed, iterations=0, local_search=False, regrow=0,
              beam=32, scout=scout)
    one = aco.plan_search_path(values, times, key_shares=(1.0,), **kw)
    two = aco.plan_search_path(values, times, key_shares=(1.0, share), **kw)
    assert two.quality >= one.quality
    assert len(set(two.path.tolist())) == two.path.size <= steps + 1
    assert all(b in nb[a] for a, b in zip(two.path[:-1], two.path[1:]))
