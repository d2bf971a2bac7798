"""The ``nsga2`` step: the Pareto front of two or more objectives (the method: :mod:`pantocli.study.nsga2`;
``runs.csv``, ``evaluations.csv``, ``pareto.csv``, ``hypervolume.csv``, ``nsga2.json``)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd

from pantocli.io.figures import save_figure  # (the figures' module is imported where they are drawn: matplotlib only then)
from pantocli.io.study_io import need_file, write_table
from pantocli.io.writers import write_json
from pantocli.steps.entry import StepType
from pantocli.steps.evaluate import evaluator_for
from pantocli.study.nsga2 import optimise
from pantocli.study.outcomes import NSGA2Outcome
from pantocli.study.preflight import global_factors_valid
from pantocli.study.schema import NSGA2Step
from pantocli.study.text import table as text_table


def run(ctx, step, evaluate=None) -> NSGA2Outcome:
    cfg = ctx.study.config
    names, lo, hi = ctx.step_factors(step)
    folder = ctx.folder(step)
    wanted = list(dict.fromkeys([o.response for o in step.objectives] + [c.response for c in step.constraints]))
    responses = [cfg.response(n) for n in wanted]
    objectives = [(out, o.minimise) for o in step.objectives for out in cfg.response(o.response).outputs]
    constraints = [(out, c.min, c.max) for c in step.constraints for out in cfg.response(c.response).outputs]
    ev = evaluate or evaluator_for(ctx, step, names, responses, prefix=step.folder)
    tables = optimise(ev, names, lo, hi, objectives, constraints, step.population, step.generations, cfg.seed,
                      step.reference_point, label=step.folder)
    marks = _marks(ctx, names)
    marked = []
    if marks:
        X = np.array([[m[n] for n in names] for m in marks.values()])
        res = ev(X, label=f"{step.folder}: reference designs")
        for i, (mname, m) in enumerate(marks.items()):
            marked.append({"design": mname, **m, **{o: float(v[i]) for o, v in res.values.items()},
                           "status": "ok" if res.ok[i] else "failed"})
    info = {"kind": "nsga2", "factors": names, "low": lo.tolist(), "high": hi.tolist(),
            "objectives": [{"output": o, "minimise": m} for o, m in objectives],
            "constraints": [{"output": o, "min": a, "max": b} for o, a, b in constraints],
            "population": step.population, "generations": step.generations, "seed": cfg.seed,
            "reference_point": tables["reference_point"], "feasible_found": tables["feasible_found"],
            "evaluations": len(tables["evaluations"]), "objective": ev.kind, "marked": marked}
    out = NSGA2Outcome(folder=folder, evaluations=tables["evaluations"], pareto=tables["pareto"],
                       hypervolume=tables["hypervolume"], info=info)
    return out


def _marks(ctx, names: list[str]) -> dict[str, dict[str, float]]:
    """The original design, and the optimum of an optimise-de step of the study over these factors."""
    marks = {"original": {n: ctx.study.levels[n][1] for n in names}}
    for st in ctx.study.config.steps:
        if st.type == "optimise-de" and (st.folder in ctx.state or (ctx.out / st.folder / "optimum.json").is_file()):
            x = ctx.outcome(st.folder).optimum["x"]
            if set(x) <= set(names):
                marks[f"DE optimum ({st.folder})"] = {n: x.get(n, ctx.study.levels[n][1]) for n in names}
    return marks


def plots(outcome: NSGA2Outcome, folder: Path) -> list[Path]:
    from pantocli.plot.figures import hypervolume_figure, pareto_front_figure
    return (save_figure(pareto_front_figure(outcome), folder / "pareto_front")
            + save_figure(hypervolume_figure(outcome.hypervolume), folder / "hypervolume"))


def report(r, outcome: NSGA2Outcome, context: dict) -> None:
    from pantocli.plot.figures import hypervolume_figure, pareto_front_figure
    i = outcome.info
    objs = ", ".join(f"{'min' if o['minimise'] else 'max'} {o['output']}" for o in i["objectives"])
    cons = ", ".join(f"{c['output']} {'<= ' + format(c['max'], 'g') if c['max'] is not None else ''}"
                     f"{'>= ' + format(c['min'], 'g') if c['min'] is not None else ''}" for c in i["constraints"])
    r.para(f"NSGA-II: {objs}" + (f", subject to {cons}" if cons else "") + f"; population {i['population']}, "
           f"{i['generations']} generations, {i['evaluations']} evaluations ({i['objective']}).")
    if not i["feasible_found"]:
        r.para("No evaluated design meets every constraint: there is no feasible Pareto front in this box.")
    else:
        r.table(outcome.pareto, f"the non-dominated set ({len(outcome.pareto)} designs)")
    if i.get("marked"):
        r.table(pd.DataFrame(i["marked"]), "reference designs")
    r.figure(lambda: pareto_front_figure(outcome), f"{outcome.folder.name}_pareto_front", "the Pareto front",
             outcome.folder / "pareto_front.png")
    r.figure(lambda: hypervolume_figure(outcome.hypervolume), f"{outcome.folder.name}_hypervolume",
             "hypervolume per generation", outcome.folder / "hypervolume.png")


def summary(outcome: NSGA2Outcome) -> list[str]:
    hv = outcome.hypervolume
    out = [f"{outcome.info['evaluations']} evaluations; "
           + (f"Pareto front of {len(outcome.pareto)} designs" if outcome.info["feasible_found"]
              else "no feasible design found (every point violates a constraint)")
           + (f"; hypervolume {hv['hypervolume'].iloc[-1]:.5g}" if len(hv) else "")]
    if len(outcome.pareto):
        cols = [*outcome.info["factors"], *[o["output"] for o in outcome.info["objectives"]]]
        out.append(text_table(outcome.pareto, cols))
    return out


def write(outcome: NSGA2Outcome, folder: Path) -> None:
    write_table(folder / "evaluations.csv", outcome.evaluations)
    write_table(folder / "pareto.csv", outcome.pareto)
    write_table(folder / "hypervolume.csv", outcome.hypervolume)
    write_json(folder / "nsga2.json", outcome.info)


def read(folder: Path) -> NSGA2Outcome:
    return NSGA2Outcome(folder=folder, evaluations=pd.read_csv(need_file(folder / "evaluations.csv")),
                        pareto=_read_maybe_empty(need_file(folder / "pareto.csv")),
                        hypervolume=pd.read_csv(need_file(folder / "hypervolume.csv")),
                        info=json.loads(need_file(folder / "nsga2.json").read_text()))


def _read_maybe_empty(path: Path) -> pd.DataFrame:
    try:
        return pd.read_csv(path)
    except pd.errors.EmptyDataError:
        return pd.DataFrame()


def preflight(study, step: NSGA2Step, where: str, known: dict) -> list[str]:
    wanted = [o.response for o in step.objectives] + [c.response for c in step.constraints]
    return global_factors_valid(study, step, wanted, where)


STEP = StepType(schema=NSGA2Step, run=run, write=write, read=read, summary=summary, marker="pareto.csv", plots=plots,
                report=report,
                preflight=preflight)
