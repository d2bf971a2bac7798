"""Everything a study can check before it runs anything or writes a file.

:func:`preflight` runs each step type's own check (its module in :mod:`pantocli.steps`, with the
helpers here: every design point validated against the model schema, so that a factor range that
puts some run outside what the model allows is refused up front, naming the step and the point;
DE's strategy and population; enough runs for a surface; sweep variants' overrides at every
speed), builds the catenary at the extremes of every factor that changes it (a pre-sag or
encumbrance that the static design cannot meet), and tries the Dask scheduler. Problems are reported all at once,
each naming the study file and the field.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable
from typing import Any

import numpy as np
from pydantic import ValidationError

from pantocli.config.overrides import apply_overrides
from pantocli.config.schema import SimulationConfig
from pantocli.config.yamlio import clip
from pantocli.errors import ConfigError, ModelError
from pantocli.model.catenary import build_model
from pantocli.simulation import check_solver
from pantocli.study import designs
from pantocli.study.load import Study
from pantocli.study.runner import check_scheduler

# a step type's own check: (study, step, where, known) -> problems (see preflight)
StepCheck = Callable[[Study, Any, str, dict[str, Any]], list[str]]

# scipy.optimize.differential_evolution's strategies (its docstring; checked against scipy in a test)
DE_STRATEGIES = ("best1bin", "best1exp", "rand1bin", "rand1exp", "rand2bin", "rand2exp", "randtobest1bin",
                 "randtobest1exp", "currenttobest1bin", "currenttobest1exp", "best2exp", "best2bin")
MAX_CORNERS = 256   # the corners of a DE box are validated up to 8 factors


def _first_error(exc: ValidationError) -> str:
    e = exc.errors()[0]
    msg = e["msg"].removeprefix("Value error, ").split("\n")[0]
    loc = ".".join(str(p) for p in e["loc"])
    return f"{loc}: {msg}" if loc else msg


def check_point(study: Study, overrides: dict[str, Any], speeds: list[float]) -> str | None:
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


def design_points(study: Study, names: list[str], coded: np.ndarray) -> list[dict[str, float]]:
    lo = np.array([study.levels[n][0] for n in names])
    hi = np.array([study.levels[n][2] for n in names])
    phys = designs.to_physical(coded, lo, hi)
    return [{study.config.factor(n).path: float(v) for n, v in zip(names, row, strict=True)} for row in phys]


def corners(study: Study, names: list[str], speeds: list[float], where: str, what: str) -> list[str]:
    """The first corner of the factors' box that is not a valid model (checked up to 8 factors)."""
    if 2 ** len(names) > MAX_CORNERS or not speeds:
        return []
    corners = np.array(list(itertools.product([-1.0, 1.0], repeat=len(names))))
    for point in design_points(study, names, corners):
        err = check_point(study, point, speeds)
        if err:
            shown = ", ".join(f"{p} = {v:.6g}" for p, v in point.items())
            return [f"{where}: the corner ({shown}) of {what} is not a valid model: {err}; narrow the ranges"]
    return []


def response_speeds(study: Study, names: list[str] | None) -> list[float]:
    cfg = study.config
    rs = [cfg.response(n) for n in names] if names else list(cfg.responses)
    return sorted({v for r in rs for v in r.speeds})


def preflight(study: Study, checks: Callable[[str], StepCheck | None] = lambda _kind: None, backend: str = "loky",
              scheduler: str | None = None, only: list[str] | None = None) -> None:
    """Raise one ConfigError listing every problem the study would meet before running anything.

    ``checks``: each step type's own check (``StepType.preflight``: ``(study, step, where, known)
    -> problems``), looked up by ``type:``; ``known`` is shared along the steps (a design step
    notes its run count there for the fit that follows it)."""
    problems: list[str] = []
    known: dict[str, Any] = {}
    for i, step in enumerate(study.config.steps):
        if only and step.folder not in only:
            continue
        check = checks(step.type)
        if check is not None:
            problems += check(study, step, f"{study.path}: steps[{i}] ({step.folder})", known)
    problems += _catenary_extremes(study)
    try:
        check_solver(study.base, study.config.solver)
    except ModelError as exc:
        problems.append(f"{study.path}: base_config: {exc}")
    if backend == "dask":
        try:
            check_scheduler(scheduler)
        except ConfigError as exc:
            problems += exc.problems
    if problems:
        raise ConfigError(problems)


def design_points_valid(study: Study, step, names: list[str], coded: np.ndarray, where: str) -> list[str]:
    """The first design point of a design step that is not a valid model, and how many are not."""
    speeds = response_speeds(study, step.responses)
    bad = []
    for k, point in enumerate(design_points(study, names, coded)):
        err = check_point(study, point, speeds)
        if err:
            bad.append((k, point, err))
    if not bad:
        return []
    k, point, err = bad[0]
    shown = ", ".join(f"{p} = {v:.6g}" for p, v in point.items())
    return [f"{where}: {len(bad)} of {len(coded)} design points are not valid models; run "
            f"{k + 1} ({shown}): {err}; narrow the factors' ranges"]


def global_factors_valid(study: Study, step, wanted: list[str] | None, where: str) -> list[str]:
    """A global step's factors: each parameter once, and the corners of their box valid models."""
    cfg = study.config
    names = step.factors or [f.name for f in cfg.factors]
    paths = [cfg.factor(n).path for n in names]
    dup = {p for p in paths if paths.count(p) > 1}
    if dup:
        return [f"{where}.factors: two factors set {sorted(dup)[0]}; give each parameter once"]
    if step.objective == "simulator":
        return corners(study, names, response_speeds(study, wanted), where, "the factors' box")
    return []


def de_settings_valid(step, n_factors: int, where: str) -> list[str]:
    """DE's strategy is scipy's, and a generation has at least 5 trial vectors."""
    problems = []
    if step.strategy not in DE_STRATEGIES:
        problems.append(f"{where}.strategy: {clip(step.strategy)} is not a DE strategy of scipy (allowed: "
                        f"{', '.join(DE_STRATEGIES)})")
    if step.popsize * n_factors < 5:
        problems.append(f"{where}.popsize: {step.popsize} x {n_factors} factor(s) = "
                        f"{step.popsize * n_factors} trial vectors a generation; scipy needs at least 5")
    return problems


def _catenary_extremes(study: Study) -> list[str]:
    """Build the catenary at each catenary factor's low and high level: the static design (pre-sag,
    encumbrance) must hold there, or every run at that level would fail."""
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
