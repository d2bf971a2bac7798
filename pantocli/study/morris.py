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

from pathlib import Path

import numpy as np
import pandas as pd
from numpy.typing import NDArray

from pantocli.study.entry import StepType
from pantocli.study.outcomes import MorrisOutcome
from pantocli.study.text import table as text_table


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
    from SALib.sample import morris as salib_morris

    problem = {"num_vars": len(names), "names": names, "bounds": [[float(a), float(b)] for a, b in zip(lo, hi)]}
    if step.optimal_trajectories:
        return salib_morris.sample(problem, step.candidates, num_levels=step.levels,
                                   optimal_trajectories=step.optimal_trajectories, local_optimization=True, seed=seed)
    return salib_morris.sample(problem, step.trajectories, num_levels=step.levels, seed=seed)


def run(ctx, step, evaluate=None) -> MorrisOutcome:
    from pantocli.io.outcomes import write_morris
    from pantocli.study.evaluate import evaluator_for
    from pantocli.study.steps import StudyError, _responses, close_manifest, open_manifest, step_factors

    cfg = ctx.study.config
    names, lo, hi = step_factors(ctx, step)
    folder, started = open_manifest(ctx, step)
    responses = _responses(ctx, step.responses)
    X = sample(names, lo, hi, step, cfg.seed)
    ev = evaluate or evaluator_for(ctx, step, names, responses, prefix=step.folder)
    res = ev(X, label=f"{step.folder}: {len(X)} points")
    bad = res.failed()
    if bad:
        raise StudyError(f"{folder}: {len(bad)} of {len(X)} Morris points failed (first: {bad[0][1]}); every point "
                         "of a trajectory is needed; see runs.csv")
    table = analyse(names, lo, hi, X, res.values, step.levels, step.resamples, step.conf_level, cfg.seed)
    info = {"kind": "morris", "factors": names, "low": lo.tolist(), "high": hi.tolist(), "trajectories": step.trajectories,
            "levels": step.levels, "points": len(X), "objective": ev.kind, "seed": cfg.seed}
    out = MorrisOutcome(folder=folder, factors=names, X=X, table=table, info=info)
    write_morris(out, folder)
    close_manifest(ctx, step, started)
    return out


def read(folder: Path) -> MorrisOutcome:
    from pantocli.io.outcomes import read_morris

    return read_morris(folder)


def plots(outcome: MorrisOutcome, folder: Path) -> list[Path]:
    from pantocli.io.figures import save_figure
    from pantocli.plot.figures import morris_figure

    return [p for r in outcome.table["response"].unique()
            for p in save_figure(morris_figure(outcome.table, r), folder / f"morris_{r}")]


def report(r, outcome: MorrisOutcome, context: dict) -> None:
    from pantocli.plot.figures import morris_figure

    r.para(f"Morris elementary effects: {outcome.info['trajectories']} trajectories on a {outcome.info['levels']}-level "
           f"grid, {outcome.info['points']} points ({outcome.info['objective']}). mu* ranks a factor's influence, "
           "sigma its interactions and non-linearity (per unit of the factor's scaled range).")
    for resp, t in outcome.table.groupby("response", sort=False):
        r.table(t.sort_values("rank")[["rank", "factor", "mu_star", "mu_star_conf", "mu", "mu_lo", "mu_hi", "sigma",
                                       "sigma_lo", "sigma_hi"]], f"Morris indices of {resp}")
        r.figure(lambda resp=resp: morris_figure(outcome.table, resp), f"{outcome.folder.name}_morris_{resp}",
                 f"mu* against sigma for {resp}", outcome.folder / f"morris_{resp}.png")


def summary(outcome: MorrisOutcome) -> list[str]:
    out = []
    for resp, t in outcome.table.groupby("response", sort=False):
        out.append(f"Morris on {resp} ({outcome.info['points']} points; mu*, sigma per unit scaled range)")
        out.append(text_table(t.sort_values("rank"), ["rank", "factor", "mu_star", "mu_star_conf", "mu", "sigma"]))
    return out


STEP = StepType(type="morris", run=run, read=read, plots=plots, report=report, marker="morris.csv", summary=summary)
