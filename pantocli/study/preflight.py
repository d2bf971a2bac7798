"""Everything a study can check before it runs anything or writes a file.

:func:`preflight` builds every design the study's steps will run and validates each design point
against the model schema (so a factor range that puts some run outside what the model allows is
refused up front, naming the step and the point), checks every step's settings (DE strategy and
population, enough runs for a surface, sweep variants' overrides at every speed), builds the
catenary at the extremes of every factor that changes it (a pre-sag or encumbrance that the
static design cannot meet), and tries the Dask scheduler. Problems are reported all at once,
each naming the study file and the field.
"""

from __future__ import annotations

import itertools
from typing import Any

import numpy as np
from pydantic import ValidationError

from pantocli.config.overrides import apply_overrides
from pantocli.config.schema import SimulationConfig
from pantocli.config.yamlio import clip
from pantocli.errors import ConfigError, ModelError
from pantocli.study import designs
from pantocli.study.load import Study
from pantocli.study.schema import (
    CalibrateStep,
    CCDStep,
    FitRSMStep,
    MorrisStep,
    NSGA2Step,
    OptimiseDEStep,
    PlackettBurmanStep,
    SobolStep,
    SweepStep,
    UncertaintyStep,
)

# scipy.optimize.differential_evolution's strategies (its docstring; checked against scipy in a test)
DE_STRATEGIES = ("best1bin", "best1exp", "rand1bin", "rand1exp", "rand2bin", "rand2exp", "randtobest1bin",
                 "randtobest1exp", "currenttobest1bin", "currenttobest1exp", "best2exp", "best2bin")
MAX_CORNERS = 256   # the corners of a DE box are validated up to 8 factors


def _first_error(exc: ValidationError) -> str:
    e = exc.errors()[0]
    msg = e["msg"].removeprefix("Value error, ").split("\n")[0]
    loc = ".".join(str(p) for p in e["loc"])
    return f"{loc}: {msg}" if loc else msg


def _check_point(study: Study, overrides: dict[str, Any], speeds: list[float]) -> str | None:
    """None when the base config with these overrides at these speeds is a valid model."""
    data = study.base.model_dump(mode="json")
    try:
        data = apply_overrides(data, {**overrides, "run.speeds_km_h": list(speeds)}, source="override")
        SimulationConfig.model_validate(data)
    except ValidationError as exc:
        return _first_error(exc)
    except ConfigError as exc:
        return str(exc).removeprefix("override: ")
    return None


def _design_points(study: Study, names: list[str], coded: np.ndarray) -> list[dict[str, float]]:
    lo = np.array([study.levels[n][0] for n in names])
    hi = np.array([study.levels[n][2] for n in names])
    phys = designs.to_physical(coded, lo, hi)
    return [{study.config.factor(n).path: float(v) for n, v in zip(names, row, strict=True)} for row in phys]


def _corners(study: Study, names: list[str], speeds: list[float], where: str, what: str) -> list[str]:
    """The first corner of the factors' box that is not a valid model (checked up to 8 factors)."""
    if 2 ** len(names) > MAX_CORNERS or not speeds:
        return []
    corners = np.array(list(itertools.product([-1.0, 1.0], repeat=len(names))))
    for point in _design_points(study, names, corners):
        err = _check_point(study, point, speeds)
        if err:
            shown = ", ".join(f"{p} = {v:.6g}" for p, v in point.items())
            return [f"{where}: the corner ({shown}) of {what} is not a valid model: {err}; narrow the ranges"]
    return []


def _response_speeds(study: Study, names: list[str] | None) -> list[float]:
    cfg = study.config
    rs = [cfg.response(n) for n in names] if names else list(cfg.responses)
    return sorted({v for r in rs for v in r.speeds})


