"""The declarative form of a chain graph: a plain-data document, with templated families.

A document is a mapping (from Python, JSON or YAML) with these keys, all optional but
``variables``::

    format: chainsearch-model
    version: 1
    index:                      # named index sets that templates range over
      v: [0, 1, 2]
      c: [mug, toothbrush]
      link: [[0, 1], [1, 2]]    # elements may be tuples, unpacked by "i,j" below
    tables:                     # named tables, referred to as "@name"
      room_pair: [[0.3, 0.1], [0.1, 0.5]]
    variables:
      - {name: "V[{v}]", for: {v: v}, states: [kitchen, bathroom]}
    potentials:
      - {variables: ["V[{i}]", "V[{j}]"], for: {"i,j": link}, table: "@room_pair"}
    cpds:
      - {child: "E[{c},{v}]", parents: ["V[{v}]"], for: {c: c, v: v}, table: "@E|V[{c}]"}

An entry with ``for`` is a *family*: it stands for one entry per element of the Cartesian product
of the index sets it names (in the order given), with every ``{placeholder}`` in its names and in
its ``"@table"`` reference filled in by `str.format`. ``for`` values are the names of index
sets or inline lists. ``states`` may also be ``"@name"``, naming an index set.

[`to_document`][chainsearch.to_document] writes the expanded form (one entry per variable and factor), which
[`build_model`][chainsearch.build_model] reads back into an equal model: the round trip is lossless.
"""

from __future__ import annotations

import itertools
import json
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from chainsearch._utils import atomic_write_text, read_document, without_gc
from chainsearch.exceptions import FormatError, ModelError
from chainsearch.model.chain_graph import ChainGraph
from chainsearch.model.rounding import renormalise_rows, warn_renormalised

__all__ = ["build_model", "to_document", "load_model", "save_model", "FORMAT_NAME", "FORMAT_VERSION"]

FORMAT_NAME = "chainsearch-model"
FORMAT_VERSION = 1

_TOP_KEYS = {"format", "version", "name", "description", "counts", "index", "tables", "variables", "cpds",
             "potentials"}
_ENTRY_KEYS = {
    "variables": {"name", "states", "for"},
    "cpds": {"child", "parents", "table", "for"},
    "potentials": {"variables", "table", "for"},
}


def _expand(entry: Mapping, where: str, index: Mapping[str, list]) -> list[dict[str, Any]]:
    spec = entry.get("for")
    if spec is None:
        return [{}]
    if not isinstance(spec, Mapping) or not spec:
        raise FormatError(f"{where}.for: expected a mapping {{placeholder: index set}}, got {spec!r}")
    keys, pools = [], []
    for key, source in spec.items():
        if isinstance(source, str):
            if source not in index:
                raise FormatError(f"{where}.for: unknown index set {source!r}; known sets are {sorted(index)}")
            pool = index[source]
        elif isinstance(source, (list, tuple)):
            pool = list(source)
        else:
            raise FormatError(f"{where}.for.{key}: expected an index-set name or a list, got {source!r}")
        names = [k.strip() for k in str(key).split(",")]
        keys.append(names)
        pools.append(pool)
    if len(keys) == 1:  # one index set (the common case): no product to form
        names, pool = keys[0], pools[0]
        if len(names) == 1:
            return [{names[0]: value} for value in pool]
        if all(isinstance(value, (list, tuple)) and len(value) == len(names) for value in pool):
            return [dict(zip(names, value)) for value in pool]
    bindings = []
    for combo in itertools.product(*pools):
        b: dict[str, Any] = {}
        for names, value in zip(keys, combo):
            if len(names) == 1:
                b[names[0]] = value
            else:
                if not isinstance(value, (list, tuple)) or len(value) != len(names):
                    raise FormatError(
                        f"{where}.for: placeholders {','.join(names)} expect elements of length "
                        f"{len(names)}, got {value!r}"
                    )
                b.update(zip(names, value))
        bindings.append(b)
    return bindings


def _fill(text: Any, b: Mapping[str, Any], where: str) -> str:
    if not isinstance(text, str):
        raise FormatError(f"{where}: expected a string, got {text!r}")
    if not b:
        return text
    try:
        return text.format_map(b)
    except (KeyError, IndexError, ValueError) as exc:
        raise FormatError(f"{where}: cannot fill template {text!r} with {dict(b)}: {exc!r}") from None


def _table(value: Any, b: Mapping, where: str, tables: Mapping[str, Any]) -> Any:
    if isinstance(value, str):
        if not value.startswith("@"):
            raise FormatError(f"{where}.table: expected a nested list or an '@name' reference, got {value!r}")
        name = _fill(value[1:], b, f"{where}.table")
        if name not in tables:
            raise FormatError(f"{where}.table: unknown table {name!r}; known tables: {sorted(tables)[:10]}")
        return tables[name]
    if value is None:
        raise FormatError(f"{where}: missing field 'table'")
    return value


