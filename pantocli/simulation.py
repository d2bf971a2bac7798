"""One simulation end to end: config -> model -> solver -> filtered force -> statistics and checks.

Pure: takes a :class:`SimulationConfig`, returns result objects; writes nothing, prints nothing.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from pantocli.config.schema import SimulationConfig
from pantocli.model.catenary import build_catenary
from pantocli.model.system import build_system
from pantocli.post.statistics import Statistics, checks, lowpass, statistics
from pantocli.solve.common import SimulationResult

SOLVERS = ("fast", "reference")


def stagger_m(config: SimulationConfig, x_m: NDArray[np.float64]) -> NDArray[np.float64]:
    """Lateral position of the contact point on the pan head [m]: the zig-zag of the contact wire,
    +stagger at even supports, -stagger at odd ones, straight between (geometry only)."""
    span = config.catenary.span_length_m
    s = config.catenary.stagger_m
    k = np.floor(np.asarray(x_m) / span)
    xi = np.asarray(x_m) / span - k
    sign = np.where(np.mod(k, 2) == 0, 1.0, -1.0)
    return sign * s * (1 - 2 * xi)


@dataclass(frozen=True)
class PantographOutcome:
    index: int
    offset_m: float
    statistics: Statistics
    checks: dict[str, object]


@dataclass(frozen=True)
class SpeedOutcome:
    """Everything computed at one speed."""

    speed_km_h: float
    result: SimulationResult
    filtered_N: NDArray[np.float64]
    pantographs: list[PantographOutcome]
    wall_time_s: float
    solve_time_s: float

    @property
    def wave_speed_m_s(self) -> float:
        return float(self.pantographs[0].checks["contact_wire_wave_speed_m_s"])


@dataclass(frozen=True)
class SimulationOutcome:
    config: SimulationConfig
    solver: str
    speeds: list[SpeedOutcome] = field(default_factory=list)
    wall_time_s: float = 0.0


def _solver(name: str):
    if name == "fast":
        from pantocli.solve.fast import simulate_fast

        return simulate_fast
    if name == "reference":
        from pantocli.solve.reference import simulate_reference

        return simulate_reference
    raise ValueError(f"unknown solver '{name}' (allowed: {', '.join(SOLVERS)})")


def simulate_speed(config: SimulationConfig, speed_km_h: float, solver: str = "fast",
                   catenary=None) -> SpeedOutcome:
    """Simulate one speed and evaluate every pantograph."""
    t0 = time.perf_counter()
    system = build_system(config, speed_km_h, catenary)
    t1 = time.perf_counter()
    res = _solver(solver)(system)
    t2 = time.perf_counter()
    run = config.run
    filtered = lowpass(res.contact_force_N, run.time_step_s, run.filter_cutoff_Hz, run.filter_order)
    pans = []
    for p, off in enumerate(config.train.pantograph_offsets_m):
        st = statistics(config, res, filtered, p)
        pans.append(PantographOutcome(index=p, offset_m=off, statistics=st, checks=checks(config, st, speed_km_h)))
    return SpeedOutcome(speed_km_h=speed_km_h, result=res, filtered_N=filtered, pantographs=pans,
                        wall_time_s=time.perf_counter() - t0, solve_time_s=t2 - t1)


def simulate(config: SimulationConfig, solver: str = "fast",
             speeds_km_h: list[float] | None = None) -> SimulationOutcome:
    """Simulate every speed of the run (or the given ones); the catenary is built once."""
    t0 = time.perf_counter()
    speeds = list(speeds_km_h) if speeds_km_h else list(config.run.speeds_km_h)
    if speeds_km_h:
        config = config.updated({"run.speeds_km_h": speeds})
    cat = build_catenary(config.catenary, config.run)
    out = [simulate_speed(config, v, solver, cat) for v in speeds]
    return SimulationOutcome(config=config, solver=solver, speeds=out, wall_time_s=time.perf_counter() - t0)
