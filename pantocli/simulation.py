"""One simulation end to end: config -> model -> solver -> filtered force -> statistics and checks.

Pure: takes a :class:`SimulationConfig`, returns result objects; writes nothing, prints nothing.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import time
from collections import OrderedDict
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from pantocli.config.schema import LineConfig, SimulationConfig
from pantocli.errors import ModelError, PantoError
from pantocli.model.catenary import build_model
from pantocli.model.system import build_system
from pantocli.post.statistics import Statistics, checks, lowpass, statistics
from pantocli.solve.common import SimulationResult

SOLVERS = ("fast", "reference")


def stagger_m(config: SimulationConfig, x_m: NDArray[np.float64]) -> NDArray[np.float64]:
    """Lateral position of the contact point on the pan head [m]: the zig-zag of the contact wire,
    +stagger at even supports, -stagger at odd ones, straight between (geometry only)."""
    cat = config.catenary
    if isinstance(cat, LineConfig):   # a line of sections: the first section's stagger over the line's supports
        s = cat.sections[0].catenary.stagger_m
    else:
        s = cat.stagger_m
    if cat.spans is None and cat.span_length_m is not None:
        span = cat.span_length_m
        k = np.floor(np.asarray(x_m) / span)
        xi = np.asarray(x_m) / span - k
    else:
        sup = np.array(cat.support_positions_m)
        k = np.clip(np.searchsorted(sup, np.asarray(x_m), side="right") - 1, 0, len(sup) - 2)
        xi = (np.asarray(x_m) - sup[k]) / np.diff(sup)[k]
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
        # deferred: numba and the compiled kernels load only for the fast solver
        from pantocli.solve.fast import simulate_fast

        return simulate_fast
    if name == "reference":
        # deferred: the reference solver loads only when it is asked for
        from pantocli.solve.reference import simulate_reference

        return simulate_reference
    raise ValueError(f"unknown solver '{name}' (allowed: {', '.join(SOLVERS)})")


def _sections(config: SimulationConfig) -> list:
    """The catenary of each tension section (a catenary alone: itself)."""
    cat = config.catenary
    return [s.catenary for s in cat.sections] if isinstance(cat, LineConfig) else [cat]


def check_solver(config: SimulationConfig, solver: str) -> None:
    """Refuse, before any work, what the chosen solver cannot run: ``run.moving_window`` is the
    fast solver's (in its batched form and, for a stitched catenary, its renumbered-band form)."""
    if config.run.moving_window is None:
        return
    if solver != "fast":
        raise ModelError(f"run.moving_window: the {solver} solver solves the whole line (it is what the fast "
                         "solver's window is checked against); leave moving_window out (null) or use the fast solver",
                         field="run.moving_window")
    if config.run.moving_window.edges == "absorbing" and any(c.stitch_wire is not None for c in _sections(config)):
        raise ModelError("run.moving_window.edges: 'absorbing' is the banded line's (a stitched catenary is solved in "
                         "its renumbered-band form, whose window holds the line beyond its ends at the static state); "
                         "given 'absorbing' on a stitched line, allowed here: 'fixed'",
                         field="run.moving_window.edges")


def fastest_wave_m_s(config: SimulationConfig) -> float:
    """The fastest transverse wave on the line's wires, ``max sqrt(T / mu)`` over the contact,
    messenger and stitch wires of every section, as designed [m/s] (point masses only slow them)."""
    wires = [w for c in _sections(config) for w in (c.contact_wire, c.messenger_wire, c.stitch_wire)
             if w is not None]
    return max(float(np.sqrt(w.tension_N / w.line_density_kg_m)) for w in wires)


