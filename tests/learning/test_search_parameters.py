import json

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import chainsearch as cs
from chainsearch._datasets import dataset_path
from chainsearch.cli import main

TINY = pd.DataFrame(
    [
        # pair, view, env, room, objects, detections
        (1, 0, "h1", "kitchen", ["mug", "kettle"], ["mug"]),
        (1, 1, "h1", "kitchen", ["mug"], ["mug", "towel"]),
        (2, 0, "h1", "kitchen", [], []),
        (2, 1, "h1", "bath", ["towel"], ["towel"]),
        (3, 0, "h2", "bath", ["towel", "mug"], ["towel"]),
        (3, 1, "h2", "bath", [], []),
    ],
    columns=["pair", "view", "environment", "room", "objects", "detections"],
)


def test_counts_by_hand_equal_the_fit():
    p = cs.fit_search_parameters(TINY, rooms=["kitchen", "bath"], categories=["mug", "kettle", "towel"], pseudocount=0.0)
    np.testing.assert_array_equal(p.counts["room"], [3, 3])
    # pairs: (k, k), (k, b), (b, b) -> symmetrised
    np.testing.assert_array_equal(p.counts["room_pair"], [[2, 1], [1, 2]])
    # kitchen images: {mug, kettle}, {mug}, {} ; bath: {towel}, {towel, mug}, {}
    np.testing.assert_array_equal(p.counts["object"], [[2, 1, 0], [1, 0, 2]])
    # over 6 images x 3 categories: present&reported 4 (mug, mug, towel, towel), present&missed 2
    # (kettle, mug in pair 3), absent&reported 1 (towel in image 2), absent&silent 11
    np.testing.assert_array_equal(p.counts["detection"], [[11, 1], [2, 4]])
    np.testing.assert_allclose(p.room_prior, [0.5, 0.5])
    np.testing.assert_allclose(p.room_pair, [[2 / 6, 1 / 6], [1 / 6, 2 / 6]])
    np.testing.assert_allclose(p.object_given_room, [[2 / 3, 1 / 3, 0], [1 / 3, 0, 2 / 3]])
    np.testing.assert_allclose(p.detection, [[11 / 12, 1 / 12], [2 / 6, 4 / 6]])
    assert p.n_pairs == 3


def test_smoothed_tables_are_normalised_and_symmetric():
    p = cs.fit_search_parameters(dataset_path("pairs", "example-pairs.csv"), pseudocount=1.0)
    assert p.room_prior.sum() == pytest.approx(1.0)
    assert p.room_pair.sum() == pytest.approx(1.0)
    np.testing.assert_array_equal(p.room_pair, p.room_pair.T)
    np.testing.assert_allclose(p.detection.sum(axis=1), 1.0)
    assert ((p.object_given_room > 0) & (p.object_given_room < 1)).all()
    assert len(p.rooms) == 7 and p.n_pairs == 150


def test_fitting_halves_and_merging_equals_fitting_the_whole():
    df = cs.read_pairs(dataset_path("pairs", "example-pairs.csv"))
    ids = df["pair"].unique()
    a = cs.fit_search_parameters(df[df["pair"].isin(ids[:60])])
    b = cs.fit_search_parameters(df[df["pair"].isin(ids[60:])])
    whole = cs.fit_search_parameters(df)
    merged = a + b
    # vocabularies may come in another order; compare by name
    for room in whole.rooms:
        i, j = whole.rooms.index(room), merged.rooms.index(room)
        assert whole.counts["room"][i] == merged.counts["room"][j]
        for cat in whole.categories:
            assert whole.counts["object"][i, whole.categories.index(cat)] == merged.counts["object"][j, merged.categories.index(cat)]
    np.testing.assert_array_equal(whole.counts["detection"], merged.counts["detection"])
    assert merged.n_pairs == whole.n_pairs
    with pytest.raises(cs.DataError, match="pseudocounts differ"):
        a.merge(b.with_pseudocount(2.0))


