"""The exception hierarchy of chainsearch.

Every error the package raises on purpose derives from :class:`ChainsearchError`, and each
subclass also derives from the builtin exception it refines, so ``except ValueError`` keeps
working for callers who do not know this package.
"""

from __future__ import annotations

from abc import ABCMeta

__all__ = [
    "ChainsearchError",
    "ModelError",
    "EvidenceError",
    "InferenceError",
    "FormatError",
    "DataError",
    "NotFittedError",
    "MapError",
]


class ChainsearchError(Exception, metaclass=ABCMeta):
    """Root of all errors raised by chainsearch.

    The standalone ant colony package defines its own ``ACOError(ValueError)`` (it imports
    nothing from chainsearch); it is registered here, so ``except ChainsearchError`` catches it.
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


class NotFittedError(ChainsearchError, ValueError, AttributeError):
    """A learner was used before ``fit`` was called."""


def _register_standalone_errors() -> None:
    from chainsearch.aco._common import ACOError

    ChainsearchError.register(ACOError)


_register_standalone_errors()
