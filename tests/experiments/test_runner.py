import json

import numpy as np
import pandas as pd
import pytest

import chainsearch as cs
from chainsearch.experiments.checkpoint import HEADER
from chainsearch.experiments import COLUMNS, load_checkpoint, plan_trials, plot_times, rerun, run, summary, trial_plan
from chainsearch.world import generate_house


@pytest.fixture(scope="module")
def houses():
    return [generate_house(0, seed=21), generate_house(2, seed=4)]


def test_every_method_gets_the_same_starts_and_targets(houses):
    df = run(houses, methods=["oracle", "random"], n_trials=2, seed=3, n_jobs=2, time_limit=40, progress=False)
    assert list(df.columns) == COLUMNS + ["SPL"]
    assert len(df) == 2 * 2 * 2
    by = {m: d.sort_values(["house", "trial"]) for m, d in df.groupby("method")}
    for col in ("house", "trial", "target"):
        assert by["oracle"][col].tolist() == by["random"][col].tolist()
    assert [list(s) for s in by["oracle"]["start"]] == [list(s) for s in by["random"]["start"]]
    assert ((df["SPL"] >= 0) & (df["SPL"] <= 1)).all()
    assert (df.loc[df["method"] == "oracle", "SPL"] == df.loc[df["method"] == "oracle", "found"]).all()
    table = summary(df)
    assert table.loc["oracle", "x oracle"] == 1.0
    assert table.loc["random", "trials"] == 4


def test_plans_are_reproducible_and_targets_are_in_the_house(houses):
    a, b = plan_trials(houses, 3, seed=1), plan_trials(houses, 3, seed=1)
    assert a == b
    by_name = {h.name: h for h in houses}
    for p in a:
        assert p["target"] in by_name[p["house"]].categories
    assert a != plan_trials(houses, 3, seed=2)


def test_a_house_s_trials_do_not_depend_on_the_rest_of_the_run(houses):
    # trial k of a house is the same alone, beside other houses, in either order, with more trials
    full = plan_trials(houses, 3, seed=0)
    alone = plan_trials(houses[1:], 2, seed=0)
    swapped = plan_trials(houses[::-1], 3, seed=0)
    second = [p for p in full if p["house"] == houses[1].name]
    assert alone == second[:2]
    assert sorted(swapped, key=lambda p: (p["house"], p["trial"])) == sorted(full, key=lambda p: (p["house"], p["trial"]))
    assert second[2] == trial_plan(houses[1], 2, seed=0)


def test_one_trial_of_a_table_reruns_alone(houses):
    df = run(houses, methods=["random"], n_trials=2, seed=4, time_limit=20, progress=False)
    row = df[(df["house"] == houses[1].name) & (df["trial"] == 1)].iloc[0]
    r = rerun(houses[1], 1, method="random", seed=4, time_limit=20)
    assert (r.found, r.time_s, r.path_length_m, r.area_m2) == (row["found"], row["time_s"], row["path_length_m"],
                                                                 row["area_m2"])
    assert row["backend"] == r.backend and "numpy" in row["versions"] and "trimesh" in row["versions"]


