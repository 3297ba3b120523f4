"""Small helpers shared across the package: seeding, checks, atomic file writes, and compiled
sums in numpy's order of additions."""

from __future__ import annotations

import gc
import importlib
import os
import tempfile
from collections import Counter
from collections.abc import Callable
from contextlib import contextmanager
from functools import wraps
from pathlib import Path

import numba as nb
import numpy as np

__all__ = ["optional_module", "available_memory", "MEMORY_SHARE", "check_random_state", "atomic_write_text", "atomic_write_bytes", "read_document", "check_output_path",
           "name_list", "check_number", "document_checksum", "write_checksummed", "read_checksummed",
           "pairwise_sum", "polyline_length"]


def optional_module(name: str, *, extra: str, what: str):
    """Import ``name``, a dependency that only an extra of chainsearch brings.

    Raises
    ------
    DependencyError
        If it is not installed, naming the package, what needs it and the extra to install.
    """
    try:
        return importlib.import_module(name)
    except ImportError as exc:
        from chainsearch.exceptions import DependencyError

        raise DependencyError(f"{what} needs {name.split('.')[0]}, which is not installed; it comes with "
                              f"chainsearch's {extra!r} extra: pip install \"chainsearch[{extra}]\"") from exc


#: The share of the memory available now that one call may take for its arrays.
MEMORY_SHARE = 0.5


def available_memory() -> int | None:
    """Bytes of memory available now (Linux's ``MemAvailable``, else the free pages), or None."""
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    try:
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return None


def check_random_state(seed: int | np.random.Generator | None) -> np.random.Generator:
    """Turn ``seed`` (None, an int or a Generator) into a `numpy.random.Generator`.

    A Generator is returned as is, so that a caller can thread one stream through many calls.

    Examples
    --------
    >>> rng = check_random_state(0)
    >>> check_random_state(rng) is rng
    True
    """
    if isinstance(seed, np.random.Generator):
        return seed
    from chainsearch.exceptions import OptionError

    if seed is None or isinstance(seed, (int, np.integer)) and not isinstance(seed, (bool, np.bool_)):
        if seed is not None and seed < 0:
            raise OptionError(f"seed: expected None, an int of at least 0 or a numpy.random.Generator, got {seed!r}")
        return np.random.default_rng(seed)
    raise OptionError(f"seed: expected None, an int or a numpy.random.Generator, got {type(seed).__name__}")