@without_gc
def build_model(
    document: Mapping[str, Any],
    *,
    index: Mapping[str, Any] | None = None,
    tables: Mapping[str, Any] | None = None,
    source: str = "model document",
) -> ChainGraph:
    """Build a [`ChainGraph`][chainsearch.ChainGraph] from its declarative document.

    Parameters
    ----------
    document : mapping
        The document (see the module docstring for the schema).
    index, tables : mapping, optional
        Index sets and named tables that add to (and override) the document's own, so that one
        template document can be instantiated for many index sets and parameter sets.
    source : str
        What a warning names (``load_model`` passes the file). A CPD row that sums to 1 within the
        rounding of the field's files (``READ_TOLERANCE``) is divided by its sum, and a
        ``RenormalisedWarning`` counts such rows; one further off is a ``ModelError``.

    Returns
    -------
    ChainGraph
        The model, validated entry by entry.

    Raises
    ------
    FormatError
        If the document does not follow the schema; the message names the entry.
    ModelError
        If an entry is an invalid variable or factor; the message names the entry.

    Examples
    --------
    >>> doc = {
    ...     "index": {"v": [0, 1, 2]},
    ...     "variables": [{"name": "X{v}", "for": {"v": "v"}, "states": ["a", "b"]}],
    ...     "potentials": [{"variables": ["X0", "X1"], "table": [[2, 1], [1, 2]]}],
    ... }
    >>> build_model(doc)
    <ChainGraph: 3 variables, 0 CPDs, 1 potential, 2 chain components>
    """
    if not isinstance(document, Mapping):
        raise FormatError(f"model document: expected a mapping, got {type(document).__name__}")
    unknown = set(document) - _TOP_KEYS
    if unknown:
        raise FormatError(f"model document: unknown key(s) {sorted(unknown)}; allowed are {sorted(_TOP_KEYS)}")
    fmt = document.get("format", FORMAT_NAME)
    if fmt != FORMAT_NAME:
        raise FormatError(f"model document: expected format {FORMAT_NAME!r}, got {fmt!r}")
    version = document.get("version", FORMAT_VERSION)
    if version != FORMAT_VERSION:
        raise FormatError(f"model document: expected version {FORMAT_VERSION}, got {version!r}")
    for where, given in (("index", document.get("index")), ("index=", index), ("tables", document.get("tables")),
                         ("tables=", tables)):
        if given is not None and not isinstance(given, Mapping):
            raise FormatError(f"model document: {where.rstrip('=')}: expected a mapping of names to "
                              f"{'lists' if where.startswith('index') else 'tables'}, got {type(given).__name__} "
                              f"{given!r:.60}")
    idx = {**dict(document.get("index") or {}), **dict(index or {})}
    for name, values in idx.items():
        if isinstance(values, (str, bytes, Mapping)) or not isinstance(values, (list, tuple, range, np.ndarray)):
            raise FormatError(f"model document: index set {name!r}: expected a list of its elements, got "
                              f"{type(values).__name__} {values!r:.60}")
    idx = {k: list(v) for k, v in idx.items()}
    tabs = {**dict(document.get("tables") or {}), **dict(tables or {})}
    if "variables" not in document:
        raise FormatError("model document: missing key 'variables'")
    for section in ("variables", "cpds", "potentials"):
        if section in document and not isinstance(document[section], list):
            raise FormatError(f"model document: {section}: expected a list of entries, got "
                              f"{type(document[section]).__name__} {document[section]!r:.60}")
    counts = document.get("counts")
    if counts is not None:   # a written document says how many entries it holds: one cut short is refused
        if not isinstance(counts, Mapping):
            raise FormatError(f"model document: counts: expected a mapping of section to count, got {counts!r:.60}")
        for section, n in counts.items():
            held = len(document.get(section) or [])
            if section not in ("variables", "cpds", "potentials") or held != n:
                raise FormatError(f"model document: counts: it says {n!r} {section}, and holds {held}: the document "
                                  "is cut short or was edited; write it again from the model")

    items = _resolve(document, idx, tabs)
    fixed = 0
    for k, (where, (child, parents, table)) in enumerate(items["cpds"]):   # rows within the rounding of 1
        arr, n = renormalise_rows(table)
        if n:
            fixed += n
            items["cpds"][k] = (where, (child, parents, arr))
    warn_renormalised(fixed, len(items["cpds"]), source)
    g = ChainGraph()
    try:
        g._add_many(*([item for _, item in items[k]] for k in ("variables", "potentials", "cpds")))
        return g
    except ModelError:
        pass  # build again one entry at a time, so that the error names the entry
    g = ChainGraph()
    with g._bulk():
        for section in ("variables", "potentials", "cpds"):
            for where, item in items[section]:
                try:
                    if section == "variables":
                        g.add_variable(*item)
                    elif section == "potentials":
                        g.add_potential(*item)
                    else:
                        g.add_cpd(*item)
                except ModelError as exc:
                    raise ModelError(f"{where}: {exc}") from None
    return g


