"""An experiment's checkpoint: a JSON-lines file of finished trials, owned by one run at a time.

The file starts with a header line that says what it is (`HEADER`), and every record is checked
field by field when it is read, so a file that is not a checkpoint (or one whose rows were edited
into nonsense) is refused without being touched. While a run uses a checkpoint it holds an OS lock
on a file beside it (``<checkpoint>.lock``, which names the holder), so a second run on the same
file is refused at once instead of interleaving its rows with the first's.
"""

from __future__ import annotations

import json
import math
import os
import socket
import time
from pathlib import Path

import pandas as pd

from chainsearch.exceptions import DataError, OutputError

__all__ = ["HEADER", "load_checkpoint", "CheckpointLock", "append_row", "checkpoint_text"]

#: The first line of a checkpoint (as JSON): what the file is, and its format's version.
HEADER = {"chainsearch": "experiment checkpoint", "format": 1}

#: The fields of a record and what each must be.
_NUMBERS = ("time_s", "area_m2", "path_length_m", "compute_s")


def _field_problem(row: dict, columns, phases) -> str | None:
    """What is wrong with a record's fields, or None."""
    missing = [c for c in columns if c not in row]
    if missing:
        return f"lacks {missing}"
    for name in ("house", "method", "target", "settings", "backend", "versions"):
        if not isinstance(row[name], str) or (name != "versions" and not row[name]):
            return f"field {name!r}: expected a non-empty str, got {row[name]!r}"
    if not isinstance(row["found"], bool):
        return f"field 'found': expected true or false, got {row['found']!r}"
    for name in ("trial", "replans", "seed"):
        v = row[name]
        if isinstance(v, bool) or not isinstance(v, int) or v < 0:
            return f"field {name!r}: expected an int of at least 0, got {v!r}"
    for name in (*_NUMBERS, *(f"{p}_s" for p in phases)):
        v = row[name]
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v < 0:
            return f"field {name!r}: expected a finite number of at least 0, got {v!r}"
    start = row["start"]
    if not (isinstance(start, list) and len(start) == 3 and all(
            isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in start)):
        return f"field 'start': expected [x, y, yaw] of finite numbers, got {start!r}"
    return None


def _row_key(r) -> tuple:
    return (r["house"], int(r["trial"]), r["method"], r["target"], tuple(round(float(v), 9) for v in r["start"]),
            int(r["seed"]))


