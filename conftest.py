"""The README and every documentation page are tests: see ``tests/docs_examples.py``."""

from tests.docs_examples import pages

pytest_collect_file = pages.pytest()
