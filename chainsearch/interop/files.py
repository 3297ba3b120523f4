"""The field's other model files: XMLBIF (Bayesian networks with state names, through pgmpy's reader
and writer) and UAI (the inference competitions' ``BAYES`` and ``MARKOV`` networks, states
``0 .. card-1``, with their evidence files; read and written here, since pgmpy's UAI reader and
writer each lay CPD tables out against the format's rule).

Each reader applies the package's rule for rounded rows (``chainsearch.model.rounding``) and names
the file in every error; each writer writes atomically.
"""

from __future__ import annotations

import os
import re
from pathlib import Path

import numpy as np

from chainsearch._utils import atomic_write_text
from chainsearch.exceptions import EvidenceError, FormatError, ModelError
from chainsearch.interop.pgmpy import from_pgmpy, to_pgmpy
from chainsearch.model.chain_graph import ChainGraph
from chainsearch.model.rounding import renormalise_rows, warn_renormalised

#: A state name XMLBIF holds as it is.
_XMLBIF_STATE = re.compile(r"[A-Za-z0-9_]+")

__all__ = ["read_xmlbif", "write_xmlbif", "read_uai", "write_uai", "read_uai_evidence"]


def _text(path, what: str) -> str:
    path = Path(path)
    try:
        return path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise FormatError(f"{path}: no such {what} file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise FormatError(f"{path}: not a readable {what} file ({exc})") from None


def _model(path, what: str, reader) -> ChainGraph:
    try:
        model = reader.get_model()
    except Exception as exc:  # pgmpy's readers raise assorted errors on bad files
        raise FormatError(f"{path}: not a readable {what} file ({type(exc).__name__}: {exc})") from None
    try:
        return from_pgmpy(model, source=str(path))
    except (ModelError, FormatError) as exc:
        raise type(exc)(f"{path}: {exc}") from None


def read_xmlbif(path: str | os.PathLike) -> ChainGraph:
    """Read an XMLBIF file (a Bayesian network with state names) into a ChainGraph.

    Parameters
    ----------
    path : path-like
        The ``.xml`` / ``.xmlbif`` file.

    Returns
    -------
    ChainGraph
        One CPD per variable, with the file's state names.

    Raises
    ------
    FormatError
        For a file that cannot be read or parsed, naming it.
    ModelError
        For a table the model refuses, naming the file and the CPD.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> import chainsearch as cs
    >>> g = cs.datasets.model()
    >>> bn = cs.ChainGraph()
    >>> bn.add_variable("rain", ["no", "yes"]); bn.add_variable("wet", ["no", "yes"])
    >>> _ = bn.add_cpd("rain", table=[0.8, 0.2]); _ = bn.add_cpd("wet", ["rain"], [[0.9, 0.1], [0.2, 0.8]])
    >>> path = cs.interop.write_xmlbif(bn, pathlib.Path(tempfile.mkdtemp()) / "wet.xml")
    >>> cs.interop.read_xmlbif(path) == bn
    True
    """
    from pgmpy.readwrite import XMLBIFReader

    text = _text(path, "XMLBIF")
    try:
        reader = XMLBIFReader(string=text)
    except Exception as exc:  # the XML parser's errors
        raise FormatError(f"{path}: not a readable XMLBIF file ({type(exc).__name__}: {exc})") from None
    return _model(path, "XMLBIF", reader)


def write_xmlbif(g: ChainGraph, path: str | os.PathLike) -> Path:
    """Write a Bayesian network (a chain graph of CPDs only) as XMLBIF, atomically.

    Parameters
    ----------
    g : ChainGraph
        The model: every variable with a CPD, no potentials.
    path : path-like
        The file to write.

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    ModelError
        For a model that is not a Bayesian network, or a state name XMLBIF cannot hold (anything but
        letters, digits and underscores), naming it.
    OutputError
        For a path that cannot be written.

    Examples
    --------
    See [`read_xmlbif`][chainsearch.interop.read_xmlbif].
    """
    from pgmpy.readwrite import XMLBIFWriter

    if g.potentials or len(g.cpds) != len(g.variables):
        raise ModelError(f"write_xmlbif: expected a Bayesian network (a CPD for every variable, no potentials), got "
                         f"{g!r}")
    for v in g.variables:   # what XMLBIF holds (pgmpy's writer would rename the others, silently)
        bad = [s for s in g.states(v) if not _XMLBIF_STATE.fullmatch(str(s))]
        if bad:
            raise ModelError(f"write_xmlbif: state {bad[0]!r} of variable {v!r}: XMLBIF states are letters, digits "
                             "and underscores only; rename the states, or keep the model as BIF or a document")
    return atomic_write_text(path, str(XMLBIFWriter(to_pgmpy(g))))


def read_uai(path: str | os.PathLike) -> ChainGraph:
    """Read a UAI file (``BAYES`` or ``MARKOV``) into a ChainGraph.

    The format names its variables by number and their states by index: the variables are
    ``var_0``, ``var_1``, ... with states ``0 .. card-1``. Each table lists its values over its
    scope as written, the last variable fastest (the format's rule); a ``BAYES`` table is the CPD of
    its scope's last variable, a ``MARKOV`` one a potential. (pgmpy's reader lays the values out
    with the child first, which transposes every CPD with a parent; this reader is written here for
    that reason.)

    Parameters
    ----------
    path : path-like
        The ``.uai`` file.

    Returns
    -------
    ChainGraph
        CPDs for ``BAYES``, potentials for ``MARKOV``.

    Raises
    ------
    FormatError
        For a file that cannot be read or parsed (its line or count named), naming it.
    ModelError
        For a table the model refuses, naming the file.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> import chainsearch as cs
    >>> mn = cs.ChainGraph()
    >>> for v in ("var_0", "var_1"):
    ...     mn.add_variable(v, [0, 1])
    >>> _ = mn.add_potential(["var_0", "var_1"], [[3.0, 1.0], [1.0, 3.0]])
    >>> path = cs.interop.write_uai(mn, pathlib.Path(tempfile.mkdtemp()) / "pair.uai")
    >>> path.read_text().splitlines()[0], cs.interop.read_uai(path) == mn
    ('MARKOV', True)
    """
    text = _text(path, "UAI")
    tokens = text.split()
    if not tokens or tokens[0] not in ("BAYES", "MARKOV"):
        raise FormatError(f"{path}: not a readable UAI file (expected BAYES or MARKOV first, got "
                          f"{tokens[0] if tokens else 'nothing'!r})")
    kind, pos = tokens[0], 1

    def take(n: int, what: str) -> list[str]:
        nonlocal pos
        if pos + n > len(tokens):
            raise FormatError(f"{path}: not a readable UAI file (cut short: {what} missing)")
        out, pos = tokens[pos:pos + n], pos + n
        return out

    def ints(n: int, what: str) -> list[int]:
        try:
            return [int(t) for t in take(n, what)]
        except ValueError:
            raise FormatError(f"{path}: not a readable UAI file ({what}: expected whole numbers)") from None

    (n,) = ints(1, "the number of variables")
    cards = ints(n, "the cardinalities")
    (m,) = ints(1, "the number of tables")
    scopes = []
    for k in range(m):
        (size,) = ints(1, f"table {k}'s scope")
        scope = ints(size, f"table {k}'s scope")
        if any(not 0 <= i < n for i in scope) or (kind == "BAYES" and not scope):
            raise FormatError(f"{path}: not a readable UAI file (table {k}'s scope {scope}: expected variables "
                              f"0..{n - 1})")
        scopes.append(scope)
    g = ChainGraph()
    names = [f"var_{i}" for i in range(n)]
    for name, card in zip(names, cards):
        g.add_variable(name, list(range(card)))
    tables = []
    for k, scope in enumerate(scopes):
        (count,) = ints(1, f"table {k}'s size")
        shape = tuple(cards[i] for i in scope)
        if count != int(np.prod(shape, dtype=np.int64)):
            raise FormatError(f"{path}: not a readable UAI file (table {k}: {count} values for a scope of shape "
                              f"{shape})")
        try:
            values = np.array([float(t) for t in take(count, f"table {k}'s values")]).reshape(shape)
        except ValueError:
            raise FormatError(f"{path}: not a readable UAI file (table {k}: expected numbers)") from None
        tables.append(values)
    if pos != len(tokens):
        raise FormatError(f"{path}: not a readable UAI file ({len(tokens) - pos} values after the last table)")
    fixed = 0
    try:
        for scope, values in zip(scopes, tables):
            if kind == "BAYES":
                values, rows = renormalise_rows(values)
                fixed += rows
                g.add_cpd(names[scope[-1]], [names[i] for i in scope[:-1]], values)
            else:
                g.add_potential([names[i] for i in scope], values)
    except ModelError as exc:
        raise ModelError(f"{path}: {exc}") from None
    warn_renormalised(fixed, len(tables), str(path))
    return g


def write_uai(g: ChainGraph, path: str | os.PathLike) -> Path:
    """Write a Bayesian network (``BAYES``) or a Markov network (``MARKOV``) as UAI, atomically.

    The file keeps the variables' order and cardinalities, not their names or state labels (the
    format has none): reading it back gives ``var_0 ..`` (``var_i`` the ``i``-th of
    ``g.variables``) with states ``0 .. card-1``. Each table is written over its scope as listed,
    the last variable fastest (a CPD's child last). (pgmpy's own UAI writer sorts a scope without
    reordering its table, which changes any CPD whose parents are not in order; this one is written
    here for that reason.)

    Parameters
    ----------
    g : ChainGraph
        CPDs only, or potentials only.
    path : path-like
        The file to write.

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    ModelError
        For a chain graph with both CPDs and potentials.
    OutputError
        For a path that cannot be written.

    Examples
    --------
    See [`read_uai`][chainsearch.interop.read_uai].
    """
    if g.potentials and g.cpds:
        raise ModelError(f"write_uai: expected a Bayesian network or a Markov network, got both CPDs and potentials "
                         f"({g!r})")
    index = {v: i for i, v in enumerate(g.variables)}
    factors = g.cpds if g.cpds else g.potentials
    lines = ["BAYES" if g.cpds else "MARKOV", str(len(g.variables)),
             " ".join(str(g.cardinality(v)) for v in g.variables), str(len(factors))]
    lines += [" ".join(map(str, [len(f.variables), *(index[v] for v in f.variables)])) for f in factors]
    lines.append("")
    for f in factors:
        lines.append(str(f.table.size))
        lines.append(" ".join(repr(float(x)) for x in f.table.ravel()))
    return atomic_write_text(path, "\n".join(lines) + "\n")


def read_uai_evidence(path: str | os.PathLike, g: ChainGraph) -> dict:
    """The evidence of a UAI evidence file (``.evid``), as ``{variable: state}`` of ``g`` (read by
    `read_uai`): the old form (``n  var state ...``) or the 2010 one (``1`` then that line).

    Parameters
    ----------
    path : path-like
        The evidence file.
    g : ChainGraph
        The model it is for (its variables ``var_0 ..``).

    Returns
    -------
    dict
        One entry per observed variable.

    Raises
    ------
    FormatError
        For a file that is not evidence of that form, naming it.
    EvidenceError
        For a variable or state the model does not have.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> import chainsearch as cs
    >>> mn = cs.ChainGraph()
    >>> for v in ("var_0", "var_1"):
    ...     mn.add_variable(v, [0, 1])
    >>> _ = mn.add_potential(["var_0", "var_1"], [[3.0, 1.0], [1.0, 3.0]])
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "pair.uai.evid"
    >>> _ = path.write_text("1\\n1 1 0\\n")
    >>> cs.interop.read_uai_evidence(path, mn)
    {'var_1': 0}
    """
    text = _text(path, "UAI evidence")
    try:
        numbers = [int(t) for t in text.split()]
    except ValueError:
        raise FormatError(f"{path}: expected whole numbers in a UAI evidence file, got {text[:60]!r}") from None
    if numbers and len(numbers) == 1 + 2 * numbers[0]:
        pairs = numbers[1:]
    elif len(numbers) >= 2 and numbers[0] == 1 and len(numbers) == 2 + 2 * numbers[1]:
        pairs = numbers[2:]
    else:
        raise FormatError(f"{path}: not a UAI evidence file (expected 'n var state ...', or '1' and that line), "
                          f"got {len(numbers)} numbers")
    out = {}
    for var, state in zip(pairs[::2], pairs[1::2]):
        name = f"var_{var}"
        if name not in g:
            raise EvidenceError(f"{path}: variable {var} ({name}) is not in the model ({len(g.variables)} variables)")
        if not 0 <= state < g.cardinality(name):
            raise EvidenceError(f"{path}: state {state} of {name}: expected 0..{g.cardinality(name) - 1}")
        out[name] = g.states(name)[state]
    return out