def window_horizon_m(config: SimulationConfig, speed_km_h: float) -> float:
    """Where the leading pantograph is when a wave sent out from the run's start could first come
    back from a moving window's end [m] (inf without a window, or where no end is ever met inside
    the line). Up to there the window's run is the whole line's to round-off; past it the waves that
    its ends reflect (fixed edges) or do not take in (absorbing ones) reach the pantographs, and
    the statistics are approximate (README, "Moving window").

    With the fastest wave c (:func:`fastest_wave_m_s`) and the speed v: the front end, ``ahead_m``
    = A ahead of the first pantograph, is reached by the run's first waves after ``A / (c - v)``
    and what it sends back is at the pantograph ``A / (c + v)`` later; the rear end, ``behind_m`` =
    B behind the last, is inside the line from when that pantograph is B past the line's start, a
    wave meets it ``B / (c + v)`` after leaving, and what comes back catches up ``B / (c - v)``
    later. Conservative: the measured errors set in later (the contact wire's slower waves carry
    most of the energy; tests/validation/test_moving_window.py)."""
    mw = config.run.moving_window
    if mw is None:
        return float("inf")
    c, v = fastest_wave_m_s(config), speed_km_h / 3.6
    if v >= c:
        return float("inf")
    x0 = config.run.start_position_m
    last0 = x0 - max(config.train.pantograph_offsets_m)
    length = config.catenary.length_m
    t = float("inf")
    if x0 + mw.ahead_m < length:
        t = min(t, mw.ahead_m / (c - v) + mw.ahead_m / (c + v))
    inside = max(0.0, (mw.behind_m - last0) / v)
    t = min(t, max(inside, mw.behind_m / (c + v)) + mw.behind_m / (c - v))
    return x0 + v * t


# the zero-phase filter's transient from a stopped run's end, at the statistics' windows, at most
# this much of where it starts (:func:`pantocli.post.filters.reach_samples`)
SETTLED_TOL = 1e-12


def settled_end_m(config: SimulationConfig, speed_km_h: float, windows_m=()) -> float:
    """Where a run whose only outputs are statistics over windows (the run's own and ``windows_m``:
    a study's runs) can stop with every statistic what the whole run gives [m]: the leading
    pantograph's position when the last pantograph has left the last window and the zero-phase
    filter's reach (:func:`~pantocli.post.filters.reach_samples`, at :data:`SETTLED_TOL`) lies
    behind it too. Never beyond the run's own end. Exact where the run is causal (every step
    depends only on the steps before it): the contact force up to the stop is the whole run's,
    and only the filter sees the record end (measured: the window statistics within 1e-14
    relative; tests/validation/test_settled_runs.py)."""
    from pantocli.config.schema import WINDOW_TOL_M
    from pantocli.post.filters import butter_sos, reach_samples

    run = config.run
    end = config.catenary.length_m if run.end_position_m is None else run.end_position_m
    last = max([config.window_m()[1]] + [float(b) for _a, b in windows_m])
    sos = butter_sos(run.filter_order, run.filter_cutoff_Hz, 1.0 / run.time_step_s)
    reach = (reach_samples(sos, SETTLED_TOL) + 1) * run.time_step_s * speed_km_h / 3.6
    return min(end, last + WINDOW_TOL_M + max(config.train.pantograph_offsets_m) + reach)


def speeds_past_window_horizon(config: SimulationConfig, speeds_km_h, end_m: float) -> list[float]:
    """The speeds at which a moving window's horizon (:func:`window_horizon_m`) comes before
    ``end_m``, where an evaluation ends: their statistics are approximate (none without a window)."""
    if config.run.moving_window is None:
        return []
    return [v for v in speeds_km_h if window_horizon_m(config, v) < end_m]


def evaluate(config: SimulationConfig, speed_km_h: float, res: SimulationResult, wall_time_s: float,
             solve_time_s: float) -> SpeedOutcome:
    """Filter the contact force and evaluate every pantograph of one solved run."""
    run = config.run
    filtered = lowpass(res.contact_force_N, run.time_step_s, run.filter_cutoff_Hz, run.filter_order)
    pans = []
    for p, off in enumerate(config.train.pantograph_offsets_m):
        st = statistics(config, res, filtered, p)
        pans.append(PantographOutcome(index=p, offset_m=off, statistics=st, checks=checks(config, st, speed_km_h)))
    return SpeedOutcome(speed_km_h=speed_km_h, result=res, filtered_N=filtered, pantographs=pans,
                        wall_time_s=wall_time_s, solve_time_s=solve_time_s)


