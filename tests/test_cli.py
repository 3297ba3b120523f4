import pytest

import chainsearch as cs
from chainsearch._datasets import dataset_path
from chainsearch.cli import main


def test_marginals_command_prints_posteriors(capsys):
    path = dataset_path("models", "two-viewpoints.yaml")
    assert main(["marginals", str(path), "-e", "O[toothbrush,1]=yes", "-v", "V1", "V2"]) == 0
    out = capsys.readouterr().out
    g = cs.load_model(path)
    m = cs.exact_marginals(g, evidence={"O[toothbrush,1]": "yes"})
    assert f"bathroom={m['V1'][1]:.4f}" in out
    assert out.count("\n") == 4  # header, evidence, two variables


# the demo (`chainsearch demo`) runs in the README's console block, with its output and picture


def test_search_command(capsys, tmp_path):
    house = str(dataset_path("houses", "eval", "eval-s1-00.json"))
    assert main(["search", "--house", house, "--target", "sofa", "--method", "coverage", "--time-limit", "60"]) == 0
    assert "simulated" in capsys.readouterr().out


def test_errors_are_reported_without_a_traceback(capsys, tmp_path):
    path = dataset_path("models", "two-viewpoints.yaml")
    assert main(["marginals", str(path), "-e", "V1=garage"]) == 2
    err = capsys.readouterr().err
    assert "chainsearch: error: evidence V1='garage': unknown state" in err
    assert main(["marginals", str(tmp_path / "none.json")]) == 2


def test_atomic_writes_leave_ordinary_permissions_and_no_temporary_files(tmp_path):
    import os

    from chainsearch._utils import atomic_write_text

    path = atomic_write_text(tmp_path / "a.txt", "one")
    umask = os.umask(0)
    os.umask(umask)
    assert os.stat(path).st_mode & 0o777 == 0o666 & ~umask
    os.chmod(path, 0o600)
    atomic_write_text(path, "two")
    assert os.stat(path).st_mode & 0o777 == 0o600 and path.read_text() == "two"
    assert [p.name for p in tmp_path.iterdir()] == ["a.txt"]


def _bad_lines(tmp_path):
    model = str(dataset_path("models", "two-viewpoints.yaml"))
    house = str(dataset_path("houses", "eval", "eval-s1-00.json"))
    pairs = str(dataset_path("pairs", "example-pairs.csv"))
    (tmp_path / "bad.csv").write_text("a,b\n1,2\n")
    return [
        ["marginals", model, "-e", "V1"],  # no '='
        ["marginals", model, "-e", "V1=kitchen", "V1=bathroom"],  # one variable, two states
        ["marginals", model, "-v", "V9"],  # an unknown query variable
        ["compare-samplers", model, "-n", "0"],
        ["compare-samplers", model, "-n", "ten"],
        ["compare-samplers", model, "-s", "gibs", "-n", "10"],
        ["compare-samplers", model, "--chains", "-1", "-n", "10"],
        ["fit", pairs, "-o", str(tmp_path / "no" / "params.json")],  # a missing output folder
        ["fit", str(tmp_path / "bad.csv"), "-o", str(tmp_path / "p.json")],
        ["fit", pairs, "-o", str(tmp_path / "p.json"), "--pseudocount", "nan"],
        ["show", str(tmp_path / "missing.json")],
        ["nodemap", str(tmp_path / "missing.yaml")],
        ["nodemap", model, "-o", str(tmp_path / "no" / "map.png")],
        ["search", "--house", house, "--target", "sofa", "--plot", str(tmp_path / "no" / "s.png")],
        ["search", "--house", house, "--target", "sofa", "--time-limit", "-5"],
        ["search", "--house", house, "--target", "sofa", "--method", "teleport"],
        ["search", "--house", "eval-s9-99", "--target", "sofa"],
        ["rerun", "--house", "eval-s1-00", "--trial", "-1"],
        ["rerun", "--house", "eval-s1-00", "--trial", "1", "--option", "region=2"],
        ["search", "--house", house, "--target", "sofa", "--option", "colour=red"],
        ["record", house, str(tmp_path / "b"), "--target", "sofa", "--option", "colour=red"],
        ["experiment", "--houses", house, "--methods", ""],
        ["experiment", "--houses", house, "--methods", "random,random"],
        ["experiment", "--houses", house, "--methods", "random,,coverage"],
        ["experiment", "--houses", house, "--jobs", "0"],
        ["experiment", "--houses", house, "--jobs", "two"],
        ["experiment", "--houses", house, "--trials", "0"],
        ["experiment", "--houses", house, "-o", str(tmp_path / "no" / "t.parquet")],
        ["experiment", "--houses", house, "--figure", str(tmp_path)],  # a folder, not a file
        ["experiment", "--houses", house, "--checkpoint", str(tmp_path / "no" / "c.jsonl")],
        ["experiment", "--houses", str(tmp_path / "missing.json")],
        ["experiment", "--houses", house, "--option", "strength"],
        ["experiment", "--houses", house, "--option", "pairwise=lots", "--methods", "chain-graph"],
        ["experiment", "--houses", house, "--option", "colour=red", "--methods", "chain-graph"],
        ["experiment", "--houses", house, "--scheduler", "local:0"],
        ["experiment", "--houses", house, "--scheduler", "somewhere"],
        ["experiment", "--houses", house, "--methods", "oracle", "--scheduler", "tcp://127.0.0.1:1"],
        ["demo", "--plot", str(tmp_path / "no" / "demo.png")],
    ]


