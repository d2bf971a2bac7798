"""The ``morris`` step: elementary effects (Morris 1991, Campolongo et al. 2007) with SALib.

r trajectories of k + 1 points on a p-level grid of the factors' ranges; each step of a trajectory
moves one factor by Delta = p / (2 (p - 1)) of its range. Per factor and response: mu (the mean
elementary effect, its sign), mu* (the mean of its absolute value: the factor's overall
influence), sigma (its spread: interactions or non-linearity), in units of the response per unit
of the factor's scaled range [0, 1]. SALib computes mu, mu*, sigma and a bootstrap interval of mu*;
the intervals of mu and sigma are a bootstrap over the trajectories here (the same elementary
effects, resampled with replacement).

Writes ``design.csv`` (the points), ``runs.csv`` (simulator), ``morris.csv``.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from numpy.typing import NDArray


def elementary_effects(X: NDArray, Y: NDArray, lo: NDArray, hi: NDArray) -> NDArray:
    """Elementary effects (r, k) of trajectories stacked in X (r (k + 1), k), per scaled unit."""
    k = X.shape[1]
    r = X.shape[0] // (k + 1)
    ee = np.empty((r, k))
    scaled = (X - lo) / (hi - lo)
    for t in range(r):
        xs, ys = scaled[t * (k + 1):(t + 1) * (k + 1)], Y[t * (k + 1):(t + 1) * (k + 1)]
        for i in range(k):
            d = xs[i + 1] - xs[i]
            j = int(np.argmax(np.abs(d)))
            ee[t, j] = (ys[i + 1] - ys[i]) / d[j]
    return ee


def analyse(names: list[str], lo: NDArray, hi: NDArray, X: NDArray, Y: dict[str, NDArray], levels: int,
            resamples: int, conf_level: float, seed: int) -> pd.DataFrame:
    """mu, mu*, sigma with intervals for every output (SALib, plus a bootstrap of mu and sigma)."""
    # deferred: SALib (about 1 s to import) loads only when the method runs
    from SALib.analyze import morris as salib_morris

    problem = {"num_vars": len(names), "names": names, "bounds": [[float(a), float(b)] for a, b in zip(lo, hi)]}
    rows = []
    rng = np.random.default_rng(seed)
    alpha = (1 - conf_level) / 2
    for out, y in Y.items():
        si = salib_morris.analyze(problem, X, y, num_resamples=resamples, conf_level=conf_level,
                                  num_levels=levels, seed=seed)
        ee = elementary_effects(X, y, lo, hi)
        r = ee.shape[0]
        boot = rng.integers(0, r, size=(resamples, r))
        mus = ee[boot].mean(axis=1)
        sig = ee[boot].std(axis=1, ddof=1) if r > 1 else np.zeros_like(mus)
        order = np.argsort(-np.asarray(si["mu_star"]))
        rank = np.empty(len(names), int)
        rank[order] = np.arange(1, len(names) + 1)
        for j, n in enumerate(names):
            rows.append({"response": out, "factor": n, "mu": float(si["mu"][j]),
                         "mu_lo": float(np.quantile(mus[:, j], alpha)), "mu_hi": float(np.quantile(mus[:, j], 1 - alpha)),
                         "mu_star": float(si["mu_star"][j]), "mu_star_conf": float(si["mu_star_conf"][j]),
                         "sigma": float(si["sigma"][j]), "sigma_lo": float(np.quantile(sig[:, j], alpha)),
                         "sigma_hi": float(np.quantile(sig[:, j], 1 - alpha)), "rank": int(rank[j])})
    return pd.DataFrame(rows)


def sample(names: list[str], lo: NDArray, hi: NDArray, step, seed: int) -> NDArray:
    # deferred: SALib (about 1 s to import) loads only when the method runs
    from SALib.sample import morris as salib_morris

    problem = {"num_vars": len(names), "names": names, "bounds": [[float(a), float(b)] for a, b in zip(lo, hi)]}
    if step.optimal_trajectories:
        return salib_morris.sample(problem, step.candidates, num_levels=step.levels,
                                   optimal_trajectories=step.optimal_trajectories, local_optimization=True, seed=seed)
    return salib_morris.sample(problem, step.trajectories, num_levels=step.levels, seed=seed)
