"""Search methods as policies: a [`Policy`][chainsearch.search.Policy] decides where to look next,
the [`Searcher`][chainsearch.search.Searcher] it serves keeps everything else (the frames, the floor
seen, the looks, the confirmation of a sighting, the time limit).

A method is a policy class registered under a name ([`register_method`][chainsearch.search.register_method]),
with its own frozen options type; ``Searcher(method=name, options=...)`` makes the policy with the
options checked against that type. A new behaviour is added by registering a policy, never by
subclassing the searcher (pomdp-py's agent and planner, nav2's behaviour plugins).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, ClassVar

from chainsearch._utils import check_registration
from chainsearch.exceptions import OptionError
from chainsearch.search.options import NoOptions

if TYPE_CHECKING:  # pragma: no cover
    from chainsearch.maps.grid import OccupancyGrid
    from chainsearch.search.decision import Decision
    from chainsearch.search.searcher import Searcher

__all__ = ["Policy", "register_method", "methods", "method_policy"]


class Policy:
    """How one search method decides where to look next.

    A policy is made once per search, by the [`Searcher`][chainsearch.search.Searcher], after every
    argument has been checked; it keeps what its method carries from one decision to the next (the
    last plan, warm chains) and reads the rest from the searcher it is given.

    Parameters
    ----------
    searcher : Searcher
        The searcher it serves (its parameters, camera and robot model, for the set-up).
    options : Options
        The method's options, checked.

    Examples
    --------
    A policy that always turns in place (``register_method("spin", Spin)`` would make it a method):

    >>> import numpy as np
    >>> import chainsearch as cs
    >>> from chainsearch.search import Decision, Leg, NoOptions, Policy
    >>> class Spin(Policy):
    ...     def decide(self, searcher, grid, pose):
    ...         leg = Leg((), pose[2] + 0.5)
    ...         return Decision("searching", leg.end(pose), (leg,), "turn")
    >>> grid = cs.OccupancyGrid(np.zeros((40, 40), dtype=np.int8), 0.05)
    >>> Spin(None, NoOptions()).decide(None, grid, (1.0, 1.0, 0.0)).goal
    (1.0, 1.0, 0.5)
    """

    #: The options the method reads (a frozen dataclass); a name it has not is refused.
    Options: ClassVar[type] = NoOptions

    #: Whether the method needs the house itself (``truth=``), as the oracle does.
    takes_truth: ClassVar[bool] = False

    #: Whether the method models the house with the parameters (its targets must be categories).
    model_based: ClassVar[bool] = False

    def __init__(self, searcher: "Searcher", options) -> None:
        self.options = options

    def decide(self, searcher: "Searcher", grid: "OccupancyGrid", pose) -> "Decision":
        """Where to look next after a look from ``pose``.

        Parameters
        ----------
        searcher : Searcher
            The searcher, with this frame taken in.
        grid : OccupancyGrid
            The robot's map.
        pose : (x, y, yaw)
            Where the look was taken.

        Returns
        -------
        Decision
            The method's decision.

        Raises
        ------
        NotImplementedError
            On the base class.
        """
        raise NotImplementedError(f"{type(self).__name__} does not implement decide")


_METHODS: dict[str, type] = {}


def register_method(name: str, policy: type, *, overwrite: bool = False) -> None:
    """Register a search method: a [`Policy`][chainsearch.search.Policy] subclass that implements ``decide``.

    Like [`register_sampler`][chainsearch.register_sampler], a name is registered once unless
    ``overwrite``. The policy's ``Options`` (a frozen dataclass, no options by default) are what
    ``run_trial``, the experiments and ``Searcher`` accept for the method.

    Parameters
    ----------
    name : str
        The name [`Searcher`][chainsearch.search.Searcher], ``run_trial`` and the experiments will know it by.
    policy : type
        A subclass of [`Policy`][chainsearch.search.Policy].
    overwrite : bool
        Replace a method already registered under ``name``.

    Raises
    ------
    OptionError
        If ``name`` is taken and ``overwrite`` is False, ``name`` is not a non-empty string, or
        ``policy`` is not a subclass of [`Policy`][chainsearch.search.Policy].

    Examples
    --------
    >>> from chainsearch.search import methods, register_method
    >>> methods()
    ['chain-graph', 'probability-only', 'greedy', 'coverage', 'random', 'oracle']
    >>> register_method("coverage", print)
    Traceback (most recent call last):
    ...
    chainsearch.exceptions.OptionError: method 'coverage' is already registered; pass overwrite=True to replace it
    """
    check_registration(_METHODS, name, policy, what="method", overwrite=overwrite)
    if not (isinstance(policy, type) and issubclass(policy, Policy)) or policy is Policy:
        raise OptionError(f"method {name!r}: expected a subclass of chainsearch.search.Policy, got {policy!r}")
    _METHODS[name] = policy


def methods() -> list[str]:
    """Names of the search methods, in the order they were registered.

    Returns
    -------
    list of str
        The paper's method (``"chain-graph"``), its two ablations, and the baselines.

    Examples
    --------
    >>> import chainsearch as cs
    >>> cs.search.methods()
    ['chain-graph', 'probability-only', 'greedy', 'coverage', 'random', 'oracle']
    """
    return list(_METHODS)


def method_policy(method) -> type:
    """The registered policy of ``method``.

    Raises
    ------
    OptionError
        For a name that is not registered, listing the registered ones.
    """
    try:
        return _METHODS[method]
    except (KeyError, TypeError):
        raise OptionError(f"method: expected one of {methods()}, got {method!r}") from None
