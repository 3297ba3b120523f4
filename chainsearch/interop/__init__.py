"""Models and data in and out of other tools: pgmpy's Bayesian and Markov networks, pyAgrum's
Bayesian networks (the ``pyagrum`` extra), the field's model files (BIF, XMLBIF, UAI with its
evidence files), and ROS 2 bags of a search (``rosbags``, no ROS install needed).

``from_pgmpy``, ``to_pgmpy`` and ``read_bif`` are also at the top level (``cs.from_pgmpy``).
"""

from chainsearch.interop.pgmpy import from_pgmpy, read_bif, to_pgmpy
from chainsearch.interop.files import read_uai, read_uai_evidence, read_xmlbif, write_uai, write_xmlbif
from chainsearch.interop.pyagrum import from_pyagrum, to_pyagrum
from chainsearch.interop.rosbag import TOPICS, BagFrame, BagWriter, SearchBag, read_search_bag

__all__ = ["from_pgmpy", "to_pgmpy", "read_bif", "read_xmlbif", "write_xmlbif", "read_uai", "write_uai",
           "read_uai_evidence", "from_pyagrum", "to_pyagrum", "BagWriter", "read_search_bag", "BagFrame", "SearchBag", "TOPICS"]
