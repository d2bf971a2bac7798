"""The ``morris`` step: elementary effects on the study's factors (the method: :mod:`pantocli.study.morris`;
``design.csv``, ``runs.csv``, ``morris.csv``, ``morris.json``)."""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd

from pantocli.errors import StudyError
from pantocli.io.figures import save_figure  # (the figures' module is imported where they are drawn: matplotlib only then)
from pantocli.io.study_io import need_file, write_points, write_table
from pantocli.io.writers import write_json
from pantocli.steps.entry import StepType
from pantocli.steps.evaluate import evaluator_for
from pantocli.study.morris import analyse, sample
from pantocli.study.outcomes import MorrisOutcome
from pantocli.study.preflight import global_factors_valid
from pantocli.study.schema import MorrisStep
from pantocli.study.text import table as text_table


def run(ctx, step, evaluate=None) -> MorrisOutcome:
    cfg = ctx.study.config
    names, lo, hi = ctx.step_factors(step)
    folder = ctx.folder(step)
    responses = ctx.responses(step.responses)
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
    return out


def plots(outcome: MorrisOutcome, folder: Path) -> list[Path]:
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


def write(outcome: MorrisOutcome, folder: Path) -> None:
    write_points(folder, outcome.X, outcome.factors)
    write_table(folder / "morris.csv", outcome.table)
    write_json(folder / "morris.json", outcome.info)


def read(folder: Path) -> MorrisOutcome:
    info = json.loads(need_file(folder / "morris.json").read_text())
    X = pd.read_csv(need_file(folder / "design.csv"))[info["factors"]].to_numpy(float)
    return MorrisOutcome(folder=folder, factors=info["factors"], X=X, table=pd.read_csv(need_file(folder / "morris.csv")),
                         info=info)


def preflight(study, step, where: str, known: dict) -> list[str]:
    return global_factors_valid(study, step, step.responses, where)


STEP = StepType(schema=MorrisStep, run=run, write=write, read=read, summary=summary, marker="morris.csv", plots=plots,
                report=report,
                preflight=preflight)
