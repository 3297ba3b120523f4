import ast
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import chainsearch as cs
from chainsearch import aco

TSPLIB = Path(__file__).resolve().parents[2] / ".." / "shared" / "data" / "real" / "tsplib"
needs_tsplib = pytest.mark.skipif(not TSPLIB.is_dir(), reason="../shared/data/real/tsplib is not available")


def optima():
    out = {}
    for line in (TSPLIB / "optimal.txt").read_text().splitlines():
        if ":" in line:
            k, v = line.split(":")
            out[k.strip()] = int(v)
    return out


def random_instance(n, seed):
    xy = np.random.default_rng(seed).random((n, 2)) * 100
    return np.floor(np.linalg.norm(xy[:, None] - xy[None], axis=-1) + 0.5)


@needs_tsplib
@pytest.mark.parametrize("name", ["eil51", "berlin52", "st70"])
def test_small_tsplib_instances_come_close_to_their_optima(name):
    _, d = aco.read_tsplib(TSPLIB / f"{name}.tsp")
    opt = optima()[name]
    tour, length = aco.solve_tsp(d, seed=0, iterations=150, local_search="2-opt")
    assert sorted(tour.tolist()) == list(range(len(d)))
    assert length == aco.tour_length(tour, d)
    assert length <= opt * 1.01


@needs_tsplib
def test_tsplib_reader_uses_nint_distances():
    xy, d = aco.read_tsplib(TSPLIB / "berlin52.tsp")
    assert xy.shape == (52, 2) and d.dtype == np.int64
    assert d[0, 1] == int(np.floor(np.hypot(*(xy[0] - xy[1])) + 0.5))
    # the published optimal tour of berlin52 has length 7542 under this convention
    assert optima()["berlin52"] == 7542


@settings(max_examples=25, deadline=None)
@given(n=st.integers(3, 25), seed=st.integers(0, 10_000), ls=st.sampled_from([None, "2-opt", "2-opt+or-opt"]))
def test_tours_are_permutations_and_seeds_reproduce(n, seed, ls):
    d = random_instance(n, seed)
    a = aco.solve_tsp(d, seed=seed, iterations=10, local_search=ls)
    b = aco.solve_tsp(d, seed=seed, iterations=10, local_search=ls)
    assert sorted(a.tour.tolist()) == list(range(n))
    assert a.length == pytest.approx(aco.tour_length(a.tour, d))
    np.testing.assert_array_equal(a.tour, b.tour)
    # never worse than a nearest-neighbour tour, which seeds the colony
    assert a.history[-1][2] <= a.history[0][2]


def test_local_search_never_lengthens_a_tour():
    from chainsearch.aco import _tsp_kernels as K

    d = random_instance(60, 3)
    nn = aco.nearest_neighbours(d, 10)
    for seed in range(10):
        tour = np.random.default_rng(seed).permutation(60)
        before = aco.tour_length(tour, d)
        K.two_opt(tour, d, nn)
        mid = aco.tour_length(tour, d)
        K.or_opt(tour, d, nn, 3)
        after = aco.tour_length(tour, d)
        assert sorted(tour.tolist()) == list(range(60))
        assert after <= mid <= before


@pytest.mark.parametrize(
    "dist, match",
    [
        (np.ones((3, 4)), "square"),
        (np.array([[0, 1, -1], [1, 0, 1], [-1, 1, 0]]), "non-negative"),
        (np.array([[0, 1, np.nan], [1, 0, 1], [np.nan, 1, 0]]), "finite"),
        (np.array([[0, 1], [1, 0]]), "at least 3 cities"),
        (np.array([[0, 1, 2], [3, 0, 1], [2, 1, 0]]), "symmetric"),
    ],
)
def test_bad_matrices(dist, match):
    with pytest.raises(aco.ACOError, match=match):
        aco.solve_tsp(dist, seed=0)
    with pytest.raises(cs.ChainsearchError):  # registered under the package's root error
        aco.solve_tsp(dist, seed=0)


def test_bad_tsplib_files(tmp_path):
    (tmp_path / "a.tsp").write_text("NAME: a\nEDGE_WEIGHT_TYPE: GEO\nNODE_COORD_SECTION\n1 0 0\nEOF\n")
    with pytest.raises(aco.ACOError, match="EDGE_WEIGHT_TYPE: expected EUC_2D, got 'GEO'"):
        aco.read_tsplib(tmp_path / "a.tsp")
    (tmp_path / "b.tsp").write_text("EDGE_WEIGHT_TYPE: EUC_2D\nNODE_COORD_SECTION\n1 0 zero\nEOF\n")
    with pytest.raises(aco.ACOError, match="line 3: expected numbers"):
        aco.read_tsplib(tmp_path / "b.tsp")


def test_nothing_under_aco_imports_other_chainsearch_code_but_the_exception_base():
    root = Path(aco.__file__).parent
    for path in root.glob("*.py"):
        tree = ast.parse(path.read_text())
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom) and node.module:
                mod = node.module
            elif isinstance(node, ast.Import):
                for alias in node.names:
                    assert not alias.name.startswith("chainsearch") or alias.name.startswith("chainsearch.aco"), path
                    assert alias.name != "chainsearch.exceptions" or path.name == "_common.py", path
                continue
            else:
                continue
            if node.level == 0 and mod.startswith("chainsearch"):
                # the exception base (which imports nothing), so that ACOError is a ChainsearchError
                assert mod.startswith("chainsearch.aco") or (mod == "chainsearch.exceptions" and path.name == "_common.py"), \
                    f"{path.name} imports {mod}"
            assert mod.split(".")[0] in {"chainsearch", "numpy", "numba", "__future__", "time", "os", "pathlib", "collections", "typing", "enum", "dataclasses"}, f"{path.name} imports {mod}"


@settings(max_examples=60, deadline=None)
@given(n=st.integers(1, 40), k=st.integers(0, 45), seed=st.integers(0, 2**32 - 1), levels=st.integers(1, 6))
def test_nearest_neighbours_are_a_stable_argsorts_first_k(n, k, seed, levels):
    rng = np.random.default_rng(seed)
    d = rng.integers(0, levels, (n, n)).astype(float)  # few levels: many ties
    got = aco.nearest_neighbours(d, k)
    np.fill_diagonal(d, np.inf)
    expected = np.argsort(d, axis=1, kind="stable")[:, : min(k, n - 1)]
    np.testing.assert_array_equal(got, expected)


@pytest.mark.parametrize(("dist", "k", "match"), [
    (np.zeros((2, 3)), 1, "square"),
    (np.array([[0.0, np.nan], [1.0, 0.0]]), 1, "finite"),
    (np.zeros((3, 3)), -1, "non-negative"),
])
def test_nearest_neighbours_bad_input(dist, k, match):
    with pytest.raises(aco.ACOError, match=match):
        aco.nearest_neighbours(dist, k)
