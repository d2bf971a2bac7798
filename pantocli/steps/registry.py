"""The step types: the one list of what the study runner knows of each ``type:`` of step.

Each module of :mod:`pantocli.steps` defines one :class:`~pantocli.steps.entry.StepType` as its
``STEP``; this list holds them. :func:`register` adds a type (its schema becomes a ``type:`` that
study files may name): a new step type is one module and one call, nothing else to change.
:func:`run_step` runs a step through its type: the manifest begun, ``run``, the outcome's
``write``, the manifest ended.
"""

from __future__ import annotations

from typing import Any

from pantocli.errors import ConfigError
from pantocli.io.study_io import now_iso, write_manifest
from pantocli.steps import (
    calibrate,
    ccd,
    fit_rsm,
    morris,
    nsga2,
    optimise_de,
    plackett_burman,
    sobol,
    sweep,
    uncertainty,
)
from pantocli.steps.context import StudyContext
from pantocli.steps.entry import StepType
from pantocli.study.schema import register_step_schema, unregister_step_schema

_REGISTRY: dict[str, StepType] = {}


def register(entry: StepType) -> StepType:
    """Add (or replace) a step type: study files may name its ``type:`` from then on, and it runs,
    writes, reads, plots and reports through ``entry``."""
    register_step_schema(entry.schema)
    _REGISTRY[entry.type] = entry
    return entry


def unregister(kind: str) -> None:
    """Forget a step type (a test's, a plugin's); the built-in types cannot be removed."""
    if kind in _BUILT_IN:
        raise ValueError(f"step type {kind!r} is built in")
    _REGISTRY.pop(kind, None)
    unregister_step_schema(kind)


for _module in (plackett_burman, ccd, fit_rsm, optimise_de, sweep, morris, sobol, nsga2, uncertainty, calibrate):
    register(_module.STEP)
_BUILT_IN = frozenset(_REGISTRY)


def step_type(kind: str) -> StepType:
    try:
        return _REGISTRY[kind]
    except KeyError:
        raise ConfigError(f"step type {kind!r}: not registered (known: {', '.join(_REGISTRY)})") from None


def all_types() -> dict[str, StepType]:
    return dict(_REGISTRY)


def run_step(ctx: StudyContext, step, **options: Any) -> Any:
    """Run one step through its registered type and write its outcome into its folder (the manifest
    says when it began and ended); the outcome is kept in the study's state, where later steps
    read it (``ctx.outcome``). ``options``: passed to the type's ``run`` (``panto optimise-de --rsm``)."""
    if ctx.types is None:
        ctx.types = step_type
    entry = step_type(step.type)
    folder = ctx.folder(step)
    jobs = ctx.runner.n_jobs if entry.simulates else 1
    study = ctx.study
    started = now_iso()
    write_manifest(folder, study, step.folder, study.config.seed, jobs, started, None)
    out = entry.run(ctx, step, **options)
    entry.write(out, folder)
    write_manifest(folder, study, step.folder, study.config.seed, jobs, started, now_iso())
    ctx.state[step.folder] = out
    return out
