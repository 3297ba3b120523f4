"""Pictures of MCMC runs: traces and autocorrelations, one colour per sampler."""

from __future__ import annotations

from collections.abc import Hashable, Mapping, Sequence

import numpy as np

from chainsearch.exceptions import EvidenceError
from chainsearch.inference.diagnostics import autocorrelation
from chainsearch.inference.sampling import SampleResult

__all__ = ["plot_sampler_comparison"]


def _default_variable(results: Mapping[str, SampleResult]) -> str:
    # The sampled variable whose marginal is most uncertain under the first sampler.
    first = next(iter(results.values()))
    m = first.marginals(first.kept_variables)
    return max(first.kept_variables, key=lambda v: 1.0 - float(m[v].max()))


def plot_sampler_comparison(
    results: Mapping[str, SampleResult],
    *,
    variable: str | None = None,
    exact: Sequence[float] | None = None,
    states: Sequence[Hashable] | None = None,
    max_lag: int = 40,
    trace_draws: int = 200,
    path=None,
):
    """Trace, running estimate and autocorrelation of one variable under each sampler.

    Parameters
    ----------
    results : mapping
        Sampler name -> [`SampleResult`][chainsearch.SampleResult] (e.g. ``compare_samplers(...).attrs["results"]``).
    variable : str, optional
        A sampled variable; by default the most uncertain one.
    exact : sequence of float, or mapping, optional
        The variable's exact marginal, when it is known (``exact_marginals``), or every
        variable's (``compare_samplers(...).attrs["exact"]``): the running estimates are drawn
        against its value as a dashed line.
    states : sequence, or mapping, optional
        The variable's state names, or every variable's (``attrs["states"]``), for the trace's
        axis; state indices without them.
    max_lag, trace_draws : int
        Lags of the autocorrelation panel; draws shown in the trace panel.
    path : path-like, optional
        Where to save the figure (PNG); it is returned either way.

    Returns
    -------
    matplotlib.figure.Figure
        Three panels: the trace of chain 0, the running estimate of the probability of the
        modal state in every chain, and that indicator's autocorrelation.

    Raises
    ------
    EvidenceError
        If ``variable`` is not sampled in every result, or ``exact`` / ``states`` do not match
        its number of states.
    OutputError
        If ``path`` cannot be written (checked before anything is drawn).

    Examples
    --------
    >>> import chainsearch as cs
    >>> g = cs.ChainGraph()
    >>> g.add_variable("a", ["off", "on"]); g.add_variable("b", ["off", "on"])
    >>> g.add_potential(["a", "b"], [[3.0, 1.0], [1.0, 3.0]])
    <Potential phi(a, b) shape=(2, 2)>
    >>> df = cs.compare_samplers(g, ["gibbs", "suwa-todo"], n_samples=500, seed=0)
    >>> fig = cs.plot_sampler_comparison(df.attrs["results"], variable="a",
    ...                                  exact=df.attrs["exact"]["a"], states=g.states("a"))
    >>> [t.get_text() for t in fig.axes[0].get_yticklabels()]
    ['off', 'on']
    """
    if path is not None:
        from chainsearch._utils import check_output_path

        check_output_path(path, what="figure")  # before any drawing
    import matplotlib

    if path is not None:
        matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    var = variable or _default_variable(results)
    for name, r in results.items():
        if var not in r.kept_variables:
            raise EvidenceError(f"plot_sampler_comparison: variable {var!r} is not sampled by {name!r} "
                                f"(sampled: {', '.join(r.kept_variables)})")
    first = next(iter(results.values()))
    n_states = int(first.model.cards[first.kept_variables.index(var)])
    exact = exact.get(var) if isinstance(exact, Mapping) else exact
    states = states.get(var) if isinstance(states, Mapping) else states
    for what, given in (("exact", exact), ("states", states)):
        if given is not None and len(given) != n_states:
            raise EvidenceError(f"plot_sampler_comparison: {what} has {len(given)} entries, "
                                f"expected one per state of {var!r} ({n_states})")
    m0 = np.asarray(exact, dtype=float) if exact is not None else first.marginals([var])[var]
    top = int(np.argmax(m0))   # one modal state for every sampler: the exact one when known
    label = str(states[top]) if states is not None else f"state {top}"
    fig, axes = plt.subplots(1, 3, figsize=(14, 4), constrained_layout=True)
    for name, r in results.items():
        k = r.kept_variables.index(var)
        d = r.kept_draws[:, :, k].astype(np.int64)
        ind = (d == top).astype(float)
        line = axes[0].step(np.arange(min(trace_draws, d.shape[1])), d[0, :trace_draws], where="post", lw=0.8, label=name)[0]
        running = np.cumsum(ind, axis=1) / np.arange(1, ind.shape[1] + 1)
        for c in range(ind.shape[0]):
            axes[1].plot(running[c], color=line.get_color(), lw=0.8, alpha=0.8, label=name if c == 0 else None)
        ac = autocorrelation(ind[..., None])[:, 0]
        axes[2].plot(np.arange(min(max_lag, ac.size)), ac[:max_lag], marker="o", ms=3, color=line.get_color(), label=name)
    axes[0].set(title=f"trace of {var} (chain 0)", xlabel="draw", ylabel="state" if states is not None else "state index",
                yticks=range(n_states))
    if states is not None:
        axes[0].set_yticklabels([str(s) for s in states])
    if exact is not None:
        axes[1].axhline(float(m0[top]), color="black", ls="--", lw=1.0, label=f"exact {float(m0[top]):.3f}")
    axes[1].set(title=f"running P({var} = {label}), every chain", xlabel="draw", ylabel="estimate", xscale="log")
    axes[2].axhline(0.0, color="grey", lw=0.5)
    axes[2].set(title="autocorrelation of that indicator", xlabel="lag (draws)", ylabel="autocorrelation")
    for ax in axes:
        ax.legend(fontsize=8)
    if path is not None:
        from chainsearch._utils import atomic_write_bytes
        import io

        buf = io.BytesIO()
        fig.savefig(buf, format="png", dpi=110)
        atomic_write_bytes(path, buf.getvalue())
    return fig