def _resolve(document: Mapping[str, Any], idx: dict, tabs: dict) -> dict[str, list]:
    """Expand every entry: ``{section: [(where, item), ...]}``, ``where`` naming the entry."""
    out: dict[str, list] = {}
    for section in ("variables", "potentials", "cpds"):
        entries = document.get(section) or []
        if not isinstance(entries, list):
            raise FormatError(f"{section}: expected a list of entries, got {type(entries).__name__}")
        located: list[tuple[str, tuple]] = []
        for k, entry in enumerate(entries):
            where = f"{section}[{k}]"
            if not isinstance(entry, Mapping):
                raise FormatError(f"{where}: expected a mapping, got {entry!r}")
            bad = set(entry) - _ENTRY_KEYS[section]
            if bad:
                raise FormatError(f"{where}: unknown field(s) {sorted(bad)}; allowed are {sorted(_ENTRY_KEYS[section])}")
            located.extend((where, item) for item in _entry_items(section, entry, _expand(entry, where, idx),
                                                                 where, idx, tabs))
        out[section] = located
    return out


def _fill_names(texts, bindings, where: str) -> list[tuple[str, ...]]:
    """``texts`` filled in for every binding: one tuple of names per binding.

    The common case runs as plain ``str.format_map`` calls; on any failure the names are filled
    again one by one through `_fill`, whose error names the entry and the template.
    """
    if not all(isinstance(t, str) for t in texts) or any(not b for b in bindings):
        return [tuple(_fill(t, b, where) for t in texts) for b in bindings]
    try:
        if len(texts) == 1:
            f0 = texts[0].format_map
            return [(f0(b),) for b in bindings]
        if len(texts) == 2:
            f0, f1 = texts[0].format_map, texts[1].format_map
            return [(f0(b), f1(b)) for b in bindings]
        return [tuple(t.format_map(b) for t in texts) for b in bindings]
    except (KeyError, IndexError, ValueError):
        return [tuple(_fill(t, b, where) for t in texts) for b in bindings]


def _entry_items(section, entry, bindings, where, idx, tabs) -> list[tuple]:
    """The items of one entry, one per binding of its ``for``.

    What does not depend on the binding (the field types, a states or table reference without
    placeholders) is checked and looked up once per entry; per binding only the names are filled.
    """

    def per_binding(ref, resolve) -> list:
        # a reference without placeholders resolves the same for every binding
        if isinstance(ref, str) and "{" not in ref:
            if not bindings:
                return []  # an empty family resolves nothing
            return [resolve(ref, {})] * len(bindings)
        return [resolve(ref, b) for b in bindings]

    if section == "variables":
        name = entry.get("name")

        def states_of(ref, b):
            if isinstance(ref, str) and ref.startswith("@"):
                key = _fill(ref[1:], b, f"{where}.states")
                if key not in idx:
                    raise FormatError(f"{where}.states: unknown index set {key!r}")
                ref = idx[key]
            if not isinstance(ref, (list, tuple)):
                raise FormatError(f"{where}.states: expected a list of state labels, got {ref!r}")
            return ref

        names = _fill_names([name], bindings, f"{where}.name")
        return [(n, st) for (n,), st in zip(names, per_binding(entry.get("states"), states_of))]
    table = per_binding(entry.get("table"), lambda ref, b: _table(ref, b, where, tabs))
    if section == "cpds":
        child, parents = entry.get("child"), entry.get("parents") or []
        if not isinstance(parents, (list, tuple)):
            raise FormatError(f"{where}.parents: expected a list of names, got {parents!r}")
        children = _fill_names([child], bindings, f"{where}.child")
        parent_names = _fill_names(list(parents), bindings, f"{where}.parents")
        return [(c, ps, t) for (c,), ps, t in zip(children, parent_names, table)]
    names = entry.get("variables")
    if not isinstance(names, (list, tuple)):
        raise FormatError(f"{where}.variables: expected a list of names, got {names!r}")
    return list(zip(_fill_names(list(names), bindings, f"{where}.variables"), table))


