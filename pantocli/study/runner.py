"""The one runner for every study step: independent, picklable runs executed through joblib
(local worker processes) or a Dask cluster.

This is the only module that imports joblib or dask. Each run carries its resolved base config (a JSON
mapping), its overrides and the speeds it needs. Runs are handed to the workers in batches
(:func:`plan_batches`): a worker validates each run, builds the models (keeping the catenaries and
factorisations it has built, :class:`pantocli.simulation.ModelCache`), puts the design points that
share a mesh through the fast solver as the lanes of one batch, and returns one row per run. A
run that fails is a row with ``status = "failed"`` and its message; a failed lane fails its row
only.

Input hash: sha256 of the canonical JSON of (base config, overrides, speeds, solver, tool version);
``--resume`` skips runs whose hash is already recorded, so a killed study loses only the runs in
flight. The progress bar (tqdm) shows runs done, failures and ETA on a terminal.
"""

from __future__ import annotations

import functools
import hashlib
import itertools
import json
import logging
import math
import os
import socket
import sys
import threading
import time
import traceback
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from typing import Any
from urllib.parse import urlparse

import joblib
import joblib.externals.loky.reusable_executor as reusable
from joblib import Parallel, delayed
from pydantic import ValidationError
from tqdm import tqdm

from pantocli.config.loader import format_validation_error
from pantocli.config.overrides import apply_overrides
from pantocli.config.schema import SimulationConfig
from pantocli.errors import ConfigError, PantoError
from pantocli.post.compare import band_powers, welch_psd
from pantocli.post.statistics import checks, statistics, window_m
from pantocli.simulation import ModelCache, batch_key, settled_end_m, simulate_points
from pantocli.solve.lanes import LANES, batch_cost
from pantocli.study.columns import at_speed, band_column, stat_column
from pantocli.study.workers import LOKY, Task, task_begins, wait_for_workers
from pantocli.version import __version__

# dask.distributed is an optional dependency (the --backend dask extra): imported where it is used


@dataclass(frozen=True)
class RunSpec:
    """One simulation of a study: the base config with overrides, at the speeds the responses need."""

    run_id: str
    base: dict[str, Any]
    overrides: dict[str, float]
    speeds_km_h: tuple[float, ...]
    solver: str = "fast"
    meta: dict[str, Any] = field(default_factory=dict)
    bands_Hz: tuple[tuple[float, float], ...] = ()    # PSD band powers to add to the row (calibration)
    windows_m: tuple[tuple[float, float], ...] = ()   # more windows to evaluate the statistics over (responses')

    @functools.cached_property
    def config(self) -> SimulationConfig:
        """The base config with the overrides at the spec's speeds, validated (once: cached)."""
        changes = {**self.overrides, "run.speeds_km_h": list(self.speeds_km_h)}
        if self.windows_m:      # statistics over windows of the responses' own: every support's rise recorded
            changes["run.support_uplift"] = "all"
        return SimulationConfig.model_validate(apply_overrides(self.base, changes, source="override"))

    @property
    def input_hash(self) -> str:
        payload = {"base": self.base, "overrides": self.overrides, "speeds": list(self.speeds_km_h),
                   "solver": self.solver, "version": __version__}
        if self.bands_Hz:
            payload["bands"] = [list(b) for b in self.bands_Hz]
        if self.windows_m:
            payload["windows"] = [list(w) for w in self.windows_m]
        return hashlib.sha256(json.dumps(payload, sort_keys=True, default=float).encode()).hexdigest()[:16]


_CACHE = None   # the worker's ModelCache: catenaries and factorisations it has built


def _worker_cache():
    global _CACHE
    if _CACHE is None:
        _CACHE = ModelCache()
    return _CACHE


def _validated(spec: RunSpec) -> SimulationConfig:
    """The spec's config, validated once: planning its batch and running it share it (it travels
    to the worker with the spec); a spec whose config is not valid raises each time."""
    return spec.config


def _failure_message(exc: BaseException) -> str:
    if isinstance(exc, ValidationError):  # a design point outside what the model allows

        return "; ".join(line.removeprefix("overrides: ")
                         for line in format_validation_error(exc, "overrides", SimulationConfig))
    msg = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
    if not isinstance(exc, (PantoError, FloatingPointError)):
        msg = f"{type(exc).__name__}: {msg} [{traceback.extract_tb(exc.__traceback__)[-1].name}]"
    return msg


