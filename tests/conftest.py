"""Hypothesis draws the same examples on every machine and every run: a failure seen once is seen
again, by anyone."""

from hypothesis import settings

settings.register_profile("chainsearch", derandomize=True, deadline=None, print_blob=True)
settings.load_profile("chainsearch")
