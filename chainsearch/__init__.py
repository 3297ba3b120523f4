"""chainsearch: active object search with chain graphs, MCMC, node maps and ant colonies.

The public API is re-exported here; see ``__all__``.
"""

from __future__ import annotations

import importlib
from importlib.metadata import PackageNotFoundError, version
from typing import TYPE_CHECKING, Any

from chainsearch.exceptions import (
    ChainsearchError,
    ChainsearchWarning,
    DataError,
    DependencyError,
    EvidenceError,
    FormatError,
    InferenceError,
    MapError,
    ModelError,
    OptionError,
    OutputError,
    SearchError,
    WorldError,
)

try:  # one version, in pyproject.toml; read from the installed metadata (a wheel, or an editable install)
    __version__ = version("chainsearch")
except PackageNotFoundError:  # pragma: no cover  (a source tree on sys.path that was never installed)
    __version__ = "0+unknown"

# Everything else loads on first use (PEP 562), so ``from chainsearch import aco`` costs numpy and
# numba only, and ``import chainsearch`` stays quick: name -> the module that defines it.
_LAZY = {
    **dict.fromkeys(["SampleResult", "compare_samplers", "plot_sampler_comparison", "exact_joint", "exact_marginals",
                     "log_probability_of_evidence", "probability_of_evidence", "register_sampler", "sample",
                     "samplers"], "chainsearch.inference"),
    **dict.fromkeys(["SearchParameters", "fit_counts", "fit_potentials", "fit_search_parameters", "read_pairs",
                     "validate_pairs", "write_pairs"], "chainsearch.learning"),
    **dict.fromkeys(["OccupancyGrid", "Viewpoints", "build_node_map", "plot_node_map", "viewpoints"], "chainsearch.maps"),
    **dict.fromkeys(["ChainGraph", "Factor", "build_model", "load_model", "save_model", "to_document"],
                    "chainsearch.model"),
    **dict.fromkeys(["from_pgmpy", "to_pgmpy", "read_bif"], "chainsearch.interop"),
}
_SUBPACKAGES = ("aco", "datasets", "experiments", "interop", "search", "world", "model", "inference", "learning",
                "maps")


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        value = getattr(importlib.import_module(_LAZY[name]), name)
    elif name in _SUBPACKAGES:
        value = importlib.import_module(f"chainsearch.{name}")
    else:
        raise AttributeError(f"module 'chainsearch' has no attribute {name!r}")
    globals()[name] = value   # later lookups skip this function
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY) | set(_SUBPACKAGES))


if TYPE_CHECKING:  # pragma: no cover  (for type checkers and editors: the names as if imported)
    from chainsearch import aco, datasets, experiments, interop, search, world
    from chainsearch.inference import (SampleResult, compare_samplers, exact_joint, exact_marginals,
                                       log_probability_of_evidence, plot_sampler_comparison,
                                       probability_of_evidence, register_sampler, sample, samplers)
    from chainsearch.interop import from_pgmpy, read_bif, to_pgmpy
    from chainsearch.learning import (SearchParameters, fit_counts, fit_potentials, fit_search_parameters,
                                      read_pairs, validate_pairs, write_pairs)
    from chainsearch.maps import OccupancyGrid, Viewpoints, build_node_map, plot_node_map, viewpoints
    from chainsearch.model import ChainGraph, Factor, build_model, load_model, save_model, to_document

__all__ = [
    "ChainsearchError",
    "ModelError",
    "EvidenceError",
    "InferenceError",
    "FormatError",
    "DataError",
    "ChainGraph",
    "Factor",
    "build_model",
    "to_document",
    "load_model",
    "save_model",
    "from_pgmpy",
    "to_pgmpy",
    "read_bif",
    "exact_marginals",
    "exact_joint",
    "probability_of_evidence",
    "log_probability_of_evidence",
    "sample",
    "samplers",
    "register_sampler",
    "SampleResult",
    "compare_samplers",
    "plot_sampler_comparison",
    "SearchParameters",
    "fit_search_parameters",
    "fit_counts",
    "fit_potentials",
    "read_pairs",
    "write_pairs",
    "validate_pairs",
    "OccupancyGrid",
    "build_node_map",
    "plot_node_map",
    "viewpoints",
    "Viewpoints",
    "MapError",
    "WorldError",
    "OutputError",
    "SearchError",
    "OptionError",
    "DependencyError",
    "ChainsearchWarning",
    "aco",
    "world",
    "search",
    "experiments",
    "datasets",
    "interop",
    "__version__",
]
