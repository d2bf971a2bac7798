"""A study's run context and the runs of its steps.

:class:`StudyContext` is what a step's ``run`` gets besides its schema: the loaded study, its
output folder, the runner, ``--resume``, the log, the count of failed runs, and the outcomes of
earlier steps (``ctx.outcome(name)``: in memory when this run made it, else read back from its
folder through its type's reader). :func:`record_runs` is the one way a step drives runs:
through the runner, each batch's rows streaming into a ``runs.csv``, those already recorded there
(``--resume``) skipped; :func:`run_specs` is a step's own table of runs on top of it.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from pantocli.errors import StudyError
from pantocli.io.study_io import RunsTable
from pantocli.study.load import Study
from pantocli.study.points import PointRuns
from pantocli.study.responses import add_responses
from pantocli.study.runner import Runner, RunSpec
from pantocli.study.schema import Response


@dataclass
class StudyContext:
    study: Study
    out: Path
    runner: Runner
    resume: bool = False
    log: Callable[[str], None] = field(default=lambda s: None)
    failures: int = 0
    state: dict[str, Any] = field(default_factory=dict)   # step name -> its outcome, in memory
    types: Callable[[str], Any] | None = None             # the step registry's lookup (pantocli.steps.registry)

    def outcome(self, name: str) -> Any:
        """The outcome of an earlier step: in memory when this run made it, else read from its folder
        (a resumed or single-step run) through the step type's reader."""
        if name not in self.state:
            step = next(s for s in self.study.config.steps if s.folder == name)
            if self.types is None:
                raise StudyError(f"{self.out / name}: no step registry to read step '{name}' with (run steps through "
                                 "pantocli.steps.registry.run_step)")
            self.state[name] = self.types(step.type).read(self.out / name)
        return self.state[name]

    @property
    def base_dict(self) -> dict[str, Any]:
        return self.study.base.model_dump(mode="json")

    def folder(self, step) -> Path:
        return self.out / step.folder

    def responses(self, names: list[str] | None) -> list[Response]:
        """The study's responses of these names (default: all)."""
        cfg = self.study.config
        return [cfg.response(n) for n in names] if names else list(cfg.responses)

    def factor_table(self, names: list[str]) -> tuple[np.ndarray, np.ndarray, list[dict[str, Any]]]:
        """The low and high levels of these factors, and their rows for design.json."""
        lv = self.study.levels
        lo = np.array([lv[n][0] for n in names])
        hi = np.array([lv[n][2] for n in names])
        info = [{"name": n, "path": self.study.config.factor(n).path, "low": lv[n][0], "base": lv[n][1],
                 "high": lv[n][2]} for n in names]
        return lo, hi, info

    def step_factors(self, step) -> tuple[list[str], np.ndarray, np.ndarray]:
        """The factors a step varies (default: all) and their low and high levels."""
        names = step.factors or [f.name for f in self.study.config.factors]
        lo, hi, _ = self.factor_table(names)
        return names, lo, hi

    def point_runs(self, names: list[str], responses: list[Response], fixed: dict[str, float] | None = None) \
            -> PointRuns:
        """How points over the factors ``names`` become this study's runs, for ``responses``."""
        return PointRuns.of(self.study, names, responses, fixed)


def record_runs(runner: Runner, table: RunsTable, specs: list[RunSpec], responses: list[Response], label: str,
                log: Callable[[str], None] | None = None) -> tuple[list[RunSpec], dict[str, dict[str, Any]]]:
    """The one way a step drives its runs: the specs not yet recorded in ``table`` (by input hash:
    ``--resume``, or DE asking again for a point) go through the runner, each batch's rows (with
    the responses) streaming into the table; rows keep the order the specs were asked in, whichever
    worker ends first. Returns the specs run and every recorded row by input hash. ``log``: told how
    many were recorded already, when some were."""
    for s in specs:
        table.order.setdefault(s.run_id, len(table.order))
    known = table.known_hashes()
    todo = [s for s in specs if s.input_hash not in known]
    if log is not None and len(todo) < len(specs):
        log(f"{label}: {len(specs) - len(todo)} of {len(specs)} runs already recorded, {len(todo)} to run")
    runner.run(todo, on_result=lambda rows: table.add([add_responses(r, responses) for r in rows]), label=label)
    return todo, {str(r["input_hash"]): r for r in table.rows.values()}


def run_specs(ctx: StudyContext, folder: Path, specs: list[RunSpec], responses: list[Response],
              label: str) -> pd.DataFrame:
    """A step's own table of runs (``runs.csv``, in the specs' order): those not yet recorded (with
    --resume) are run; rows recorded with other inputs are dropped and run again; a failed run is
    counted in the study's failures and logged."""
    table = RunsTable(folder / "runs.csv", [s.run_id for s in specs], ctx.resume)
    wanted = {s.input_hash for s in specs}
    for rid in [r for r, row in table.rows.items() if row["input_hash"] not in wanted]:
        table.rows.pop(rid)          # recorded with other inputs: rerun
    record_runs(ctx.runner, table, specs, responses, label, ctx.log if ctx.resume else None)
    table.write()
    df = table.frame()
    failed = df[df["status"] != "ok"] if len(df) else df
    ctx.failures += len(failed)
    for _, r in failed.iterrows():
        ctx.log(f"{label}: run {r['run_id']} failed: {r['message']}")
    return df
