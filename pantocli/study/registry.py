"""Step types: the one list of what the study runner knows of each ``type:`` of step.

A step type is one entry (:class:`pantocli.study.entry.StepType`): its schema (in
:mod:`pantocli.study.schema`), the function that runs it and returns its typed outcome, the reader
that gets the outcome back from its folder (``--resume``, the single-step commands, ``panto plot``
and ``panto report``), its plots (drawn from the outcome) and its report section. Each global step
module defines its ``STEP``; the design-of-experiments steps of the seed paper (screening, CCD,
surface, DE, sweep) are in :mod:`pantocli.study.steps`. This module sits above them all and
imports them; they import it not (a step reads an earlier one through ``ctx.outcome``, which asks
the registry the study context was given).
"""

from __future__ import annotations

from typing import Any

from pantocli.study import calibrate, morris, nsga2, sobol, steps, uncertainty
from pantocli.study.entry import StepType

_REGISTRY: dict[str, StepType] = {m.STEP.type: m.STEP for m in (calibrate, morris, nsga2, sobol, uncertainty)}
_REGISTRY.update({
    "plackett-burman": StepType(type="plackett-burman", run=steps.plackett_burman_step,
                                summary=steps.plackett_burman_summary),
    "ccd": StepType(type="ccd", run=steps.ccd_step, summary=steps.ccd_summary),
    "fit-rsm": StepType(type="fit-rsm", run=steps.fit_rsm_step, read=steps.read_fit, summary=steps.fit_summary),
    "optimise-de": StepType(type="optimise-de", run=steps.optimise_step, read=steps.read_optimum,
                            summary=steps.optimum_summary),
    "sweep": StepType(type="sweep", run=steps.sweep_step, summary=steps.sweep_summary),
})


def register(entry: StepType) -> StepType:
    """Add (or replace) a step type: its ``type:`` runs through ``entry`` from then on."""
    _REGISTRY[entry.type] = entry
    return entry


def step_type(kind: str) -> StepType:
    return _REGISTRY[kind]


def all_types() -> dict[str, StepType]:
    return dict(_REGISTRY)


def run_step(ctx: steps.StudyContext, step) -> Any:
    """Run one step through its registered type; its outcome is kept in the study's state (and
    earlier steps' outcomes are read through this registry)."""
    if ctx.types is None:
        ctx.types = step_type
    out = step_type(step.type).run(ctx, step)
    ctx.state[step.folder] = out
    return out
