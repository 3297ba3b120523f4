"""Run the examples of the README and the documentation pages, as a reader would.

One mechanism (Sybil) for every page:

- ```` ```pycon ```` blocks are doctests: each ``>>>`` line runs and its printed output is compared
  with the lines below it;
- ```` ```python ```` blocks run as code;
- ```` ```console ```` blocks are shell sessions: each ``$ command`` runs in a shell and its output
  (stdout and stderr together) is compared with the lines below it, with doctest's ``...`` and
  whitespace rules;
- ``<!-- skip: next -->`` (Sybil's own) skips the next block; ``<!-- reduced: OLD => NEW; ... -->``
  runs the next console block with each ``OLD`` replaced by ``NEW`` (a full experiment in a reduced
  form: the page says so in its text, and shows ``...`` where the figures differ).

Every page runs in a fresh empty working directory outside the repository, with the package's
command on the ``PATH``, so a page that reads ``datasets/...`` or writes next to the code fails
here as it would for a user. After the page has run, each picture it shows (``![...](x.png)``)
must have been written by the page's own code, under the same file name, with the size of the
picture the page shows (README and tutorials; the results page shows the figures of hour-long
runs, recorded with their commands).
"""

from __future__ import annotations

import doctest
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

from PIL import Image
from sybil import Document, Region, Sybil
from sybil.evaluators.doctest import NUMBER
from sybil.parsers.abstract.doctest import DocTestStringParser
from sybil.evaluators.doctest import DocTestEvaluator
from sybil.parsers.markdown import CodeBlockParser, PythonCodeBlockParser, SkipParser
from sybil.parsers.markdown.lexers import DirectiveInHTMLCommentLexer

OPTIONFLAGS = doctest.NORMALIZE_WHITESPACE | doctest.ELLIPSIS | NUMBER
BIN = Path(sys.executable).parent
PICTURE = re.compile(r"!\[[^\]]*\]\(([^)\s]+\.png)\)")
PAGE = "__docs_page__"
CWD = "__docs_cwd__"
REDUCED = "__docs_reduced__"


class PyconParser:
    """Doctests in ```` ```pycon ```` fenced blocks."""

    def __init__(self) -> None:
        self.blocks = CodeBlockParser(language="pycon")
        self.doctests = DocTestStringParser(DocTestEvaluator(OPTIONFLAGS))

    def __call__(self, document: Document):
        for region in self.blocks(document):
            source = region.parsed
            for example in self.doctests(source, document.path):
                example.adjust(region, source)
                yield example


def _split_session(text: str) -> list[tuple[str, str]]:
    """``$ command`` lines (``\\`` continues one) and the output expected after each."""
    steps: list[tuple[str, list[str]]] = []
    lines = iter(str(text).splitlines())
    for line in lines:
        if line.startswith("$ "):
            command = line[2:]
            while command.endswith("\\"):
                command = command[:-1] + " " + next(lines).strip()
            steps.append((command, []))
        elif steps:
            steps[-1][1].append(line)
        elif line.strip():
            raise ValueError(f"console block line {line!r} comes before any '$ ' command")
    return [(command, "\n".join(out).strip() + "\n") for command, out in steps]


def _environment() -> dict[str, str]:
    env = dict(os.environ)
    env["PATH"] = f"{BIN}{os.pathsep}{env.get('PATH', '')}"
    env.update(MPLBACKEND="Agg", COLUMNS="100", PYTHONHASHSEED="0")
    return env


def evaluate_console(example) -> str | None:
    namespace = example.namespace
    replacements = namespace.pop(REDUCED, [])
    checker = doctest.OutputChecker()
    for command, expected in _split_session(example.parsed):
        for old, new in replacements:
            if old not in command:
                return f"reduced form: {old!r} is not in the command {command!r}"
            command = command.replace(old, new)
        run = subprocess.run(command, shell=True, cwd=namespace[CWD], env=_environment(),
                             stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=900)
        got = run.stdout if run.stdout.endswith("\n") or not run.stdout else run.stdout + "\n"
        if run.returncode != 0:
            return f"$ {command}\nexited with status {run.returncode}:\n{got}"
        if not checker.check_output(expected, got, OPTIONFLAGS):
            return f"$ {command}\nexpected:\n{expected}got:\n{got}"
    return None


