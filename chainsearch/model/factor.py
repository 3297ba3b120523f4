"""The factor container shared by the model, the inference and the learning code."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

__all__ = ["Factor"]


@dataclass(frozen=True, eq=False)
class Factor:
    """One table of a chain graph: a CPD or an undirected potential.

    ``ChainGraph`` makes them as tables are added (``g.cpd(child)``, ``g.potentials``); they are
    immutable.

    Parameters
    ----------
    kind : {'cpd', 'potential'}
        A CPD ``P(child | parents)`` or a non-negative potential.
    variables : tuple of str
        The table's axes, in order. For a CPD the child comes last: ``(*parents, child)``.
    table : ndarray of float64
        Read-only, of shape ``tuple(cardinality(v) for v in variables)``.
    child : str or None
        The CPD's child, None for a potential.

    Examples
    --------
    >>> import chainsearch as cs
    >>> g = cs.ChainGraph()
    >>> g.add_variable("rain", ["no", "yes"]); g.add_variable("wet", ["no", "yes"])
    >>> g.add_cpd("wet", parents=["rain"], table=[[0.9, 0.1], [0.2, 0.8]])
    <CPD P(wet | rain) shape=(2, 2)>
    >>> f = g.cpd("wet")
    >>> f.kind, f.variables, f.parents, f.child, f.table.flags.writeable
    ('cpd', ('rain', 'wet'), ('rain',), 'wet', False)
    """

    kind: Literal["cpd", "potential"]
    variables: tuple[str, ...]
    table: np.ndarray
    child: str | None = None

    @property
    def parents(self) -> tuple[str, ...]:
        """The parents of a CPD (its variables but the last); empty for a potential."""
        return self.variables[:-1] if self.kind == "cpd" else ()

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Factor):
            return NotImplemented
        return (
            self.kind == other.kind
            and self.variables == other.variables
            and self.child == other.child
            and self.table.shape == other.table.shape
            and bool(np.array_equal(self.table, other.table))
        )

    def __hash__(self) -> int:  # pragma: no cover - factors are rarely hashed
        return hash((self.kind, self.variables, self.child, self.table.tobytes()))

    def __repr__(self) -> str:
        if self.kind == "cpd":
            given = f" | {', '.join(self.parents)}" if self.parents else ""
            return f"<CPD P({self.child}{given}) shape={self.table.shape}>"
        return f"<Potential phi({', '.join(self.variables)}) shape={self.table.shape}>"
