"""Comparing samplers on one model: speed, mixing, convergence and accuracy side by side."""

from __future__ import annotations

from collections.abc import Hashable, Mapping, Sequence

import numpy as np

from chainsearch._utils import name_list
from chainsearch.exceptions import InferenceError, OptionError
from chainsearch.inference.diagnostics import ess_bulk, rhat, tau_int
from chainsearch.inference.exact import exact_marginals
from chainsearch.inference.sampling import SampleResult, sample, samplers as registered
from chainsearch.model.chain_graph import ChainGraph

__all__ = ["compare_samplers", "chain_statistics"]


def chain_statistics(result: SampleResult) -> dict[str, float]:
    """Mixing figures of a run over its sampled variables' state indicators.

    Returns ``ess_bulk_min``, ``ess_bulk_median``, ``tau_int_median`` and ``rhat_max``; a
    variable's figure is its worst state's (states that never vary are skipped).
    """
    d = result.kept_draws.astype(np.int64)
    C, S, K = d.shape
    if K == 0:
        return {"ess_bulk_min": np.nan, "ess_bulk_median": np.nan, "tau_int_median": np.nan, "rhat_max": np.nan}
    cards = result.model.cards
    kc = int(cards.max())
    ind = (d[..., None] == np.arange(kc)).reshape(C, S, K * kc).astype(np.float64)
    eb = ess_bulk(ind).reshape(K, kc)
    ta = tau_int(ind).reshape(K, kc)
    rh = rhat(ind).reshape(K, kc)
    with np.errstate(all="ignore"):
        import warnings

        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            per_ess = np.nanmin(eb, axis=1)
            per_tau = np.nanmax(ta, axis=1)
            return {
                "ess_bulk_min": float(np.nanmin(per_ess)) if np.isfinite(per_ess).any() else np.nan,
                "ess_bulk_median": float(np.nanmedian(per_ess)) if np.isfinite(per_ess).any() else np.nan,
                "tau_int_median": float(np.nanmedian(per_tau)) if np.isfinite(per_tau).any() else np.nan,
                "rhat_max": float(np.nanmax(rh)) if np.isfinite(rh).any() else np.nan,
            }


def compare_samplers(
    g: ChainGraph,
    samplers: Sequence[str] | None = None,
    *,
    evidence: Mapping[str, Hashable] | None = None,
    n_samples: int | None = None,
    budget_seconds: float | None = None,
    n_chains: int = 4,
    burn_in: int | None = None,
    seed: int = 0,
    exact_max_factor_size: int = 1_000_000,
    progress: bool = False,
):
    """Run several samplers on the same model and tabulate how they do.

    Parameters
    ----------
    g : ChainGraph
    samplers : sequence of str, optional
        Registered sampler names; all by default.
    evidence : dict, optional
    n_samples : int, optional
        Draws per chain for every sampler. Give this or ``budget_seconds``.
    budget_seconds : float, optional
        Sampling time per sampler; a short pilot run measures each sampler's speed first.
    n_chains, burn_in, seed
        As for [`sample`][chainsearch.sample]; every sampler gets the same seed.
    exact_max_factor_size : int
        Exact marginals are computed for the error column when variable elimination stays
        below this factor size; otherwise the column is NaN.
    progress : bool
        A progress bar over the samplers (on a terminal only).

    Returns
    -------
    pandas.DataFrame
        One row per sampler: ``site_updates_per_s``, ``ess_per_s`` (smallest bulk ESS over
        the sampled variables per second of sampling), ``ess_bulk_min``, ``tau_int_median``
        (draws), ``rhat_max``, ``flip_rate``, ``max_abs_error`` (against exact marginals),
        ``n_samples``, ``wall_time_s``. ``df.attrs["results"]`` maps each sampler to its
        [`SampleResult`][chainsearch.SampleResult], ``df.attrs["exact"]`` holds the exact marginals (or None) and
        ``df.attrs["states"]`` each variable's state names, for
        [`plot_sampler_comparison`][chainsearch.plot_sampler_comparison].

    Raises
    ------
    OptionError
        If neither or both of ``n_samples`` and ``budget_seconds`` are given, or a sampler is
        unknown.

    Examples
    --------
    >>> import chainsearch as cs
    >>> g = cs.ChainGraph()
    >>> g.add_variable("a", ["off", "on"]); g.add_variable("b", ["off", "on"])
    >>> g.add_potential(["a", "b"], [[3.0, 1.0], [1.0, 3.0]])
    <Potential phi(a, b) shape=(2, 2)>
    >>> df = cs.compare_samplers(g, ["gibbs", "suwa-todo"], n_samples=2000, seed=0)
    >>> list(df.index), bool((df["max_abs_error"] < 0.05).all())
    (['gibbs', 'suwa-todo'], True)
    """
    import pandas as pd

    names = list(registered() if samplers is None else name_list(samplers, "samplers", OptionError,
                                                                  known=registered()))
    if not names:
        raise OptionError(f"samplers: expected names from {registered()}, got none")
    if (n_samples is None) == (budget_seconds is None):
        raise OptionError(
            f"compare_samplers: give exactly one of n_samples and budget_seconds, got n_samples={n_samples!r}, "
            f"budget_seconds={budget_seconds!r}"
        )
    if budget_seconds is not None and not budget_seconds > 0:
        raise OptionError(f"budget_seconds: expected a positive number, got {budget_seconds!r}")
    try:
        exact = exact_marginals(g, evidence=evidence, max_factor_size=exact_max_factor_size)
    except InferenceError:
        exact = None
    rows, results = [], {}
    from tqdm.auto import tqdm

    # disable=None: a bar on a terminal only, never in a log or a test's captured output
    for name in tqdm(names, desc="samplers", unit="sampler", disable=None if progress else True, leave=False):
        draws = n_samples
        bi = burn_in
        # warm-up: loads the compiled kernel and the model's compilation before anything is timed
        sample(g, evidence, sampler=name, n_samples=2, n_chains=1, burn_in=0, seed=seed)
        if budget_seconds is not None:
            pilot = sample(g, evidence, sampler=name, n_samples=50, n_chains=n_chains, burn_in=0, seed=seed,
                           rao_blackwell=False)
            sweeps_per_s = pilot.site_updates_per_second / max(1, n_chains * len(pilot.kept_variables))
            total = max(20, int(budget_seconds * sweeps_per_s))
            bi = total // 10 if burn_in is None else burn_in
            draws = max(10, total - bi)
        bi = max(1, draws // 10) if bi is None else bi
        r = sample(g, evidence, sampler=name, n_samples=draws, n_chains=n_chains, burn_in=bi, seed=seed)
        results[name] = r
        stats = chain_statistics(r)
        err = np.nan
        if exact is not None:
            m = r.marginals()
            err = max(float(np.abs(m[v] - exact[v]).max()) for v in g.variables)
        rows.append(
            {
                "sampler": name,
                "site_updates_per_s": r.site_updates_per_second,
                "ess_per_s": stats["ess_bulk_min"] / r.sampling_time if r.sampling_time > 0 else np.nan,
                "ess_bulk_min": stats["ess_bulk_min"],
                "tau_int_median": stats["tau_int_median"],
                "rhat_max": stats["rhat_max"],
                "flip_rate": r.flip_rate,
                "max_abs_error": err,
                "n_samples": draws,
                "wall_time_s": r.wall_time,
            }
        )
    df = pd.DataFrame(rows).set_index("sampler")
    df.attrs["results"] = results
    df.attrs["exact"] = exact
    df.attrs["states"] = {v: tuple(g.states(v)) for v in g.variables}
    return df
