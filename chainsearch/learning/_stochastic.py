"""Potentials fitted by stochastic gradient where exact likelihood is out of reach: Adam on the
likelihood, the sampled components' expectations from persistent chains (``fit_potentials``'s
``method="likelihood"`` on components too large to enumerate)."""

from __future__ import annotations

import math

import numpy as np

from chainsearch._utils import check_random_state
from chainsearch.model.chain_graph import ChainGraph

__all__ = ["stochastic_fit"]


def stochastic_fit(pr, exact, sampled, x0, *, l2, n_iter, n_chains, sweeps, learning_rate, sampler, seed,
                progress) -> np.ndarray:
    """Adam on the likelihood, the sampled components' expectations from persistent chains;
    returns the average of the iterates over the second half."""
    from tqdm.auto import tqdm

    from chainsearch.inference.sampling import sample

    rng = check_random_state(seed)
    sub = ChainGraph()  # the sampled components as one Markov network
    names = [v for c in sampled for v in c.variables]
    for v in names:
        sub.add_variable(v, pr.g.states(v))
    members = [i for c in sampled for i in c.potentials]
    for i in members:
        sub.add_potential(pr.factors[i].variables, np.ones(pr.factors[i].table.shape))
    data_counts = np.zeros(pr.n_theta)
    for i in members:
        data_counts += np.bincount(pr.flat_index(i), weights=pr.w, minlength=pr.n_theta)
    data_counts /= pr.W
    free = pr.free
    x = x0.copy()
    m1 = np.zeros_like(x)
    m2 = np.zeros_like(x)
    avg = np.zeros_like(x)
    n_avg = 0
    last = None
    beta1, beta2 = 0.9, 0.999
    for it in tqdm(range(n_iter), desc="fit_potentials", disable=not progress):
        theta = pr.full(x)
        tables = []
        for i in members:
            t = pr.table(theta, i)
            peak = t[np.isfinite(t)].max(initial=0.0)
            tables.append(np.exp(t - peak))
        model = sub.with_tables(tables)
        r = sample(model, sampler=sampler, n_samples=sweeps, n_chains=n_chains, burn_in=0 if last else 20 * sweeps,
                   seed=rng, initial=last, rao_blackwell=False)
        last = r.last_states()
        draws = r.draws.reshape(-1, len(r.variables))
        pos = {v: k for k, v in enumerate(r.variables)}
        expect = np.zeros(pr.n_theta)
        for i in members:
            f = pr.factors[i]
            grp = pr.group_of[i]
            idx = grp.offset + np.ravel_multi_index(tuple(draws[:, pos[v]] for v in f.variables), grp.shape)
            expect += np.bincount(idx, minlength=pr.n_theta)
        expect /= len(draws)
        grad = expect - data_counts
        if exact:
            grad = grad + pr.exact_part(theta, exact)[1]
        grad = grad[free] + l2 * x
        m1 = beta1 * m1 + (1 - beta1) * grad
        m2 = beta2 * m2 + (1 - beta2) * grad * grad
        step = learning_rate / math.sqrt(1 + it / 50)
        x = x - step * (m1 / (1 - beta1 ** (it + 1))) / (np.sqrt(m2 / (1 - beta2 ** (it + 1))) + 1e-8)
        if it >= n_iter // 2:
            avg += x
            n_avg += 1
    return avg / max(n_avg, 1)
