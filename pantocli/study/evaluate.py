"""What a step evaluates its points with: the FE model, a fitted surface, or a function (tests).

A step gets an :class:`Evaluate` and calls it with a table of points (physical values of its
factors, one row per point); it never calls the simulator itself. So a sensitivity analysis runs
the same code on the FE model, on a response surface, or on the Ishigami function of a test.

- :class:`SimulatorEvaluate`: the points become runs of the study's runner (batched, in parallel),
  recorded in the step's ``runs.csv``; a point already recorded there (same input hash) is not run
  again, so a killed step resumes where it was (DE, NSGA-II: the same seed asks for the same
  points).
- :class:`SurfaceEvaluate`: the fitted quadratic surfaces of a ``fit-rsm`` step.
- :class:`FunctionEvaluate`: any function of the points.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from pantocli.errors import ConfigError


@dataclass
class Evaluation:
    """Values at n points: one array (n,) per output (NaN where a point failed)."""

    values: dict[str, NDArray[np.float64]]
    ok: NDArray[np.bool_]
    messages: list[str]
    rows: list[dict[str, Any]] | None = None   # the runs' rows (simulator): every statistic, EN verdicts

    def failed(self) -> list[tuple[int, str]]:
        return [(i, m) for i, (good, m) in enumerate(zip(self.ok, self.messages, strict=True)) if not good]


class Evaluate:
    """Interface: ``evaluate(X, label) -> Evaluation`` for points X of shape (n, len(factors))."""

    factors: list[str]
    outputs: list[str]
    kind: str = "function"

    def __call__(self, X: NDArray[np.float64], label: str = "points") -> Evaluation:
        raise NotImplementedError


@dataclass
class FunctionEvaluate(Evaluate):
    """``fn(X) -> {output: values}`` on points X (n, k); every point counts as ok unless NaN."""

    fn: Callable[[NDArray[np.float64]], dict[str, NDArray[np.float64]]]
    factors: list[str]
    outputs: list[str]
    kind: str = "function"
    calls: int = 0

    def __call__(self, X, label="points"):
        X = np.atleast_2d(np.asarray(X, dtype=float))
        self.calls += len(X)
        vals = {k: np.asarray(v, dtype=float).reshape(len(X)) for k, v in self.fn(X).items()}
        ok = np.all([np.isfinite(v) for v in vals.values()], axis=0) if vals else np.ones(len(X), bool)
        return Evaluation(values=vals, ok=ok, messages=["" if g else "not finite" for g in ok])


@dataclass
class SurfaceEvaluate(Evaluate):
    """Predictions of fitted response surfaces (their factors must be among the step's)."""

    surfaces: dict[str, Any]        # output -> pantocli.study.rsm.ResponseSurface
    factors: list[str]
    kind: str = "surface"

    def __post_init__(self):
        self.outputs = list(self.surfaces)
        for name, s in self.surfaces.items():
            missing = [f for f in s.factors if f not in self.factors]
            if missing:
                raise ConfigError(f"the surface of {name} needs factor {missing[0]!r}, which the step does not vary")

    def __call__(self, X, label="points"):
        X = np.atleast_2d(np.asarray(X, dtype=float))
        vals = {}
        for name, s in self.surfaces.items():
            cols = [self.factors.index(f) for f in s.factors]
            vals[name] = np.asarray(s.predict(X[:, cols]), dtype=float)
        ok = np.ones(len(X), dtype=bool)
        return Evaluation(values=vals, ok=ok, messages=[""] * len(X))


@dataclass
class SimulatorEvaluate(Evaluate):
    """FE runs through the study's runner, recorded in ``table`` (a RunsTable), resumable by hash."""

    ctx: Any                        # pantocli.study.steps.StudyContext
    table: Any                      # pantocli.io.study_io.RunsTable
    factors: list[str]
    responses: list[Any]            # pantocli.study.schema.Response
    prefix: str
    fixed: dict[str, float] = field(default_factory=dict)   # config path -> value held for every point
    kind: str = "simulator"
    counter: int = 0

    def __post_init__(self):
        from pantocli.study.responses import outputs_of

        # run ids follow the order of evaluation; recorded rows are matched by input hash
        self.outputs = outputs_of(self.responses)

    def specs(self, X, extra: list[dict[str, Any]] | None = None, meta: list[dict[str, Any]] | None = None):
        """One run per row of X; ``extra`` and ``meta`` (optional): more overrides per row (a sample's
        line) and more columns for its row (the line's seed)."""
        from pantocli.study.responses import speeds_of, windows_of
        from pantocli.study.runner import RunSpec

        cfg = self.ctx.study.config
        out = []
        for k, x in enumerate(np.atleast_2d(X)):
            self.counter += 1
            vals = {n: float(v) for n, v in zip(self.factors, x, strict=True)}
            overrides = {**self.fixed, **{cfg.factor(n).path: v for n, v in vals.items()}, **(extra[k] if extra else {})}
            out.append(RunSpec(run_id=f"{self.prefix}-{self.counter:05d}", base=self.ctx.base_dict,
                               overrides=overrides, speeds_km_h=speeds_of(self.responses), solver=cfg.solver,
                               meta={**vals, **(meta[k] if meta else {})}, windows_m=windows_of(self.responses)))
        return out

    def __call__(self, X, label="points", extra=None, meta=None):
        from pantocli.study.responses import add_responses

        specs = self.specs(X, extra, meta)
        for s in specs:
            self.table.order.setdefault(s.run_id, len(self.table.order))
        known = {str(r["input_hash"]): r for r in self.table.rows.values()}
        todo = [s for s in specs if s.input_hash not in known]
        if self.ctx.resume and len(todo) < len(specs):
            self.ctx.log(f"{label}: {len(specs) - len(todo)} of {len(specs)} runs already recorded")
        self.ctx.runner.run(todo, on_result=lambda rows: self.table.add([add_responses(r, self.responses)
                                                                        for r in rows]), label=label)
        by_hash = {str(r["input_hash"]): r for r in self.table.rows.values()}
        rows = [dict(by_hash[s.input_hash]) for s in specs]
        for r in rows:
            add_responses(r, self.responses)
        ok = np.array([r["status"] == "ok" for r in rows])
        vals = {o: np.array([float(r.get(o, np.nan)) if ok[i] else np.nan for i, r in enumerate(rows)])
                for o in self.outputs}
        self.ctx.failures += int((~ok).sum())
        return Evaluation(values=vals, ok=ok, messages=[str(r.get("message", "")) for r in rows], rows=rows)


def evaluator_for(ctx, step, factors: list[str], responses: list[Any], prefix: str,
                  fixed: dict[str, float] | None = None) -> Evaluate:
    """The Evaluate a global step uses: its ``objective`` (simulator, or the surfaces of a fit-rsm
    step) over ``factors``; FE runs are recorded in the step folder's runs.csv."""
    from pantocli.io.study_io import RunsTable
    from pantocli.study.responses import outputs_of

    if step.objective == "surface":
        fit = ctx.outcome(step.surface)
        wanted = outputs_of(responses)
        missing = [o for o in wanted if o not in fit.surfaces]
        if missing:
            raise ConfigError(f"{ctx.study.path}: steps ({step.folder}).surface: step '{step.surface}' has no surface "
                              f"for {missing[0]!r} (fitted: {', '.join(fit.surfaces)})")
        return SurfaceEvaluate(surfaces={o: fit.surfaces[o] for o in wanted}, factors=factors)
    table = RunsTable(ctx.folder(step) / "runs.csv", None, ctx.resume)
    return SimulatorEvaluate(ctx=ctx, table=table, factors=factors, responses=responses, prefix=prefix,
                             fixed=dict(fixed or {}))
