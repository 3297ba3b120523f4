"""``python -m chainsearch``: the same as the ``chainsearch`` command."""

import sys

from chainsearch.cli import main

if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
