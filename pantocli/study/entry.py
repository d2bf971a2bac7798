"""What the study runner knows of one ``type:`` of step (a leaf: the step modules define their
entry with it, :mod:`pantocli.study.registry` collects them)."""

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
    summary: Callable[[Any], list[str]] | None = None        # outcome -> the lines the console prints
