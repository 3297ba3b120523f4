"""Experiments: many search trials over houses and methods, and the paper's tables."""

from chainsearch.experiments.runner import run, summary

__all__ = ["run", "summary"]