def test_save_and_load_is_exact(tmp_path):
    p = cs.fit_search_parameters(dataset_path("pairs", "example-pairs.csv"), pseudocount=0.5)
    path = p.save(tmp_path / "params.json")
    q = cs.SearchParameters.load(path)
    assert q == p
    np.testing.assert_array_equal(q.object_given_room, p.object_given_room)


def test_truncated_edited_or_foreign_files_raise_format_errors(tmp_path):
    p = cs.fit_search_parameters(TINY)
    path = p.save(tmp_path / "params.json")
    text = path.read_text()
    (tmp_path / "cut.json").write_text(text[: len(text) - 40])
    with pytest.raises(cs.FormatError, match="not a complete JSON document"):
        cs.SearchParameters.load(tmp_path / "cut.json")
    doc = json.loads(text)
    doc["counts"]["room"][0] += 1
    (tmp_path / "edited.json").write_text(json.dumps(doc))
    with pytest.raises(cs.FormatError, match="checksum mismatch"):
        cs.SearchParameters.load(tmp_path / "edited.json")
    doc = json.loads(text)
    doc["version"] = 2
    (tmp_path / "v2.json").write_text(json.dumps(doc))
    with pytest.raises(cs.FormatError, match="expected format version 1, got 2"):
        cs.SearchParameters.load(tmp_path / "v2.json")
    (tmp_path / "other.json").write_text(json.dumps({"format": "something-else"}))
    with pytest.raises(cs.FormatError, match="expected a 'chainsearch-search-parameters' file"):
        cs.SearchParameters.load(tmp_path / "other.json")
    with pytest.raises(cs.FormatError, match="cannot read"):
        cs.SearchParameters.load(tmp_path / "missing.json")


@pytest.mark.parametrize(
    "mutate, match",
    [
        (lambda d: d.drop(columns=["room"]), r"missing column\(s\) \['room'\]"),
        (lambda d: d.iloc[:0], "is empty"),
        (lambda d: d.drop(index=1), r"row 1, column 'pair': pair 1 needs exactly one image of view 0 and one of view 1, got 1 and 0"),
        (lambda d: d.assign(view=[0, 1, 0, 1, 0, 2]), r"row 6, column 'view': expected 0 or 1, got 2"),
        (lambda d: d.assign(room=["kitchen"] * 5 + ["garage"]), r"row 6, column 'room': unknown room 'garage'"),
        (lambda d: d.assign(objects=[["mug"]] * 5 + [["spoon"]]), r"row 6, column 'objects': unknown category \['spoon'\]"),
        (lambda d: d.assign(detections=["[1, 2]"] * 6), r"row 1, column 'detections': expected a list of names"),
    ],
)
def test_validation_names_row_and_column(mutate, match):
    with pytest.raises(cs.DataError, match=match):
        cs.fit_search_parameters(mutate(TINY.copy()), rooms=["kitchen", "bath"], categories=["mug", "kettle", "towel"])


def test_files_name_themselves_in_errors(tmp_path):
    (tmp_path / "empty.csv").write_text("")
    with pytest.raises(cs.DataError, match="empty.csv: the labelled-pair file is empty"):
        cs.read_pairs(tmp_path / "empty.csv")
    TINY.drop(columns=["objects"]).to_csv(tmp_path / "noobj.csv", index=False)
    with pytest.raises(cs.DataError, match=r"noobj.csv: missing column\(s\) \['objects'\]"):
        cs.read_pairs(tmp_path / "noobj.csv")


@pytest.mark.parametrize("suffix", [".csv", ".parquet"])
def test_pair_files_round_trip(tmp_path, suffix):
    df = TINY.assign(image=[f"img/{i}.png" for i in range(6)])
    path = cs.write_pairs(df, tmp_path / f"pairs{suffix}")
    back = cs.read_pairs(path)
    pd.testing.assert_frame_equal(back, cs.validate_pairs(df))
    assert back["objects"].iloc[0] == ["mug", "kettle"]


names = st.sampled_from(["a", "b", "c", "d"])
room_names = st.sampled_from(["r1", "r2", "r3"])