def simulate_speed(config: SimulationConfig, speed_km_h: float, solver: str = "fast",
                   catenary=None) -> SpeedOutcome:
    """Simulate one speed and evaluate every pantograph."""
    t0 = time.perf_counter()
    system = build_system(config, speed_km_h, catenary)
    t1 = time.perf_counter()
    res = _solver(solver)(system)
    t2 = time.perf_counter()
    sp = evaluate(config, speed_km_h, res, 0.0, t2 - t1)
    return dataclasses.replace(sp, wall_time_s=time.perf_counter() - t0)


def simulate(config: SimulationConfig, solver: str = "fast", speeds_km_h: list[float] | None = None,
             progress=None) -> SimulationOutcome:
    """Simulate every speed of the run (or the given ones); the catenary is built once.
    ``progress`` (optional) is called with a short line before each stage of long work."""
    t0 = time.perf_counter()
    check_solver(config, solver)
    speeds = list(speeds_km_h) if speeds_km_h else list(config.run.speeds_km_h)
    if speeds_km_h:
        config = config.updated({"run.speeds_km_h": speeds})
    # a line per stage only on long work (the seed case is 7e7 unknown-steps, about a second)
    steps = (config.catenary.length_m - config.run.start_position_m) / (min(speeds) / 3.6 * config.run.time_step_s)
    unknowns = 4 * config.catenary.length_m / config.run.element_length_m
    long_work = solver == "reference" or unknowns * steps * len(speeds) > 5e7
    say = progress if (progress and long_work) else (lambda _m: None)
    say(f"building the catenary ({config.catenary.n_spans} spans, element {config.run.element_length_m:g} m)")
    cat = build_model(config.catenary, config.run)
    out = []
    for v in speeds:
        say(f"simulating {v:g} km/h with the {solver} solver")
        out.append(simulate_speed(config, v, solver, cat))
    return SimulationOutcome(config=config, solver=solver, speeds=out, wall_time_s=time.perf_counter() - t0)


# ------------------------------------------------------------------------------------------------
# many design points: batched


def catenary_build_key(config: SimulationConfig) -> str:
    """What :func:`build_model` depends on: the catenary and the run settings it reads (the key of
    the built models a worker keeps). The factorisations have a key of their own,
    :func:`pantocli.solve.fast.catenary_key`, of the built matrices' values: lines that differ only
    in their geometry (a tolerance study's dropper lengths) are different models with one factor."""
    run = config.run
    payload = {"catenary": config.catenary.model_dump(mode="json"), "element_length_m": run.element_length_m,
               "gravity_m_s2": run.gravity_m_s2, "rayleigh_mass_1_s": run.rayleigh_mass_1_s,
               "rayleigh_stiffness_s": run.rayleigh_stiffness_s}
    return hashlib.sha256(json.dumps(payload, sort_keys=True).encode()).hexdigest()


def batch_key(config: SimulationConfig, speed_km_h: float | None = None) -> tuple:
    """Design points with equal keys share a mesh, time step, integrator, train and run
    positions, and record the same supports (``run.support_uplift`` and the window) and solve the
    same rows (``run.moving_window``), and can go
    through the solver as lanes of one batch. The speed is not in it: lanes at different speeds
    run their own head positions on the shared time grid; but with a moving window it is (a
    batch's window covers every lane's heads: lanes at other speeds would widen each other's
    window, and a lane would no longer be its single run)."""
    cat, run = config.catenary, config.run
    if isinstance(cat, LineConfig):
        mesh = tuple((s.start_m, tuple(s.catenary.key_points_m())) for s in cat.sections)
    else:
        mesh = ((cat.n_spans, cat.span_length_m, tuple(cat.dropper_positions_m)) if cat.uniform_mesh
                else tuple(cat.key_points_m()))
    return (mesh, run.element_length_m,
            run.time_step_s, run.integrator, run.hht_alpha if run.integrator == "hht" else 0.0,
            run.start_position_m, run.end_position_m, tuple(config.train.pantograph_offsets_m),
            len(config.pantograph.masses_kg), run.support_uplift, config.window_m(), run.moving_window,
            speed_km_h if run.moving_window is not None else None)


