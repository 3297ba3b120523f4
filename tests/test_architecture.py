"""The architecture holds: the layers of DESIGN.md, a standalone ant colony, no private reach.

The import contracts live in pyproject.toml (``[tool.importlinter]``) and are checked by
import-linter's ``lint-imports``, which anyone can run for the report.
"""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "chainsearch"
BIN = Path(sys.executable).parent


def test_the_import_contracts_are_kept():
    run = subprocess.run([str(BIN / "lint-imports")], cwd=PACKAGE.parent, capture_output=True, text=True,
                         timeout=300)
    assert run.returncode == 0, run.stdout + run.stderr
    assert "0 broken" in run.stdout


def test_the_ant_colony_loads_numpy_and_numba_only():
    code = ("import sys, chainsearch.aco\n"
            "ours = sorted(m for m in sys.modules if m.startswith('chainsearch'))\n"
            "heavy = sorted({m.split('.')[0] for m in sys.modules} & {'pandas', 'networkx', 'matplotlib', "
            "'trimesh', 'pgmpy', 'skimage', 'skan', 'shapely', 'joblib', 'tqdm', 'arviz_stats', 'pyarrow'})\n"
            "print(ours); print(heavy)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.splitlines()
    loaded = eval(out[0])
    assert "chainsearch.aco.tsp" in loaded
    assert all(m in ("chainsearch", "chainsearch.exceptions") or m.startswith("chainsearch.aco") for m in loaded), loaded
    assert eval(out[1]) == []


def test_import_chainsearch_loads_the_subpackages_on_first_use():
    code = "import sys, chainsearch\nprint(sorted(m for m in sys.modules if m.startswith('chainsearch')))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert eval(out) == ["chainsearch", "chainsearch.exceptions"]


def _subpackage(path: Path) -> str:
    rel = path.relative_to(PACKAGE).parts
    return rel[0] if len(rel) > 1 else ""


def test_no_private_name_is_used_across_subpackages():
    """A module of ``chainsearch.A`` imports no ``_private`` module or name of ``chainsearch.B``.

    The package's own shared helpers (``chainsearch._utils``, ``chainsearch._datasets``) are
    the package's, not a subpackage's: every subpackage may use them.
    """
    reach = []
    for path in sorted(PACKAGE.rglob("*.py")):
        home = _subpackage(path)
        for node in ast.walk(ast.parse(path.read_text())):
            if not isinstance(node, ast.ImportFrom) or not (node.module or "").startswith("chainsearch."):
                continue
            parts = node.module.split(".")
            if len(parts) < 3 or parts[1] == home:
                continue   # a top-level helper, or the module's own subpackage
            private = [p for p in parts[2:] if p.startswith("_")] + \
                [a.name for a in node.names if a.name.startswith("_")]
            if private:
                reach.append(f"{path.relative_to(PACKAGE.parent)}:{node.lineno}: {node.module} {private}")
    assert reach == []


def _compiled(fn: ast.AST) -> bool:
    """A function numba compiles (its sort is numba's own, the same on every machine)."""
    return any("jit" in ast.unparse(d) for d in getattr(fn, "decorator_list", ()))


def _unstable_sorts(tree: ast.AST, where: str) -> list[str]:
    found = []

    def visit(node, compiled):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            compiled = compiled or _compiled(node)
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) and not compiled:
            f = node.func
            numpy_sort = f.attr in ("argsort", "sort") and isinstance(f.value, ast.Name) and f.value.id == "np"
            if numpy_sort or f.attr in ("argsort", "sort_values", "sort_index"):
                kind = next((k.value for k in node.keywords if k.arg == "kind"), None)
                if not (isinstance(kind, ast.Constant) and kind.value in ("stable", "mergesort")):
                    found.append(f"{where}:{node.lineno}: {ast.unparse(node)}")
        for child in ast.iter_child_nodes(node):
            visit(child, compiled)

    visit(tree, False)
    return found


def test_every_sort_orders_ties_the_same_on_every_machine():
    # numpy's default sort is an introsort, or on x86-64 with AVX2 or AVX-512 a SIMD network
    # (x86-simd-sort): equal keys come out in an order that depends on the CPU. A search that
    # sorts ties (nodes at the same distance, ants with the same score) then decides differently
    # on another machine; a stable sort keeps them in index order everywhere.
    found = []
    for path in sorted(PACKAGE.rglob("*.py")):
        found += _unstable_sorts(ast.parse(path.read_text()), str(path.relative_to(PACKAGE.parent)))
    assert not found, "sorts without kind='stable':\n" + "\n".join(found)


def test_the_sort_check_finds_an_unstable_sort():
    code = ("import numpy as np\n"
            "def f(x):\n    return np.argsort(x), x.argsort(kind='stable'), np.sort(x, kind='quicksort')\n"
            "@nb.njit\ndef g(x):\n    return np.argsort(x)\n")
    assert [s.split(": ", 1)[1] for s in _unstable_sorts(ast.parse(code), "m")] == \
        ["np.argsort(x)", "np.sort(x, kind='quicksort')"]


#: Modules allowed over the size limit, each with its reason.
LONG_MODULES: dict[str, str] = {}
#: Non-blank lines a module may have (DESIGN.md: modules under about 500 lines, one topic each).
MODULE_LINES = 500


def test_no_module_is_over_the_size_limit_without_a_stated_reason():
    sizes = {path.relative_to(PACKAGE).as_posix(): sum(1 for line in path.read_text().splitlines() if line.strip())
             for path in sorted(PACKAGE.rglob("*.py"))}
    over = {name: n for name, n in sizes.items() if n > MODULE_LINES and name not in LONG_MODULES}
    assert over == {}
    assert set(LONG_MODULES) <= set(sizes)   # a reason for a module that is gone goes too
    stale = [name for name in LONG_MODULES if sizes[name] <= MODULE_LINES]
    assert stale == [], "these are under the limit now: take them off LONG_MODULES"