@st.composite
def pair_tables(draw):
    n = draw(st.integers(1, 12))
    rows = []
    for pid in range(n):
        for view in (0, 1):
            objs = sorted(set(draw(st.lists(names, max_size=3))))
            dets = sorted(set(draw(st.lists(names, max_size=3))))
            rows.append((pid, view, "e", draw(room_names), objs, dets))
    return pd.DataFrame(rows, columns=["pair", "view", "environment", "room", "objects", "detections"])


VOCAB = dict(rooms=["r1", "r2", "r3"], categories=["a", "b", "c", "d"])


@settings(max_examples=60, deadline=None)
@given(df=pair_tables(), seed=st.integers(0, 1000))
def test_fit_is_invariant_to_row_order(df, seed):
    shuffled = df.sample(frac=1.0, random_state=seed)
    assert cs.fit_search_parameters(shuffled, **VOCAB) == cs.fit_search_parameters(df, **VOCAB)


@settings(max_examples=60, deadline=None)
@given(df=pair_tables(), k=st.floats(0.01, 50.0))
def test_smoothing_only_moves_probabilities_toward_uniform(df, k):
    raw = cs.fit_search_parameters(df, pseudocount=0.0, **VOCAB)
    smooth = raw.with_pseudocount(k)
    for name, uniform in [("room_prior", 1 / 3), ("room_pair", 1 / 9), ("object_given_room", 0.5), ("detection", 0.5)]:
        a, b = getattr(raw, name), getattr(smooth, name)
        # b lies between a and uniform: |b - u| <= |a - u| and on the same side
        assert (np.abs(b - uniform) <= np.abs(a - uniform) + 1e-12).all(), name
        assert ((b - uniform) * (a - uniform) >= -1e-12).all(), name


def test_fit_and_show_commands(tmp_path, capsys):
    out = tmp_path / "params.json"
    src = str(dataset_path("pairs", "example-pairs.csv"))
    assert main(["fit", src, "-o", str(out), "--pseudocount", "2"]) == 0
    text = capsys.readouterr().out
    assert "7 rooms, 27 categories, 150 pairs" in text and "bathroom" in text and "toothbrush" in text
    assert cs.SearchParameters.load(out).pseudocount == 2.0
    assert main(["show", str(out)]) == 0
    assert "objects most tied to each room" in capsys.readouterr().out
    out.write_text(out.read_text().replace('"pseudocount": 2.0', '"pseudocount": 3.0'))
    assert main(["show", str(out)]) == 2
    assert "checksum mismatch" in capsys.readouterr().err


@pytest.mark.parametrize("kwargs", [{"rooms": "kitchen"}, {"categories": "mug"}, {"rooms": ["kitchen", "kitchen"]},
                                    {"categories": 3}])
def test_a_vocabulary_given_as_one_string_or_a_number_is_refused(kwargs):
    from chainsearch._datasets import dataset_path

    name = next(iter(kwargs))
    with pytest.raises(cs.DataError, match=f"^{name}: expected"):
        cs.fit_search_parameters(dataset_path("pairs", "example-pairs.csv"), **kwargs)


@pytest.mark.parametrize("what", ["rooms", "categories"])
def test_a_room_or_category_named_with_whitespace_only_is_refused(what):
    p = cs.datasets.default_parameters()
    names = list(getattr(p, what))
    names[1] = "   "
    kwargs = dict(rooms=p.rooms, categories=p.categories)
    kwargs[what] = names
    with pytest.raises(cs.DataError, match="names must be non-empty strings, got '   '"):
        cs.SearchParameters.from_counts(counts=p.counts, **kwargs)


def test_probabilities_edited_without_their_counts_are_refused(tmp_path):
    from chainsearch._utils import document_checksum

    path = cs.datasets.default_parameters().save(tmp_path / "p.json")
    doc = json.loads(path.read_text())
    doc["probabilities"]["room_prior"][0] += 0.05   # edited by hand, the checksum made to match
    doc.pop("checksum")
    doc["checksum"] = document_checksum(doc)
    path.write_text(json.dumps(doc))
    with pytest.raises(cs.FormatError, match="its probabilities 'room_prior' are not those of its counts"):
        cs.SearchParameters.load(path)
