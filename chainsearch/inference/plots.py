"""Pictures of MCMC runs: traces and autocorrelations, one colour per sampler."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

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
    max_lag: int = 40,
    trace_draws: int = 200,
    path=None,
):
    """Trace, running estimate and autocorrelation of one variable under each sampler.

    Parameters
    ----------
    results : mapping
        Sampler name -> :class:`SampleResult` (e.g. ``compare_samplers(...).attrs["results"]``).
    variable : str, optional
        A sampled variable; by default the most uncertain one.
    max_lag, trace_draws : int
        Lags of the autocorrelation panel; draws shown in the trace panel.
    path : path-like, optional
        Where to save the figure (PNG); it is returned either way.

    Returns
    -------
    matplotlib.figure.Figure
    """
    if path is not None:
        from chainsearch._utils import check_output_path

        check_output_path(path, what="figure")  # before any drawing
    import matplotlib

    if path is not None:
        matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    var = variable or _default_variable(results)
    fig, axes = plt.subplots(1, 3, figsize=(14, 4), constrained_layout=True)
    for name, r in results.items():
        k = r.kept_variables.index(var)
        d = r.kept_draws[:, :, k].astype(np.int64)
        states = r.model.cards[k]
        m = r.marginals([var])[var]
        top = int(np.argmax(m))
        ind = (d == top).astype(float)
        line = axes[0].step(np.arange(min(trace_draws, d.shape[1])), d[0, :trace_draws], where="post", lw=0.8, label=name)[0]
        running = np.cumsum(ind, axis=1) / np.arange(1, ind.shape[1] + 1)
        for c in range(ind.shape[0]):
            axes[1].plot(running[c], color=line.get_color(), lw=0.8, alpha=0.8, label=name if c == 0 else None)
        ac = autocorrelation(ind[..., None])[:, 0]
        axes[2].plot(np.arange(min(max_lag, ac.size)), ac[:max_lag], marker="o", ms=3, color=line.get_color(), label=name)
    axes[0].set(title=f"trace of {var} (chain 0)", xlabel="draw", ylabel="state index", yticks=range(int(states)))
    axes[1].set(title=f"running P({var} = its modal state), every chain", xlabel="draw", ylabel="estimate", xscale="log")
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
