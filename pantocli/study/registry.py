"""Step types: what the study runner knows of each ``type:`` of step.

A step type is one registry entry: its schema (in :mod:`pantocli.study.schema`), the function that
runs it and returns its typed outcome, the reader that gets the outcome back from its folder
(``--resume``, the single-step commands, ``panto plot`` and ``panto report``), its plots (drawn
from the outcome) and its report section. A new step is one module with its entry, plus its schema.
The design-of-experiments steps of the seed paper (screening, CCD, surface, DE, sweep) write and
plot through their own folder files (:mod:`pantocli.study.steps`, :mod:`pantocli.plot.folder`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any


@dataclass(frozen=True)
class StepType:
    type: str
    run: Callable[[Any, Any], Any]                          # (StudyContext, step) -> outcome
    read: Callable[[Path], Any] | None = None               # step folder -> outcome
    plots: Callable[[Any, Path], list[Path]] | None = None  # (outcome, folder) -> figure files
    report: Callable[[Any, Any, dict[str, Any]], None] | None = None   # (Report, outcome, study context)
    marker: str | None = None                                # a file only this step's folder holds


_REGISTRY: dict[str, StepType] = {}
_LOADED = False


def register(entry: StepType) -> StepType:
    _REGISTRY[entry.type] = entry
    return entry


def _load() -> None:
    global _LOADED
    if _LOADED:
        return
    _LOADED = True
    from pantocli.study import calibrate, morris, nsga2, sobol, steps, uncertainty  # noqa: F401  (they register)

    for kind, fn in (("plackett-burman", steps.plackett_burman_step), ("ccd", steps.ccd_step),
                     ("fit-rsm", steps.fit_rsm_step), ("optimise-de", steps.optimise_step),
                     ("sweep", steps.sweep_step)):
        readers = {"optimise-de": steps.read_optimum, "fit-rsm": steps.read_fit}
        _REGISTRY.setdefault(kind, StepType(type=kind, run=fn, read=readers.get(kind)))


def step_type(kind: str) -> StepType:
    _load()
    return _REGISTRY[kind]


def all_types() -> dict[str, StepType]:
    _load()
    return dict(_REGISTRY)