def _plain_state(s: Any, var: str) -> Any:
    if isinstance(s, (bool, int, float, str)) and not isinstance(s, np.generic):
        return s
    if isinstance(s, np.generic):
        return s.item()
    raise FormatError(
        f"variable {var!r}: state {s!r} of type {type(s).__name__} cannot be written to a document; "
        "use str, int, float or bool labels"
    )


def to_document(g: ChainGraph) -> dict[str, Any]:
    """The expanded declarative document of ``g``; [`build_model`][chainsearch.build_model] reads it back exactly.

    Parameters
    ----------
    g : ChainGraph
        The model.

    Returns
    -------
    dict
        ``format``, ``version``, ``variables``, ``potentials`` and ``cpds``, every family written
        out (JSON- and YAML-ready).

    Examples
    --------
    >>> import chainsearch as cs
    >>> g = cs.ChainGraph()
    >>> g.add_variable("rain", ["no", "yes"])
    >>> g.add_cpd("rain", table=[0.8, 0.2])
    <CPD P(rain) shape=(2,)>
    >>> doc = cs.to_document(g)
    >>> doc["variables"], doc["cpds"]
    ([{'name': 'rain', 'states': ['no', 'yes']}], [{'child': 'rain', 'parents': [], 'table': [0.8, 0.2]}])
    >>> cs.build_model(doc) == g
    True
    """
    return {
        "format": FORMAT_NAME,
        "version": FORMAT_VERSION,
        # first: a file cut short keeps the counts and loses entries, which the reader then sees
        "counts": {"variables": len(g.variables), "potentials": len(g.potentials), "cpds": len(g.cpds)},
        "variables": [{"name": v, "states": [_plain_state(s, v) for s in g.states(v)]} for v in g.variables],
        "potentials": [{"variables": list(f.variables), "table": f.table.tolist()} for f in g.potentials],
        "cpds": [
            {"child": f.child, "parents": list(f.parents), "table": f.table.tolist()} for f in g.cpds
        ],
    }


def _is_yaml(path: Path) -> bool:
    suffix = path.suffix.lower()
    if suffix in {".yaml", ".yml"}:
        return True
    if suffix == ".json":
        return False
    raise FormatError(f"{path}: expected a .json, .yaml or .yml file name, got suffix {suffix!r}")


def save_model(g: ChainGraph, path: str | os.PathLike) -> Path:
    """Write ``g`` as a document (JSON or YAML, by suffix), atomically.

    Parameters
    ----------
    g : ChainGraph
        The model.
    path : path-like
        ``.json``, ``.yaml`` or ``.yml``.

    Returns
    -------
    pathlib.Path
        The path written.

    Raises
    ------
    OutputError
        If the file cannot be written (nothing is left half-written).

    Examples
    --------
    >>> import pathlib, tempfile
    >>> import chainsearch as cs
    >>> g = cs.datasets.model()
    >>> path = cs.save_model(g, pathlib.Path(tempfile.mkdtemp()) / "model.json")
    >>> cs.load_model(path) == g
    True
    """
    path = Path(path)
    doc = to_document(g)
    if _is_yaml(path):
        import yaml

        text = yaml.safe_dump(doc, sort_keys=False, default_flow_style=None)
    else:
        text = json.dumps(doc, indent=1)
    return atomic_write_text(path, text)


def load_model(
    path: str | os.PathLike,
    *,
    index: Mapping[str, Any] | None = None,
    tables: Mapping[str, Any] | None = None,
) -> ChainGraph:
    """Read a document (JSON or YAML, by suffix) and build the model; see [`build_model`][chainsearch.build_model].

    Parameters
    ----------
    path : path-like
        ``.json``, ``.yaml`` or ``.yml``.
    index, tables : mapping, optional
        Index sets and named tables that add to (and override) the document's own.

    Returns
    -------
    ChainGraph
        The model.

    Raises
    ------
    FormatError
        If the file cannot be read or does not follow the schema; the message names the file.
    ModelError
        If an entry is an invalid variable or factor; the message names the file and entry.

    Examples
    --------
    >>> import chainsearch as cs
    >>> g = cs.load_model(cs.datasets.path("models", "two-viewpoints.yaml"))
    >>> g
    <ChainGraph: 10 variables, 8 CPDs, 1 potential, 9 chain components>
    """
    path = Path(path)
    doc = read_document(path, "model file", yaml=_is_yaml(path))
    try:
        return build_model(doc, index=index, tables=tables, source=str(path))
    except FormatError as exc:
        raise FormatError(f"{path}: {exc}") from None
    except ModelError as exc:
        raise ModelError(f"{path}: {exc}") from None
