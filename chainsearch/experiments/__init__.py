"""Experiments: many search trials over houses and methods, and the paper's tables and figure."""

from chainsearch.experiments.runner import COLUMNS, PHASES, load_checkpoint, plan_trials, plot_times, run, spl, summary

__all__ = ["run", "summary", "plan_trials", "load_checkpoint", "spl", "plot_times", "COLUMNS", "PHASES"]