def atomic_write_bytes(path: str | os.PathLike, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically: to a temporary file beside it, then rename.

    A reader never sees half a file, and a failed write leaves the old file untouched; a path
    that cannot be written raises [`OutputError`][chainsearch.OutputError]
    (`check_output_path`) before anything is written.
    """
    path = check_output_path(path, what="file")
    try:
        fd, tmp = tempfile.mkstemp(dir=path.parent if str(path.parent) else ".", prefix=f".{path.name}.")
    except OSError as exc:
        from chainsearch.exceptions import OutputError

        raise OutputError(f"file {path}: could not be written ({exc.strerror or exc}); it is as it was") from None
    try:
        # mkstemp makes the file private (0600); give it the mode an ordinary open() would
        try:
            mode = os.stat(path).st_mode & 0o777
        except FileNotFoundError:
            umask = os.umask(0)
            os.umask(umask)
            mode = 0o666 & ~umask
        os.chmod(tmp, mode)
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException as exc:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        if isinstance(exc, OSError):   # a full disk, a quota: the old file is untouched, nothing is left behind
            from chainsearch.exceptions import OutputError

            raise OutputError(f"file {path}: could not be written ({exc.strerror or exc}); it is as it was, and no "
                              "partial file is left") from None
        raise
    return path


def name_list(names, what: str, error: type[Exception], *, known=None) -> tuple[str, ...]:
    """``names`` as a tuple of distinct strings, or ``error`` naming ``what``.

    A single string (which would iterate as its letters), a number or any other non-sequence
    is refused rather than reinterpreted; with ``known``, so is a name not in it.

    >>> name_list(["rain", "wet"], "variables", ValueError)
    ('rain', 'wet')
    >>> name_list("rain", "variables", ValueError)
    Traceback (most recent call last):
    ...
    ValueError: variables: expected a sequence of names, got the single string 'rain' (write ['rain'])
    """
    if isinstance(names, (str, bytes)):
        raise error(f"{what}: expected a sequence of names, got the single string {names!r} (write [{names!r}])")
    if isinstance(names, dict) or not hasattr(names, "__iter__"):
        raise error(f"{what}: expected a sequence of names, got {type(names).__name__} {names!r:.60}")
    out = tuple(names)
    bad = [n for n in out if not isinstance(n, str)]
    if bad:
        raise error(f"{what}: expected names (str), got {bad[:5]!r}")
    if len(set(out)) < len(out):
        twice = sorted({n for n, k in Counter(out).items() if k > 1})
        raise error(f"{what}: expected distinct names, got {twice} more than once")
    if known is not None:
        unknown = [n for n in out if n not in known]
        if unknown:
            listed = list(known)
            shown = f"{listed[:12]} and {len(listed) - 12} more" if len(listed) > 12 else f"{listed}"
            raise error(f"{what}: unknown {unknown[:5]}; expected names from {shown}")
    return out


def check_number(value, what: str, *, low: float = 0.0, strict: bool = False) -> float:
    """``value`` as a finite float at least ``low`` (above it with ``strict``), else an
    ``OptionError`` naming ``what``: a bad number given as an argument is one kind of mistake,
    wherever it is given.

    >>> check_number(2, "pseudocount")
    2.0
    >>> check_number("1", "pseudocount")
    Traceback (most recent call last):
    ...
    chainsearch.exceptions.OptionError: pseudocount: expected a finite number of at least 0, got '1'
    """
    import math

    from chainsearch.exceptions import OptionError as error

    rel = "above" if strict else "of at least"
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise error(f"{what}: expected a finite number {rel} {low:g}, got {value!r}")
    v = float(value)
    if not math.isfinite(v) or (v <= low if strict else v < low):
        raise error(f"{what}: expected a finite number {rel} {low:g}, got {value!r}")
    return v


def check_output_path(path: str | os.PathLike, *, what: str = "output", append: bool = False) -> Path:
    """Refuse, before any work starts, an output path that cannot be written.

    The path's folder must exist and be writable, and the path must not be a folder (with
    ``append``, an existing file must be writable too). ``what`` names the path in the message
    ("figure", "checkpoint", ...). Nothing is created. Returns the path.

    Raises
    ------
    OutputError
        Naming the path, what was expected and what was found.

    Examples
    --------
    >>> check_output_path("/no/such/folder/fig.png", what="figure")
    Traceback (most recent call last):
    ...
    chainsearch.exceptions.OutputError: figure /no/such/folder/fig.png: its folder /no/such/folder does not exist
    """
    from chainsearch.exceptions import OutputError

    if not isinstance(path, (str, os.PathLike)) or str(path) == "":
        raise OutputError(f"{what}: expected a file path, got {path!r}")
    path = Path(path)
    folder = path.parent if str(path.parent) else Path(".")
    if path.is_dir():
        raise OutputError(f"{what} {path}: expected a file name, got a folder")
    if not folder.exists():
        raise OutputError(f"{what} {path}: its folder {folder} does not exist")
    if not folder.is_dir():
        raise OutputError(f"{what} {path}: {folder} is not a folder")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise OutputError(f"{what} {path}: its folder {folder} is not writable")
    if append and path.exists() and not os.access(path, os.W_OK):
        raise OutputError(f"{what} {path}: the file is not writable")
    return path


def atomic_write_text(path: str | os.PathLike, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically; see `atomic_write_bytes`."""
    return atomic_write_bytes(path, text.encode("utf-8"))


def document_checksum(payload: dict) -> str:
    """SHA-256 hex digest of a JSON document's canonical form (sorted keys, no spaces).

    >>> document_checksum({"b": 1, "a": [1.5]}) == document_checksum({"a": [1.5], "b": 1})
    True
    """
    import hashlib
    import json

    return hashlib.sha256(json.dumps(payload, sort_keys=True, separators=(",", ":")).encode("utf-8")).hexdigest()


def write_checksummed(path: str | os.PathLike, payload: dict) -> Path:
    """Write ``payload`` as indented JSON with its `document_checksum` under ``"checksum"``,
    atomically."""
    import json

    return atomic_write_text(path, json.dumps({**payload, "checksum": document_checksum(payload)}, indent=1))


def read_checksummed(path: str | os.PathLike, what: str, format_name: str, version: int, *, fix: str) -> dict:
    """A document written by `write_checksummed`, its format, version and checksum checked
    (the checksum removed); errors are ``FormatError`` naming the file. ``fix`` says what to do
    about a changed file."""
    from chainsearch.exceptions import FormatError

    path = Path(path)
    doc = read_document(path, what)
    if not isinstance(doc, dict) or doc.get("format") != format_name:
        got = doc.get("format") if isinstance(doc, dict) else type(doc).__name__
        raise FormatError(f"{path}: expected a {format_name!r} file, got format {got!r}")
    if doc.get("version") != version:
        raise FormatError(f"{path}: expected format version {version}, got {doc.get('version')!r}")
    stored = doc.pop("checksum", None)
    if stored != document_checksum(doc):
        raise FormatError(f"{path}: checksum mismatch: the file was changed after it was written; {fix}")
    return doc


