"""A checkpoint is owned by one run, recognised by its header, checked field by field, and never
overwritten when it is not a checkpoint (the second sweep's lost-data cases)."""

from __future__ import annotations

import errno
import json
import multiprocessing
import time

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import chainsearch as cs
from chainsearch.cli import main
from chainsearch.experiments import checkpoint as ckmod
from chainsearch.experiments import run
from chainsearch.experiments.checkpoint import HEADER, CheckpointLock, load_checkpoint

HOUSE = cs.datasets.house("eval-s0-00")


@pytest.fixture(scope="module")
def good(tmp_path_factory):
    ck = tmp_path_factory.mktemp("ck") / "trials.jsonl"
    run([HOUSE], methods=["oracle"], n_trials=2, progress=False, checkpoint=ck)
    return ck.read_text()


def _hold(path, ready, release):
    with CheckpointLock(path):
        ready.set()
        release.wait(30)


def test_a_second_run_on_a_checkpoint_in_use_is_refused_at_once_naming_the_holder(tmp_path, good):
    ck = tmp_path / "trials.jsonl"
    ck.write_text(good)
    ctx = multiprocessing.get_context("spawn")
    ready, release = ctx.Event(), ctx.Event()
    holder = ctx.Process(target=_hold, args=(ck, ready, release))
    holder.start()
    try:
        assert ready.wait(30)
        t0 = time.perf_counter()
        with pytest.raises(cs.OutputError, match=rf"checkpoint .*trials.jsonl: in use by another run \(pid {holder.pid} on "):
            run([HOUSE], methods=["oracle"], n_trials=3, progress=False, checkpoint=ck)
        assert time.perf_counter() - t0 < 20 and ck.read_text() == good   # refused, untouched
    finally:
        release.set()
        holder.join(30)
    again = run([HOUSE], methods=["oracle"], n_trials=2, progress=False, checkpoint=ck)   # free again
    assert len(again) == 2 and ck.read_text() == good


not_checkpoints = st.one_of(
    st.text(min_size=1).filter(lambda t: t.strip() and not t.lstrip().startswith("{")).map(lambda t: t + "\n"),
    st.just("remember the milk\n"),
    st.just(json.dumps({"chainsearch": "something else"}) + "\n"),
    st.just("house,trial\nx,1\n"),
)


@settings(max_examples=25, deadline=None, derandomize=True)
@given(text=not_checkpoints)
def test_a_file_that_is_not_a_checkpoint_is_refused_and_left_as_it_is(text, tmp_path_factory):
    ck = tmp_path_factory.mktemp("not") / "notes.txt"
    ck.write_bytes(text.encode("utf-8"))
    with pytest.raises(cs.DataError, match=r"notes.txt: not a chainsearch checkpoint"):
        run([HOUSE], methods=["oracle"], n_trials=1, progress=False, checkpoint=ck)
    assert ck.read_bytes() == text.encode("utf-8")


def test_a_file_that_is_not_text_is_refused_and_left_as_it_is(tmp_path):
    ck = tmp_path / "trials.jsonl"
    ck.write_bytes("année\n".encode("latin-1"))
    with pytest.raises(cs.DataError, match="not a chainsearch checkpoint \\(not UTF-8 text"):
        load_checkpoint(ck)
    assert ck.read_bytes() == "année\n".encode("latin-1")


@pytest.mark.parametrize("field, value, match", [
    ("found", "false", "field 'found': expected true or false"),
    ("time_s", float("nan"), "field 'time_s': expected a finite number"),
    ("time_s", -3.0, "field 'time_s': expected a finite number of at least 0"),
    ("trial", 1.5, "field 'trial': expected an int"),
    ("start", [1.0, 2.0], "field 'start': expected \\[x, y, yaw\\]"),
    ("method", "", "field 'method': expected a non-empty str"),
])
def test_an_edited_row_is_refused_naming_its_line_and_field(field, value, match, tmp_path, good):
    lines = good.splitlines()
    row = json.loads(lines[2])
    row[field] = value
    ck = tmp_path / "trials.jsonl"
    text = "\n".join([*lines[:2], json.dumps(row)]) + "\n"
    ck.write_text(text)
    with pytest.raises(cs.DataError, match=f"line 3 {match}"):
        run([HOUSE], methods=["oracle"], n_trials=2, progress=False, checkpoint=ck)
    assert ck.read_text() == text


class _Full:
    """A file on a full disk: every write fails as the OS says so."""

    def write(self, text):
        raise OSError(errno.ENOSPC, "No space left on device")

    def flush(self):
        pass


def test_a_full_disk_while_appending_is_an_output_error_and_keeps_the_trials_before(tmp_path, monkeypatch):
    ck = tmp_path / "trials.jsonl"
    real, calls = ckmod.append_row, []

    def append(out, path, row):   # the second trial's write finds the disk full
        calls.append(1)
        real(_Full() if len(calls) > 1 else out, path, row)

    monkeypatch.setattr("chainsearch.experiments.runner.append_row", append)
    with pytest.raises(cs.OutputError, match="checkpoint .*trials.jsonl: could not write a finished trial "
                                             "\\(No space left on device\\); the trials written before it are kept"):
        run([HOUSE], methods=["oracle"], n_trials=3, progress=False, checkpoint=ck)
    assert len(load_checkpoint(ck)) == 1


def test_an_output_that_is_the_checkpoint_is_refused_before_any_trial(tmp_path, good, capsys):
    ck = tmp_path / "trials.jsonl"
    ck.write_text(good)
    code = main(["experiment", "--houses", "eval-s0-00", "--methods", "oracle", "--trials", "2",
                 "--checkpoint", str(ck), "-o", str(ck)])
    assert code == 2 and "given as two outputs (table, checkpoint)" in capsys.readouterr().err
    assert ck.read_text() == good


def test_the_header_is_the_first_line_and_an_older_checkpoint_is_read(tmp_path, good):
    lines = good.splitlines()
    assert json.loads(lines[0]) == HEADER
    old = tmp_path / "old.jsonl"
    old.write_text("\n".join(lines[1:]) + "\n")   # an earlier chainsearch's checkpoint: records only
    assert len(load_checkpoint(old)) == 2
    run([HOUSE], methods=["oracle"], n_trials=2, progress=False, checkpoint=old)
    assert old.read_text() == good   # written again in the present format
