"""A standalone max-min ant system for tours and for search paths.

This package imports numpy and numba only, and of chainsearch only its exception base (so
``ACOError`` is a ``ChainsearchError``); it serves any routing problem::

    from chainsearch import aco
    tour, length = aco.solve_tsp(dist, seed=0)
    path, quality = aco.plan_search_path(values, times, start=0, seed=0)
"""

from chainsearch.aco._common import ACOError
from chainsearch.aco.search_path import PathPlan, path_quality, plan_search_path
from chainsearch.aco.tsp import TourResult, nearest_neighbours, read_tsplib, solve_tsp, tour_length

__all__ = [
    "ACOError",
    "solve_tsp",
    "read_tsplib",
    "tour_length",
    "nearest_neighbours",
    "TourResult",
    "plan_search_path",
    "path_quality",
    "PathPlan",
]
