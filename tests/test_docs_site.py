"""The documentation site builds with ``--strict`` and its API reference covers every public name."""

from __future__ import annotations

import importlib
import inspect
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SUBPACKAGES = ["model", "inference", "learning", "interop", "maps", "world", "aco", "search", "experiments", "datasets"]


@pytest.fixture(scope="module")
def site(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("site")
    env = {**os.environ, "NO_MKDOCS_2_WARNING": "1"}
    # not --quiet: it hides the warnings that --strict counts
    run = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "-d", str(out)],
                         cwd=ROOT, env=env, capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, f"mkdocs build --strict failed:\n{run.stdout}\n{run.stderr}"
    assert "WARNING" not in run.stderr, run.stderr
    return out


def test_every_page_of_the_navigation_is_built(site):
    for page in ["index.html", "tutorials/01-chain-graphs/index.html", "tutorials/08-experiments/index.html",
                 "results/index.html", "design-decisions/index.html", "api/index.html"]:
        assert (site / page).exists(), page


@pytest.mark.parametrize("sub", SUBPACKAGES)
def test_the_api_reference_shows_every_public_function_and_class(site, sub):
    module = importlib.import_module(f"chainsearch.{sub}")
    html = (site / "api" / sub / "index.html").read_text(encoding="utf-8")
    shown = set(re.findall(r'id="(chainsearch\.[\w.]+)"', html))
    wanted = {f"chainsearch.{sub}.{name}" for name in module.__all__
              if inspect.isfunction(getattr(module, name)) or inspect.isclass(getattr(module, name))}
    assert wanted - shown == set()


def test_the_pictures_of_the_pages_are_in_the_site(site):
    for png in (ROOT / "docs" / "images").glob("*.png"):
        assert (site / "images" / png.name).exists(), png.name
