"""Houses and maps from files people write: no rooms, rooms that overlap or leave the map, map
resolutions that are not lengths (the second sweep of bad input)."""

from __future__ import annotations

import copy

import numpy as np
import pytest

import chainsearch as cs
from chainsearch.world import House

SQUARE = [(0.0, 0.0), (3.0, 0.0), (3.0, 2.0), (0.0, 2.0)]


def _doc():
    return cs.datasets.house("eval-s1-00").to_dict()


def test_a_house_spec_with_no_rooms_is_refused():
    doc = _doc()
    doc["rooms"] = []
    with pytest.raises(cs.FormatError, match="a house needs at least one room, got none"):
        House.from_dict(doc, source="spec.json")


def test_overlapping_rooms_are_refused_naming_both():
    doc = copy.deepcopy(_doc())
    doc["rooms"][1]["polygon"] = doc["rooms"][0]["polygon"]
    with pytest.raises(cs.FormatError, match=r"spec.json: rooms\[0\] \(.*\) and rooms\[1\] \(.*\) overlap by"):
        House.from_dict(doc, source="spec.json")


@pytest.fixture()
def grid():
    data = np.zeros((40, 60), dtype=np.int8)
    data[:, :2] = data[:, -2:] = data[:2] = data[-2:] = 100
    return cs.OccupancyGrid(data, 0.05, (0.0, 0.0, 0.0))


@pytest.mark.parametrize("rooms, match", [
    ([], "a house needs at least one room"),
    ([("kitchen", [(0.0, 0.0), (100.0, 0.0), (100.0, 100.0), (0.0, 100.0)])],
     r"rooms\[0\] \(kitchen\): its polygon reaches .* outside the map \(x 0..3, y 0..2\)"),
    ([("kitchen", SQUARE), ("study", [(1.0, 0.5), (2.0, 0.5), (2.0, 1.5), (1.0, 1.5)])],
     r"rooms\[0\] \(kitchen\) and rooms\[1\] \(study\) overlap by 1 m²"),
    ([("kitchen", [(0.0, 0.0), (3.0, 2.0), (3.0, 0.0), (0.0, 2.0)])], "expected a simple polygon with an area"),
])
def test_rooms_of_a_real_map_are_checked(grid, rooms, match):
    from chainsearch.world.from_map import house_from_grid

    with pytest.raises(cs.DataError, match=match):
        house_from_grid(grid, rooms=rooms, objects=[])
    assert house_from_grid(grid, rooms=[("kitchen", SQUARE)], objects=[]).rooms[0].category == "kitchen"


@pytest.mark.parametrize("value, match", [
    ("true", "expected a number of metres per cell, got True"),
    ("1e-300", "expected metres per cell from 0.001 to 100, got 1e-300"),
    ("5000", "expected metres per cell from 0.001 to 100, got 5000"),
    ("'0.05'", "expected a number of metres per cell, got '0.05'"),
])
def test_a_map_resolution_that_is_not_a_length_is_refused(tmp_path, value, match):
    src = cs.datasets.path("real", "aws-small-house")
    (tmp_path / "map.pgm").write_bytes((src / "map.pgm").read_bytes())
    text = (src / "map.yaml").read_text()
    lines = [f"resolution: {value}" if line.startswith("resolution:") else line for line in text.splitlines()]
    (tmp_path / "map.yaml").write_text("\n".join(lines) + "\n")
    with pytest.raises(cs.FormatError, match=f"map.yaml: field 'resolution': {match}"):
        cs.OccupancyGrid.from_ros(tmp_path / "map.yaml")


@pytest.mark.parametrize("resolution", [True, 1e-300, float("nan"), -0.05])
def test_a_grid_resolution_that_is_not_a_length_is_a_map_error(resolution):
    with pytest.raises(cs.MapError, match="OccupancyGrid resolution: expected metres per cell"):
        cs.OccupancyGrid(np.zeros((4, 4), dtype=np.int8), resolution)


@pytest.mark.parametrize("sensor, kwargs, match", [
    ("Camera", dict(fov=0), "Camera fov: expected a finite number > 0"),
    ("Camera", dict(fov=float("nan")), "Camera fov: expected a finite number"),
    ("Camera", dict(range_m=-1.0), "Camera range_m: expected a finite number > 0"),
    ("Camera", dict(false_negative=1.5), "Camera false_negative: expected a finite number >= 0 and <= 1"),
    ("Camera", dict(vertical=(0.4, 0.1)), "Camera vertical\\[1\\]: expected a finite number > 0.4"),
    ("Camera", dict(vertical=0.3), "Camera vertical: expected \\(lowest, highest\\)"),
    ("Lidar", dict(range_m=float("nan")), "Lidar range_m: expected a finite number > 0"),
    ("Lidar", dict(beams=0), "Lidar beams: expected an int of at least 1"),
])
def test_a_sensor_setting_out_of_its_range_is_a_world_error(sensor, kwargs, match):
    with pytest.raises(cs.WorldError, match=match):
        getattr(cs.world, sensor)(**kwargs)


def test_a_trial_or_an_experiment_of_something_that_is_not_a_house_is_refused():
    with pytest.raises(cs.WorldError, match="house: expected a chainsearch.world.House"):
        cs.search.run_trial(None, target="bed")
    with pytest.raises(cs.DataError, match="houses: expected a sequence of chainsearch.world.House"):
        cs.experiments.run("eval", methods=["oracle"], n_trials=1, progress=False)