def _yaml_loader():
    """A YAML loader for documents people write: the YAML 1.2 core schema's types (``no``, ``on``,
    ``1:20`` stay strings; only ``true``/``false`` are booleans) and no key given twice."""
    import re

    import yaml as _yaml

    class Loader(_yaml.SafeLoader):
        pass

    Loader.yaml_implicit_resolvers = {}
    rules = [
        ("tag:yaml.org,2002:bool", r"^(?:true|True|TRUE|false|False|FALSE)$", "tTfF"),
        ("tag:yaml.org,2002:int", r"^(?:[-+]?[0-9]+|0o[0-7]+|0x[0-9a-fA-F]+)$", "-+0123456789"),
        ("tag:yaml.org,2002:float", r"^(?:[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)(?:[eE][-+]?[0-9]+)?"
                                    r"|[-+]?\.(?:inf|Inf|INF)|\.(?:nan|NaN|NAN))$", "-+.0123456789"),
        ("tag:yaml.org,2002:null", r"^(?:~|null|Null|NULL|)$", ["~", "n", "N", ""]),
    ]
    for tag, pattern, first in rules:
        Loader.add_implicit_resolver(tag, re.compile(pattern), list(first))

    def mapping(loader, node, deep=False):
        keys = set()
        for key_node, _ in node.value:
            key = loader.construct_object(key_node, deep=deep)
            if key in keys:
                raise _yaml.constructor.ConstructorError(None, None, f"key {key!r} is given twice",
                                                         key_node.start_mark)
            keys.add(key)
        return _yaml.SafeLoader.construct_mapping(loader, node, deep=deep)

    Loader.add_constructor("tag:yaml.org,2002:map", mapping)
    return Loader


def _no_duplicates(pairs):
    out = {}
    for key, value in pairs:
        if key in out:
            raise ValueError(f"key {key!r} is given twice")
        out[key] = value
    return out


def read_document(path: str | os.PathLike, what: str, *, yaml: bool = False):
    """Parse a JSON (or, with ``yaml``, YAML) file; errors are ``FormatError`` naming the file.

    ``what`` names the kind of file in messages ("model file", "house spec", ...). A key given twice
    is refused (JSON and YAML would keep the last silently), and YAML takes the types of the 1.2 core
    schema: ``no``, ``yes``, ``on`` and ``1:20`` stay strings.
    """
    from chainsearch.exceptions import FormatError

    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise FormatError(f"{path}: cannot read the {what} ({exc.strerror})") from None
    except UnicodeDecodeError as exc:
        raise FormatError(f"{path}: the {what} is not UTF-8 text (byte {exc.start} is "
                          f"{exc.object[exc.start:exc.start + 1]!r}); save it as UTF-8") from None
    kind = "YAML" if yaml else "JSON"
    try:
        if yaml:
            import yaml as _yaml

            return _yaml.load(text, Loader=_yaml_loader())  # noqa: S506 - a safe loader, restricted further
        import json

        return json.loads(text, object_pairs_hook=_no_duplicates)
    except ValueError as exc:
        if "given twice" in str(exc):
            raise FormatError(f"{path}: not a valid {kind} document: {exc}") from None
        raise FormatError(
            f"{path}: not a valid {kind} document: truncated (not a complete {kind} document) or corrupted ({exc})"
        ) from None
    except Exception as exc:  # yaml.YAMLError
        problem, mark = getattr(exc, "problem", None), getattr(exc, "problem_mark", None)
        if problem and "given twice" in problem:
            raise FormatError(f"{path}: not a valid {kind} document: line {mark.line + 1}: {problem}") from None
        raise FormatError(
            f"{path}: not a valid {kind} document: truncated (not a complete {kind} document) or corrupted ({exc})"
        ) from None


@contextmanager
def paused_gc():
    """Pause the cyclic garbage collector for a block that allocates many small objects.

    Building a model of tens of thousands of variables creates no reference cycles worth
    collecting, but triggers full collections that scan the whole heap: about 40% of the build
    time. Reference counting still frees everything as usual.
    """
    was = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was:
            gc.enable()


def without_gc(fn: Callable) -> Callable:
    """Decorator form of `paused_gc`."""

    @wraps(fn)
    def wrapper(*args, **kwargs):
        with paused_gc():
            return fn(*args, **kwargs)

    return wrapper


