"""The ``sobol`` step: Sobol' indices of the study's responses (the method: :mod:`pantocli.study.sobol`;
``design.csv``, ``runs.csv``, ``sobol.csv``, ``sobol_second_order.csv``, ``sobol.json``)."""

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
from pantocli.study.outcomes import SobolOutcome
from pantocli.study.preflight import global_factors_valid
from pantocli.study.schema import SobolStep
from pantocli.study.sobol import analyse, sample
from pantocli.study.text import table as text_table


def run(ctx, step, evaluate=None) -> SobolOutcome:
    cfg = ctx.study.config
    names, lo, hi = ctx.step_factors(step)
    folder = ctx.folder(step)
    responses = ctx.responses(step.responses)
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
    return out


def plots(outcome: SobolOutcome, folder: Path) -> list[Path]:
    from pantocli.plot.figures import sobol_figure
    return [p for r in outcome.table["response"].unique()
            for p in save_figure(sobol_figure(outcome.table, r), folder / f"sobol_{r}")]


def report(r, outcome: SobolOutcome, context: dict) -> None:
    from pantocli.plot.figures import sobol_figure
    i = outcome.info
    r.para(f"Sobol' indices: N = {i['n']} base points, {i['points']} evaluations ({i['objective']}); "
           f"{i['conf_level']:.0%} bootstrap intervals. S1: the share of the variance a factor explains alone; ST: "
           "its share with every interaction.")
    pb = screening_ranks(context)
    for resp, t in outcome.table.groupby("response", sort=False):
        t = t.sort_values("rank")[["rank", "factor", "S1", "S1_conf", "ST", "ST_conf"]].copy()
        if resp in pb:
            t["Plackett-Burman rank"] = [pb[resp].get(f, "") for f in t["factor"]]
        r.table(t, f"Sobol' indices of {resp}" + (" beside the screening ranking" if resp in pb else ""))
        r.figure(lambda resp=resp: sobol_figure(outcome.table, resp), f"{outcome.folder.name}_sobol_{resp}",
                 f"Sobol' indices of {resp}", outcome.folder / f"sobol_{resp}.png")
    if outcome.second is not None:
        r.table(outcome.second, "second-order indices")


def screening_ranks(context: dict) -> dict[str, dict[str, int]]:
    """Plackett-Burman ranks per response of the study's screening step(s), to set beside Sobol's."""
    out: dict[str, dict[str, int]] = {}
    for name in context.get("steps", []):
        if context["kinds"][name] == "plackett-burman":
            eff = context["outcome"](name).effects
            eff = eff[eff["factor"] != "intercept"]
            for resp, t in eff.groupby("response"):
                out.setdefault(resp, {}).update(dict(zip(t["factor"], t["rank"].astype(int), strict=True)))
    return out


def summary(outcome: SobolOutcome) -> list[str]:
    out = []
    for resp, t in outcome.table.groupby("response", sort=False):
        out.append(f"Sobol' indices of {resp} ({outcome.info['points']} points, {outcome.info['conf_level']:.0%} "
                   "intervals)")
        out.append(text_table(t.sort_values("rank"), ["rank", "factor", "S1", "S1_conf", "ST", "ST_conf"]))
    return out


def write(outcome: SobolOutcome, folder: Path) -> None:
    write_points(folder, outcome.X, outcome.factors)
    write_table(folder / "sobol.csv", outcome.table)
    if outcome.second is not None:
        write_table(folder / "sobol_second_order.csv", outcome.second)
    write_json(folder / "sobol.json", outcome.info)


def read(folder: Path) -> SobolOutcome:
    info = json.loads(need_file(folder / "sobol.json").read_text())
    X = pd.read_csv(need_file(folder / "design.csv"))[info["factors"]].to_numpy(float)
    second = pd.read_csv(folder / "sobol_second_order.csv") if (folder / "sobol_second_order.csv").is_file() else None
    return SobolOutcome(folder=folder, factors=info["factors"], X=X, table=pd.read_csv(need_file(folder / "sobol.csv")),
                        second=second, info=info)


def preflight(study, step, where: str, known: dict) -> list[str]:
    return global_factors_valid(study, step, step.responses, where)


STEP = StepType(schema=SobolStep, run=run, write=write, read=read, summary=summary, marker="sobol.csv", plots=plots,
                report=report,
                preflight=preflight)