@dataclass
class ModelCache:
    """What a worker keeps between batches: the last catenaries it built and their factorisations
    (by a hash of the catenary and the run settings), so that a study on one line builds and
    factorises it once per worker. ``size`` bounds how many are kept."""

    size: int = 4
    catenaries: OrderedDict = field(default_factory=OrderedDict)
    factors: OrderedDict = field(default_factory=OrderedDict)

    def catenary(self, config: SimulationConfig):
        key = catenary_build_key(config)
        if key in self.catenaries:
            self.catenaries.move_to_end(key)
            return self.catenaries[key]
        cat = build_model(config.catenary, config.run)
        self.catenaries[key] = cat
        while len(self.catenaries) > self.size:
            self.catenaries.popitem(last=False)
        return cat

    def trim(self) -> None:
        while len(self.factors) > self.size:
            self.factors.popitem(last=False)


def simulate_points(points: list[tuple[SimulationConfig, float]], solver: str = "fast",
                    cache: ModelCache | None = None, max_batch: int | None = None,
                    stops_m: list[float | None] | None = None) -> list[SpeedOutcome | Exception]:
    """Simulate many (config, speed) design points; with the fast solver, compatible points (equal
    :func:`batch_key`) go through the solver together as the lanes of one batch (at most
    ``max_batch`` lanes; their own ends too: a lane that stops earlier is carried, not solved).
    ``stops_m``: where each point's run may stop (None: its own end; :func:`settled_end_m`). One
    outcome, or the error of that point, per point, in order."""
    cache = cache if cache is not None else ModelCache()
    out: list[SpeedOutcome | Exception | None] = [None] * len(points)
    systems: dict[int, object] = {}
    built_s: dict[int, float] = {}
    for i, (cfg, v) in enumerate(points):
        t0 = time.perf_counter()
        try:
            check_solver(cfg, solver)
            systems[i] = build_system(cfg, v, cache.catenary(cfg))
            if stops_m is not None and stops_m[i] is not None:
                systems[i] = dataclasses.replace(systems[i], stop_m=float(stops_m[i]))
        except PantoError as exc:
            out[i] = exc
        built_s[i] = time.perf_counter() - t0
    if solver != "fast":
        for i, system in systems.items():
            t0 = time.perf_counter()
            try:
                res = _solver(solver)(system)
            except PantoError as exc:
                out[i] = exc
                continue
            t1 = time.perf_counter()
            cfg, v = points[i]
            out[i] = evaluate(cfg, v, res, built_s[i] + time.perf_counter() - t0, t1 - t0)
        return out  # type: ignore[return-value]
    # deferred: numba and the compiled kernels load only for the fast solver
    from pantocli.solve.fast import simulate_batch

    groups: dict[tuple, list[int]] = {}
    for i in systems:
        groups.setdefault(batch_key(*points[i]), []).append(i)
    for members in groups.values():
        # slowest first: lanes of one batch at close speeds need close numbers of steps (the
        # batch runs until its slowest lane is done)
        members.sort(key=lambda i: points[i][1])
        step = max_batch or len(members)
        for k in range(0, len(members), step):
            chunk = members[k:k + step]
            t0 = time.perf_counter()
            results = simulate_batch([systems[i] for i in chunk], factors=cache.factors)
            cache.trim()
            solve_s = (time.perf_counter() - t0) / len(chunk)
            for i, res in zip(chunk, results, strict=True):
                if isinstance(res, Exception):
                    out[i] = res
                    continue
                t1 = time.perf_counter()
                cfg, v = points[i]
                sp = evaluate(cfg, v, res, 0.0, solve_s)
                out[i] = dataclasses.replace(sp, wall_time_s=built_s[i] + solve_s + time.perf_counter() - t1)
    return out  # type: ignore[return-value]