def check_registration(registry: dict, name, entry, *, what: str, overwrite: bool) -> None:
    """Refuse to register ``entry`` under ``name`` in ``registry`` unless the name is a non-empty
    string, the entry callable, and the name free (or ``overwrite``); ``what`` names the kind.

    >>> check_registration({"a": print}, "a", print, what="sampler", overwrite=False)
    Traceback (most recent call last):
    ...
    chainsearch.exceptions.OptionError: sampler 'a' is already registered; pass overwrite=True to replace it
    """
    from chainsearch.exceptions import OptionError

    if not isinstance(name, str) or not name:
        raise OptionError(f"{what} name: expected a non-empty string, got {name!r}")
    if not callable(entry):
        raise OptionError(f"{what} {name!r}: expected a callable, got {type(entry).__name__}")
    if name in registry and not overwrite:
        raise OptionError(f"{what} {name!r} is already registered; pass overwrite=True to replace it")


@nb.njit(cache=True)
def ordered_dot(a, b):  # pragma: no cover - compiled
    """``a @ b`` for 2-D float arrays, each entry summed in index order.

    BLAS sums in an order of its own that depends on the CPU it runs on; where a result feeds a
    decision (the searcher's values, the look likelihoods), this keeps the bits the same on any
    machine. Meant for small inner dimensions.
    """
    n, k = a.shape
    out = np.zeros((n, b.shape[1]))
    for i in range(n):
        for j in range(b.shape[1]):
            acc = 0.0
            for r in range(k):
                acc += a[i, r] * b[r, j]
            out[i, j] = acc
    return out


@nb.njit(cache=True)
def _pairwise_block(a, lo, n):  # pragma: no cover - compiled
    """numpy's pairwise summation of ``a[lo:lo + n]`` for ``n <= 128``: a running sum below 8,
    else eight running sums over the block, combined in pairs."""
    if n < 8:
        res = 0.0
        for i in range(n):
            res += a[lo + i]
        return res
    r = np.empty(8)
    for j in range(8):
        r[j] = a[lo + j]
    i = 8
    while i < n - (n % 8):
        for j in range(8):
            r[j] += a[lo + i + j]
        i += 8
    res = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]))
    while i < n:
        res += a[lo + i]
        i += 1
    return res


@nb.njit(cache=True)
def pairwise_sum(a):  # pragma: no cover - compiled
    """``a.sum()`` of a 1-D float64 array in numpy's order of additions (its pairwise
    summation: blocks of up to 128, halves above, rounded down to a multiple of 8), so the bits
    are numpy's. Without recursion (a cached compiled function must not call itself): the
    halving is walked with an explicit stack.

    >>> import numpy as np
    >>> a = np.random.default_rng(0).standard_normal(1000) * 1e6
    >>> bool(pairwise_sum(a) == a.sum())
    True
    """
    n = a.size
    if n <= 128:
        return _pairwise_block(a, 0, n)
    lo = np.empty(64, dtype=np.int64)
    size = np.empty(64, dtype=np.int64)
    state = np.empty(64, dtype=np.int64)  # 0: go left, 1: go right, 2: add the two
    left = np.empty(64)
    right = np.empty(64)
    lo[0], size[0], state[0] = 0, n, 0
    sp = 1
    out = 0.0
    while sp > 0:
        t = sp - 1
        m = size[t]
        if m <= 128 or state[t] == 2:
            v = _pairwise_block(a, lo[t], m) if m <= 128 else left[t] + right[t]
            sp -= 1
            if sp == 0:
                out = v
            elif state[sp - 1] == 1:
                left[sp - 1] = v
            else:
                right[sp - 1] = v
            continue
        half = m // 2
        half -= half % 8
        if state[t] == 0:
            state[t] = 1
            lo[sp], size[sp], state[sp] = lo[t], half, 0
        else:
            state[t] = 2
            lo[sp], size[sp], state[sp] = lo[t] + half, m - half, 0
        sp += 1
    return out


@nb.njit(cache=True)
def polyline_length(pts):  # pragma: no cover - compiled
    """The length of a polyline ``(k, 2)``: ``np.sqrt((np.diff(pts, axis=0) ** 2).sum(axis=1)).sum()``
    with the same bits, in one pass.

    >>> import numpy as np
    >>> pts = np.cumsum(np.random.default_rng(1).random((300, 2)), axis=0)
    >>> bool(polyline_length(pts) == np.sqrt((np.diff(pts, axis=0) ** 2).sum(axis=1)).sum())
    True
    """
    k = pts.shape[0]
    if k < 2:
        return 0.0
    seg = np.empty(k - 1)
    for i in range(k - 1):
        dx = pts[i + 1, 0] - pts[i, 0]
        dy = pts[i + 1, 1] - pts[i, 1]
        seg[i] = np.sqrt(dx * dx + dy * dy)
    return pairwise_sum(seg)