def test_no_command_prints_a_traceback_for_bad_input(capsys, tmp_path):
    for line in _bad_lines(tmp_path):
        try:
            code = main(line)
        except SystemExit as exc:  # argparse's own refusal: usage and the message
            code = exc.code
        err = capsys.readouterr().err
        assert code == 2, line
        assert "Traceback" not in err and "error" in err, (line, err)
    assert not (tmp_path / "p.json").exists() and not (tmp_path / "no").exists()


def test_rerun_replays_one_trial_of_the_experiment(capsys):
    from chainsearch.experiments import rerun

    assert main(["rerun", "--house", "eval-s1-00", "--trial", "3", "--method", "random", "--time-limit", "30",
                 "-q"]) == 0
    out = capsys.readouterr().out
    house = cs.world.House.load(dataset_path("houses", "eval", "eval-s1-00.json"))
    r = rerun(house, 3, method="random", time_limit=30)
    assert f"{r.time_s:.1f} s simulated, path {r.path_length_m:.1f} m" in out
    assert "ray casting: " in out and "trimesh" in out


def test_rerun_of_a_real_map_s_trial_by_category(capsys):
    assert main(["rerun", "--house", "aws-bookstore", "--trial", "3", "--targets", "categories", "--method", "oracle",
                 "--time-limit", "60", "-q"]) == 0
    assert "trial 3 of aws-bookstore (experiment seed 0): target 'laptop'" in capsys.readouterr().out
    with pytest.raises(SystemExit) as exit_:
        main(["rerun", "--house", "aws-bookstore", "--trial", "3", "--targets", "rooms"])
    assert exit_.value.code == 2
    assert "--targets: targets: expected one of objects, categories, got 'rooms'" in capsys.readouterr().err


def test_rerun_takes_the_experiments_method_options(capsys):
    from chainsearch.experiments import rerun

    line = ["rerun", "--house", "eval-s1-00", "--trial", "2", "--time-limit", "40", "--option", "region=8",
            "--option", "max_viewpoints=40", "-q"]
    assert main(line) == 0
    out = capsys.readouterr().out
    assert "region=8, max_viewpoints=40" in out
    house = cs.world.House.load(dataset_path("houses", "eval", "eval-s1-00.json"))
    r = rerun(house, 2, time_limit=40, region=8, max_viewpoints=40)
    plain = rerun(house, 2, time_limit=40)
    assert f"{r.time_s:.1f} s simulated, path {r.path_length_m:.1f} m" in out
    assert r.path != plain.path  # the options reached the searcher