def preflight(study: Study, backend: str = "loky", scheduler: str | None = None,
              only: list[str] | None = None) -> None:
    """Raise one ConfigError listing every problem the study would meet before running anything."""
    cfg, path = study.config, study.path
    problems: list[str] = []
    n_runs: dict[str, int] = {}
    for i, step in enumerate(cfg.steps):
        where = f"{path}: steps[{i}] ({step.folder})"
        if only and step.folder not in only:
            continue
        if isinstance(step, (PlackettBurmanStep, CCDStep)):
            names = step.factors or [f.name for f in cfg.factors]
            try:
                if isinstance(step, PlackettBurmanStep):
                    coded = designs.plackett_burman(len(names), step.runs)
                else:
                    coded, _ = designs.central_composite(len(names), step.alpha, step.variant, step.center_points)
            except ValueError as exc:
                problems.append(f"{where}: {exc}")
                continue
            n_runs[step.folder] = len(coded)
            speeds = _response_speeds(study, step.responses)
            bad = []
            for k, point in enumerate(_design_points(study, names, coded)):
                err = _check_point(study, point, speeds)
                if err:
                    bad.append((k, point, err))
            if bad:
                k, point, err = bad[0]
                shown = ", ".join(f"{p} = {v:.6g}" for p, v in point.items())
                problems.append(f"{where}: {len(bad)} of {len(coded)} design points are not valid models; run "
                                f"{k + 1} ({shown}): {err}; narrow the factors' ranges")
        elif isinstance(step, FitRSMStep):
            k = len(next((s.factors for s in cfg.steps if s.folder == step.design and s.factors), None)
                     or cfg.factors)
            terms = 1 + 2 * k + k * (k - 1) // 2
            have = n_runs.get(step.design)
            if have is not None and have < terms + 1:
                problems.append(f"{where}.design: '{step.design}' has {have} runs; a full quadratic in {k} factors "
                                f"has {terms} terms and needs at least {terms + 1} runs (use a ccd step)")
        elif isinstance(step, OptimiseDEStep):
            if step.strategy not in DE_STRATEGIES:
                problems.append(f"{where}.strategy: {clip(step.strategy)} is not a DE strategy of scipy (allowed: "
                                f"{', '.join(DE_STRATEGIES)})")
            names = step.factors or [f.name for f in cfg.factors]
            if step.popsize * len(names) < 5:
                problems.append(f"{where}.popsize: {step.popsize} x {len(names)} factor(s) = "
                                f"{step.popsize * len(names)} trial vectors a generation; scipy needs at least 5")
            if step.objective == "simulator":
                speeds = _response_speeds(study, [step.response] + [c.response for c in step.constraints])
                problems += _corners(study, names, speeds, where, "the search box")
        elif isinstance(step, (MorrisStep, SobolStep, NSGA2Step)):
            names = step.factors or [f.name for f in cfg.factors]
            paths = [cfg.factor(n).path for n in names]
            dup = {p for p in paths if paths.count(p) > 1}
            if dup:
                problems.append(f"{where}.factors: two factors set {sorted(dup)[0]}; give each parameter once")
            if isinstance(step, NSGA2Step):
                wanted = [o.response for o in step.objectives] + [c.response for c in step.constraints]
            else:
                wanted = step.responses
            if step.objective == "simulator" and not dup:
                problems += _corners(study, names, _response_speeds(study, wanted), where, "the factors' box")
        elif isinstance(step, CalibrateStep):
            if step.strategy not in DE_STRATEGIES:
                problems.append(f"{where}.strategy: {clip(step.strategy)} is not a DE strategy of scipy")
            speeds = sorted({t.speed_km_h for t in step.targets})
            if step.measured is not None:
                from pantocli.io.records import read_record

                try:
                    rec = read_record((path.parent / step.measured.file), step.measured.speed_km_h, None,
                                      study.base.run.filter_cutoff_Hz, study.base.run.element_length_m)
                    speeds.append(rec.speed_km_h)
                except ConfigError as exc:
                    problems += [f"{where}.measured.file: {p}" for p in exc.problems]
            problems += _corners(study, list(step.unknowns), sorted(set(speeds)), where, "the unknowns' box")
        elif isinstance(step, UncertaintyStep):
            sections = getattr(study.base.catenary, "sections", None)
            if step.line is not None and sections is not None:
                problems.append(f"{where}.line: line tolerances draw one catenary's irregularity; the base config's "
                                f"catenary is a line of tension sections ({', '.join(s.name for s in sections)}), "
                                "which this step does not scatter yet: give tolerances of factors, or run it on one "
                                "section's run file")
            if step.objective == "simulator" and step.design.set is not None:
                speeds = _response_speeds(study, step.responses)
                point = {cfg.factor(n).path: v for n, v in step.design.set.items()}
                err = _check_point(study, point, speeds)
                if err:
                    problems.append(f"{where}.design.set: not a valid model: {err}")
        elif isinstance(step, SweepStep):
            for j, var in enumerate(step.variants):
                for v in step.speeds_km_h:
                    err = _check_point(study, dict(var.set), [v])
                    if err:
                        problems.append(f"{where}.variants[{j}] ({var.name}): at {v:g} km/h: {err}")
                        break
    problems += _catenary_extremes(study)
    if backend == "dask":
        from pantocli.study.runner import check_scheduler

        try:
            check_scheduler(scheduler)
        except ConfigError as exc:
            problems += exc.problems
    if problems:
        raise ConfigError(problems)


def _catenary_extremes(study: Study) -> list[str]:
    """Build the catenary at each catenary factor's low and high level: the static design (pre-sag,
    encumbrance) must hold there, or every run at that level would fail."""
    from pantocli.model.catenary import build_model

    out = []
    for i, f in enumerate(study.config.factors):
        if not (f.path.startswith("catenary.") or f.path in ("run.element_length_m", "run.gravity_m_s2")):
            continue
        for label, v in (("low", study.levels[f.name][0]), ("high", study.levels[f.name][2])):
            try:
                cfg = study.base.updated({f.path: v})
                build_model(cfg.catenary, cfg.run)
            except ModelError as exc:
                out.append(f"{study.path}: factors[{i}].{label}: {f.path} = {v:g}: {exc}")
            except (ValidationError, ConfigError):
                pass   # reported by the factor checks of load_study
    return out
