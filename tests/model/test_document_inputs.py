"""Model documents as people write and damage them: keys given twice, YAML's type guessing, index
sets and tables of the wrong kind, files cut short, tables too large, text that is not UTF-8 (the
second sweep of bad input). Each is a clear error naming the file or entry, or the model as meant."""

from __future__ import annotations

import json

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import chainsearch as cs


def _model():
    g = cs.ChainGraph()
    for v in ("a", "b", "c"):
        g.add_variable(v, ["no", "yes"])
    g.add_potential(["a", "b"], [[3.0, 1.0], [1.0, 3.0]])
    g.add_potential(["b", "c"], [[2.0, 1.0], [1.0, 2.0]])
    g.add_variable("d", ["off", "on"])
    g.add_cpd("d", parents=["c"], table=[[0.9, 0.1], [0.3, 0.7]])
    return g


@pytest.mark.parametrize("suffix, text", [
    (".json", '{"format": "chainsearch-model", "variables": [], "variables": [{"name": "x", "states": [0, 1]}]}'),
    (".yaml", "variables: []\nvariables:\n  - {name: x, states: [0, 1]}\n"),
])
def test_a_key_given_twice_is_refused_naming_it(tmp_path, suffix, text):
    path = tmp_path / f"m{suffix}"
    path.write_text(text)
    with pytest.raises(cs.FormatError, match=f"m{suffix}: not a valid .* key 'variables' is given twice"):
        cs.load_model(path)


def test_yaml_keeps_state_names_as_written(tmp_path):
    path = tmp_path / "m.yaml"
    path.write_text("variables:\n  - {name: rain, states: [no, yes]}\n  - {name: switch, states: [off, on]}\n"
                    "  - {name: clock, states: ['1:20', 1:30]}\n")
    g = cs.load_model(path)
    assert g.states("rain") == ("no", "yes") and g.states("switch") == ("off", "on")
    assert g.states("clock") == ("1:20", "1:30")


@pytest.mark.parametrize("doc, match", [
    ({"index": [1, 2], "variables": []}, "index: expected a mapping of names to lists, got list"),
    ({"index": {"v": "abc"}, "variables": []}, "index set 'v': expected a list of its elements, got str"),
    ({"index": {"v": {"x": 1}}, "variables": []}, "index set 'v': expected a list of its elements, got dict"),
    ({"index": {"v": 7}, "variables": []}, "index set 'v': expected a list of its elements, got int"),
    ({"tables": [1, 2], "variables": []}, "tables: expected a mapping of names to tables, got list"),
    ({"variables": {"name": "x"}}, "variables: expected a list of entries, got dict"),
])
def test_index_sets_and_tables_of_the_wrong_kind_are_format_errors(doc, match):
    with pytest.raises(cs.FormatError, match=match):
        cs.build_model(doc)


@settings(max_examples=30, deadline=None, derandomize=True)
@given(cut=st.floats(0.05, 0.98), suffix=st.sampled_from([".yaml", ".json"]))
def test_a_document_cut_short_is_refused_not_loaded_smaller(cut, suffix, tmp_path_factory):
    g = _model()
    path = tmp_path_factory.mktemp("cut") / f"m{suffix}"
    cs.save_model(g, path)
    text = path.read_text()
    lines = text.splitlines(keepends=True)
    keep = max(1, int(len(lines) * cut)) if suffix == ".yaml" else None
    path.write_text("".join(lines[:keep]) if keep is not None else text[: max(1, int(len(text) * cut))])
    try:
        loaded = cs.load_model(path)
    except cs.FormatError as exc:
        assert str(path) in str(exc) or "model document" in str(exc)
    except cs.ModelError:
        pass   # an entry cut in the middle: named by the model's own checks
    else:
        assert loaded == g   # only what carries no entry was cut (a trailing newline)


def test_counts_refuse_a_document_that_lost_entries():
    doc = cs.to_document(_model())
    assert doc["counts"] == {"variables": 4, "potentials": 2, "cpds": 1}
    doc["potentials"] = doc["potentials"][:1]
    with pytest.raises(cs.FormatError, match="counts: it says 2 potentials, and holds 1: the document is cut short"):
        cs.build_model(doc)


def test_a_table_too_large_for_inference_is_refused_and_the_model_kept():
    g = _model()
    before = cs.exact_marginals(g)
    with pytest.raises(cs.ModelError, match=r"potential phi\(c, d\): expected entries of at most 1e\+100 .* got 1e\+308"):
        g.add_potential(["c", "d"], [[1e308, 1.0], [1.0, 1.0]])
    after = cs.exact_marginals(g)
    assert all((before[v] == after[v]).all() for v in before)


@pytest.mark.parametrize("encoding", ["latin-1", "utf-16"])
def test_a_file_that_is_not_utf8_is_a_format_error_naming_it(tmp_path, encoding):
    path = tmp_path / "m.json"
    path.write_bytes(json.dumps({"variables": [{"name": "année", "states": [0, 1]}]}, ensure_ascii=False)
                     .encode(encoding))
    with pytest.raises(cs.FormatError, match=r"m.json: the model file is not UTF-8 text \(byte \d+ is"):
        cs.load_model(path)
