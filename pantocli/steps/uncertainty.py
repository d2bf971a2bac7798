"""The ``uncertainty`` step: the spread of the responses over tolerances around a design (the method:
:mod:`pantocli.study.uncertainty`; ``runs.csv``, ``samples.csv``, ``uncertainty.csv``, ``uncertainty.json``)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd

from pantocli.errors import StudyError
from pantocli.io.figures import save_figure  # (the figures' module is imported where they are drawn: matplotlib only then)
from pantocli.io.study_io import need_file, write_table
from pantocli.io.writers import write_json
from pantocli.steps.entry import StepType
from pantocli.steps.evaluate import evaluator_for
from pantocli.study.outcomes import UncertaintyOutcome
from pantocli.study.preflight import check_point, response_speeds
from pantocli.study.responses import speeds_of
from pantocli.study.schema import UncertaintyStep
from pantocli.study.text import table as text_table
from pantocli.study.uncertainty import draw, en50119_risk, line_overrides, line_seeds, summarise


def design_center(ctx, step) -> tuple[str, dict[str, float]]:
    """The design's label and its values: the toleranced factors and those the design sets (the rest
    of the config stays at the base values). Two factors on one config path cannot both be given."""

    levels = ctx.study.levels
    cfg = ctx.study.config
    d = step.design
    if d.original:
        label, given = "original", {}
    elif d.set:
        label, given = "given values", dict(d.set)
    elif d.from_optimum:
        label, given = f"optimum of {d.from_optimum}", dict(ctx.outcome(d.from_optimum).optimum["x"])
    else:
        front = ctx.outcome(d.from_pareto).pareto
        if front.empty:
            raise StudyError(f"{ctx.out / d.from_pareto}: the Pareto front is empty (no feasible design): nothing "
                             "to pick")
        if d.pick.startswith("min:"):
            col = d.pick[4:]
            if col not in front.columns:
                raise StudyError(f"{ctx.study.path}: steps ({step.folder}).design.pick: {col!r} is not an objective "
                                 f"of '{d.from_pareto}' (columns: {', '.join(front.columns)})")
            row = front.loc[front[col].idxmin()]
        else:
            k = int(d.pick)
            if not 0 <= k < len(front):
                raise StudyError(f"{ctx.study.path}: steps ({step.folder}).design.pick: row {k} of a front of "
                                 f"{len(front)}")
            row = front.iloc[k]
        label = f"Pareto point {d.pick} of {d.from_pareto}"
        given = {n: float(row[n]) for n in ctx.outcome(d.from_pareto).info["factors"]}
    names = list(dict.fromkeys([*given, *(t.factor for t in step.tolerances)]))
    by_path: dict[str, str] = {}
    for n in names:
        p = cfg.factor(n).path
        if p in by_path:
            raise StudyError(f"{ctx.study.path}: steps ({step.folder}): factors '{by_path[p]}' and '{n}' both set {p}")
        by_path[p] = n
    return label, {n: float(given.get(n, levels[n][1])) for n in names}


def run(ctx, step, evaluate=None) -> UncertaintyOutcome:
    cfg = ctx.study.config
    folder = ctx.folder(step)
    label, center = design_center(ctx, step)
    names = list(center)
    responses = ctx.responses(step.responses)
    X = draw(center, step.tolerances, step.samples, step.method, cfg.seed)
    ev = evaluate or evaluator_for(ctx, step, names, responses, prefix=step.folder)
    label_ = f"{step.folder}: {len(X)} samples"
    if step.line is not None:       # a different line per sample (the simulator: checked by the schema)
        X["line_seed"] = line_seeds(cfg.seed, len(X))
        res = ev(X[names].to_numpy(), label=label_, extra=[line_overrides(step.line, int(s)) for s in X["line_seed"]],
                 meta=[{"line_seed": int(s)} for s in X["line_seed"]])
    else:
        res = ev(X[names].to_numpy(), label=label_)
    samples = X.copy()
    for out, v in res.values.items():
        samples[out] = v
    samples["status"] = np.where(res.ok, "ok", "failed")
    table = summarise(res.values, res.ok)
    risk = en50119_risk(res.rows, speeds_of(responses))
    info = {"kind": "uncertainty", "design": label, "center": center, "samples": step.samples, "method": step.method,
            "seed": cfg.seed, "tolerances": [t.model_dump() for t in step.tolerances],
            "line": step.line.model_dump() if step.line is not None else None, "objective": ev.kind,
            "failed": int((~res.ok).sum()), "en50119": risk}
    out = UncertaintyOutcome(folder=folder, samples=samples, table=table, info=info)
    return out


def plots(outcome: UncertaintyOutcome, folder: Path) -> list[Path]:
    from pantocli.plot.figures import uncertainty_figure
    return save_figure(uncertainty_figure(outcome), folder / "histograms")


def report(r, outcome: UncertaintyOutcome, context: dict) -> None:
    from pantocli.plot.figures import uncertainty_figure
    i = outcome.info
    tol = ", ".join(f"{t['factor']} " + (f"normal sd {t['normal']['sd_percent']:g} %" if t.get("normal")
                                         else f"uniform +/- {t['uniform']['percent']:g} %") for t in i["tolerances"])
    line = i.get("line")
    if line:
        parts = ([f"dropper lengths sd {line['dropper_length_sd_mm']:g} mm"] if line.get("dropper_length_sd_mm") else [])
        if line.get("waviness"):
            w = line["waviness"]
            parts.append(f"waviness {w['rms_mm']:g} mm rms over {w['wavelength_min_m']:g} - {w['wavelength_max_m']:g} m")
        tol = ", ".join([*parts, tol]) if tol else ", ".join(parts)
        tol += " (a different line per sample)"
    r.para(f"Uncertainty of the {i['design']}: {i['samples']} {i['method']} samples ({i['objective']}), {tol}; "
           f"{i['failed']} failed.")
    r.table(outcome.table, "spread of each response")
    if i["en50119"]:
        r.table(pd.DataFrame(i["en50119"]), "probability of failing each EN 50119 check (95 % Wilson interval)")
    r.figure(lambda: uncertainty_figure(outcome), f"{outcome.folder.name}_histograms", "histograms of the responses",
             outcome.folder / "histograms.png")


def summary(outcome: UncertaintyOutcome) -> list[str]:
    i = outcome.info
    return [f"{i['samples']} samples around the {i['design']} ({i['failed']} failed)",
            text_table(outcome.table, ["response", "mean", "std", "p5", "p50", "p95"]),
            *(f"  P({r['check']} at {r['speed_km_h']:g} km/h) = {r['probability']:.3f} "
              f"[{r['ci_low']:.3f}, {r['ci_high']:.3f}]" for r in i["en50119"])]


def write(outcome: UncertaintyOutcome, folder: Path) -> None:
    write_table(folder / "samples.csv", outcome.samples)
    write_table(folder / "uncertainty.csv", outcome.table)
    write_json(folder / "uncertainty.json", outcome.info)


def read(folder: Path) -> UncertaintyOutcome:
    return UncertaintyOutcome(folder=folder, samples=pd.read_csv(need_file(folder / "samples.csv")),
                              table=pd.read_csv(need_file(folder / "uncertainty.csv")),
                              info=json.loads(need_file(folder / "uncertainty.json").read_text()))


def preflight(study, step: UncertaintyStep, where: str, known: dict) -> list[str]:
    """Line tolerances need one catenary; a given design is a valid model."""
    problems = []
    sections = getattr(study.base.catenary, "sections", None)
    if step.line is not None and sections is not None:
        problems.append(f"{where}.line: line tolerances draw one catenary's irregularity; the base config's "
                        f"catenary is a line of tension sections ({', '.join(s.name for s in sections)}), "
                        "which this step does not scatter yet: give tolerances of factors, or run it on one "
                        "section's run file")
    if step.objective == "simulator" and step.design.set is not None:
        point = {study.config.factor(n).path: v for n, v in step.design.set.items()}
        err = check_point(study, point, response_speeds(study, step.responses))
        if err:
            problems.append(f"{where}.design.set: not a valid model: {err}")
    return problems


STEP = StepType(schema=UncertaintyStep, write=write, run=run, read=read, plots=plots, report=report, marker="uncertainty.csv",
                summary=summary,
                preflight=preflight)
