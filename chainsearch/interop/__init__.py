"""Models in and out of other tools: pgmpy's Bayesian and Markov networks, and BIF files.

``from_pgmpy``, ``to_pgmpy`` and ``read_bif`` are also at the top level (``cs.from_pgmpy``).
"""

from chainsearch.interop.pgmpy import from_pgmpy, read_bif, to_pgmpy

__all__ = ["from_pgmpy", "to_pgmpy", "read_bif"]
