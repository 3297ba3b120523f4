"""Models and data in and out of other tools: pgmpy's Bayesian and Markov networks, BIF files,
and ROS 2 bags of a search (``rosbags``, no ROS install needed).

``from_pgmpy``, ``to_pgmpy`` and ``read_bif`` are also at the top level (``cs.from_pgmpy``).
"""

from chainsearch.interop.pgmpy import from_pgmpy, read_bif, to_pgmpy
from chainsearch.interop.rosbag import TOPICS, BagFrame, BagWriter, SearchBag, read_search_bag

__all__ = ["from_pgmpy", "to_pgmpy", "read_bif", "BagWriter", "read_search_bag", "BagFrame", "SearchBag", "TOPICS"]
