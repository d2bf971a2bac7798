"""Differential evolution (scipy) on a fitted surface or directly on the simulator.

Strategy ``rand1bin`` by default, as in the seed paper (Storn and Price): a trial vector
x_r1 + F (x_r2 - x_r3), binomial crossover with rate CR. The population is always updated once per
generation (``updating="deferred"``), so a run with the same seed gives the same result whether its
evaluations go one by one or in parallel. Constraints on other responses enter as a penalty
proportional to the violation.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import differential_evolution

from pantocli.study.points import PointRuns
from pantocli.study.responses import add_responses
from pantocli.study.rsm import ResponseSurface
from pantocli.study.runner import RunSpec, execute
from pantocli.study.schema import Response


@dataclass(frozen=True)
class DESettings:
    strategy: str = "rand1bin"
    mutation: float | tuple[float, float] = 0.8
    recombination: float = 0.9
    popsize: int = 15
    maxiter: int = 200
    tol: float = 1e-8
    polish: bool = False
    seed: int = 12345


@dataclass(frozen=True)
class DEResult:
    x: NDArray[np.float64]
    fun: float
    nfev: int
    nit: int
    success: bool
    message: str
    history: list[tuple[int, float, list[float]]] = field(default_factory=list)
    population: NDArray[np.float64] | None = None           # the final population (NP, k)
    population_energies: NDArray[np.float64] | None = None  # their objective values


def penalised(values: dict[str, float], response: str, minimise: bool,
              constraints: list[tuple[str, float | None, float | None]], penalty: float) -> float:
    """Objective value from response values: the response (negated to maximise) plus penalties."""
    f = values[response] if minimise else -values[response]
    for name, lo, hi in constraints:
        v = values[name]
        if hi is not None and v > hi:
            f += penalty * (v - hi)
        if lo is not None and v < lo:
            f += penalty * (lo - v)
    return float(f)


@dataclass(frozen=True)
class SurfaceObjective:
    """Penalised objective on fitted surfaces (picklable)."""

    surfaces: dict[str, ResponseSurface]
    response: str
    minimise: bool = True
    constraints: tuple[tuple[str, float | None, float | None], ...] = ()
    penalty: float = 1e3

    vectorized = True   # also takes a whole population, x of shape (k, S) as scipy sends it

    def values(self, x: NDArray[np.float64]) -> dict[str, float]:
        return {k: float(s.predict(np.asarray(x))) for k, s in self.surfaces.items()}

    def __call__(self, x: NDArray[np.float64]) -> float | NDArray[np.float64]:
        x = np.asarray(x, dtype=float)
        if x.ndim == 1:
            return penalised(self.values(x), self.response, self.minimise, list(self.constraints), self.penalty)
        pts = x.T
        vals = {k: s.predict(pts) for k, s in self.surfaces.items()}
        return np.array([penalised({k: float(v[i]) for k, v in vals.items()}, self.response, self.minimise,
                                   list(self.constraints), self.penalty) for i in range(pts.shape[0])])


def minimise(objective: Callable[[NDArray[np.float64]], float], bounds: list[tuple[float, float]],
             settings: DESettings, workers: Callable | int = 1) -> DEResult:
    """Run scipy's differential evolution and record the best value of every generation."""
    for name, lo_hi in (("popsize", (4, None)), ("maxiter", (1, None))):
        v = getattr(settings, name)
        if v < lo_hi[0]:
            raise ValueError(f"{name} must be >= {lo_hi[0]} (given {v})")
    history: list[tuple[int, float, list[float]]] = []

    def callback(intermediate_result: Any) -> None:  # scipy passes an OptimizeResult to this name
        res = intermediate_result
        history.append((len(history) + 1, float(res.fun), [float(v) for v in res.x]))

    kwargs: dict[str, Any] = {}
    params = inspect.signature(differential_evolution).parameters
    kwargs["rng" if "rng" in params else "seed"] = settings.seed
    points = [0]
    func = objective
    if workers == 1 and getattr(objective, "vectorized", False):
        kwargs["vectorized"] = True     # one call per generation (same values: see ResponseSurface.predict)

        def func(x):                    # scipy then counts calls; count the points evaluated
            points[0] += 1 if np.ndim(x) == 1 else np.shape(x)[1]
            return objective(x)
    res = differential_evolution(
        func, bounds, strategy=settings.strategy, maxiter=settings.maxiter, popsize=settings.popsize,
        tol=settings.tol, mutation=settings.mutation, recombination=settings.recombination,
        callback=callback, polish=settings.polish, updating="deferred", workers=workers, init="latinhypercube",
        **kwargs,
    )
    return DEResult(x=np.asarray(res.x), fun=float(res.fun), nfev=points[0] or int(res.nfev), nit=int(res.nit),
                    success=bool(res.success), message=str(res.message), history=history,
                    population=np.asarray(res.get("population")) if "population" in res else None,
                    population_energies=np.asarray(res.get("population_energies"))
                    if "population_energies" in res else None)


@dataclass(frozen=True)
class SimulatorObjective:
    """Penalised objective straight from the simulator (picklable: carries its runs' base config)."""

    points: PointRuns
    responses: tuple[Response, ...]
    response: str
    minimise: bool
    constraints: tuple[tuple[str, float | None, float | None], ...]
    penalty: float

    def spec(self, x: NDArray[np.float64], run_id: str) -> RunSpec:
        return self.points.spec(run_id, self.points.values(x))

    def from_row(self, row: dict[str, Any]) -> float:
        if row["status"] != "ok":
            return float("inf")
        add_responses(row, list(self.responses))
        return penalised({r.name: row[r.name] for r in self.responses}, self.response, self.minimise,
                         list(self.constraints), self.penalty)

    def __call__(self, x: NDArray[np.float64]) -> float:
        return self.from_row(execute(self.spec(np.asarray(x), "de")))
