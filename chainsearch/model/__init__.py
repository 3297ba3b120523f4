"""The chain-graph DSL: discrete variables, directed CPDs and undirected potentials, validated as
they are added, and the declarative document form with templated families.

pgmpy models and BIF files come in and go out through `chainsearch.interop`.
"""

from chainsearch.model.chain_graph import CPD_TOLERANCE, ChainGraph
from chainsearch.model.document import build_model, load_model, save_model, to_document
from chainsearch.model.factor import Factor

__all__ = [
    "ChainGraph",
    "Factor",
    "CPD_TOLERANCE",
    "build_model",
    "to_document",
    "load_model",
    "save_model",
]
