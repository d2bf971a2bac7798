"""What a step evaluates its points with: the FE model, a fitted surface, or a function (tests).

A step gets an :class:`Evaluate` and calls it with a table of points (physical values of its
factors, one row per point); it never calls the simulator itself. So a sensitivity analysis runs
the same code on the FE model, on a response surface, or on the Ishigami function of a test.

- :class:`pantocli.steps.evaluate.SimulatorEvaluate`: the points become runs of the study's runner
  (batched, in parallel), recorded in the step's ``runs.csv``; a point already recorded there
  (same input hash) is not run again, so a killed step resumes where it was (DE, NSGA-II: the
  same seed asks for the same points).
- :class:`SurfaceEvaluate`: the fitted quadratic surfaces of a ``fit-rsm`` step.
- :class:`FunctionEvaluate`: any function of the points.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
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
