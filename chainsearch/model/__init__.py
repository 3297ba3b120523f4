"""The chain-graph DSL: variables, CPDs, potentials, the declarative form and the pgmpy bridge."""

from chainsearch.model.chain_graph import CPD_TOLERANCE, ChainGraph
from chainsearch.model.document import build_model, load_model, save_model, to_document
from chainsearch.model.factor import Factor
from chainsearch.model.pgmpy_bridge import from_pgmpy, read_bif, to_pgmpy

__all__ = [
    "ChainGraph",
    "Factor",
    "CPD_TOLERANCE",
    "build_model",
    "to_document",
    "load_model",
    "save_model",
    "from_pgmpy",
    "to_pgmpy",
    "read_bif",
]
