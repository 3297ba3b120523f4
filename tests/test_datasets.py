"""The shipped data by name: every entry loads, and a wrong name is a clear error."""

import pytest

import chainsearch as cs
from chainsearch.exceptions import DataError


def test_every_shipped_house_loads_under_its_name():
    for kind in ("eval", "train"):
        names = cs.datasets.house_names(kind)
        assert names == sorted(names) and len(names) == {"eval": 60, "train": 20}[kind]
    assert [h.name for h in cs.datasets.houses("train")] == cs.datasets.house_names("train")


@pytest.mark.parametrize("call, message", [
    (lambda: cs.datasets.house("eval-s9-99"), "not a shipped house"),
    (lambda: cs.datasets.house_names("test"), "house kind"),
    (lambda: cs.datasets.pairs("validation"), "pairs: expected one of"),
    (lambda: cs.datasets.model("three-viewpoints"), "not a shipped model"),
    (lambda: cs.datasets.path("params", "other.json"), "no such file"),
])
def test_a_wrong_name_is_a_data_error_naming_it(call, message):
    with pytest.raises(DataError, match=message):
        call()


def test_the_real_map_comes_with_its_licence_and_object_list():
    folder = cs.datasets.path("real", "aws-small-house")
    assert "MIT No Attribution" in (folder / "LICENSE").read_text()
    grid = cs.datasets.aws_small_house_map()
    assert grid.data.shape == (500, 500) and grid.origin[:2] == (-12.5, -12.5)
    objects = cs.datasets.aws_small_house_objects()
    assert set(objects["category"]) - {""} == set(cs.datasets.AWS_SMALL_HOUSE_CATEGORIES.values())
    params = cs.datasets.default_parameters()
    assert set(cs.datasets.AWS_SMALL_HOUSE_CATEGORIES.values()) <= set(params.categories)


def test_the_data_does_not_depend_on_the_working_directory(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert cs.datasets.default_parameters() == cs.search.default_parameters()
    assert cs.datasets.pairs("example").shape == (300, 6)
