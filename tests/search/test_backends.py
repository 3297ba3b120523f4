"""The same seeded trials under both ray-cast backends: identical, trial for trial."""

import pytest

import chainsearch as cs
from chainsearch._datasets import dataset_path
from chainsearch.experiments import trial_plan


# trials of the experiment's plan (seed 0), each method once found and once at the time limit
@pytest.mark.parametrize(("method", "name", "trial", "limit"), [
    ("chain-graph", "eval-s0-00", 2, 60.0),
    ("chain-graph", "eval-s1-02", 0, 40.0),
    ("coverage", "eval-s3-05", 2, 60.0),
    ("coverage", "eval-s0-00", 1, 40.0),
    ("random", "eval-s3-05", 5, 60.0),
    ("random", "eval-s0-00", 2, 40.0),
])
def test_embree_and_numpy_give_the_same_trial(method, name, trial, limit):
    house = cs.world.House.load(dataset_path("houses", "eval", f"{name}.json"))
    plan = trial_plan(house, trial, seed=0)
    runs = {b: cs.search.run_trial(house, target=plan["target"], start=plan["start"], method=method, seed=plan["seed"],
                                   time_limit=limit, backend=b) for b in ("embree", "numpy")}
    a, b = runs["embree"], runs["numpy"]
    assert (a.backend, b.backend) == ("embree", "numpy")
    assert len(a.path) > 20
    assert a.path == b.path  # every pose of the robot, bit for bit
    assert [d for _, d in a.detections] == [d for _, d in b.detections]
    assert (a.found, a.time_s, a.area_m2, a.path_length_m, a.replans) == (b.found, b.time_s, b.area_m2,
                                                                          b.path_length_m, b.replans)
    assert (a.grid.data == b.grid.data).all()


_TRIALS = """
import json, sys
import chainsearch as cs
from chainsearch._datasets import dataset_path
from chainsearch.experiments import rerun
out = []
for name, trial, method in [("eval-s0-00", 1, "chain-graph"), ("eval-s3-05", 2, "coverage")]:
    house = cs.world.House.load(dataset_path("houses", "eval", name + ".json"))
    r = rerun(house, trial, method=method, time_limit=30)
    out.append([r.found, r.time_s, r.area_m2, [list(p) for p in r.path]])
json.dump(out, sys.stdout)
"""


def test_trials_do_not_depend_on_the_cpu_features_or_the_hash_seed(tmp_path):
    # the same trials in a process whose numba compiles for a generic x86-64, whose numpy keeps
    # to its baseline SIMD, whose OpenBLAS takes another core type and whose str hashes differ
    import json
    import os
    import platform
    import subprocess
    import sys

    env = dict(os.environ, PYTHONHASHSEED="123", NUMBA_CACHE_DIR=str(tmp_path))
    if platform.machine() in ("x86_64", "AMD64"):
        env.update(NUMBA_CPU_NAME="generic", NPY_DISABLE_CPU_FEATURES="X86_V3", OPENBLAS_CORETYPE="Nehalem")
    here = json.loads(subprocess.run([sys.executable, "-c", _TRIALS], capture_output=True, text=True, check=True,
                                     env=dict(os.environ, PYTHONHASHSEED="0")).stdout)
    there = json.loads(subprocess.run([sys.executable, "-c", _TRIALS], capture_output=True, text=True, check=True,
                                      env=env).stdout)
    assert here == there
    assert len(here[0][3]) > 10
