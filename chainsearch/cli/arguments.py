"""The command line's argument types: each turns one argument's text into its value, or says in one
line what was expected (argparse prints it and exits with status 2)."""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from pathlib import Path

from chainsearch.exceptions import ChainsearchError, EvidenceError, OptionError

__all__: list[str] = []


def _parse_evidence(items: Sequence[str]) -> dict[str, str]:
    out: dict[str, str] = {}
    for item in items:
        if "=" not in item:
            raise EvidenceError(f"evidence {item!r}: expected VARIABLE=STATE")
        k, v = item.split("=", 1)
        if k in out and out[k] != v:
            raise EvidenceError(f"evidence {k}: given twice, as {out[k]!r} and {v!r}; expected one state")
        out[k] = v
    return out


def _number_arg(kind: type, *, low: float, strict: bool, also: tuple = (), what: str):
    """An argparse ``type`` that reads ``kind`` and refuses values below ``low`` (or at it, with
    ``strict``) other than those in ``also``, and non-finite numbers, naming ``what`` it expected."""
    import math

    def parse(text: str):
        try:
            v = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected {what}, got {text!r}") from None
        if v in also:
            return v
        if not math.isfinite(v) or v < low or (strict and v == low):
            raise argparse.ArgumentTypeError(f"expected {what}, got {text!r}")
        return v

    return parse


_positive_int = _number_arg(int, low=1, strict=False, what="a positive integer")
_non_negative_int = _number_arg(int, low=0, strict=False, what="a non-negative integer")
_jobs = _number_arg(int, low=1, strict=False, also=(-1,), what="a positive integer or -1 (all cores)")
_positive_float = _number_arg(float, low=0.0, strict=True, what="a finite positive number")


def _option(text: str) -> tuple[str, object]:
    from chainsearch.search.options import option_from_text

    try:
        return option_from_text(text)
    except OptionError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


#: The help line of every command's ``--params``.
_TARGETS_HELP = ("how each trial's target is picked: 'objects', the category of a random object (the paper's way), "
                 "or 'categories', the house's categories in turn (default: objects)")


def _targets(text: str) -> str:
    """``--targets``, checked by the experiments' own rule."""
    from chainsearch.experiments.runner import check_targets

    try:
        return check_targets(text)
    except OptionError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


_PARAMS_HELP = "search parameters from 'chainsearch fit', or the shipped 'default' or 'floors' (default: the shipped default)"


def _methods(text: str) -> list[str]:
    from chainsearch.search.searcher import methods as known

    names = [m.strip() for m in text.split(",")]
    if not text.strip() or any(not m for m in names):
        raise argparse.ArgumentTypeError(f"expected comma-separated method names from {known()}, got {text!r}")
    unknown = [m for m in names if m not in known()]
    if unknown:
        raise argparse.ArgumentTypeError(f"unknown {unknown}; expected names from {known()}")
    twice = sorted({m for m in names if names.count(m) > 1})
    if twice:
        raise argparse.ArgumentTypeError(f"each method once, got {twice} more than once")
    return names


def _start(text: str) -> tuple[float, float, float]:
    """``X,Y,YAW``: metres and radians in the house's frame."""
    import math

    parts = text.split(",")
    try:
        values = tuple(float(p) for p in parts)
    except ValueError:
        values = ()
    if len(values) != 3 or not all(math.isfinite(v) for v in values):
        raise argparse.ArgumentTypeError(f"expected X,Y,YAW (metres, metres, radians), got {text!r}")
    return values  # type: ignore[return-value]


def _params(text: str):
    """A search-parameter file (``chainsearch fit`` writes one), or a shipped set by name:
    ``default`` (the houses') or ``floors`` (the large floors', with the corridor)."""
    from chainsearch import datasets
    from chainsearch.learning.search_parameters import SearchParameters

    if text in ("default", "floors") and not Path(text).exists():
        return datasets.default_parameters() if text == "default" else datasets.floor_parameters()
    try:
        return SearchParameters.load(text)
    except (ChainsearchError, OSError) as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def _method(text: str) -> str:
    names = _methods(text)
    if len(names) != 1:
        raise argparse.ArgumentTypeError(f"expected one method name, got {text!r}")
    return names[0]


def _house(text: str):
    """A house spec by path, or by the name of a shipped house (evaluation, training or real map)."""
    from chainsearch import datasets
    from chainsearch.world import House

    if Path(text).exists():
        return House.load(text)
    return datasets.real_house(text) if text in datasets.REAL_HOUSES else datasets.house(text)


