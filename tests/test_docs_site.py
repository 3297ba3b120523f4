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
    for page in ["index.html", "tutorials/01-chain-graphs.html", "tutorials/08-experiments.html",
                 "results.html", "results-history.html", "design-decisions.html", "api/index.html",
                 "api/errors.html"]:
        assert (site / page).exists(), page


@pytest.mark.parametrize("sub", SUBPACKAGES)
def test_the_api_reference_shows_every_public_function_and_class(site, sub):
    module = importlib.import_module(f"chainsearch.{sub}")
    html = (site / "api" / f"{sub}.html").read_text(encoding="utf-8")
    shown = set(re.findall(r'id="(chainsearch\.[\w.]+)"', html))
    wanted = {f"chainsearch.{sub}.{name}" for name in module.__all__
              if inspect.isfunction(getattr(module, name)) or inspect.isclass(getattr(module, name))}
    assert wanted - shown == set()


def test_the_pictures_of_the_pages_are_in_the_site(site):
    for png in (ROOT / "docs" / "images").glob("*.png"):
        assert (site / "images" / png.name).exists(), png.name


#: A reStructuredText role left in a docstring: mkdocstrings shows it as text (``:func:`` then the name).
RAW_ROLE = re.compile(r":(?:func|class|meth|data|attr|mod|exc|obj):(?:`|<code>)")


def test_no_page_shows_a_raw_restructuredtext_role(site):
    shown = {str(page.relative_to(site)): len(RAW_ROLE.findall(page.read_text(encoding="utf-8")))
             for page in site.rglob("*.html")}
    assert {page: n for page, n in shown.items() if n} == {}


def test_the_api_pages_link_their_cross_references(site):
    html = (site / "api" / "search.html").read_text(encoding="utf-8")
    # a cross-reference in a docstring becomes a link to the object's anchor, on its page or another
    assert re.search(r'<a [^>]*href="(search\.html)?#chainsearch\.search\.run_trial"', html)
    assert re.search(r'<a [^>]*href="(\.\./)?api/maps\.html#chainsearch\.maps\.build_node_map"|'
                     r'<a [^>]*href="maps\.html#chainsearch\.maps\.build_node_map"', html)


def test_the_searcher_and_every_policy_show_their_real_signatures(site):
    html = (site / "api" / "search.html").read_text(encoding="utf-8")
    text = re.sub(r"<[^>]+>", "", html)
    assert re.search(r"\bSearcher\(\s*target", text)
    for name in ("Policy", "ChainGraphPolicy", "ProbabilityOnlyPolicy", "GreedyPolicy", "CoveragePolicy",
                 "RandomPolicy", "OraclePolicy"):
        assert re.search(rf"\b{name}\(\s*searcher,\s*options\)", text), name
    assert "*args" not in text


@pytest.mark.parametrize("sub", SUBPACKAGES)
def test_each_api_page_states_its_description_once(site, sub):
    """The page's description is its module's docstring, shown once; the page adds only its title."""
    page = (ROOT / "docs" / "api" / f"{sub}.md").read_text(encoding="utf-8").split("\n")
    assert [line for line in page if line.strip()] == [page[0], f"::: chainsearch.{sub}"]
    summary = importlib.import_module(f"chainsearch.{sub}").__doc__.split("\n\n")[0]
    words = re.sub(r"\[`([^`]+)`\]\[[^\]]+\]", r"\1", summary)          # a cross-reference shows its title
    words = re.sub(r"\s+", " ", re.sub(r"`+", "", words)).strip()
    html = (site / "api" / f"{sub}.html").read_text(encoding="utf-8")
    text = re.sub(r"\s+", " ", re.sub(r"<[^>]+>", "", html))
    assert text.count(words) == 1


def test_the_site_works_from_disk(site):
    """Every link between pages names a file that exists (no folder links, which file:// lists)."""
    broken = []
    for page in site.rglob("*.html"):
        if page.name == "404.html":
            continue  # served only: mkdocs writes its links from the site's root
        for href in re.findall(r'href="([^"#?]+)(?:[#?][^"]*)?"', page.read_text(encoding="utf-8")):
            if re.match(r"[a-z]+:", href) or href.startswith("//"):
                continue  # another site, or mailto:
            target = (page.parent / href).resolve()
            if target.is_dir() or not target.exists():
                broken.append(f"{page.relative_to(site)} -> {href}")
    assert broken == []