def test_version_and_python_dash_m(capsys):
    import subprocess
    import sys

    import pytest

    with pytest.raises(SystemExit) as exc:
        main(["--version"])
    assert exc.value.code == 0 and capsys.readouterr().out.strip() == f"chainsearch {cs.__version__}"
    run = subprocess.run([sys.executable, "-m", "chainsearch", "--version"], capture_output=True, text=True)
    assert run.returncode == 0 and run.stdout.strip() == f"chainsearch {cs.__version__}"


def test_help_lists_every_choice_and_default_without_markup(capsys):
    import pytest

    from chainsearch.cli import build_parser

    parser = build_parser()
    sub = next(a for a in parser._actions if a.__class__.__name__ == "_SubParsersAction")
    for name, command in sub.choices.items():
        text = command.format_help()
        assert "``" not in text and ":func:" not in text and ":class:" not in text, name
        assert "(default: None)" not in text, name
    for name in ("search", "rerun", "experiment"):
        text = " ".join(sub.choices[name].format_help().split())
        for method in cs.search.methods():
            assert method in text, (name, method)
        assert "(default: 600.0)" in text
    text = " ".join(sub.choices["compare-samplers"].format_help().split())
    assert all(s in text for s in cs.samplers())
    with pytest.raises(SystemExit):
        main(["--help"])
    assert "Run 'chainsearch COMMAND --help'" in capsys.readouterr().out


def test_search_takes_a_start_and_a_users_parameters(capsys, tmp_path):
    params = cs.fit_search_parameters(cs.datasets.pairs("example"))
    path = params.save(tmp_path / "mine.json")
    assert main(["search", "--house", "eval-s1-00", "--target", "bed", "--method", "oracle", "--start", "2,2,0",
                 "--params", str(path)]) == 0
    out = capsys.readouterr().out
    r = cs.search.run_trial(cs.datasets.house("eval-s1-00"), target="bed", start=(2.0, 2.0, 0.0), method="oracle",
                            seed=0, params=params)
    assert f"found: {r.time_s:.1f} s simulated" in out


def test_bad_arguments_fail_before_any_output(capsys, tmp_path):
    import pytest

    for argv in (["search", "--house", "eval-s1-00", "--target", "bed", "--start", "2,2"],
                 ["search", "--house", "eval-s1-00", "--target", "bed", "--params", str(tmp_path / "none.json")],
                 ["experiment", "--methods", "chain-graph,teleport"],
                 ["demo", "--params", str(tmp_path / "none.json")]):
        with pytest.raises(SystemExit) as exc:
            main(argv)
        captured = capsys.readouterr()
        assert exc.value.code == 2 and captured.out == "", argv
        assert "error:" in captured.err
    # a target the model does not know, a start outside the house: refused before the header
    for argv in (["search", "--house", "eval-s1-00", "--target", "unicorn"],
                 ["search", "--house", "eval-s1-00", "--target", "bed", "--start", "50,50,0"]):
        assert main(argv) == 2
        captured = capsys.readouterr()
        assert captured.out == "" and captured.err.startswith("chainsearch: error:"), argv
    model = dataset_path("models", "two-viewpoints.yaml")
    assert main(["compare-samplers", str(model), "-s", "gibbs", "hmc"]) == 2
    captured = capsys.readouterr()
    assert captured.out == "" and "hmc" in captured.err
    assert main(["compare-samplers", str(model), "--variable", "V9"]) == 2
    assert capsys.readouterr().out == ""
    # a checkpoint of other settings is refused before the run's header is printed
    ck = tmp_path / "ck.jsonl"
    assert main(["experiment", "--houses", "eval-s0-00", "--trials", "1", "--methods", "oracle",
                 "--checkpoint", str(ck)]) == 0
    capsys.readouterr()
    assert main(["experiment", "--houses", "eval-s0-00", "--trials", "1", "--methods", "oracle",
                 "--time-limit", "60", "--checkpoint", str(ck)]) == 2
    captured = capsys.readouterr()
    assert captured.out == "" and "other settings" in captured.err


