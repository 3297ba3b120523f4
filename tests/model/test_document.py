import json

import numpy as np
import pytest
from hypothesis import given, settings

import chainsearch as cs
from chainsearch._datasets import dataset_path
from tests.strategies import chain_graphs

TEMPLATE = {
    "index": {"v": [0, 1, 2], "c": ["mug", "cup"], "link": [[0, 1], [1, 2]]},
    "tables": {
        "pair": [[3.0, 1.0], [1.0, 3.0]],
        "E|V[mug]": [[0.9, 0.1], [0.2, 0.8]],
        "E|V[cup]": [[0.5, 0.5], [0.7, 0.3]],
    },
    "variables": [
        {"name": "V[{v}]", "for": {"v": "v"}, "states": ["kitchen", "bath"]},
        {"name": "E[{c},{v}]", "for": {"c": "c", "v": "v"}, "states": ["no", "yes"]},
    ],
    "potentials": [{"variables": ["V[{i}]", "V[{j}]"], "for": {"i,j": "link"}, "table": "@pair"}],
    "cpds": [{"child": "E[{c},{v}]", "parents": ["V[{v}]"], "for": {"c": "c", "v": "v"}, "table": "@E|V[{c}]"}],
}


def test_templates_expand_over_index_sets_and_tuples():
    g = cs.build_model(TEMPLATE)
    assert g.variables[:3] == ("V[0]", "V[1]", "V[2]")
    assert "E[cup,2]" in g and len(g) == 9
    assert g.neighbours("V[1]") == ("V[0]", "V[2]")
    assert g.parents("E[cup,1]") == ("V[1]",)
    np.testing.assert_array_equal(g.cpd("E[cup,0]").table, TEMPLATE["tables"]["E|V[cup]"])
    assert [sorted(c) for c in g.chain_components()][0] == ["V[0]", "V[1]", "V[2]"]


def test_index_and_tables_given_at_build_time_override_the_document():
    g = cs.build_model(TEMPLATE, index={"v": [7, 8], "link": [[7, 8]]})
    assert g.variables[:2] == ("V[7]", "V[8]") and len(g) == 6


@pytest.mark.parametrize("suffix", [".json", ".yaml"])
def test_save_and_load_round_trip_is_exact(tmp_path, suffix):
    g = cs.build_model(TEMPLATE)
    g.add_variable("w", [0, 1, 2])
    g.add_cpd("w", parents=["V[0]"], table=[[0.1, 0.2, 0.7], [1 / 3, 1 / 3, 1 / 3]])
    path = cs.save_model(g, tmp_path / f"m{suffix}")
    back = cs.load_model(path)
    assert back == g
    assert back.cpd("w").table[1, 0] == 1 / 3  # bit-exact floats


@settings(max_examples=40, deadline=None)
@given(g=chain_graphs())
def test_document_round_trip_of_random_graphs(g):
    assert cs.build_model(json.loads(json.dumps(cs.to_document(g)))) == g


@pytest.mark.parametrize(
    "patch, error, match",
    [
        ({"variables": [{"name": "V[{v}]", "for": {"v": "nope"}, "states": [0]}]}, cs.FormatError, "unknown index set 'nope'"),
        ({"version": 99}, cs.FormatError, "expected version 1, got 99"),
        ({"format": "other"}, cs.FormatError, "expected format 'chainsearch-model'"),
        ({"colour": 1}, cs.FormatError, r"unknown key\(s\) \['colour'\]"),
        ({"cpds": [{"child": "E[mug,0]", "parents": ["V[0]"], "table": "@missing"}]}, cs.FormatError, "unknown table 'missing'"),
        ({"cpds": [{"child": "E[mug,0]", "parents": ["V[0]"], "table": [[1, 0]]}]}, cs.ModelError, r"cpds\[0\]: CPD P\(E\[mug,0\] \| V\[0\]\): expected a table of shape"),
        ({"cpds": [{"child": "E[{c},0]", "for": {"c": "c"}, "tabel": 1}]}, cs.FormatError, r"unknown field\(s\) \['tabel'\]"),
        ({"variables": [{"name": "V[{w}]", "for": {"v": "v"}, "states": [0]}]}, cs.FormatError, "cannot fill template"),
        ({"potentials": [{"variables": ["V[{i}]"], "for": {"i,j": "v"}, "table": [1, 1]}]}, cs.FormatError, "expect elements of length 2"),
    ],
)
def test_bad_documents_name_the_entry(patch, error, match):
    with pytest.raises(error, match=match):
        cs.build_model({**TEMPLATE, **patch})


def test_corrupted_and_missing_files(tmp_path):
    g = cs.build_model(TEMPLATE)
    path = cs.save_model(g, tmp_path / "m.json")
    text = path.read_text()
    path.write_text(text[: len(text) // 2])
    with pytest.raises(cs.FormatError, match="m.json: not a valid JSON document"):
        cs.load_model(path)
    with pytest.raises(cs.FormatError, match="cannot read the model file"):
        cs.load_model(tmp_path / "absent.json")
    with pytest.raises(cs.FormatError, match="expected a .json, .yaml or .yml"):
        cs.save_model(g, tmp_path / "m.txt")
    assert not (tmp_path / "m.txt").exists()


def test_unsaveable_state_labels_are_rejected_before_writing(tmp_path):
    g = cs.ChainGraph()
    g.add_variable("t", [(0, 1), (1, 0)])
    with pytest.raises(cs.FormatError, match="cannot be written to a document"):
        cs.save_model(g, tmp_path / "t.json")
    assert list(tmp_path.iterdir()) == []


def test_shipped_example_model_loads():
    g = cs.load_model(dataset_path("models", "two-viewpoints.yaml"))
    assert len(g) == 10 and g.states("E[mug,1]") == ("no", "yes")
    g.validate()


@settings(max_examples=40, deadline=None)
@given(g=chain_graphs())
def test_the_one_pass_build_keeps_the_checks_for_later_calls(g):
    # build_model fills the model in one pass; later add_* calls must see the same structure
    built = cs.build_model(cs.to_document(g))
    assert built.chain_components() == g.chain_components()
    for a in g.variables:
        for b in g.variables:
            if a >= b:
                continue
            outcomes = []
            for model in (g.copy(), built.copy()):
                try:
                    model.add_potential([a, b], np.ones((model.cardinality(a), model.cardinality(b))))
                    outcomes.append(model.chain_components())
                except cs.ModelError:
                    outcomes.append("refused")
            assert outcomes[0] == outcomes[1], (a, b)


@pytest.mark.parametrize(
    "patch, match",
    [
        # a family whose second member closes a partially directed cycle
        ({"cpds": [{"child": "V[{v}]", "parents": ["E[mug,0]"], "for": {"v": [0, 1]}, "table": [[0.5, 0.5], [0.5, 0.5]]},
                   {"child": "E[mug,0]", "parents": ["V[2]"], "table": "@E|V[mug]"}]}, r"cpds\[1\]: .*cycle"),
        # a family member with rows that do not sum to one
        ({"cpds": [{"child": "E[{c},0]", "parents": ["V[0]"], "for": {"c": ["mug", "cup"]}, "table": [[0.5, 0.6], [0.5, 0.5]]}]},
         r"cpds\[0\]: .*sum to 1"),
        ({"variables": [{"name": "V[{v}]", "for": {"v": [0, 0]}, "states": ["a"]}]}, r"variables\[0\]: .*already used"),
    ],
)
def test_errors_found_in_one_pass_still_name_the_entry(patch, match):
    with pytest.raises(cs.ModelError, match=match):
        cs.build_model({**TEMPLATE, **patch})