def test_a_checkpoint_resumes_without_rerunning(tmp_path, houses):
    ck = tmp_path / "trials.jsonl"
    first = run(houses[:1], methods=["oracle"], n_trials=2, seed=0, progress=False, checkpoint=ck)
    lines = ck.read_text().splitlines()
    assert len(lines) == 3 and json.loads(lines[0]) == HEADER   # the header, then a line per trial
    # a torn last line (the run was stopped while writing) is ignored, and only the missing trial runs
    ck.write_text("\n".join(lines[:2]) + "\n" + lines[2][: len(lines[2]) // 2])
    again = run(houses[:1], methods=["oracle"], n_trials=2, seed=0, progress=False, checkpoint=ck)
    pd.testing.assert_frame_equal(first.drop(columns="compute_s"), again.drop(columns="compute_s"))
    assert len(load_checkpoint(ck)) == 2
    # a smaller run from the same checkpoint takes only its own trials
    fewer = run(houses[:1], methods=["oracle"], n_trials=1, seed=0, progress=False, checkpoint=ck)
    assert len(fewer) == 1 and fewer["trial"].tolist() == [0]


def test_a_corrupt_checkpoint_is_refused(tmp_path, houses):
    ck = tmp_path / "trials.jsonl"
    ck.write_text(json.dumps(HEADER) + "\nnot json\n" + json.dumps({"house": "x"}) + "\n")
    with pytest.raises(cs.DataError, match="line 2 is not a JSON record"):
        run(houses[:1], methods=["oracle"], n_trials=1, progress=False, checkpoint=ck)


def test_bad_arguments_are_refused(houses):
    with pytest.raises(cs.OptionError, match="teleport"):
        run(houses, methods=["teleport"], n_trials=1, progress=False)
    with pytest.raises(cs.OptionError, match="n_trials"):
        run(houses, methods=["oracle"], n_trials=0, progress=False)
    with pytest.raises(cs.DataError, match="at least one house"):
        run([], methods=["oracle"], n_trials=1, progress=False)


def test_a_misspelt_option_fails_before_any_trial_runs(houses, tmp_path):
    checkpoint = tmp_path / "trials.jsonl"
    with pytest.raises(cs.OptionError, match=r"option horizn: no method of the run reads it \(oracle\)"):
        run(houses, methods=["oracle"], n_trials=1, progress=False, checkpoint=checkpoint, horizn=8)
    assert not checkpoint.exists() or checkpoint.read_text() == ""


def test_the_dask_backend_runs_the_same_trials(houses):
    distributed = pytest.importorskip("distributed")
    from joblib import parallel_config

    local = run(houses[:1], methods=["oracle", "random"], n_trials=2, seed=5, time_limit=30, progress=False)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, \
            distributed.Client(cluster), parallel_config(backend="dask"):
        remote = run(houses[:1], methods=["oracle", "random"], n_trials=2, seed=5, time_limit=30, progress=False)
    cols = ["house", "trial", "target", "method", "found", "time_s", "area_m2", "path_length_m"]
    pd.testing.assert_frame_equal(local[cols], remote[cols])


def test_the_time_histograms_are_drawn(tmp_path, houses):
    df = run(houses[:1], methods=["oracle", "random"], n_trials=2, seed=0, time_limit=30, progress=False)
    out = tmp_path / "fig4.png"
    fig = plot_times(df, path=out, time_limit=30)
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert [ax.get_title().split(":")[0] for ax in fig.axes] == ["oracle", "random"]
    assert np.isclose(sum(p.get_height() for p in fig.axes[1].patches), 2)


def test_a_checkpoint_of_other_settings_is_refused_and_left_as_it_was(tmp_path, houses):
    ck = tmp_path / "trials.jsonl"
    run(houses[:1], methods=["random"], n_trials=1, seed=0, time_limit=20, progress=False, checkpoint=ck)
    before = ck.read_text()
    for other in ({"time_limit": 30}, {"step": 0.25}, {"targets": "categories"},
                  {"params": cs.search.default_parameters().merge(cs.search.default_parameters())}):
        kwargs = {"time_limit": 20, **other}
        with pytest.raises(cs.DataError, match="other settings than this run's"):
            run(houses[:1], methods=["random"], n_trials=1, seed=0, progress=False, checkpoint=ck, **kwargs)
        assert ck.read_text() == before
    # the same settings reuse the row; a row from an older chainsearch (no settings) is refused
    again = run(houses[:1], methods=["random"], n_trials=1, seed=0, time_limit=20, progress=False, checkpoint=ck)
    assert ck.read_text() == before and len(again) == 1
    row = json.loads(before.splitlines()[1])
    del row["settings"]
    ck.write_text(json.dumps(HEADER) + "\n" + json.dumps(row) + "\n")
    with pytest.raises(cs.DataError, match="lacks \\['settings'\\]"):
        run(houses[:1], methods=["random"], n_trials=1, seed=0, time_limit=20, progress=False, checkpoint=ck)


def test_a_repeated_row_is_counted_once_and_the_file_repaired(tmp_path, houses):
    ck = tmp_path / "trials.jsonl"
    first = run(houses[:1], methods=["oracle"], n_trials=2, seed=0, progress=False, checkpoint=ck)
    lines = ck.read_text().splitlines()
    ck.write_text("\n".join(lines + lines[1:2]) + "\n\n")  # two runs appended the same trial
    assert len(load_checkpoint(ck)) == 2
    again = run(houses[:1], methods=["oracle"], n_trials=2, seed=0, progress=False, checkpoint=ck)
    assert len(again) == 2 and summary(again).loc["oracle", "trials"] == 2
    assert ck.read_text().splitlines() == lines
    pd.testing.assert_frame_equal(first.drop(columns="compute_s"), again.drop(columns="compute_s"))


def test_ctrl_c_keeps_the_finished_trials(tmp_path, houses, monkeypatch, capsys):
    from chainsearch.cli import main
    from chainsearch.experiments import runner

    real, calls = runner._one, []

    def one_then_interrupt(*args):
        calls.append(1)
        if len(calls) > 1:
            raise KeyboardInterrupt
        return real(*args)

    monkeypatch.setattr(runner, "_one", one_then_interrupt)
    spec = houses[0].save(tmp_path / "h.json")
    ck = tmp_path / "trials.jsonl"
    code = main(["experiment", "--houses", str(spec), "--methods", "oracle", "--trials", "3", "--checkpoint", str(ck)])
    err = capsys.readouterr().err
    assert code == 130
    assert "chainsearch: interrupted (the finished trials are kept in the checkpoint)" in err
    assert "Traceback" not in err
    assert len(load_checkpoint(ck)) == 1


def test_outputs_are_checked_before_any_trial_runs(tmp_path, houses):
    with pytest.raises(cs.OutputError, match="checkpoint .*its folder .* does not exist"):
        run(houses, methods=["oracle"], n_trials=1, progress=False, checkpoint=tmp_path / "no" / "c.jsonl")
    with pytest.raises(cs.OutputError, match="figure .*: expected a file name, got a folder"):
        plot_times(pd.DataFrame(columns=COLUMNS), path=tmp_path)


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"methods": "random"}, "non-empty sequence"),
    ({"methods": []}, "non-empty sequence"),
    ({"methods": ["random", "random"]}, "more than once"),
    ({"n_trials": 1.5}, "n_trials"),
    ({"n_jobs": 0}, "n_jobs"),
    ({"time_limit": float("nan")}, "time_limit"),
    ({"time_limit": -1}, "time_limit"),
    ({"seed": -3}, "seed"),
    ({"seed": "0"}, "seed"),
    ({"targets": "rooms"}, "targets: expected one of objects, categories"),
])
def test_bad_run_arguments_are_refused_naming_the_argument(houses, kwargs, match):
    args = {"methods": ["oracle"], "n_trials": 1, "progress": False, **kwargs}
    with pytest.raises(cs.ChainsearchError, match=match):
        run(houses, **args)