def load_checkpoint(path: str | os.PathLike) -> pd.DataFrame:
    """The trials recorded in a checkpoint file (JSON lines after a header line).

    A torn last line (the run stopped while writing it) is ignored; a record repeated (the same
    trial and method twice) is kept once. A checkpoint of an earlier chainsearch (records without
    the header line) is read if every record is sound.

    Parameters
    ----------
    path : path-like
        The checkpoint; a missing or empty file is an empty checkpoint.

    Returns
    -------
    pandas.DataFrame
        One row per recorded trial, columns ``experiments.COLUMNS``.

    Raises
    ------
    DataError
        For a directory, a file that is not a checkpoint (not UTF-8 text, no header and no sound
        record on its first line), a damaged line before the last, or a record with a missing or
        malformed field; the message names the file, the line and the field.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> import chainsearch as cs
    >>> ck = pathlib.Path(tempfile.mkdtemp()) / "trials.jsonl"
    >>> df = cs.experiments.run([cs.datasets.house("eval-s0-00")], methods=["oracle"], n_trials=2,
    ...                         progress=False, checkpoint=ck)
    >>> len(load_checkpoint(ck)), len(load_checkpoint(ck.with_name("none.jsonl")))
    (2, 0)
    >>> _ = ck.with_name("notes.txt").write_text("remember the milk\\n")
    >>> load_checkpoint(ck.with_name("notes.txt"))
    Traceback (most recent call last):
    ...
    chainsearch.exceptions.DataError: checkpoint .../notes.txt: not a chainsearch checkpoint (its first line is neither the checkpoint header nor a trial record: 'remember the milk'); it is left as it is
    """
    from chainsearch.experiments.runner import COLUMNS, PHASES

    path = Path(path)
    if not path.exists():
        return pd.DataFrame(columns=COLUMNS)
    if not path.is_file():
        raise DataError(f"checkpoint {path}: expected a JSON-lines file, got a directory")
    try:
        lines = path.read_text(encoding="utf-8").splitlines()
    except UnicodeDecodeError as exc:
        raise DataError(f"checkpoint {path}: not a chainsearch checkpoint (not UTF-8 text: byte {exc.start} is "
                        f"{exc.object[exc.start:exc.start + 1]!r}); it is left as it is") from None
    body = [(k, line) for k, line in enumerate(lines) if line.strip()]
    if body:
        k, first = body[0]
        try:
            head = json.loads(first)
        except json.JSONDecodeError:
            head = None
        if head == HEADER:
            body = body[1:]
        elif not (isinstance(head, dict) and _field_problem(head, COLUMNS, PHASES) is None):
            raise DataError(f"checkpoint {path}: not a chainsearch checkpoint (its first line is neither the checkpoint "
                            f"header nor a trial record: {first[:60]!r}); it is left as it is")
    rows, seen = [], set()
    for k, line in body:
        try:
            row = json.loads(line)
        except json.JSONDecodeError:
            if k == len(lines) - 1:
                break  # the run stopped while writing it
            raise DataError(f"checkpoint {path}: line {k + 1} is not a JSON record: {line[:60]!r}") from None
        problem = _field_problem(row, COLUMNS, PHASES) if isinstance(row, dict) else "is not a record"
        if problem:
            raise DataError(f"checkpoint {path}: line {k + 1} {problem} (edited, or written by another program); "
                            "expected a trial record with the columns of experiments.COLUMNS")
        key = _row_key(row)
        if key in seen:
            continue  # the same trial twice: counted once
        seen.add(key)
        rows.append(row)
    return pd.DataFrame(rows, columns=COLUMNS)


def checkpoint_text(rows) -> str:
    """A checkpoint's whole text: the header line, then one line per record."""
    return "".join(json.dumps(r) + "\n" for r in [HEADER, *rows])


def append_row(out, path, row: dict) -> None:
    """Append one record to the open checkpoint ``out``; a failed write (a full disk) is an
    OutputError naming the file, the trials written before it kept."""
    try:
        out.write(json.dumps(row) + "\n")
        out.flush()
    except OSError as exc:
        raise OutputError(f"checkpoint {path}: could not write a finished trial ({exc.strerror or exc}); the "
                          "trials written before it are kept, and a rerun with this checkpoint resumes") from None


class CheckpointLock:
    """Hold ``<checkpoint>.lock`` (an OS file lock) while a run uses a checkpoint.

    Parameters
    ----------
    path : path-like
        The checkpoint.

    Raises
    ------
    OutputError
        On entering, if another run holds the checkpoint, naming it and the holder.
    """

    def __init__(self, path) -> None:
        self.path = Path(path)
        self.lock = self.path.with_name(self.path.name + ".lock")
        self._fh = None

    def __enter__(self) -> "CheckpointLock":
        import fcntl

        try:
            fh = open(self.lock, "a+", encoding="utf-8")
        except OSError as exc:
            raise OutputError(f"checkpoint {self.path}: cannot make its lock {self.lock} ({exc.strerror or exc})") \
                from None
        try:
            fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            fh.seek(0)
            holder = fh.read().strip() or "another process"
            fh.close()
            raise OutputError(f"checkpoint {self.path}: in use by another run ({holder}); wait for it to finish, or "
                              "give this run a checkpoint of its own") from None
        fh.seek(0)
        fh.truncate()
        fh.write(f"pid {os.getpid()} on {socket.gethostname()}, since {time.strftime('%Y-%m-%d %H:%M:%S')}\n")
        fh.flush()
        self._fh = fh
        return self

    def __exit__(self, *exc) -> None:
        # the lock file stays (deleting it would let a run that opened it a moment before lock a
        # file no one else sees); emptied, it names no holder
        try:
            self._fh.seek(0)
            self._fh.truncate()
        finally:
            self._fh.close()   # closing releases the lock
