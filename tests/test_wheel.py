"""The package as a user installs it: a wheel built from this tree, installed into a new virtual
environment, run from an empty folder.

The new environment reaches the package and its data only through the wheel: its dependencies (numpy,
trimesh, ...) come from the environment that runs the tests, through a ``.pth`` line naming that
environment's ``site-packages`` (a line in a ``.pth`` file adds a folder to ``sys.path`` without
reading the ``.pth`` files in it, so the editable install of this tree stays out of reach), and every
check asserts that nothing of chainsearch was imported or read from the repository.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import sysconfig
import tomllib
import venv
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
VERSION = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]["version"]

#: The repository's data files that a wheel does not carry, and why (datasets/README.md says the same).
NOT_IN_WHEEL = {
    "README.md": "describes the repository's data; the package does not read it",
    "pairs/training-pairs.csv": "the pairs the default parameters were fitted on: training, not run time",
    "pairs/floor-pairs.csv": "the pairs the floors' parameters were fitted on: training, not run time",
}


def repository_data() -> set[str]:
    folder = ROOT / "datasets"
    return {p.relative_to(folder).as_posix() for p in folder.rglob("*") if p.is_file()}


def run(cmd, *, cwd, env=None, timeout=600) -> subprocess.CompletedProcess:
    out = subprocess.run([str(c) for c in cmd], cwd=cwd, env=env, capture_output=True, text=True,
                         timeout=timeout)
    assert out.returncode == 0, f"{' '.join(map(str, cmd))} failed ({out.returncode}):\n{out.stdout}\n{out.stderr}"
    return out


def build_wheel(source: Path, out: Path) -> Path:
    run([sys.executable, "-m", "pip", "wheel", "--quiet", "--no-deps", "--no-build-isolation", "-w", out, source],
        cwd=out)
    (wheel,) = out.glob("chainsearch-*.whl")
    return wheel


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    return build_wheel(ROOT, tmp_path_factory.mktemp("dist"))


@pytest.fixture(scope="module")
def installed(wheel, tmp_path_factory):
    """A new virtual environment with the wheel installed (not editable): its bin folder, an empty
    working folder, and the environment variables to run it with."""
    env_dir = tmp_path_factory.mktemp("venv")
    venv.create(env_dir, with_pip=True, symlinks=True)
    bin_dir = env_dir / "bin"
    run([bin_dir / "python", "-m", "pip", "install", "--quiet", "--no-deps", "--no-index", wheel], cwd=env_dir)
    site = Path(run([bin_dir / "python", "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                    cwd=env_dir).stdout.strip())
    (site / "_test_dependencies.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    env = {k: v for k, v in os.environ.items() if not k.startswith(("PYTHON", "VIRTUAL_ENV"))}
    env.update(PATH=f"{bin_dir}{os.pathsep}{env.get('PATH', '')}", PYTHONNOUSERSITE="1", MPLBACKEND="Agg")
    work = tmp_path_factory.mktemp("empty")
    return bin_dir, work, env, site


def test_the_wheel_carries_the_data_the_package_reads(wheel):
    names = set(zipfile.ZipFile(wheel).namelist())
    carried = {n.removeprefix("chainsearch/_data/") for n in names if n.startswith("chainsearch/_data/")}
    # every data file is either carried or kept back for a stated reason, and none is both
    assert carried | set(NOT_IN_WHEEL) == repository_data()
    assert carried & set(NOT_IN_WHEEL) == set()
    assert not any(n.startswith("datasets/") for n in names)   # never a top-level datasets folder
    assert {"chainsearch/py.typed", "chainsearch-%s.dist-info/licenses/LICENSE" % VERSION,
            "chainsearch-%s.dist-info/licenses/datasets/real/aws-small-house/LICENSE" % VERSION,
            "chainsearch-%s.dist-info/licenses/datasets/real/aws-bookstore/LICENSE" % VERSION} <= names
    from chainsearch._datasets import REPOSITORY_ONLY

    assert {"/".join(p) for p in REPOSITORY_ONLY} == set(NOT_IN_WHEEL) - {"README.md"}


def test_the_metadata_a_packager_expects(wheel):
    meta = zipfile.ZipFile(wheel).read(f"chainsearch-{VERSION}.dist-info/METADATA").decode()
    assert f"Version: {VERSION}\n" in meta and "License-Expression: MIT AND MIT-0\n" in meta
    assert "Classifier: Typing :: Typed\n" in meta
    extras = {line.split(": ", 1)[1] for line in meta.splitlines() if line.startswith("Provides-Extra: ")}
    assert {"test", "docs", "ros", "cluster", "pyagrum"} <= extras
    assert "Requires-Dist: rosbags>=0.11; extra == 'ros'" in meta


def test_the_installed_command_runs_from_an_empty_folder(installed):
    bin_dir, work, env, _ = installed
    assert run([bin_dir / "chainsearch", "--version"], cwd=work, env=env).stdout.strip() == f"chainsearch {VERSION}"
    out = run([bin_dir / "chainsearch", "demo"], cwd=work, env=env)
    assert "found:" in out.stdout and (work / "demo-search.png").stat().st_size > 10_000


SCRIPT = r"""
import json, sys
from pathlib import Path
import chainsearch as cs
from chainsearch.exceptions import DataError