def test_a_house_changed_under_the_same_name_does_not_reuse_its_rows(tmp_path, houses):
    import dataclasses

    ck = tmp_path / "trials.jsonl"
    run(houses[:1], methods=["oracle"], n_trials=1, seed=0, progress=False, checkpoint=ck)
    house = houses[0]
    moved = dataclasses.replace(house, objects=[dataclasses.replace(o, x=o.x + 0.01) if o.kind == "object" else o
                                                for o in house.objects], _world=None)
    with pytest.raises(cs.DataError, match="the house's content differs"):
        run([moved], methods=["oracle"], n_trials=1, seed=0, progress=False, checkpoint=ck)


def test_an_option_reaches_the_methods_that_read_it(houses):
    df = run(houses[:1], methods=["greedy", "coverage"], n_trials=1, time_limit=20, progress=False, n_samples=30)
    assert sorted(df["method"]) == ["coverage", "greedy"]
    with pytest.raises(cs.OptionError, match=r"option horizon: no method of the run reads it \(greedy\)"):
        run(houses[:1], methods=["greedy"], n_trials=1, time_limit=20, progress=False, horizon=6)


def test_targets_by_category_search_for_each_category_equally_often(houses):
    categories = sorted(houses[0].categories)
    plans = plan_trials(houses[:1], 2 * len(categories), seed=3, targets="categories")
    assert [p["target"] for p in plans] == categories * 2
    df = run(houses[:1], methods=["oracle"], n_trials=3, seed=3, targets="categories", time_limit=30, progress=False)
    assert list(df["target"]) == categories[:3]
    assert rerun(houses[0], 2, method="oracle", seed=3, targets="categories", time_limit=30).time_s == df["time_s"].iloc[2]
