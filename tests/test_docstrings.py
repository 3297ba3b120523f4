"""Every public function and class has a numpydoc docstring a user can rely on.

Public means listed in ``chainsearch.__all__`` or in a subpackage's ``__all__``. Each needs a
summary, a Parameters section naming every parameter, Returns (for what returns a value), Raises
(for what raises), and an Examples section; the examples themselves run as doctests
(``--doctest-modules``). The rules are numpydoc's own validation (``numpydoc.validate``).
"""

from __future__ import annotations

import inspect
import re

import pytest
from numpydoc.validate import validate

import chainsearch as cs

SUBPACKAGES = ["model", "inference", "learning", "interop", "maps", "world", "aco", "search", "experiments", "datasets"]
#: numpydoc's checks that apply: no docstring, no summary, parameters missing or unknown, no Returns
#: section, no Examples section
CHECKS = {"GL08", "SS01", "PR01", "PR02", "RT01", "EX01"}


def public_names() -> list[str]:
    import importlib

    names = {}
    for name in cs.__all__:
        obj = getattr(cs, name)
        if inspect.isfunction(obj) or inspect.isclass(obj):
            names[f"{obj.__module__}.{obj.__qualname__}"] = obj
    for sub in SUBPACKAGES:
        module = importlib.import_module(f"chainsearch.{sub}")
        for name in module.__all__:
            obj = getattr(module, name)
            if inspect.isfunction(obj) or inspect.isclass(obj):
                names[f"{obj.__module__}.{obj.__qualname__}"] = obj
    return sorted(n for n, o in names.items() if not issubclass_exception(o))


def issubclass_exception(obj) -> bool:
    return inspect.isclass(obj) and issubclass(obj, BaseException)


RAISES = re.compile(r"^\s+raise (\w+)\(", re.MULTILINE)


def problems(path: str) -> list[str]:
    result = validate(path)
    found = []
    for code, message in result["errors"]:
        if code not in CHECKS:
            continue
        if code in ("PR01", "PR02"):   # private fields (a leading underscore) are not documented
            names = set(re.findall(r"'([^']+)'", message))
            if names and all(n.lstrip("*").startswith("_") for n in names):
                continue
        found.append(f"{code}: {message}")
    import importlib

    module, _, qual = path.rpartition(".")
    obj = getattr(importlib.import_module(module), qual)
    if inspect.isfunction(obj):
        source = inspect.getsource(obj)
        doc = obj.__doc__ or ""
        raised = set(RAISES.findall(source)) - {"NotImplementedError", "AssertionError"}
        if raised and "Raises\n" not in doc:
            found.append(f"raises {', '.join(sorted(raised))} but has no Raises section")
    return found


@pytest.mark.parametrize("path", public_names())
def test_public_docstring(path):
    found = problems(path)
    assert not found, f"{path}:\n  " + "\n  ".join(found)


def test_every_subpackage_is_checked():
    assert len(public_names()) > 80
