import numpy as np
import pytest

import chainsearch as cs
from chainsearch._datasets import dataset_path
from chainsearch.cli import main


def model():
    return cs.load_model(dataset_path("models", "two-viewpoints.yaml"))


def test_compare_samplers_table():
    df = cs.compare_samplers(model(), ["gibbs", "suwa-todo"], evidence={"O[mug,1]": "yes"}, n_samples=2000, seed=0)
    assert list(df.index) == ["gibbs", "suwa-todo"]
    for col in ("site_updates_per_s", "ess_per_s", "tau_int_median", "rhat_max", "max_abs_error", "wall_time_s"):
        assert col in df.columns
    assert (df["max_abs_error"] < 0.02).all()
    assert (df["rhat_max"] < 1.05).all()
    # Suwa-Todo rejects less than the heat bath: it changes state more often
    assert df.loc["suwa-todo", "flip_rate"] > df.loc["gibbs", "flip_rate"]
    assert set(df.attrs["results"]) == {"gibbs", "suwa-todo"}


def test_compare_samplers_with_a_time_budget():
    df = cs.compare_samplers(model(), ["suwa-todo"], budget_seconds=0.05, seed=0)
    assert df.loc["suwa-todo", "n_samples"] >= 10


def test_compare_samplers_errors():
    with pytest.raises(cs.OptionError, match="exactly one of n_samples and budget_seconds"):
        cs.compare_samplers(model())
    with pytest.raises(cs.OptionError, match="expected names from"):
        cs.compare_samplers(model(), ["nope"], n_samples=10)


def test_compare_samplers_command_prints_and_plots(tmp_path, capsys):
    png = tmp_path / "cmp.png"
    path = dataset_path("models", "two-viewpoints.yaml")
    assert main(["compare-samplers", str(path), "-e", "O[mug,1]=yes", "-n", "500", "--plot", str(png)]) == 0
    out = capsys.readouterr().out
    assert "suwa-todo" in out and "tau_int_median" in out
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_big_model_has_no_exact_error_column():
    g = cs.ChainGraph()
    rng = np.random.default_rng(0)
    for i in range(14):
        g.add_variable(f"x{i}", list(range(5)))
    for i in range(14):
        for j in range(i + 1, 14):
            g.add_potential([f"x{i}", f"x{j}"], rng.random((5, 5)) + 0.5)
    df = cs.compare_samplers(g, ["gibbs"], n_samples=50, seed=0, exact_max_factor_size=10_000)
    assert np.isnan(df.loc["gibbs", "max_abs_error"])
