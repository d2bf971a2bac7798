"""The ``sobol`` step: variance-based sensitivity indices (Sobol' 2001, Saltelli 2010) with SALib.

Saltelli's sampling of a scrambled Sobol' sequence, N base points: N (k + 2) evaluations (first
order and total), N (2k + 2) with second order. Per factor and response: S1, the share of the
response's variance the factor explains alone; ST, its total share including every interaction;
S2 for each pair (optional); each with a bootstrap confidence interval (SALib). On the FE model or
on a fitted surface (``objective: surface``), which makes large N cheap.

Writes ``design.csv``, ``runs.csv`` (simulator), ``sobol.csv`` (and ``sobol_second_order.csv``).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
from numpy.typing import NDArray

from pantocli.study.entry import StepType
from pantocli.study.outcomes import SobolOutcome
from pantocli.study.text import table as text_table


def problem_of(names: list[str], lo, hi) -> dict:
    return {"num_vars": len(names), "names": names, "bounds": [[float(a), float(b)] for a, b in zip(lo, hi)]}


def sample(names, lo, hi, n: int, second_order: bool, seed: int) -> NDArray:
    from SALib.sample import sobol as salib_sobol

    return salib_sobol.sample(problem_of(names, lo, hi), n, calc_second_order=second_order, scramble=True, seed=seed)


def analyse(names, lo, hi, Y: dict[str, NDArray], second_order: bool, resamples: int, conf_level: float,
            seed: int) -> tuple[pd.DataFrame, pd.DataFrame | None]:
    from SALib.analyze import sobol as salib_sobol

    rows, pairs = [], []
    for out, y in Y.items():
        si = salib_sobol.analyze(problem_of(names, lo, hi), y, calc_second_order=second_order,
                                 num_resamples=resamples, conf_level=conf_level, seed=seed)
        order = np.argsort(-np.asarray(si["ST"]))
        rank = np.empty(len(names), int)
        rank[order] = np.arange(1, len(names) + 1)
        for j, n in enumerate(names):
            rows.append({"response": out, "factor": n, "S1": float(si["S1"][j]), "S1_conf": float(si["S1_conf"][j]),
                         "ST": float(si["ST"][j]), "ST_conf": float(si["ST_conf"][j]), "rank": int(rank[j])})
        if second_order:
            for i in range(len(names)):
                for j in range(i + 1, len(names)):
                    pairs.append({"response": out, "factor_i": names[i], "factor_j": names[j],
                                  "S2": float(si["S2"][i, j]), "S2_conf": float(si["S2_conf"][i, j])})
    return pd.DataFrame(rows), (pd.DataFrame(pairs) if second_order else None)


def runs_needed(k: int, n: int, second_order: bool) -> int:
    return n * (2 * k + 2) if second_order else n * (k + 2)


def run(ctx, step, evaluate=None) -> SobolOutcome:
    from pantocli.io.outcomes import write_sobol
    from pantocli.study.evaluate import evaluator_for
    from pantocli.study.steps import StudyError, _responses, close_manifest, open_manifest, step_factors

    cfg = ctx.study.config
    names, lo, hi = step_factors(ctx, step)
    folder, started = open_manifest(ctx, step)
    responses = _responses(ctx, step.responses)
    X = sample(names, lo, hi, step.n, step.second_order, cfg.seed)
    ev = evaluate or evaluator_for(ctx, step, names, responses, prefix=step.folder)
    res = ev(X, label=f"{step.folder}: {len(X)} points")
    bad = res.failed()
    if bad:
        raise StudyError(f"{folder}: {len(bad)} of {len(X)} Sobol' points failed (first: {bad[0][1]}); the "
                         "estimators need every point; see runs.csv")
    table, second = analyse(names, lo, hi, res.values, step.second_order, step.resamples, step.conf_level, cfg.seed)
    info = {"kind": "sobol", "factors": names, "low": lo.tolist(), "high": hi.tolist(), "n": step.n,
            "second_order": step.second_order, "points": len(X), "objective": ev.kind, "seed": cfg.seed,
            "conf_level": step.conf_level}
    out = SobolOutcome(folder=folder, factors=names, X=X, table=table, second=second, info=info)
    write_sobol(out, folder)
    close_manifest(ctx, step, started)
    return out


def read(folder: Path) -> SobolOutcome:
    from pantocli.io.outcomes import read_sobol

    return read_sobol(folder)


def plots(outcome: SobolOutcome, folder: Path) -> list[Path]:
    from pantocli.io.figures import save_figure
    from pantocli.plot.figures import sobol_figure

    return [p for r in outcome.table["response"].unique()
            for p in save_figure(sobol_figure(outcome.table, r), folder / f"sobol_{r}")]


def report(r, outcome: SobolOutcome, context: dict) -> None:
    from pantocli.plot.figures import sobol_figure

    i = outcome.info
    r.para(f"Sobol' indices: N = {i['n']} base points, {i['points']} evaluations ({i['objective']}); "
           f"{i['conf_level']:.0%} bootstrap intervals. S1: the share of the variance a factor explains alone; ST: "
           "its share with every interaction.")
    pb = context.get("screening_ranks", {})
    for resp, t in outcome.table.groupby("response", sort=False):
        t = t.sort_values("rank")[["rank", "factor", "S1", "S1_conf", "ST", "ST_conf"]].copy()
        if resp in pb:
            t["Plackett-Burman rank"] = [pb[resp].get(f, "") for f in t["factor"]]
        r.table(t, f"Sobol' indices of {resp}" + (" beside the screening ranking" if resp in pb else ""))
        r.figure(lambda resp=resp: sobol_figure(outcome.table, resp), f"{outcome.folder.name}_sobol_{resp}",
                 f"Sobol' indices of {resp}", outcome.folder / f"sobol_{resp}.png")
    if outcome.second is not None:
        r.table(outcome.second, "second-order indices")


def summary(outcome: SobolOutcome) -> list[str]:
    out = []
    for resp, t in outcome.table.groupby("response", sort=False):
        out.append(f"Sobol' indices of {resp} ({outcome.info['points']} points, {outcome.info['conf_level']:.0%} "
                   "intervals)")
        out.append(text_table(t.sort_values("rank"), ["rank", "factor", "S1", "S1_conf", "ST", "ST_conf"]))
    return out


STEP = StepType(type="sobol", run=run, read=read, plots=plots, report=report, marker="sobol.csv", summary=summary)
