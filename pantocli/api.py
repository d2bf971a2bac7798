"""The Python API: the objects the command line uses, for notebooks and scripts.

    import pantocli

    cfg = pantocli.load_config("configs/s50-1-305.yaml", {"pantograph.masses_kg[0]": 6.0})
    run = pantocli.simulate(cfg, speeds_km_h=[280, 305])
    run.statistics              # a DataFrame: one row per speed and pantograph
    run.time_history(305)       # a DataFrame: the columns of time_history.csv
    study = pantocli.run_study("studies/pb.yaml", out="results/pb")
    study["screening"].tables["effects"]    # each step's tables as DataFrames

Nothing here prints, and :func:`simulate` writes no file unless asked (:meth:`Simulation.write`).
Errors are the command line's: :class:`pantocli.errors.PantoError` and its kinds, each naming the
file and field (a :class:`~pantocli.errors.ConfigError` for bad input, a
:class:`~pantocli.errors.StudyError` for a study that cannot go on).
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd

from pantocli.config.loader import load_config as _load_config
from pantocli.config.schema import SimulationConfig
from pantocli.errors import ConfigError, StudyError
from pantocli.io.folders import check_target, is_ours, locked, result_folder, write_marker
from pantocli.io.results import support_uplift_frame, time_history_frame, write_simulation
from pantocli.simulation import SimulationOutcome, SpeedOutcome, window_horizon_m
from pantocli.simulation import simulate as _simulate

__all__ = ["Simulation", "StepResult", "load_config", "run_study", "simulate"]


def load_config(path: str | Path, overrides: Mapping[str, Any] | None = None) -> SimulationConfig:
    """Load a run file (``configs/*.yaml``) into a validated, frozen config.

    Parameters
    ----------
    path : the run file; its catenary and pantograph pieces are resolved as ``panto`` does.
    overrides : dotted-path fields to replace (``{"run.time_step_s": 5e-4}``), validated like the
        file; a bad value raises :class:`~pantocli.errors.ConfigError` naming the field.
    """
    return _load_config(Path(path), dict(overrides) if overrides else None)


@dataclass(frozen=True)
class Simulation:
    """One simulation at one or more speeds: what ``panto simulate`` computes, in memory."""

    outcome: SimulationOutcome

    @property
    def config(self) -> SimulationConfig:
        return self.outcome.config

    @property
    def speeds_km_h(self) -> list[float]:
        return [sp.speed_km_h for sp in self.outcome.speeds]

    @property
    def statistics(self) -> pd.DataFrame:
        """One row per speed and pantograph: the window's statistics (``mean_contact_force_N``,
        ``std_contact_force_N``, ...) and the EN 50119 verdict."""
        rows = []
        for sp in self.outcome.speeds:
            for p in sp.pantographs:
                rows.append({"speed_km_h": sp.speed_km_h, "pantograph": p.index + 1, **p.statistics.as_dict(),
                             "en50119_pass": bool(p.checks["en50119_pass"])})
        return pd.DataFrame(rows)

    @property
    def checks(self) -> pd.DataFrame:
        """One row per speed and pantograph: every standard's check (EN 50119, EN 50367, wave speed)."""
        return pd.DataFrame([{"speed_km_h": sp.speed_km_h, "pantograph": p.index + 1, **p.checks}
                             for sp in self.outcome.speeds for p in sp.pantographs])

    def window_horizon_m(self, speed_km_h: float | None = None) -> float | None:
        """With ``run.moving_window``: where the leading pantograph is when the window's ends can
        first reach the pantographs [m] (up to there the run is the whole line's to round-off, past it
        approximate: :func:`pantocli.simulation.window_horizon_m`); None without a window."""
        if self.config.run.moving_window is None:
            return None
        return window_horizon_m(self.config, self._speed(speed_km_h).speed_km_h)

    def _speed(self, speed_km_h: float | None) -> SpeedOutcome:
        if speed_km_h is None:
            if len(self.outcome.speeds) != 1:
                raise ConfigError(f"time_history: give the speed; this simulation ran {self.speeds_km_h} km/h")
            return self.outcome.speeds[0]
        for sp in self.outcome.speeds:
            if sp.speed_km_h == float(speed_km_h):
                return sp
        raise ConfigError(f"time_history: {speed_km_h:g} km/h was not simulated (speeds: {self.speeds_km_h})")

    def time_history(self, speed_km_h: float | None = None) -> pd.DataFrame:
        """The time history at one speed (the only one, by default): the columns of
        ``time_history.csv`` (time, position, contact force raw and filtered, head displacement,
        lateral position; on a line of tension sections each wire's force and height)."""

        return pd.DataFrame(time_history_frame(self.outcome, self._speed(speed_km_h)))

    def support_uplift(self, speed_km_h: float | None = None) -> pd.DataFrame:
        """The contact wire's rise at every steady arm [mm] against time: ``support_uplift.csv``."""

        return pd.DataFrame(support_uplift_frame(self._speed(speed_km_h)))

    def write(self, out: str | Path, plots: bool = False) -> list[Path]:
        """Write ``panto simulate``'s result folder (time histories, summary.json; with ``plots``
        the figures) to ``out``, staged and swapped in whole as the command does."""

        with result_folder(Path(out), {"kind": "simulation", "config_file": None, "name": self.config.name},
                           "out") as stage:
            files = write_simulation(self.outcome, stage, None)
            if plots:
                # deferred: matplotlib loads only when figures are asked for
                from pantocli.plot.folder import simulation_plots

                files += simulation_plots(stage)
        return [Path(out) / f.relative_to(stage) for f in files]


def simulate(config: SimulationConfig | str | Path, speeds_km_h: Iterable[float] | None = None,
             overrides: Mapping[str, Any] | None = None, solver: str = "fast") -> Simulation:
    """Simulate a run at its speeds (or ``speeds_km_h``).

    Parameters
    ----------
    config : a config from :func:`load_config`, or the path of a run file.
    speeds_km_h : the speeds to run instead of the config's.
    overrides : dotted-path fields to replace first (as ``--set``).
    solver : ``fast`` (default) or ``reference``.

    Returns
    -------
    Simulation
        The statistics, checks and time histories in memory; no file is written.
    """
    if isinstance(config, (str, Path)):
        cfg = load_config(config, overrides)
    else:
        cfg = config.updated(dict(overrides)) if overrides else config
    return Simulation(_simulate(cfg, solver=solver, speeds_km_h=list(speeds_km_h) if speeds_km_h else None))


@dataclass(frozen=True)
class StepResult:
    """A study step's outcome: the step's own object (its fields as the step type defines them),
    its folder, and every table it wrote (``name.csv`` -> ``tables["name"]``) as a DataFrame."""

    name: str
    type: str
    folder: Path
    outcome: Any
    tables: dict[str, pd.DataFrame] = field(default_factory=dict)


def run_study(path: str | Path, steps: Iterable[str] | None = None, jobs: int | None = None,
              out: str | Path | None = None, resume: bool = False, allow_failures: bool = False,
              smoke: bool = False) -> dict[str, StepResult]:
    """Run a study file (or a shipped study's name) as ``panto study`` does, without the report.

    Parameters
    ----------
    path : ``studies/NAME.yaml``, a path, or a shipped study's name.
    steps : the names of the steps to run (default: all, in order).
    jobs : worker processes (default: the study's ``jobs``).
    out : the output folder (default: the study's ``out``, else ``results/studies/<name>``).
    resume : reuse runs already recorded in the output folder (by input hash).
    allow_failures : return even if runs failed (their rows say why); by default a failed run
        raises :class:`~pantocli.errors.StudyError` after the steps finish.
    smoke : the study's smoke form (a coarse, quick check of the whole chain).

    Returns
    -------
    dict[str, StepResult]
        The outcomes by step name, in the order they ran.
    """
    # deferred: the study stack loads with the first study, not with simulate
    from pantocli.steps.registry import run_step

    wanted = list(steps) if steps is not None else None
    ctx = _open_study(path, out, jobs, resume, only=wanted, smoke=smoke, steps_field="steps")
    results: dict[str, StepResult] = {}
    with _held_folder(ctx):
        for step in ctx.study.config.steps:
            if wanted is not None and step.folder not in wanted:
                continue
            outcome = run_step(ctx, step)
            folder = ctx.folder(step)
            tables = {p.stem: pd.read_csv(p) for p in sorted(folder.glob("*.csv"))}
            results[step.folder] = StepResult(name=step.folder, type=step.type, folder=folder, outcome=outcome,
                                              tables=tables)
    if ctx.failures and not allow_failures:
        raise StudyError(f"{ctx.out}: {ctx.failures} run(s) failed (see status and message in each step's runs.csv); "
                         "pass allow_failures=True to keep the outcomes")
    return results


def _open_study(name: str | Path, out: str | Path | None = None, jobs: int | None = None, resume: bool = False,
                backend: str = "loky", scheduler: str | None = None, batch: int | None = None,
                only: list[str] | None = None, smoke: bool = False, quiet: bool = True, log=None,
                out_field: str = "out", steps_field: str = "--steps"):
    """Load and check a whole study (nothing written yet) and its run context: the one way both
    :func:`run_study` and ``panto study`` / ``panto <step>`` open a study. ``only``: the step
    names to run (checked against the study's); ``out_field``/``steps_field``: how an error
    names the output folder and the step list (the command line's option or the API's
    argument)."""
    # deferred: the study stack (step types, SALib, pymoo, matplotlib) loads with the first study, not with simulate
    from pantocli.steps.context import StudyContext
    from pantocli.steps.registry import step_type
    from pantocli.study.load import load_study
    from pantocli.study.preflight import preflight
    from pantocli.study.runner import Runner

    study = load_study(name, smoke=smoke)
    cfg = study.config
    if only is not None:
        names = [s.folder for s in cfg.steps]
        unknown = [w for w in only if w not in names]
        if unknown:
            raise ConfigError(f"{steps_field}: unknown step {unknown[0]!r} (steps: {', '.join(names)})")
    target = Path(out) if out else Path(cfg.out) if cfg.out else Path("results") / "studies" / cfg.name
    check_target(target, out_field if out else f"{study.path}: out")
    preflight(study, lambda kind: step_type(kind).preflight, backend=backend, scheduler=scheduler, only=only)
    runner = Runner(jobs=jobs or cfg.jobs, backend=backend, scheduler=scheduler, quiet=quiet, batch=batch, log=log)
    return StudyContext(study=study, out=target, runner=runner, resume=resume, log=log or (lambda _s: None),
                        types=step_type)


def _held_folder(ctx):
    """Hold the study's output folder for this run (one writer at a time) and mark it as ours."""

    @contextlib.contextmanager
    def hold():
        with locked(ctx.out, "study output folder"):
            if not is_ours(ctx.out):
                write_marker(ctx.out, {"kind": "study", "study_file": str(ctx.study.path.resolve())})
            yield

    return hold()
