"""Inference: exact variable elimination (and, as they land, the samplers)."""

from chainsearch.inference.exact import (
    exact_joint,
    exact_marginals,
    log_probability_of_evidence,
    probability_of_evidence,
)

__all__ = ["exact_marginals", "exact_joint", "probability_of_evidence", "log_probability_of_evidence"]
