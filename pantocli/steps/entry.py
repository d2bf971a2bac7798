"""What the study runner knows of one ``type:`` of step: the step contract.

A step type is one :class:`StepType`: its schema (a :class:`~pantocli.study.schema.StepSchema`
subclass: the ``type:`` literal, its fields, what of the study it refers to, its smoke form),
``run(ctx, step) -> outcome`` (a frozen object; the runs it makes stream into the folder's
``runs.csv``, so that ``--resume`` finds them), and the outcome's ``write`` (its tables and files),
``read`` (the outcome back from its folder: ``--resume``, later steps, ``panto plot`` and ``panto
report``), ``plots``, ``report`` section and console ``summary``; ``preflight``: what can be
checked before anything runs (:func:`pantocli.study.preflight.preflight` calls it). ``marker``: a
file that this type's folders hold (how ``panto plot`` knows a step folder's type; for a type
that draws plots, one that only its folders hold). ``plots_read``: the types of step whose
folders beside this one its plots read (a study draws its plots after those steps).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pantocli.study.schema import StepSchema, step_tag


@dataclass(frozen=True)
class StepType:
    schema: type[StepSchema]
    run: Callable[[Any, Any], Any]                           # (StudyContext, step) -> outcome
    write: Callable[[Any, Path], None]                       # (outcome, folder): its files
    read: Callable[[Path], Any]                              # step folder -> outcome
    summary: Callable[[Any], list[str]]                      # outcome -> the lines the console prints
    marker: str                                              # a file only this type's folders hold
    plots: Callable[[Any, Path], list[Path]] | None = None   # (outcome, folder) -> figure files
    report: Callable[[Any, Any, dict[str, Any]], None] | None = None   # (Report, outcome, report context)
    preflight: Callable[[Any, Any, str, dict[str, Any]], list[str]] | None = None   # (study, step, where, known)
    simulates: bool = True                                   # runs the FE model (its manifest names the jobs)
    # the step types whose folders beside this one its plots read (fit-rsm marks an optimise-de
    # step's optimum): a study draws this step's plots only once its steps of those types are done
    plots_read: tuple[str, ...] = ()

    @property
    def type(self) -> str:
        return step_tag(self.schema)