_WATCHING = False


def _watch_parent(parent_pid: int) -> None:
    """In a worker process: exit as soon as the study that started it is gone (killed with
    SIGKILL, say), instead of finishing its queue and idling for minutes. A daemon thread checks
    the parent once a second; the solver releases the GIL, so this works mid-batch too."""
    global _WATCHING
    if _WATCHING or os.getpid() == parent_pid:
        return
    _WATCHING = True

    def watch() -> None:
        while True:
            time.sleep(1.0)
            if os.getppid() != parent_pid:
                os._exit(1)

    threading.Thread(target=watch, name="pantocli-parent-watch", daemon=True).start()


def execute_many(specs: list[RunSpec], max_batch: int | None = None, parent_pid: int | None = None) \
        -> list[dict[str, Any]]:
    """Run specs; never raises (a failure is a row). Their (config, speed) points that share a
    mesh and time step (at any speeds) go through the fast solver as the lanes of one batch (at most
    ``max_batch`` lanes; 1: one run at a time); a failed lane fails its row only."""

    task_begins()
    if parent_pid is not None:
        _watch_parent(parent_pid)

    t0 = time.perf_counter()
    rows: list[dict[str, Any]] = []
    points: dict[str, list[tuple[SimulationConfig, float]]] = {}
    stops: dict[str, list[float | None]] = {}
    owner: dict[str, list[int]] = {}
    for k, spec in enumerate(specs):
        row: dict[str, Any] = {"run_id": spec.run_id, "input_hash": spec.input_hash, **spec.meta}
        row.update(dict(spec.overrides.items()))
        rows.append(row)
        try:
            cfg = _validated(spec)
        except Exception as exc:
            row["status"], row["message"] = "failed", _failure_message(exc)
            continue
        for v in spec.speeds_km_h:
            points.setdefault(spec.solver, []).append((cfg, float(v)))
            # a study's run gives statistics only: it stops once they are settled (the whole run's
            # to 1e-14 relative, simulation.settled_end_m)
            stops.setdefault(spec.solver, []).append(settled_end_m(cfg, float(v), spec.windows_m))
            owner.setdefault(spec.solver, []).append(k)
    walls = [0.0] * len(specs)

    for solver, pts in points.items():
        outcomes = simulate_points(pts, solver=solver, cache=_worker_cache(), max_batch=max_batch,
                                   stops_m=stops[solver])
        for i, (k, sp) in enumerate(zip(owner[solver], outcomes, strict=True)):
            row = rows[k]
            if row.get("status") == "failed":
                continue
            if isinstance(sp, Exception):
                row["status"], row["message"] = "failed", _failure_message(sp)
                continue
            walls[k] += sp.wall_time_s
            for p in sp.pantographs:
                for name, value in p.statistics.as_dict().items():
                    row[stat_column(name, sp.speed_km_h, p.index + 1)] = value
                row[stat_column("en50119_pass", sp.speed_km_h, p.index + 1)] = bool(p.checks["en50119_pass"])
                row[stat_column("en50367_pass", sp.speed_km_h, p.index + 1)] = bool(
                    p.checks["en50367_mean_below_upper_limit"])
            row[at_speed("speed_over_wave_speed", sp.speed_km_h)] = sp.pantographs[0].checks["speed_over_wave_speed"]
            for win in specs[k].windows_m:        # the responses' own windows (an overlap, say)
                for p in sp.pantographs:
                    st = statistics(pts[i][0], sp.result, sp.filtered_N, p.index, window=win)
                    for name, value in st.as_dict().items():
                        row[stat_column(name, sp.speed_km_h, p.index + 1, win)] = value
                    row[stat_column("en50119_pass", sp.speed_km_h, p.index + 1, win)] = bool(
                        checks(pts[i][0], st, sp.speed_km_h)["en50119_pass"])
            if specs[k].bands_Hz:
                a, b = window_m(pts[i][0])
                pos = sp.result.position_m[:, 0]
                inside = (pos >= a) & (pos <= b)
                f, pxx = welch_psd(sp.filtered_N[inside, 0], 1.0 / sp.result.t_s[1])
                for (lo, hi), value in zip(specs[k].bands_Hz, band_powers(f, pxx, list(specs[k].bands_Hz)), strict=True):
                    row[band_column(lo, hi, sp.speed_km_h)] = value
    for k, row in enumerate(rows):
        if "status" not in row:
            bad = [c for c, v in row.items() if isinstance(v, float) and not math.isfinite(v)]
            if bad:
                row["status"], row["message"] = "failed", f"non-finite result in {bad[0]} (the run diverged)"
            else:
                row["status"], row["message"] = "ok", ""
        row["wall_time_s"] = walls[k] if walls[k] else (time.perf_counter() - t0) / len(specs)
    return rows