root, expected, venv = Path(sys.argv[1]), set(json.loads(sys.argv[2])), Path(sys.argv[3])
data = cs.datasets.root()
assert data.is_relative_to(venv) and data.name == "_data", data
got = {p.relative_to(data).as_posix() for p in data.rglob("*") if p.is_file()}
assert got == expected, f"missing from the wheel: {sorted(expected - got)}; not expected: {sorted(got - expected)}"
counts = {kind: len(cs.datasets.house_names(kind)) for kind in ("eval", "train", "eval-floors", "train-floors")}
assert counts == {"eval": 60, "train": 20, "eval-floors": 10, "train-floors": 6}, counts
house = cs.datasets.house("eval-s0-00")
floor = cs.datasets.house("train-floor-00")
assert cs.datasets.pairs("example")["pair"].nunique() == 150
try:
    cs.datasets.pairs("training")
except DataError as exc:
    assert "source repository" in str(exc), exc
else:
    raise AssertionError("the training pairs are not in the wheel")
params = cs.datasets.default_parameters()
assert cs.datasets.floor_parameters().rooms[-1] == "corridor"
assert len(cs.datasets.model().variables) > 0 and len(cs.datasets.commonsense()) == 40
assert cs.datasets.aws_small_house_map().data.shape == (500, 500)
assert len(cs.datasets.aws_small_house_objects()) == 87
assert "MIT No Attribution" in (data / "real" / "aws-small-house" / "LICENSE").read_text()
assert cs.datasets.aws_small_house().name == "aws-small-house"
assert cs.datasets.aws_bookstore_map().data.shape == (384, 384)
assert "MIT No Attribution" in (data / "real" / "aws-bookstore" / "LICENSE").read_text()
assert len(cs.world.generate_house(0, seed=1).objects) > 0
cs.search.Searcher(target="mug", method="chain-graph", options={"pairwise": "learned"}, seed=0)  # links.json
result = cs.search.run_trial(house, target="toothbrush", method="chain-graph", seed=0, time_limit=120)
assert result.time_s > 0 and result.stopped, result
loaded = [m.__file__ for name, m in sys.modules.items()
          if name.split(".")[0] == "chainsearch" and getattr(m, "__file__", None)]
assert loaded and not [f for f in loaded if Path(f).is_relative_to(root)], loaded
assert all(Path(f).is_relative_to(venv) for f in loaded)
assert str(root) not in sys.path and str(root / "chainsearch") not in sys.path
print("ok", cs.__version__, result.found, round(result.time_s, 1))
"""


def test_the_installed_package_reads_every_kind_of_data_and_searches(installed):
    bin_dir, work, env, site = installed
    expected = sorted(repository_data() - set(NOT_IN_WHEEL))
    out = run([bin_dir / "python", "-c", SCRIPT, ROOT, json.dumps(expected), bin_dir.parent], cwd=work, env=env)
    assert out.stdout.startswith(f"ok {VERSION} ")


@pytest.mark.parametrize("python", ["installed", "development"])
def test_python_m_chainsearch_runs_from_the_folder_that_holds_a_clone(installed, tmp_path, python):
    """A folder named ``chainsearch`` in the working folder (a clone) is not taken for the package."""
    bin_dir, _, env, _ = installed
    (tmp_path / "chainsearch").symlink_to(ROOT, target_is_directory=True)
    exe = bin_dir / "python" if python == "installed" else Path(sys.executable)
    out = run([exe, "-m", "chainsearch", "--version"], cwd=tmp_path,
              env=env if python == "installed" else None)
    assert out.stdout.strip() == f"chainsearch {VERSION}"


def test_the_sdist_builds_the_same_wheel(wheel, tmp_path):
    run([sys.executable, "-m", "hatchling", "build", "-t", "sdist", "-d", tmp_path], cwd=ROOT)
    (sdist,) = tmp_path.glob("chainsearch-*.tar.gz")
    (tmp_path / "from-sdist").mkdir()
    again = build_wheel(sdist, tmp_path / "from-sdist")

    def record(path):   # every file with its hash, the RECORD's own line aside
        lines = zipfile.ZipFile(path).read(f"chainsearch-{VERSION}.dist-info/RECORD").decode().splitlines()
        return sorted(line for line in lines if not line.startswith(f"chainsearch-{VERSION}.dist-info/RECORD"))

    assert record(again) == record(wheel)
