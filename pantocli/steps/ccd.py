"""The ``ccd`` step: a central composite design and its runs (``design.csv``, ``design.json``,
``runs.csv``), for a fit-rsm step to fit."""

from __future__ import annotations

from pathlib import Path

from pantocli.errors import ConfigError
from pantocli.steps.context import StudyContext
from pantocli.steps.design_runs import read_design, report_design, run_design, write_design
from pantocli.steps.entry import StepType
from pantocli.study import designs
from pantocli.study.outcomes import DesignOutcome
from pantocli.study.preflight import design_points_valid
from pantocli.study.schema import CCDStep


def run(ctx: StudyContext, step: CCDStep) -> DesignOutcome:
    names = step.factors or [f.name for f in ctx.study.config.factors]
    coded, info = designs.central_composite(len(names), step.alpha, step.variant, step.center_points)
    return run_design(ctx, step, "ccd", coded, names,
                      {"alpha": info.alpha, "alpha_rule": info.alpha_rule, "variant": info.variant,
                       "n_factorial": info.n_factorial, "n_star": info.n_star, "n_center": info.n_center})


def read(folder: Path) -> DesignOutcome:
    out = read_design(folder)
    if out.info.get("kind") != "ccd":
        raise ConfigError(f"{folder / 'design.json'}: not a central composite design (kind {out.info.get('kind')!r})")
    return out


def report(r, outcome: DesignOutcome, context: dict) -> None:
    design = outcome.info
    r.para(f"Central composite design: {design['n_factorial']} factorial + {design['n_star']} star + "
           f"{design['n_center']} centre runs, alpha = {design['alpha']:.4f} ({design['alpha_rule']}, "
           f"{design['variant']}).")
    report_design(r, outcome)


def summary(outcome: DesignOutcome) -> list[str]:
    i = outcome.info
    return [f"{len(outcome.runs)} runs: {i['n_factorial']} factorial + {i['n_star']} star + {i['n_center']} centre; "
            f"alpha = {i['alpha']:.4f} ({i['alpha_rule']}, {i['variant']})"]


def preflight(study, step: CCDStep, where: str, known: dict) -> list[str]:
    """The design can be built, and each of its points is a valid model."""
    names = step.factors or [f.name for f in study.config.factors]
    try:
        coded, _ = designs.central_composite(len(names), step.alpha, step.variant, step.center_points)
    except ValueError as exc:
        return [f"{where}: {exc}"]
    known.setdefault("n_runs", {})[step.folder] = len(coded)
    return design_points_valid(study, step, names, coded, where)


STEP = StepType(schema=CCDStep, run=run, write=write_design, read=read, summary=summary, marker="design.json",
                report=report,
                preflight=preflight)