def _failed_row(spec: RunSpec, message: str) -> dict[str, Any]:
    """The row of a run that never came back from its worker."""
    return {"run_id": spec.run_id, "input_hash": spec.input_hash, **spec.meta, **spec.overrides,
            "status": "failed", "message": message, "wall_time_s": 0.0}


def execute(spec: RunSpec) -> dict[str, Any]:
    """Run one spec on its own (no batching); never raises."""
    return execute_many([spec], max_batch=1)[0]


def plan_batches(specs: list[RunSpec], n_jobs: int, batch: int | None) -> list[list[RunSpec]]:
    """Split specs into the batches the workers run.

    Specs whose design points can share a batch (same mesh, time step, integrator, train; the
    speeds may differ) are grouped, in order of their speeds within a group (a batch runs until
    its slowest lane is done, so close speeds go together). With ``batch`` given, each group is
    cut into batches of that many runs.
    By default a group gets its share of the ``n_jobs`` workers (its share of the runs), each
    worker's share of the group's runs is cut into the batch sizes that cost it least to run
    (:func:`worker_batch_sizes`, by the solver's cost of a step per lane layout), and the batches
    go out largest first, so that the small ones fill in at the end of the round.
    """
    groups: dict[Any, list[RunSpec]] = {}
    for s in specs:
        groups.setdefault(_spec_key(s), []).append(s)
    total = len(specs)
    out: list[list[RunSpec]] = []
    for members in groups.values():
        members.sort(key=lambda s: tuple(s.speeds_km_h))
        n = len(members)
        if batch is not None:
            out += [members[i:i + batch] for i in range(0, n, batch)]
            continue
        workers = max(1, min(n, round(n_jobs * n / total)))
        sizes = sorted((b for w in range(workers) for b in worker_batch_sizes(n // workers + (w < n % workers))),
                       reverse=True)
        bounds = [0, *itertools.accumulate(sizes)]
        out += [members[a:b] for a, b in itertools.pairwise(bounds)]
    return out


@functools.lru_cache(maxsize=256)
def worker_batch_sizes(m: int) -> tuple[int, ...]:
    """Batch sizes, largest first, that one worker runs ``m`` runs in at the least cost
    (:func:`pantocli.solve.lanes.batch_cost` summed; of equal costs, fewer batches): 22 runs as
    16 + 6 (2.55 the cost of a step of 8 lanes) rather than 8 + 8 + 6 (3.0) or 11 + 11 (3.1)."""
    cost = [0.0] + [batch_cost(b) for b in range(1, LANES + 1)]
    best: list[tuple[float, int, int]] = [(0.0, 0, 0)]     # (cost, batches, last batch's size) of k runs
    for k in range(1, m + 1):
        best.append(min((best[k - b][0] + cost[b], best[k - b][1] + 1, -b) for b in range(1, min(k, LANES) + 1)))
    sizes = []
    while m:
        sizes.append(-best[m][2])
        m -= sizes[-1]
    return tuple(sorted(sizes, reverse=True))


def _spec_key(spec: RunSpec) -> Any:
    """The batch key of a spec's design points, from its resolved config (None: not valid, the
    run fails on its own)."""
    try:

        cfg = _validated(spec)
    except Exception:
        return ("invalid", spec.run_id)
    speeds = tuple(spec.speeds_km_h) if cfg.run.moving_window is not None else ()   # see batch_key
    return (spec.solver, batch_key(cfg), speeds)


def check_scheduler(address: str | None, timeout_s: float = 3.0) -> None:
    """Refuse ``--backend dask`` without an installed Dask or a reachable scheduler, before a study
    writes anything."""

    try:
        # deferred: Dask is an optional extra (the --backend dask cluster)
        import dask.distributed  # noqa: F401
    except ImportError:
        raise ConfigError("--backend dask needs the optional extra: pip install 'pantocli[dask]'") from None
    if not address:
        raise ConfigError("--backend dask needs --scheduler tcp://HOST:PORT (the address of a running Dask scheduler)")
    u = urlparse(address if "://" in address else f"tcp://{address}")
    if u.scheme != "tcp" or not u.hostname or not u.port:
        raise ConfigError(f"--scheduler: {address!r} is not an address like tcp://HOST:PORT")
    try:
        socket.create_connection((u.hostname, u.port), timeout=timeout_s).close()
    except OSError as exc:
        raise ConfigError(f"--scheduler {address}: cannot reach the scheduler ({exc.strerror or exc}); is it "
                          "running?") from None


def stop_workers() -> None:
    """Stop the worker processes now (on an interrupt or a termination signal), instead of
    leaving them to finish their batches and idle out."""
    executor = getattr(reusable, "_executor", None)
    if executor is not None:
        executor.shutdown(wait=False, kill_workers=True)


@dataclass
class Runner:
    """Executes runs in parallel, in batches, and hands the rows of each batch to ``on_result`` as
    soon as the batch finishes.

    Parameters
    ----------
    jobs : worker processes (default: all cores).
    backend : "loky" (local processes) or "dask" (a Dask cluster, needs ``scheduler``).
    scheduler : address of a Dask scheduler, e.g. tcp://host:8786.
    quiet : no progress bar (it is also off when stderr is not a terminal).
    batch : runs per batch of the fast solver (None: chosen from the run count and the jobs;
        1: one run at a time).
    scheduler_timeout_s : with dask, how long the scheduler may be out of reach (at connection
        and during the study) before the study ends with an error.
    log : where a line per tenth of the runs goes when stderr is not a terminal (CI logs: the
        progress bar is off there).
    """

    jobs: int | None = None
    backend: str = "loky"
    scheduler: str | None = None
    quiet: bool = False
    batch: int | None = None
    log: Callable[[str], None] | None = None
    scheduler_timeout_s: float = 30.0

    @property
    def n_jobs(self) -> int:
        return self.jobs or os.cpu_count() or 1

    def plan(self, specs: list[RunSpec]) -> list[list[RunSpec]]:
        """The batches of ``specs`` (:func:`plan_batches`) for this runner's workers: ``n_jobs``
        local ones; on a Dask cluster, whose size is not known here, shares of at most 8 runs
        (as many batches as a cluster of that many workers keeps busy; ``--jobs N`` asks for N)."""
        shares = max(self.n_jobs, math.ceil(len(specs) / 8)) if self.backend == "dask" else self.n_jobs
        return plan_batches(specs, shares, self.batch)

    def _local_batches(self, batches: list[list[RunSpec]]) -> Iterable[list[dict[str, Any]]]:
        """Batches on local worker processes (loky); each worker exits when the study is gone."""

        wait_for_workers()
        with joblib.parallel_config(**LOKY):
            if self.n_jobs == 1:
                yield from (execute_many(b, self.batch) for b in batches)
                return
            yield from Parallel(n_jobs=self.n_jobs, return_as="generator_unordered")(
                delayed(execute_many)(b, self.batch, os.getpid()) for b in batches)

    def _dask_batches(self, batches: list[list[RunSpec]]) -> Iterable[list[dict[str, Any]]]:
        """Batches on a Dask cluster: one task per batch, submitted through a client of the scheduler.

        The workers are other machines' processes (a nanny's children), so there is no parent
        watch here. A worker that dies running a batch has the batch moved to another worker by
        the scheduler; a batch that has killed ``distributed.scheduler.allowed-failures + 1``
        workers (3 + 1 by default) comes back as failed rows naming the reason, and the study goes
        on. A scheduler that stays out of reach for ``scheduler_timeout_s`` ends the study with a
        :class:`PantoError`.
        """
        # deferred: Dask is an optional extra (the --backend dask cluster)
        from dask.distributed import Client, wait
        from distributed.client import FutureCancelledError, FuturesCancelledError
        from distributed.scheduler import KilledWorker

        if not self.scheduler:
            raise ConfigError("--backend dask needs --scheduler tcp://HOST:PORT")
        # the client logs a lost connection with a traceback of its own; the study says it in one line
        for name in ["distributed", *(n for n in logging.root.manager.loggerDict if n.startswith("distributed."))]:
            logging.getLogger(name).setLevel(logging.CRITICAL)
        lost = PantoError(f"--scheduler {self.scheduler}: lost the Dask scheduler (out of reach for more than "
                          f"{self.scheduler_timeout_s:g} s); the runs recorded so far are kept (--resume goes on "
                          "from them)")
        try:
            client = Client(self.scheduler, timeout=f"{self.scheduler_timeout_s}s", set_as_default=False)
        except OSError as exc:
            raise PantoError(f"--scheduler {self.scheduler}: cannot connect to the Dask scheduler ({exc})") from None
        try:
            futures = {client.submit(execute_many, b, self.batch, None, pure=False): b for b in batches}
            pending = set(futures)
            lost_since: float | None = None
            while pending:
                try:
                    with client.as_current():
                        done, pending = wait(pending, timeout=1.0, return_when="FIRST_COMPLETED")
                except TimeoutError:    # nothing finished within the second: check the scheduler
                    done = set()
                except (FuturesCancelledError, FutureCancelledError):   # the client gave up reconnecting
                    raise lost from None
                for fut in done:
                    try:
                        rows = fut.result()
                    except KilledWorker as exc:
                        rows = [_failed_row(s, f"the Dask workers running this run died repeatedly ({exc})")
                                for s in futures[fut]]
                    except (FutureCancelledError, FuturesCancelledError):
                        raise lost from None
                    except Exception as exc:   # a task that raised on the worker (execute_many never does)
                        rows = [_failed_row(s, _failure_message(exc)) for s in futures[fut]]
                    yield rows
                if client.status == "running":
                    lost_since = None
                    continue
                lost_since = lost_since or time.monotonic()
                if time.monotonic() - lost_since > self.scheduler_timeout_s:
                    raise lost
        finally:
            client.close(timeout=2)

    def run(self, specs: list[RunSpec], on_result: Callable[[list[dict[str, Any]]], None] | None = None,
            label: str = "runs") -> list[dict[str, Any]]:
        """Run every spec; rows come back in the order of ``specs``."""

        rows: dict[str, dict[str, Any]] = {}
        if not specs:
            return []
        failures = 0
        tty = sys.stderr.isatty()
        bar = tqdm(total=len(specs), desc=label, unit="run", disable=self.quiet or not tty, file=sys.stderr)
        say = self.log if (self.log and not self.quiet and not tty) else None
        t0 = time.perf_counter()
        every = max(1, len(specs) // 10)
        batches = self.plan(specs)
        if say:
            where = f"the Dask cluster at {self.scheduler}" if self.backend == "dask" else f"{self.n_jobs} worker(s)"
            say(f"{label}: {len(specs)} run(s) in {len(batches)} batch(es) on {where}")
        if self.backend not in ("loky", "dask"):
            raise ConfigError(f"--backend: '{self.backend}' is not known (allowed: loky, dask)")
        source = self._dask_batches(batches) if self.backend == "dask" else self._local_batches(batches)
        try:
            shown = 0
            for done in source:
                for row in done:
                    rows[row["run_id"]] = row
                    failures += row["status"] != "ok"
                if on_result:
                    on_result(done)
                bar.update(len(done))
                bar.set_postfix(failed=failures)
                if say and (len(rows) - shown >= every or len(rows) == len(specs)):
                    shown = len(rows)
                    say(f"{label}: {len(rows)}/{len(specs)} runs done, {failures} failed, "
                        f"{time.perf_counter() - t0:.0f} s")
        finally:
            bar.close()
            close = getattr(source, "close", None)
            if close is not None:
                close()
        return [rows[s.run_id] for s in specs]

    def map(self, fn: Callable[[Any], Any], items: Iterable[Any]) -> list[Any]:
        """A map-like callable (for scipy's ``workers=``): ``fn`` over ``items`` in parallel, in order."""

        items = list(items)
        if self.backend == "dask":
            # deferred: Dask is an optional extra
            from dask.distributed import Client

            with Client(self.scheduler, timeout=f"{self.scheduler_timeout_s}s", set_as_default=False) as client:
                return client.gather(client.map(fn, items, pure=False))
        if self.n_jobs == 1:
            return [fn(x) for x in items]
        wait_for_workers()
        with joblib.parallel_config(**LOKY):
            return list(Parallel(n_jobs=self.n_jobs)(delayed(Task(fn))(x) for x in items))
