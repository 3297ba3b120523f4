"""Active object search: the online searcher and its methods, search bags, the environment model,
viewpoint values, and the simulated trial."""

from chainsearch.search.bags import Replay, record, replay
from chainsearch.search.baselines import CoverageSearcher, OracleSearcher, RandomSearcher
from chainsearch.search.model import (ENVIRONMENT_TEMPLATE, compiled_environment, detection_evidence, environment_model,
                                      pairwise_table)
from chainsearch.search.model_based import ChainGraphSearcher, GreedySearcher, ProbabilityOnlySearcher
from chainsearch.search.plot import plot_searcher, plot_trial
from chainsearch.search.options import RobotModel, SearchOptions
from chainsearch.search.decision import Decision, Leg, SearcherState
from chainsearch.search.floor import camera_floor
from chainsearch.search.incremental import IncrementalModel, ModelChange
from chainsearch.search.searcher import Searcher, default_parameters, methods, register_method
from chainsearch.search.simulation import TrialResult, run_trial
from chainsearch.search.value import mutual_information_2x2, viewpoint_values

__all__ = [
    "Searcher",
    "Decision",
    "Leg",
    "SearcherState",
    "SearchOptions",
    "RobotModel",
    "camera_floor",
    "run_trial",
    "record",
    "replay",
    "Replay",
    "plot_searcher",
    "plot_trial",
    "methods",
    "register_method",
    "TrialResult",
    "default_parameters",
    "ChainGraphSearcher",
    "ProbabilityOnlySearcher",
    "GreedySearcher",
    "CoverageSearcher",
    "RandomSearcher",
    "OracleSearcher",
    "environment_model",
    "compiled_environment",
    "IncrementalModel",
    "ModelChange",
    "detection_evidence",
    "pairwise_table",
    "ENVIRONMENT_TEMPLATE",
    "viewpoint_values",
    "mutual_information_2x2",
]
