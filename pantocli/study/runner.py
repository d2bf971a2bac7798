"""The one runner for every study step: independent, picklable runs executed through joblib.

This is the only module that imports joblib. Each run carries its resolved base config (a JSON
mapping), its overrides and the speeds it needs; a worker validates it, builds its own model and
returns one row. A run that fails is a row with ``status = "failed"`` and its message.

Input hash: sha256 of the canonical JSON of (base config, overrides, speeds, solver, tool version);
``--resume`` skips runs whose hash is already recorded, so a killed study loses only the runs in
flight. The progress bar (tqdm) shows runs done, failures and ETA on a terminal.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import sys
import time
import traceback
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from typing import Any

from pydantic import ValidationError

from pantocli import __version__
from pantocli.config.schema import SimulationConfig
from pantocli.errors import ConfigError


@dataclass(frozen=True)
class RunSpec:
    """One simulation of a study: the base config with overrides, at the speeds the responses need."""

    run_id: str
    base: dict[str, Any]
    overrides: dict[str, float]
    speeds_km_h: tuple[float, ...]
    solver: str = "fast"
    meta: dict[str, Any] = field(default_factory=dict)

    @property
    def input_hash(self) -> str:
        payload = json.dumps({"base": self.base, "overrides": self.overrides, "speeds": list(self.speeds_km_h),
                              "solver": self.solver, "version": __version__}, sort_keys=True, default=float)
        return hashlib.sha256(payload.encode()).hexdigest()[:16]


def stat_column(statistic: str, speed_km_h: float, pantograph: int = 1) -> str:
    """Column name of a statistic in runs.csv, e.g. ``std_contact_force_N@305kmh`` (``_p2`` for others)."""
    sfx = "" if pantograph == 1 else f"_p{pantograph}"
    return f"{statistic}{sfx}@{speed_km_h:g}kmh"


def execute(spec: RunSpec) -> dict[str, Any]:
    """Run one spec; never raises (a failure is a row)."""
    from pantocli.simulation import simulate

    t0 = time.perf_counter()
    row: dict[str, Any] = {"run_id": spec.run_id, "input_hash": spec.input_hash, **spec.meta}
    row.update({k: v for k, v in spec.overrides.items()})
    try:
        cfg = SimulationConfig.model_validate(spec.base).updated(
            {**spec.overrides, "run.speeds_km_h": list(spec.speeds_km_h)})
        out = simulate(cfg, solver=spec.solver)
        for sp in out.speeds:
            for p in sp.pantographs:
                for k, v in p.statistics.as_dict().items():
                    row[stat_column(k, sp.speed_km_h, p.index + 1)] = v
                row[stat_column("en50119_pass", sp.speed_km_h, p.index + 1)] = bool(p.checks["en50119_pass"])
            row[f"speed_over_wave_speed@{sp.speed_km_h:g}kmh"] = sp.pantographs[0].checks["speed_over_wave_speed"]
        bad = [k for k, v in row.items() if isinstance(v, float) and not math.isfinite(v)]
        if bad:
            raise FloatingPointError(f"non-finite result in {bad[0]} (the run diverged)")
        row["status"], row["message"] = "ok", ""
    except ValidationError as exc:  # a design point outside what the model allows
        from pantocli.config.loader import format_validation_error

        row["status"], row["message"] = "failed", "; ".join(
            line.removeprefix("overrides: ") for line in format_validation_error(exc, "overrides", SimulationConfig))
    except Exception as exc:  # a failed run is a row, the study goes on
        msg = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        if not isinstance(exc, (ConfigError, FloatingPointError)):
            msg = f"{type(exc).__name__}: {msg} [{traceback.extract_tb(exc.__traceback__)[-1].name}]"
        row["status"], row["message"] = "failed", msg
    row["wall_time_s"] = time.perf_counter() - t0
    return row


@dataclass
class Runner:
    """Executes runs in parallel and hands each row to ``on_result`` as soon as it finishes.

    Parameters
    ----------
    jobs : worker processes (default: all cores).
    backend : "loky" (local processes) or "dask" (joblib's dask backend, needs ``scheduler``).
    scheduler : address of a Dask scheduler, e.g. tcp://host:8786.
    quiet : no progress bar (it is also off when stderr is not a terminal).
    """

    jobs: int | None = None
    backend: str = "loky"
    scheduler: str | None = None
    quiet: bool = False

    @property
    def n_jobs(self) -> int:
        return self.jobs or os.cpu_count() or 1

    def _context(self):
        import joblib

        if self.backend == "dask":
            try:
                from dask.distributed import Client
            except ImportError:
                raise ConfigError("--backend dask needs the optional extra: pip install 'pantocli[dask]'") from None
            if not self.scheduler:
                raise ConfigError("--backend dask needs --scheduler tcp://HOST:PORT")
            client = Client(self.scheduler)
            return client, joblib.parallel_config(backend="dask")
        if self.backend != "loky":
            raise ConfigError(f"--backend: '{self.backend}' is not known (allowed: loky, dask)")
        return None, joblib.parallel_config(backend="loky", inner_max_num_threads=1)

    def run(self, specs: list[RunSpec], on_result: Callable[[dict[str, Any]], None] | None = None,
            label: str = "runs") -> list[dict[str, Any]]:
        """Run every spec; rows come back in the order of ``specs``."""
        from joblib import Parallel, delayed
        from tqdm import tqdm

        rows: dict[str, dict[str, Any]] = {}
        if not specs:
            return []
        failures = 0
        bar = tqdm(total=len(specs), desc=label, unit="run", disable=self.quiet or not sys.stderr.isatty(),
                   file=sys.stderr)
        client, ctx = self._context()
        try:
            with ctx:
                if self.n_jobs == 1 and self.backend == "loky":
                    it: Iterable[dict[str, Any]] = (execute(s) for s in specs)
                else:
                    it = Parallel(n_jobs=self.n_jobs, return_as="generator_unordered")(
                        delayed(execute)(s) for s in specs)
                for row in it:
                    rows[row["run_id"]] = row
                    failures += row["status"] != "ok"
                    if on_result:
                        on_result(row)
                    bar.update(1)
                    bar.set_postfix(failed=failures)
        finally:
            bar.close()
            if client is not None:
                client.close()
        return [rows[s.run_id] for s in specs]

    def map(self, fn: Callable[[Any], Any], items: Iterable[Any]) -> list[Any]:
        """A map-like callable (for scipy's ``workers=``): ``fn`` over ``items`` in parallel, in order."""
        from joblib import Parallel, delayed

        items = list(items)
        client, ctx = self._context()
        try:
            with ctx:
                if self.n_jobs == 1 and self.backend == "loky":
                    return [fn(x) for x in items]
                return list(Parallel(n_jobs=self.n_jobs)(delayed(fn)(x) for x in items))
        finally:
            if client is not None:
                client.close()
