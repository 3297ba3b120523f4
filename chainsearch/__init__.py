"""chainsearch: active object search with chain graphs, MCMC, node maps and ant colonies.

The public API is re-exported here; see ``__all__``.
"""

from chainsearch.exceptions import (
    ChainsearchError,
    DataError,
    EvidenceError,
    FormatError,
    InferenceError,
    MapError,
    WorldError,
    OutputError,
    ModelError,
    NotFittedError,
)
from chainsearch.inference import (
    SampleResult,
    compare_samplers,
    plot_sampler_comparison,
    exact_joint,
    exact_marginals,
    log_probability_of_evidence,
    probability_of_evidence,
    register_sampler,
    sample,
    samplers,
)
from chainsearch.learning import (
    SearchParameters,
    fit_counts,
    fit_search_parameters,
    read_pairs,
    validate_pairs,
    write_pairs,
)
from chainsearch.maps import OccupancyGrid, Viewpoints, build_node_map, plot_node_map, viewpoints
from chainsearch.model import (
    ChainGraph,
    Factor,
    build_model,
    from_pgmpy,
    load_model,
    read_bif,
    save_model,
    to_document,
    to_pgmpy,
)

from chainsearch import aco, datasets, experiments, search, world  # noqa: E402  (subpackages: cs.world, cs.search, ...)

__version__ = "0.1.0"

__all__ = [
    "ChainsearchError",
    "ModelError",
    "EvidenceError",
    "InferenceError",
    "FormatError",
    "DataError",
    "NotFittedError",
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
    "aco",
    "world",
    "search",
    "experiments",
    "datasets",
    "__version__",
]
