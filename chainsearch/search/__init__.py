"""Active object search: the environment model, viewpoint values, the agent and its baselines."""

from chainsearch.search.agent import TrialResult, default_parameters, methods, register_method, run_trial
from chainsearch.search.model import ENVIRONMENT_TEMPLATE, detection_evidence, environment_model, pairwise_table
from chainsearch.search.value import mutual_information_2x2, viewpoint_values

__all__ = [
    "run_trial",
    "methods",
    "register_method",
    "TrialResult",
    "default_parameters",
    "environment_model",
    "detection_evidence",
    "pairwise_table",
    "ENVIRONMENT_TEMPLATE",
    "viewpoint_values",
    "mutual_information_2x2",
]
