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


def test_demo_runs_a_search_and_draws_it(capsys, tmp_path):
    png = tmp_path / "demo.png"
    assert main(["demo", "--plot", str(png)]) == 0
    out = capsys.readouterr().out
    assert "searching for 'toothbrush'" in out and "found:" in out
    assert png.read_bytes()[:4] == b"\x89PNG"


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
