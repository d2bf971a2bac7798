"""Evaluations on the FE model, recorded in a step's ``runs.csv``: a global step's points
(:class:`SimulatorEvaluate`) and DE's generations (:class:`SimulatorMap`)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from pantocli.errors import ConfigError, StudyError
from pantocli.io.study_io import RunsTable
from pantocli.steps.context import StudyContext, record_runs
from pantocli.study.evaluate import Evaluate, Evaluation, SurfaceEvaluate
from pantocli.study.optimise import DESettings, minimise
from pantocli.study.points import PointRuns
from pantocli.study.responses import add_responses, outputs_of
from pantocli.study.runner import Runner
from pantocli.study.schema import Response


@dataclass
class SimulatorEvaluate(Evaluate):
    """FE runs through the study's runner, recorded in ``table``, resumable by input hash."""

    ctx: StudyContext
    table: RunsTable
    points: PointRuns
    responses: list[Response]
    prefix: str
    kind: str = "simulator"
    counter: int = 0
    factors: list[str] = field(init=False)
    outputs: list[str] = field(init=False)

    def __post_init__(self):
        # run ids follow the order of evaluation; recorded rows are matched by input hash
        self.factors = self.points.names
        self.outputs = outputs_of(self.responses)

    def specs(self, X, extra: list[dict[str, Any]] | None = None, meta: list[dict[str, Any]] | None = None):
        """One run per row of X; ``extra`` and ``meta`` (optional): more overrides per row (a sample's
        line) and more columns for its row (the line's seed)."""
        out = []
        for k, x in enumerate(np.atleast_2d(X)):
            self.counter += 1
            vals = self.points.values(x)
            out.append(self.points.spec(f"{self.prefix}-{self.counter:05d}", vals, {**vals, **(meta[k] if meta else {})},
                                        extra[k] if extra else None))
        return out

    def __call__(self, X, label="points", extra=None, meta=None):
        specs = self.specs(X, extra, meta)
        _, by_hash = record_runs(self.ctx.runner, self.table, specs, self.responses, label,
                                 self.ctx.log if self.ctx.resume else None)
        rows = [dict(by_hash[s.input_hash]) for s in specs]
        for r in rows:
            add_responses(r, self.responses)
        ok = np.array([r["status"] == "ok" for r in rows])
        vals = {o: np.array([float(r.get(o, np.nan)) if ok[i] else np.nan for i, r in enumerate(rows)])
                for o in self.outputs}
        self.ctx.failures += int((~ok).sum())
        return Evaluation(values=vals, ok=ok, messages=[str(r.get("message", "")) for r in rows], rows=rows)


def evaluator_for(ctx: StudyContext, step, factors: list[str], responses: list[Response], prefix: str,
                  fixed: dict[str, float] | None = None) -> Evaluate:
    """The Evaluate a global step uses: its ``objective`` (simulator, or the surfaces of a fit-rsm
    step) over ``factors``; FE runs are recorded in the step folder's runs.csv."""
    if step.objective == "surface":
        fit = ctx.outcome(step.surface)
        wanted = outputs_of(responses)
        missing = [o for o in wanted if o not in fit.surfaces]
        if missing:
            raise ConfigError(f"{ctx.study.path}: steps ({step.folder}).surface: step '{step.surface}' has no surface "
                              f"for {missing[0]!r} (fitted: {', '.join(fit.surfaces)})")
        return SurfaceEvaluate(surfaces={o: fit.surfaces[o] for o in wanted}, factors=factors)
    table = RunsTable(ctx.folder(step) / "runs.csv", None, ctx.resume)
    return SimulatorEvaluate(ctx=ctx, table=table, points=ctx.point_runs(factors, responses, fixed),
                             responses=responses, prefix=prefix)


@dataclass
class SimulatorMap:
    """``workers=`` for scipy: a generation's trial vectors run through the study runner, each row
    recorded in runs.csv; energies are the objective of each row (what ``func(x)`` would give)."""

    objective: Any            # SimulatorObjective or Misfit: .spec(x, run_id), .from_row(row), .responses
    runner: Runner
    table: RunsTable
    counter: int = 0
    failed: int = 0         # trial vectors whose run failed (each counts in the study's failures)

    def __call__(self, func, xs) -> list[float]:
        specs = []
        for x in xs:
            self.counter += 1
            specs.append(self.objective.spec(np.asarray(x), f"de-{self.counter:05d}"))
        # with --resume, rows recorded by an earlier (killed) run with the same inputs are reused:
        # the same seed asks for the same trial vectors in the same order
        _, by_hash = record_runs(self.runner, self.table, specs, list(self.objective.responses), "de generation")
        self.failed += sum(by_hash[s.input_hash].get("status") != "ok" for s in specs)
        return [self.objective.from_row(dict(by_hash[s.input_hash])) for s in specs]


def minimise_on_simulator(ctx: StudyContext, objective, bounds, settings: DESettings, table: RunsTable, step,
                          what: str):
    """DE with every generation's trial vectors run through the study's runner (``SimulatorMap``);
    failed trials count as failed runs of the study, and a search whose every trial failed is an
    error (``what`` says what it leaves unwritten)."""
    trials = SimulatorMap(objective, ctx.runner, table)
    res = minimise(objective, bounds, settings, workers=trials)
    ctx.failures += trials.failed       # a failed trial is inf to DE, and a failed run of the study
    if not np.isfinite(res.fun):
        raise StudyError(f"{ctx.study.path}: steps ({step.folder}): every trial run failed (see status and message "
                         f"in {table.path}): {what}")
    return res
