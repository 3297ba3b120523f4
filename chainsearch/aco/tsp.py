"""The max-min ant system (Stutzle & Hoos, 2000) for the symmetric travelling salesman problem.

Follows the reference settings of ACOTSP: ``alpha = 1``, ``beta = 2``, candidate lists of the 20
nearest neighbours, ``tau_max = 1 / (rho * L_best)``, ``tau_min`` from ``p_best = 0.05``,
iteration-best deposits with the best-so-far tour mixed in more and more often, and pheromone
re-initialisation when the colony stagnates (lambda-branching factor near 1 and no improvement for
a while). Without local search ``rho = 0.02`` and one ant per city; with local search (2-opt with
don't-look bits, then Or-opt) ``rho = 0.2`` and 25 ants.
"""

from __future__ import annotations

import math
import os
import time
from pathlib import Path

import numpy as np

from chainsearch.aco import _tsp_kernels as K
from chainsearch.aco._common import ACOError, check_colony, check_memory, check_seed

#: A tour replaces the best only if it is shorter by more than this (rounding is no improvement).
IMPROVEMENT = 1e-12

__all__ = ["solve_tsp", "read_tsplib", "tour_length", "TourResult", "nearest_neighbours"]


class TourResult(tuple):
    """``(tour, length)``, unpackable as a pair, with the run's details as attributes.

    Parameters
    ----------
    tour : ndarray of int
        A permutation of the cities; the tour closes from the last back to the first.
    length : float
        The tour's length.
    iterations : int
        Colony iterations run.
    seconds : float
        Wall time of the run.
    history : list of (iteration, seconds, length)
        Every improvement of the best-so-far tour.

    Examples
    --------
    >>> from chainsearch import aco
    >>> d = np.array([[0, 1, 2, 1], [1, 0, 1, 2], [2, 1, 0, 1], [1, 2, 1, 0]], float)
    >>> result = aco.solve_tsp(d, seed=0, iterations=10)
    >>> tour, length = result
    >>> length, result.iterations
    (4.0, 10)
    """

    def __new__(cls, tour, length, iterations, seconds, history):
        obj = super().__new__(cls, (tour, length))
        obj.tour, obj.length = tour, length
        obj.iterations, obj.seconds, obj.history = iterations, seconds, history
        return obj

    def __init__(self, tour, length, iterations, seconds, history) -> None:  # noqa: D107  (set in __new__)
        super().__init__()


def _check_dist(dist) -> np.ndarray:
    d = np.asarray(dist)
    if d.ndim != 2 or d.shape[0] != d.shape[1]:
        raise ACOError(f"dist: expected a square matrix, got shape {d.shape}")
    if d.shape[0] < 3:
        raise ACOError(f"dist: expected at least 3 cities, got {d.shape[0]}")
    if not np.issubdtype(d.dtype, np.number):
        raise ACOError(f"dist: expected numbers, got dtype {d.dtype}")
    if not np.isfinite(d).all():
        raise ACOError("dist: expected finite distances, got NaN or infinity")
    if (d < 0).any():
        i, j = np.argwhere(d < 0)[0]
        raise ACOError(f"dist: expected non-negative distances, got {d[i, j]} at ({i}, {j})")
    if not np.array_equal(d, d.T):
        raise ACOError("dist: expected a symmetric matrix (solve_tsp is for the symmetric TSP)")
    top = float(d.max())
    if top == 0:
        raise ACOError("dist: every distance is 0 (every tour has length 0: nothing to optimise)")
    if not math.isfinite(top * d.shape[0]):
        raise ACOError(f"dist: distances up to {top:g} over {d.shape[0]} cities: a tour's length would overflow "
                       "(scale the distances down)")
    return d


