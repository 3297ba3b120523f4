"""The error tree: every error the package raises is a ChainsearchError, and the builtin it refines."""

import subprocess
import sys

import numpy as np
import pytest

import chainsearch as cs
from chainsearch import aco


def test_the_ant_colony_s_errors_are_chainsearch_errors():
    assert issubclass(aco.ACOError, cs.ChainsearchError) and issubclass(aco.ACOError, ValueError)
    try:
        aco.solve_tsp(np.ones((3, 4)), seed=0)
    except cs.ChainsearchError as exc:  # a real subclass: ``except`` honours it
        assert isinstance(exc, aco.ACOError)
    else:
        pytest.fail("a non-square distance matrix was accepted")


@pytest.mark.parametrize("first", ["chainsearch.aco", "chainsearch.exceptions", "chainsearch.aco._common"])
def test_the_ant_colony_imports_on_its_own(first):
    code = (f"import {first}; from chainsearch import aco; import numpy as np; "
            "d = np.array([[0, 1, 2], [1, 0, 1], [2, 1, 0.]]); print(aco.solve_tsp(d, seed=0).length)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert float(out.stdout) == 4.0


def test_every_error_class_refines_a_builtin():
    for name in cs.exceptions.__all__:
        cls = getattr(cs, name)
        if issubclass(cls, Warning):
            assert cls is cs.ChainsearchWarning or issubclass(cls, cs.ChainsearchWarning)
            continue
        assert issubclass(cls, cs.ChainsearchError)
        if cls is not cs.ChainsearchError:
            assert any(issubclass(cls, b) for b in (ValueError, RuntimeError, OSError, AttributeError, ImportError)), name


def test_the_errors_page_draws_the_tree_of_the_classes():
    """docs/api/errors.md lists every error class under its parent, with the builtin it refines."""
    import re
    from pathlib import Path

    page = (Path(__file__).resolve().parents[1] / "docs" / "api" / "errors.md").read_text(encoding="utf-8")
    drawn = {}   # name -> (parent, builtin)
    stack: list[tuple[int, str]] = []
    for indent, name, builtin in re.findall(r"^( *)- \[`(\w+)`\]\[[\w.]+\] \(`(\w+)`\)", page, re.MULTILINE):
        while stack and stack[-1][0] >= len(indent):
            stack.pop()
        drawn[name] = (stack[-1][1] if stack else None, builtin)
        stack.append((len(indent), name))
    classes = [c for c in (getattr(cs.exceptions, n) for n in cs.exceptions.__all__) if not issubclass(c, Warning)]
    classes += [aco.ACOError]
    actual = {}
    for cls in classes:
        ours = [b for b in cls.__bases__ if issubclass(b, cs.ChainsearchError)]
        builtin = [b for b in cls.__bases__ if not issubclass(b, cs.ChainsearchError)]
        actual[cls.__name__] = (ours[0].__name__ if ours else None, builtin[0].__name__)
    assert drawn == actual
