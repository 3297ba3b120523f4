"""Learned room links: fitted on whole labelled viewpoint graphs, tied per kind, symmetric."""

from __future__ import annotations

import json

import numpy as np
import pytest

import chainsearch as cs
from chainsearch.learning import LabelledViewpoints, LinkPotentials, fit_link_potentials

ROOMS = ("kitchen", "hall", "bath")


def lattice(rows: int, cols: int):
    """A grid of viewpoints: links along rows are "heading", down columns "open"."""
    idx = np.arange(rows * cols).reshape(rows, cols)
    across = np.stack([idx[:, :-1].ravel(), idx[:, 1:].ravel()], axis=1)
    down = np.stack([idx[:-1, :].ravel(), idx[1:, :].ravel()], axis=1)
    return np.vstack([across, down]), np.array(["heading"] * len(across) + ["open"] * len(down))


def sampled_graphs(n_graphs: int, strong: float, weak: float, seed: int):
    """Room labels drawn (by a long Gibbs run) from a lattice model with known tied tables."""
    links, kinds = lattice(6, 6)
    g = cs.ChainGraph()
    R = len(ROOMS)
    tables = {"heading": np.exp(strong * np.eye(R)), "open": np.exp(weak * np.eye(R))}
    for v in range(36):
        g.add_variable(f"V{v}", list(ROOMS))
        g.add_potential([f"V{v}"], np.array([1.0, 0.7, 0.4]))
    for (a, b), k in zip(links, kinds):
        g.add_potential([f"V{a}", f"V{b}"], tables[k])
    # one independent draw per chain, after a long burn-in
    r = cs.sample(g, n_samples=1, n_chains=n_graphs, burn_in=300, seed=seed)
    col = [r.variables.index(f"V{v}") for v in range(36)]
    return [LabelledViewpoints([ROOMS[k] for k in r.draws[s, 0, col]], links, kinds, name=f"g{s}")
            for s in range(n_graphs)]


@pytest.fixture(scope="module")
def fitted():
    graphs = sampled_graphs(300, strong=1.5, weak=0.5, seed=1)
    return fit_link_potentials(graphs, ROOMS, l2=0.1)


def test_the_fit_recovers_the_tied_tables_of_a_loopy_model(fitted):
    # the model's log contrast (equal rooms minus different) is 1.5 for heading links, 0.5 for open ones
    contrast = fitted.contrast()
    assert contrast["heading"] == pytest.approx(1.5, abs=0.2)
    assert contrast["open"] == pytest.approx(0.5, abs=0.2)
    # and the unary table's shape: 1 > 0.7 > 0.4, up to the fit's noise
    assert fitted.prior[0] == 1.0 and fitted.prior[0] > fitted.prior[1] > fitted.prior[2]


def test_the_tables_are_symmetric_positive_and_scaled(fitted):
    assert fitted.tables.shape == (2, 3, 3)
    assert np.array_equal(fitted.tables, fitted.tables.transpose(0, 2, 1))
    assert (fitted.tables > 0).all() and np.allclose(fitted.tables.max(axis=(1, 2)), 1.0)
    assert fitted.info["links"] == {"heading": 300 * 30, "open": 300 * 30}


def test_save_and_load_round_trip_and_a_changed_file_is_refused(fitted, tmp_path):
    path = fitted.save(tmp_path / "links.json")
    back = LinkPotentials.load(path)
    assert back == fitted and back.info == fitted.info
    doc = json.loads(path.read_text())
    doc["tables"][0][0][1] *= 2
    path.write_text(json.dumps(doc))
    with pytest.raises(cs.FormatError, match="checksum"):
        LinkPotentials.load(path)
    from chainsearch._datasets import dataset_path

    with pytest.raises(cs.FormatError, match="expected a 'chainsearch-link-potentials' file"):
        LinkPotentials.load(dataset_path("params", "default.json"))


def test_rooms_reorder_and_unknown_kinds_are_named(fitted):
    flipped = fitted.for_rooms(ROOMS[::-1])
    assert np.array_equal(flipped.table("open")[::-1, ::-1], fitted.table("open"))
    with pytest.raises(cs.DataError, match="link kind: expected one of"):
        fitted.table("door")
    with pytest.raises(cs.DataError, match="rooms"):
        fitted.for_rooms(["kitchen", "hall"])


@pytest.mark.parametrize("graphs, match", [
    ([], "at least one"),
    ([LabelledViewpoints(["kitchen", "attic"], [(0, 1)], ["open"])], "room 'attic'"),
    ([LabelledViewpoints(["kitchen", None], [(0, 1)], ["open"])], "no link joins two labelled viewpoints"),
])
def test_bad_data_is_named(graphs, match):
    with pytest.raises(cs.DataError, match=match):
        fit_link_potentials(graphs, ROOMS)


@pytest.mark.parametrize("l2", [-1.0, float("nan"), "1", True])
def test_a_bad_penalty_is_named(l2):
    ring = LabelledViewpoints(["kitchen", "hall"], [(0, 1)], ["open"])
    with pytest.raises(cs.OptionError, match="l2: expected a finite number of at least 0"):
        fit_link_potentials([ring], ROOMS, l2=l2)


def test_labelled_viewpoints_check_their_links():
    with pytest.raises(cs.DataError, match="one kind per link"):
        LabelledViewpoints(["kitchen", "hall"], [(0, 1)], [])
    with pytest.raises(cs.DataError, match="two different viewpoints"):
        LabelledViewpoints(["kitchen", "hall"], [(0, 2)], ["open"])
    with pytest.raises(cs.DataError, match="not one of"):
        fit_link_potentials([LabelledViewpoints(["kitchen", "hall"], [(0, 1)], ["door"])], ROOMS, kinds=["open"])


def test_bad_tables_are_refused():
    with pytest.raises(cs.DataError, match="symmetric"):
        LinkPotentials(ROOMS[:2], ("open",), [1.0, 1.0], [[[1.0, 0.5], [0.2, 1.0]]])
    with pytest.raises(cs.DataError, match="positive"):
        LinkPotentials(ROOMS[:2], ("open",), [1.0, 0.0], [[[1.0, 0.5], [0.5, 1.0]]])
