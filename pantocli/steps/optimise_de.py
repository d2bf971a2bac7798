"""The ``optimise-de`` step: differential evolution on a fitted surface (verified on the simulator)
or on the simulator itself (``optimum.json``, ``history.csv``, ``verification.csv``, ``runs.csv``)."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from pantocli.errors import ConfigError, StudyError
from pantocli.io.figures import save_figure  # (the figures' module is imported where they are drawn: matplotlib only then)
from pantocli.io.study_io import RunsTable, read_json, write_table
from pantocli.io.writers import write_json
from pantocli.steps.context import StudyContext, record_runs, run_specs
from pantocli.steps.entry import StepType
from pantocli.steps.evaluate import minimise_on_simulator
from pantocli.steps.fit_rsm import load_surfaces
from pantocli.study.optimise import DESettings, SimulatorObjective, SurfaceObjective, minimise
from pantocli.study.outcomes import OptimiseOutcome
from pantocli.study.preflight import corners, de_settings_valid, response_speeds
from pantocli.study.responses import windows_of
from pantocli.study.schema import OptimiseDEStep


def _de_settings(step: OptimiseDEStep, seed: int) -> DESettings:
    return DESettings(strategy=step.strategy, mutation=step.mutation, recombination=step.recombination,
                      popsize=step.popsize, maxiter=step.maxiter, tol=step.tol, polish=step.polish, seed=seed)


def run(ctx: StudyContext, step: OptimiseDEStep, surface_path: Path | None = None) -> OptimiseOutcome:
    """``surface_path``: a surface other than the study's fit step's (``panto optimise-de --rsm``)."""
    cfg = ctx.study.config
    folder = ctx.folder(step)
    cons = tuple((c.response, c.min, c.max) for c in step.constraints)
    settings = _de_settings(step, cfg.seed)
    predicted: dict[str, float] = {}
    responses = [cfg.response(n) for n in dict.fromkeys([step.response] + [c.response for c in step.constraints])]
    if step.objective == "surface":
        # the study's fit step (read through its type), or a surface file named on the command line
        path = surface_path or (ctx.out / str(step.surface) / "rsm.json")
        surfaces = load_surfaces(surface_path) if surface_path else ctx.outcome(str(step.surface)).surfaces
        need = [step.response] + [c.response for c in step.constraints]
        absent = [n for n in need if n not in surfaces]
        if absent:
            raise StudyError(f"{path}: no surface for response '{absent[0]}' (fitted: {', '.join(surfaces)})")
        s0 = surfaces[step.response]
        names = s0.factors
        if step.factors and list(step.factors) != names:
            raise ConfigError(f"{ctx.study.path}: steps ({step.folder}).factors: the surface's factors are {names}")
        objective = SurfaceObjective({n: surfaces[n] for n in need}, step.response, step.minimise, cons, step.penalty)
        bounds = list(zip(s0.low, s0.high, strict=True))
        res = minimise(objective, bounds, settings, workers=1)
        predicted = objective.values(res.x)
    else:
        names = step.factors or [f.name for f in cfg.factors]
        lo, hi, _ = ctx.factor_table(names)
        sim = SimulatorObjective(ctx.point_runs(names, responses), tuple(responses), step.response, step.minimise,
                                 cons, step.penalty)
        table = RunsTable(folder / "runs.csv", None, ctx.resume)
        res = minimise_on_simulator(ctx, sim, list(zip(lo, hi, strict=True)), settings, table, step, "no optimum")
    x = {n: float(v) for n, v in zip(names, res.x, strict=True)}
    original = {n: ctx.study.levels[n][1] for n in names}
    optimum: dict[str, Any] = {
        "objective": step.objective, "response": step.response, "minimise": step.minimise, "x": x, "f": res.fun,
        "nfev": res.nfev, "generations": res.nit, "success": res.success, "message": res.message,
        "seed": cfg.seed, "settings": settings.__dict__ | {"mutation": settings.mutation},
        "constraints": [c.model_dump() for c in step.constraints],
        "paths": {n: cfg.factor(n).path for n in names},
        "original": original,
    }
    if predicted:
        optimum["predicted"] = predicted
    history = pd.DataFrame([{"generation": g, "best_f": f, **dict(zip(names, xv, strict=True))}
                            for g, f, xv in res.history])
    ver = None
    # the original (and a surface's optimum) on the simulator, with every window the study's responses name
    checks = dataclasses.replace(ctx.point_runs(names, responses), windows_m=windows_of(cfg.responses))
    if step.objective == "surface" and step.verify:
        specs = [checks.spec("original", original), checks.spec("optimum", x)]
        runs = run_specs(ctx, folder, specs, responses, label=f"{step.folder} verification")
        ver = []
        for r in responses:
            row = {"response": r.name}
            for _, rr in runs.iterrows():
                row[f"{rr['run_id']}_simulated"] = rr.get(r.name, float("nan"))
            row["original_predicted"] = objective.values(np.array(list(original.values()))).get(r.name)
            row["optimum_predicted"] = predicted.get(r.name)
            ver.append(row)
        optimum["verification"] = ver
    if step.objective == "simulator":
        # the optimum is a simulated point already; simulate the original beside it
        orig = checks.spec("original", original)
        _, by_hash = record_runs(ctx.runner, table, [orig], responses, f"{step.folder} original")
        best = by_hash.get(sim.spec(res.x, "best").input_hash, {})
        first = by_hash.get(orig.input_hash, {})
        ver = [{"response": r.name, "original_simulated": first.get(r.name, float("nan")),
                "optimum_simulated": best.get(r.name, float("nan"))} for r in responses]
        optimum["verification"] = ver
        optimum["fe_runs"] = len(table.rows)
    return OptimiseOutcome(folder=folder, factors=names, result=res, optimum=optimum, history=history,
                           verification=None if ver is None else pd.DataFrame(ver))


def write(outcome: OptimiseOutcome, folder: Path) -> None:
    write_table(folder / "history.csv", outcome.history)
    if outcome.verification is not None:
        write_table(folder / "verification.csv", outcome.verification)
    write_json(folder / "optimum.json", outcome.optimum)


def read(folder: Path) -> OptimiseOutcome:
    path = folder / "optimum.json"
    if not path.is_file():
        raise StudyError(f"{path}: missing (run the optimise-de step first)")
    opt = read_json(path)
    history = pd.read_csv(folder / "history.csv") if (folder / "history.csv").is_file() else None
    ver = pd.read_csv(folder / "verification.csv") if (folder / "verification.csv").is_file() else None
    return OptimiseOutcome(folder=folder, factors=list(opt["x"]), result=None, optimum=opt, history=history,
                           verification=ver)


def plots(outcome: OptimiseOutcome, folder: Path) -> list[Path]:
    from pantocli.plot import figures
    if outcome.history is None:
        return []
    return save_figure(figures.de_history_figure(outcome.history, outcome.optimum["response"]), folder / "de_history")


def report(r, outcome: OptimiseOutcome, context: dict) -> None:
    from pantocli.plot import figures
    o, d = outcome.optimum, outcome.folder
    rows = [{"factor": k, "original": o["original"].get(k), "optimum": v} for k, v in o["x"].items()]
    r.table(pd.DataFrame(rows), f"optimum of {o['response']} on the {o['objective']} "
                                f"(f = {o['f']:.5g}, {o['nfev']} evaluations, {o['generations']} generations, "
                                f"{'converged' if o['success'] else 'not converged'})")
    if o.get("verification"):
        r.table(pd.DataFrame(o["verification"]), "verification: predicted beside simulated")
    if outcome.history is not None:
        r.figure(lambda: figures.de_history_figure(pd.read_csv(d / "history.csv"), o["response"]),
                 f"{d.name}_history", "best value per generation", d / "de_history.png")


def summary(outcome: OptimiseOutcome) -> list[str]:
    o = outcome.optimum
    xs = ", ".join(f"{k} = {v:.5g}" for k, v in o["x"].items())
    lines = [f"optimum on the {o['objective']}: {xs}",
             f"{o['response']} = {o['f']:.4f} ({o['nfev']} evaluations, {o['generations']} generations, "
             f"{'converged' if o['success'] else 'not converged'}: {o['message']})"]
    for v in o.get("verification", []):
        pred = f"predicted {v['optimum_predicted']:.3f} / " if v.get("optimum_predicted") is not None else ""
        lines.append(f"  {v['response']}: original simulated {v.get('original_simulated', float('nan')):.3f}, "
                     f"optimum {pred}simulated {v.get('optimum_simulated', float('nan')):.3f}")
    return lines


def preflight(study, step: OptimiseDEStep, where: str, known: dict) -> list[str]:
    """DE's settings, and (on the simulator) the corners of the search box valid models."""
    names = step.factors or [f.name for f in study.config.factors]
    problems = de_settings_valid(step, len(names), where)
    if step.objective == "simulator":
        speeds = response_speeds(study, [step.response] + [c.response for c in step.constraints])
        problems += corners(study, names, speeds, where, "the search box")
    return problems


STEP = StepType(schema=OptimiseDEStep, run=run, write=write, read=read, summary=summary, marker="optimum.json",
                plots=plots, report=report,
                preflight=preflight)