def nearest_neighbours(dist: np.ndarray, k: int) -> np.ndarray:
    """The indices of each city's ``k`` nearest other cities, nearest first (ties by index).

    Parameters
    ----------
    dist : (n, n) array_like
        Any finite square matrix (row ``i`` holds the distances from ``i``); the diagonal is
        ignored.
    k : int
        Neighbours per city; at most ``n - 1`` are returned.

    Returns
    -------
    ndarray of int, shape (n, min(k, n - 1))
        Row ``i`` lists the cities nearest to ``i``.

    Raises
    ------
    ACOError
        If ``dist`` is not square or not finite off the diagonal, or ``k`` is negative.

    Examples
    --------
    >>> d = np.array([[0, 2, 1, 2], [2, 0, 3, 1], [1, 3, 0, 1], [2, 1, 1, 0]], float)
    >>> nearest_neighbours(d, 2).tolist()
    [[2, 1], [3, 0], [0, 3], [1, 2]]
    """
    d = np.asarray(dist, dtype=np.float64)
    if d.ndim != 2 or d.shape[0] != d.shape[1]:
        raise ACOError(f"dist: expected a square matrix, got shape {d.shape}")
    n = d.shape[0]
    if not np.isfinite(d[~np.eye(n, dtype=bool)]).all():
        raise ACOError("dist: expected finite distances off the diagonal, got NaN or infinity")
    if isinstance(k, bool) or not isinstance(k, (int, np.integer)) or k < 0:
        raise ACOError(f"k: expected a non-negative integer, got {k!r}")
    k = min(int(k), n - 1)
    if k <= 0:
        return np.zeros((n, 0), dtype=np.int64)
    return K.nearest(np.ascontiguousarray(d), k)


def tour_length(tour, dist) -> float:
    """The length of a closed tour.

    Parameters
    ----------
    tour : sequence of int
        A permutation of the cities; the tour returns from the last to the first.
    dist : (n, n) array_like
        Distances.

    Returns
    -------
    float
        The sum of the distances along the tour, the closing edge included.

    Examples
    --------
    >>> d = np.array([[0, 1, 2], [1, 0, 3], [2, 3, 0]], float)
    >>> tour_length([0, 1, 2], d)
    6.0
    """
    t = np.asarray(tour)
    return float(np.asarray(dist)[t, np.roll(t, -1)].sum())


def _local_search(tour_closed: np.ndarray, dist: np.ndarray, nn: np.ndarray, or_opt: bool) -> np.ndarray:
    t = tour_closed[:-1].copy()
    K.two_opt(t, dist, nn)
    if or_opt:
        while K.or_opt(t, dist, nn, 3) and K.two_opt(t, dist, nn):
            pass
    return np.append(t, t[0])


