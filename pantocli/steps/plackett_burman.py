"""The ``plackett-burman`` step: a screening design, its runs and the ranked main effects
(``design.csv``, ``design.json``, ``runs.csv``, ``effects.csv``)."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pandas as pd

from pantocli.errors import ConfigError, StudyError
from pantocli.io.figures import save_figure  # (the figures' module is imported where they are drawn: matplotlib only then)
from pantocli.steps.context import StudyContext
from pantocli.steps.design_runs import read_design, report_design, run_design, write_design
from pantocli.steps.entry import StepType
from pantocli.study import designs, rsm
from pantocli.study.outcomes import DesignOutcome
from pantocli.study.preflight import design_points_valid
from pantocli.study.responses import outputs_of
from pantocli.study.schema import PlackettBurmanStep
from pantocli.study.text import table as text_table


def run(ctx: StudyContext, step: PlackettBurmanStep) -> DesignOutcome:
    names = step.factors or [f.name for f in ctx.study.config.factors]
    try:
        coded = designs.plackett_burman(len(names), step.runs)
    except ValueError as exc:
        raise ConfigError(f"{ctx.study.path}: steps ({step.folder}).runs: {exc}") from None
    out = run_design(ctx, step, "plackett-burman", coded, names, {})
    ok = out.runs["status"] == "ok"
    if int(ok.sum()) < len(names) + 1:
        raise StudyError(f"{out.folder / 'runs.csv'}: only {int(ok.sum())} of {len(ok)} runs succeeded; the main effects "
                         f"of {len(names)} factors need at least {len(names) + 1} (see the failed rows' messages)")
    lo, hi, _ = ctx.factor_table(names)
    return dataclasses.replace(out, effects=main_effects(out, ok, outputs_of(ctx.responses(step.responses)), lo, hi))


def main_effects(out: DesignOutcome, ok: pd.Series, outputs: list[str], lo: np.ndarray, hi: np.ndarray) -> pd.DataFrame:
    """The main effects of each output on the design's factors, ranked by size (coded and physical)."""
    c, d = (lo + hi) / 2, (hi - lo) / 2
    rows = []
    for name in outputs:
        y = out.runs.loc[ok, name].to_numpy(float)
        beta, _ = rsm.main_effects(out.coded[ok.to_numpy()], y)
        b = beta[1:]
        order = np.argsort(-np.abs(b))
        rank = np.empty(len(b), int)
        rank[order] = np.arange(1, len(b) + 1)
        rows.append({"response": name, "factor": "intercept", "coef_coded": beta[0], "effect": float("nan"),
                     "coef_physical": beta[0] - float(np.sum(b * c / d)), "rank": 0})
        for j, n in enumerate(out.factors):
            rows.append({"response": name, "factor": n, "coef_coded": b[j], "effect": 2 * b[j],
                         "coef_physical": b[j] / d[j], "rank": int(rank[j])})
    return pd.DataFrame(rows)


def read(folder: Path) -> DesignOutcome:
    out = read_design(folder)
    if out.effects is None:
        raise ConfigError(f"{folder / 'effects.csv'}: missing (run the step first)")
    return out


def plots(outcome: DesignOutcome, folder: Path) -> list[Path]:
    from pantocli.plot import figures
    eff = outcome.effects
    return [p for r in eff["response"].unique() for p in save_figure(figures.pareto_figure(eff, r), folder / f"pareto_{r}")]


def report(r, outcome: DesignOutcome, context: dict) -> None:
    from pantocli.plot import figures
    report_design(r, outcome)
    eff, d = outcome.effects, outcome.folder
    for resp in eff["response"].unique():
        t = eff[(eff["response"] == resp) & (eff["factor"] != "intercept")].sort_values("rank")
        r.table(t[["rank", "factor", "coef_coded", "effect", "coef_physical"]], f"main effects on {resp}, ranked")
        r.figure(lambda eff=eff, resp=resp: figures.pareto_figure(eff, resp), f"{d.name}_pareto_{resp}",
                 f"Pareto chart of the effects on {resp}", d / f"pareto_{resp}.png")


def summary(outcome: DesignOutcome) -> list[str]:
    effects = outcome.effects
    lines = [f"{len(outcome.runs)} runs ({(outcome.runs['status'] == 'ok').sum()} ok)"]
    for resp, t in effects[effects["factor"] != "intercept"].groupby("response", sort=False):
        lines.append(f"main effects on {resp} (coded: change per half-range; ranked by size)")
        lines.append(text_table(t.sort_values("rank"), ["rank", "factor", "coef_coded", "effect", "coef_physical"]))
    return lines


def preflight(study, step: PlackettBurmanStep, where: str, known: dict) -> list[str]:
    """The design can be built, and each of its points is a valid model."""
    names = step.factors or [f.name for f in study.config.factors]
    try:
        coded = designs.plackett_burman(len(names), step.runs)
    except ValueError as exc:
        return [f"{where}: {exc}"]
    known.setdefault("n_runs", {})[step.folder] = len(coded)
    return design_points_valid(study, step, names, coded, where)


STEP = StepType(schema=PlackettBurmanStep, run=run, write=write_design, read=read, summary=summary,
                marker="effects.csv", plots=plots, report=report,
                preflight=preflight)
