"""The exception classes, one root and a subclass per kind of mistake.

Every error the package raises on purpose derives from ``ChainsearchError``, and each subclass also
derives from the builtin exception it refines, so ``except ValueError`` keeps working for callers who
do not know this package. The documentation's Errors page draws the tree.
"""

from __future__ import annotations

__all__ = [
    "ChainsearchError",
    "ModelError",
    "EvidenceError",
    "InferenceError",
    "FormatError",
    "DataError",
    "MapError",
    "WorldError",
    "OutputError",
    "OptionError",
    "SearchError",
    "DependencyError",
    "ChainsearchWarning",
]


class ChainsearchError(Exception):
    """Root of all errors raised by chainsearch.

    The standalone ant colony package's ``ACOError`` derives from it too (``chainsearch.aco``
    imports this module and nothing else of chainsearch), so ``except ChainsearchError``
    catches every error the package raises.
    """


class ModelError(ChainsearchError, ValueError):
    """A chain graph, or a call that would change one, is invalid.

    The message names the offending variables, what was expected and what was given.
    """


class EvidenceError(ChainsearchError, ValueError):
    """Evidence names an unknown variable or state, or has probability zero."""


class InferenceError(ChainsearchError, RuntimeError):
    """Inference cannot be carried out as asked (for example, a factor would be too large)."""


class FormatError(ChainsearchError, ValueError):
    """A file or document is malformed, corrupted or of an unsupported format version."""


class DataError(ChainsearchError, ValueError):
    """Tabular input data (labelled pairs, observations) does not follow its schema."""


class MapError(ChainsearchError, ValueError):
    """An occupancy grid or node map is invalid, or cannot yield what was asked."""


class WorldError(ChainsearchError, ValueError):
    """A house, a pose, a sensor or a simulation setting is invalid for the simulated world."""


class OutputError(ChainsearchError, OSError):
    """An output path (a figure, a table, a checkpoint, a parameter file) cannot be written.

    Raised before any work starts, so a long run never ends in a missing folder.
    """


class OptionError(ChainsearchError, ValueError):
    """An option or a name is not one the call knows: an unknown method, sampler or option, a
    bad option value, or a name registered twice.

    The message names the option, what was expected (the known names) and what was given.
    """


class SearchError(ChainsearchError, ValueError):
    """A frame given to a searcher is invalid: a pose outside the map, an unknown category, a
    clock going backwards.

    The searcher is unchanged by the refused frame and can go on.
    """


class DependencyError(ChainsearchError, ImportError):
    """An optional dependency that the call needs is not installed.

    The message names the package and the extra that brings it (``pip install "chainsearch[ros]"``).
    """


class ChainsearchWarning(UserWarning):
    """Root of the warnings chainsearch gives: something was done that the caller may want to know
    of (rows of a file renormalised), with the source named. Not an error: nothing was refused."""