def solve_tsp(
    dist,
    *,
    seed: int | np.random.Generator | None = None,
    time_limit: float | None = None,
    iterations: int | None = None,
    local_search: str | None = None,
    n_ants: int | None = None,
    rho: float | None = None,
    alpha: float = 1.0,
    beta: float = 2.0,
    candidates: int = 20,
    p_best: float = 0.05,
    target: float | None = None,
) -> TourResult:
    """Solve a symmetric TSP with MMAS; returns ``(tour, length)`` (a [`TourResult`][chainsearch.aco.TourResult]).

    Parameters
    ----------
    dist : (n, n) array_like
        Symmetric, non-negative distances.
    seed : int, Generator or None
        The same seed gives the same tour.
    time_limit : float, optional
        Seconds of search; ``iterations`` caps the count. Without either, 1,000 iterations.
    iterations : int, optional
        The number of colony iterations (at most, with ``time_limit``).
    local_search : {None, '2-opt', '2-opt+or-opt'}
        Applied to every ant's tour.
    n_ants, rho, alpha, beta, candidates, p_best
        MMAS settings; ``n_ants`` and ``rho`` default to the reference values above.
    target : float, optional
        Stop as soon as a tour this short is found.

    Returns
    -------
    TourResult
        ``(tour, length)`` with the run's iterations, seconds and history.

    Raises
    ------
    ACOError
        On a non-square, asymmetric, negative or non-finite matrix, fewer than 3 cities, or an
        unknown local search.

    Examples
    --------
    >>> pts = np.array([[0, 0], [0, 1], [1, 1], [1, 0], [0.5, -0.2]])
    >>> d = np.linalg.norm(pts[:, None] - pts[None], axis=-1)
    >>> tour, length = solve_tsp(d, seed=0, iterations=50)
    >>> round(length, 3)
    4.077
    """
    check_colony(n_ants=n_ants, iterations=iterations, time_limit=time_limit, alpha=alpha, beta=beta, rho=rho,
                 p_best=p_best, candidates=candidates)
    if target is not None and not (isinstance(target, (int, float, np.integer, np.floating))
                                   and not isinstance(target, bool) and math.isfinite(target)):
        raise ACOError(f"target: expected a finite tour length or None, got {target!r}")
    if local_search not in (None, "2-opt", "2-opt+or-opt"):
        raise ACOError(f"local_search: expected None, '2-opt' or '2-opt+or-opt', got {local_search!r}")
    n = np.shape(dist)[0] if np.ndim(dist) == 2 else 0
    check_memory(6 * 8 * n * n, f"dist: a TSP of {n} cities")   # the solver's six n x n arrays of float64
    d = _check_dist(dist)
    rng = check_seed(seed)
    n = d.shape[0]
    ls = local_search is not None
    m = n_ants if n_ants is not None else (min(25, n) if ls else n)
    rho = rho if rho is not None else (0.2 if ls else 0.02)
    if iterations is None and time_limit is None:
        iterations = 1000
    nn = nearest_neighbours(d, candidates)
    dist_f = d.astype(np.float64)
    with np.errstate(divide="ignore"):
        eta = np.where(dist_f > 0, 1.0 / np.where(dist_f > 0, dist_f, 1.0), 1.0 / 0.1)
    eta_beta = eta**beta
    # Initial best from a nearest-neighbour tour (as ACOTSP sets its first trail level).
    start_tour = np.zeros(n + 1, dtype=np.int64)
    seen = np.zeros(n, dtype=bool)
    seen[0] = True
    for k in range(1, n):
        row = np.where(seen, np.inf, dist_f[start_tour[k - 1]])
        start_tour[k] = int(np.argmin(row))
        seen[start_tour[k]] = True
    best_tour = start_tour
    if ls:
        best_tour = _local_search(best_tour, d, nn, local_search == "2-opt+or-opt")
    best_len = float(K.tour_lengths(best_tour[None, :], d)[0])
    p_x = np.exp(np.log(p_best) / n)
    avg = (nn.shape[1] + 1) / 2.0

    def bounds(length):
        t_max = 1.0 / (rho * length)
        return t_max * (1.0 - p_x) / (p_x * avg), t_max

    tau_min, tau_max = bounds(best_len)
    tau = np.full((n, n), tau_max)
    restart_best_len, restart_best = best_len, best_tour
    restart_iter = last_improve = 0
    history = [(0, 0.0, best_len)]
    t0 = time.perf_counter()
    it = 0
    while True:
        if iterations is not None and it >= iterations:
            break
        if time_limit is not None and time.perf_counter() - t0 >= time_limit:
            break
        if target is not None and best_len <= target:
            break
        it += 1
        total = K.choice_info(tau, eta_beta, alpha)
        starts = rng.integers(0, n, size=m)
        u = rng.random((m, n))
        tours = K.construct_tours(total, nn, starts, u)
        if ls:
            for a in range(m):
                tours[a] = _local_search(tours[a], d, nn, local_search == "2-opt+or-opt")
        lengths = K.tour_lengths(tours, d)
        ib = int(np.argmin(lengths))
        ib_len = float(lengths[ib])
        if ib_len < best_len - IMPROVEMENT:
            best_len, best_tour = ib_len, tours[ib].copy()
            last_improve = it
            history.append((it, time.perf_counter() - t0, best_len))
            tau_min, tau_max = bounds(best_len)
        if ib_len < restart_best_len - IMPROVEMENT:
            restart_best_len, restart_best = ib_len, tours[ib].copy()
        # ACOTSP's schedule: the best tour since the last restart deposits more and more often.
        since = it - restart_iter
        u_gb = 25 if since < 25 else 5 if since < 75 else 3 if since < 125 else 2 if since < 250 else 1
        if it % u_gb == 0:
            dep, dep_len = restart_best, restart_best_len
        else:
            dep, dep_len = tours[ib], ib_len
        K.deposit_tour(tau, dep, 1.0 / dep_len, rho, tau_min, tau_max)
        if it % 100 == 0 and it - last_improve > 250:
            if K.branching_factor(tau, nn, 0.05) < 1.00001 * 2 or it - last_improve > 1000:
                tau[:] = tau_max
                restart_best_len, restart_best = np.inf, best_tour
                restart_iter = it
    tour = best_tour[:-1].copy()
    # Present the tour from city 0 for readability.
    tour = np.roll(tour, -int(np.flatnonzero(tour == 0)[0]))
    return TourResult(tour, float(best_len), it, time.perf_counter() - t0, history)


