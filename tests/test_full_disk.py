"""A full disk under every writer is an OutputError naming the file, and leaves nothing behind: the
old file as it was, no temporary file or folder (the error injected where the OS would raise it)."""

from __future__ import annotations

import errno
import os
import sqlite3

import pytest

import chainsearch as cs
from chainsearch.cli import main


def _full(*args, **kwargs):
    raise OSError(errno.ENOSPC, "No space left on device")


def test_fit_output_on_a_full_disk(tmp_path, monkeypatch, capsys):
    pairs = tmp_path / "pairs.csv"
    cs.write_pairs(cs.datasets.pairs("example"), pairs)
    out = tmp_path / "params.json"
    out.write_text("the parameters that were here")
    monkeypatch.setattr(os, "fsync", _full)
    assert main(["fit", str(pairs), "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert f"file {out}: could not be written (No space left on device)" in err
    assert out.read_text() == "the parameters that were here"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["pairs.csv", "params.json"]


def test_a_parameter_file_on_a_full_disk(tmp_path, monkeypatch):
    params = cs.datasets.default_parameters()
    monkeypatch.setattr(os, "fsync", _full)
    with pytest.raises(cs.OutputError, match="could not be written \\(No space left on device\\)"):
        params.save(tmp_path / "p.json")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("where", ["write", "close"])
def test_record_on_a_full_disk_leaves_no_bag_and_no_temporary_folder(tmp_path, monkeypatch, where):
    from rosbags.rosbag2 import Writer

    calls = []

    def fail(self, *args, **kwargs):
        calls.append(1)
        if where == "close" or len(calls) > 5:
            raise sqlite3.OperationalError("database or disk is full")
        return real(self, *args, **kwargs)

    real = getattr(Writer, where)
    monkeypatch.setattr(Writer, where, fail)
    with pytest.raises(cs.OutputError, match="bag .*search: could not be written \\(database or disk is full\\); "
                                             "nothing is left behind"):
        cs.search.record(cs.datasets.house("eval-s1-00"), tmp_path / "search", target="bed", method="coverage",
                         start=(2.0, 2.0, 0.0), time_limit=20)
    assert list(tmp_path.iterdir()) == []