def _reduce(example) -> None:
    pairs = []
    for item in str(example.parsed).split(";"):
        old, sep, new = item.partition("=>")
        if not sep:
            raise ValueError(f"reduced: expected 'OLD => NEW', got {item!r}")
        pairs.append((old.strip(), new.strip()))
    example.namespace[REDUCED] = pairs


class ReducedParser:
    """``<!-- reduced: OLD => NEW; ... -->``: how the next console block runs in the tests."""

    def __init__(self) -> None:
        self.lexer = DirectiveInHTMLCommentLexer(directive="reduced", arguments=".+?")

    def __call__(self, document: Document):
        for lexed in self.lexer(document):
            yield Region(lexed.start, lexed.end, lexed.lexemes["arguments"], _reduce)


class PageSybil(Sybil):
    """Remembers which page a namespace belongs to, for the picture check."""

    def parse(self, path: Path) -> Document:
        document = super().parse(path)
        document.namespace[PAGE] = Path(path)
        return document


def _registries() -> list[dict]:
    """The registries a page may add to (a method or a sampler of its own): restored after it."""
    from chainsearch.inference import sampling
    from chainsearch.search import policy

    return [policy._METHODS, sampling._REGISTRY]


def setup(namespace: dict) -> None:
    namespace["__docs_registries__"] = [dict(r) for r in _registries()]
    namespace["__docs_home__"] = os.getcwd()
    namespace[CWD] = tempfile.mkdtemp(prefix="chainsearch-docs-")
    os.chdir(namespace[CWD])


def shown_pictures(page: Path) -> list[Path]:
    """The PNG pictures a page shows, as paths of the shipped files."""
    text = page.read_text(encoding="utf-8")
    return [(page.parent / target).resolve() for target in PICTURE.findall(text)
            if not target.startswith(("http://", "https://"))]


def check_pictures(page: Path, written: Path) -> list[str]:
    """Each picture the page shows was written by its code, with the same size in pixels."""
    problems = []
    for shown in shown_pictures(page):
        made = written / shown.name
        if not made.exists():
            problems.append(f"{page.name} shows {shown.name}, which its code does not write")
            continue
        if os.environ.get("CHAINSEARCH_UPDATE_DOC_PICTURES") == "1":
            shutil.copyfile(made, shown)   # make docs-pictures: the page's pictures from its code
        if not shown.exists():
            problems.append(f"{page.name} shows {shown}, which is not there (make docs-pictures)")
            continue
        with Image.open(shown) as a, Image.open(made) as b:
            if a.size != b.size:
                problems.append(f"{page.name}: {shown.name} is {a.size[0]} x {a.size[1]} px, "
                                f"its code writes {b.size[0]} x {b.size[1]} px")
    return problems


def teardown(namespace: dict) -> None:
    for registry, before in zip(_registries(), namespace["__docs_registries__"]):
        registry.clear()
        registry.update(before)
    os.chdir(namespace["__docs_home__"])
    written = Path(namespace[CWD])
    page = namespace[PAGE]
    try:
        problems = check_pictures(page, written) if page.name == "README.md" or page.parent.name == "tutorials" else []
    finally:
        shutil.rmtree(written, ignore_errors=True)
    if problems:
        raise AssertionError("; ".join(problems))


pages = PageSybil(
    parsers=[
        SkipParser(),
        ReducedParser(),
        PyconParser(),
        PythonCodeBlockParser(),
        CodeBlockParser(language="console", evaluator=evaluate_console),
    ],
    patterns=["README.md", "docs/*.md", "docs/*/*.md"],
    path=str(Path(__file__).resolve().parent.parent),
    setup=setup,
    teardown=teardown,
    name="docs",
)

__all__ = ["pages", "shown_pictures", "check_pictures"]