def read_tsplib(path: str | os.PathLike) -> tuple[np.ndarray, np.ndarray]:
    """Read a TSPLIB file with ``EDGE_WEIGHT_TYPE: EUC_2D``.

    Parameters
    ----------
    path : path-like
        A ``.tsp`` file.

    Returns
    -------
    coords : (n, 2) ndarray
        The cities' coordinates.
    dist : (n, n) ndarray of int64
        ``nint`` of the Euclidean distances, the TSPLIB convention under which the published
        optima hold.

    Raises
    ------
    ACOError
        If the file is missing, not EUC_2D, or its coordinates are malformed.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> from chainsearch import aco
    >>> f = pathlib.Path(tempfile.mkdtemp()) / "square.tsp"
    >>> lines = ["NAME: square", "TYPE: TSP", "DIMENSION: 4", "EDGE_WEIGHT_TYPE: EUC_2D",
    ...          "NODE_COORD_SECTION", "1 0 0", "2 0 10", "3 10 10", "4 10 0", "EOF"]
    >>> _ = f.write_text("\\n".join(lines))
    >>> xy, dist = aco.read_tsplib(f)
    >>> dist[0].tolist(), aco.solve_tsp(dist, seed=0, iterations=5).length
    ([0, 10, 14, 10], 40.0)
    """
    path = Path(path)
    try:
        lines = path.read_text().splitlines()
    except OSError as exc:
        raise ACOError(f"{path}: cannot read the TSPLIB file ({exc.strerror})") from None
    header: dict[str, str] = {}
    coords: list[tuple[float, float]] = []
    in_coords = False
    for lineno, raw in enumerate(lines, 1):
        line = raw.strip()
        if not line:
            continue
        if line.startswith("NODE_COORD_SECTION"):
            in_coords = True
            continue
        if line.startswith("EOF"):
            break
        if in_coords:
            parts = line.split()
            if len(parts) < 3:
                raise ACOError(f"{path}: line {lineno}: expected 'index x y', got {line!r}")
            try:
                coords.append((float(parts[1]), float(parts[2])))
            except ValueError:
                raise ACOError(f"{path}: line {lineno}: expected numbers, got {line!r}") from None
        elif ":" in line:
            key, value = line.split(":", 1)
            header[key.strip().upper()] = value.strip()
    kind = header.get("EDGE_WEIGHT_TYPE")
    if kind != "EUC_2D":
        raise ACOError(f"{path}: EDGE_WEIGHT_TYPE: expected EUC_2D, got {kind!r}")
    if "DIMENSION" in header and int(header["DIMENSION"]) != len(coords):
        raise ACOError(f"{path}: DIMENSION says {header['DIMENSION']} cities, the coordinates give {len(coords)}")
    if len(coords) < 3:
        raise ACOError(f"{path}: expected at least 3 cities, got {len(coords)}")
    xy = np.array(coords)
    diff = xy[:, None, :] - xy[None, :, :]
    dist = np.floor(np.sqrt((diff**2).sum(-1)) + 0.5).astype(np.int64)
    return xy, dist