def test_nodemap_knows_the_shipped_real_map(capsys):
    assert main(["nodemap", "aws-small-house"]) == 0
    assert "node map: 102 nodes (34 branch, 16 end, 52 waypoint), 112 edges" in capsys.readouterr().out


def test_a_training_house_is_found_by_name(capsys):
    # (the name lookup used to try the evaluation folder only, and failed there)
    assert main(["search", "--house", "train-s1-03", "--target", "bed", "--method", "oracle", "--time-limit", "30"]) == 0
    assert "<House 'train-s1-03'" in capsys.readouterr().out


def test_experiment_passes_method_options_and_records_them(capsys, tmp_path):
    import pandas as pd

    house = str(dataset_path("houses", "eval", "eval-s1-00.json"))
    out = tmp_path / "t.parquet"
    args = ["experiment", "--houses", house, "--trials", "1", "--methods", "chain-graph", "--time-limit", "20",
            "-o", str(out)]
    assert main(args + ["--option", "pairwise=learned", "--option", "strength=0.5"]) == 0
    assert "options pairwise='learned', strength=0.5" in capsys.readouterr().out
    learned = pd.read_parquet(out)
    assert main(args) == 0
    plain = pd.read_parquet(out)
    # the options enter the trial's settings, and so its digest
    assert learned["settings"].iloc[0] != plain["settings"].iloc[0]


def test_experiment_runs_on_a_local_dask_cluster_with_a_checkpoint(capsys, tmp_path):
    import pandas as pd

    ck, out = tmp_path / "ck.jsonl", tmp_path / "t.parquet"
    args = ["experiment", "--houses", "eval-floors", "--trials", "1", "--methods", "oracle", "--time-limit", "60",
            "--params", "floors", "--checkpoint", str(ck), "-o", str(out)]
    assert main(args + ["--scheduler", "local:2"]) == 0
    printed = capsys.readouterr().out
    assert "2 workers" in printed and "10 houses x 1 trials" in printed
    on_cluster = pd.read_parquet(out)
    assert len(ck.read_text().splitlines()) == 1 + 10   # the header, then a line per trial
    assert main(args) == 0  # here, from the checkpoint: nothing is run again, the same rows
    here = pd.read_parquet(out)
    cols = ["house", "trial", "method", "found", "time_s", "path_length_m"]
    pd.testing.assert_frame_equal(on_cluster[cols], here[cols])


def test_repeated_list_flags_are_merged(tmp_path, capsys):
    model = str(cs.datasets.path("models", "two-viewpoints.yaml"))
    assert main(["marginals", model, "-e", "O[mug,1]=yes", "-e", "O[mug,2]=no", "-v", "V1", "-v", "V2"]) == 0
    out = capsys.readouterr().out
    assert "O[mug,1]" in out.split("evidence:")[1].splitlines()[0] and "O[mug,2]" in out
    assert "V1" in out and "V2" in out and "E[mug,1]" not in out


@pytest.mark.parametrize("argv, message", [
    (["marginals", "MODEL", "-v"], "argument -v/--variables: expected at least one argument"),
    (["search", "--house", "eval-s1-00", "--target", "bed", "--seed", "1", "--seed", "2"],
     "argument --seed: given more than once"),
    (["search", "--house", "eval-s1-00", "--target", "bed", "--house", "eval-s0-00"],
     "argument --house: given more than once"),
    (["marginals", "MODEL", "-e", "O[mug,1]=yes", "-e", "O[mug,1]=no"], "O[mug,1]: given twice"),
])
def test_a_flag_given_twice_or_without_its_values_is_refused(argv, message, capsys):
    model = str(cs.datasets.path("models", "two-viewpoints.yaml"))
    argv = [model if a == "MODEL" else a for a in argv]
    try:
        code = main(argv)
    except SystemExit as exc:
        code = exc.code
    assert code == 2 and message in capsys.readouterr().err
