"""Load and check a study file: schema, factor paths against the base config, factor levels."""

from __future__ import annotations

import copy
import difflib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pydantic import ValidationError

from pantocli.config.loader import format_validation_error, load_config, read_yaml
from pantocli.config.overrides import apply_overrides, get_path
from pantocli.config.schema import SimulationConfig
from pantocli.errors import ConfigError
from pantocli.resources import study_file
from pantocli.study.schema import STEP_SCHEMAS, StudyConfig


@dataclass(frozen=True)
class Study:
    """A validated study with its base config resolved and each factor's levels in config units."""

    path: Path
    text: str
    config: StudyConfig
    base: SimulationConfig
    base_path: Path
    levels: dict[str, tuple[float, float, float]]   # name -> (low, base, high)


def resolve_study_path(name: str | Path) -> Path:
    """A study file: a path, or a name in ./studies or the shipped studies (pantocli.resources)."""

    return study_file(str(name))


# --smoke, where the study file says nothing: a coarse mesh, a longer step, and tiny samples (each
# step type's schema says how its own shrink: StepSchema.smoke)
SMOKE_SET = {"run.element_length_m": 1.0, "run.time_step_s": 2e-3}


def _smoke(data: dict[str, Any], cfg: StudyConfig) -> tuple[dict[str, Any], dict[str, Any]]:
    """The study's data in smoke form, and the base config overrides."""
    block = cfg.smoke
    out = copy.deepcopy(data)
    out["name"] = f"{cfg.name}-smoke"
    if cfg.out:
        out["out"] = f"{cfg.out}-smoke"
    for st in out["steps"]:
        name = st.get("name") or st["type"]
        st.update(STEP_SCHEMAS[st["type"]].smoke(st))
        if block and name in block.steps:
            st.update(block.steps[name])
    return out, {**SMOKE_SET, **(block.set if block else {})}


def load_study(name: str | Path, smoke: bool = False) -> Study:
    path = resolve_study_path(name)
    data = read_yaml(path)
    text = path.read_text(encoding="utf-8")
    try:
        cfg = StudyConfig.model_validate(data)
    except ValidationError as exc:
        raise ConfigError(format_validation_error(exc, path, StudyConfig)) from None
    base_overrides: dict[str, Any] = {}
    if cfg.smoke is not None:   # a smoke: block names steps of this study, checked whether or not --smoke is given
        names = [st.name or st.type for st in cfg.steps]
        bad = [n for n in cfg.smoke.steps if n not in names]
        if bad:
            hint = difflib.get_close_matches(bad[0], names, n=1)
            raise ConfigError(f"{path}: smoke.steps: '{bad[0]}' is not a step of this study (steps: {', '.join(names)})"
                              + (f"; did you mean '{hint[0]}'?" if hint else ""))
    if smoke:
        data, base_overrides = _smoke(data, cfg)
        try:
            cfg = StudyConfig.model_validate(data)
        except ValidationError as exc:
            raise ConfigError([f"{line} (in smoke form)" for line in format_validation_error(exc, path, StudyConfig)]) \
                from None
    base_path = (path.parent / cfg.base_config).resolve()
    if not base_path.is_file():
        raise ConfigError(f"{path}: base_config: no such file '{cfg.base_config}' (looked at {base_path})")
    if base_path.suffix.lower() not in (".yaml", ".yml"):
        raise ConfigError(f"{path}: base_config: '{cfg.base_config}' is not a run file (a .yaml file is expected)")
    try:
        base = load_config(base_path, base_overrides or None, dict.fromkeys(base_overrides, f"{path}: smoke.set"))
    except ConfigError as exc:
        raise ConfigError([f"{path}: base_config: {p}" for p in exc.problems]) from None
    dumped = base.model_dump(mode="json")
    problems, levels = [], {}
    for i, f in enumerate(cfg.factors):
        try:
            value = get_path(dumped, f.path)
        except (KeyError, IndexError, TypeError):
            problems.append(f"{path}: factors[{i}].path: '{f.path}' is not a field of the base config")
            continue
        if not isinstance(value, (int, float)) or isinstance(value, bool):
            problems.append(f"{path}: factors[{i}].path: '{f.path}' is not a number (given {value!r})")
            continue
        lo, hi = (f.low, f.high) if f.percent is None else (value * (1 - f.percent / 100), value * (1 + f.percent / 100))
        assert lo is not None and hi is not None
        if lo >= hi:
            problems.append(f"{path}: factors[{i}]: low ({lo:g}) must be below high ({hi:g})")
            continue
        for label, v in (("low", lo), ("high", hi)):
            try:
                SimulationConfig.model_validate(apply_overrides(dumped, {f.path: v}, source=str(path)))
            except ValidationError as exc:
                msg = exc.errors()[0]["msg"].removeprefix("Value error, ")
                problems.append(f"{path}: factors[{i}].{label}: {f.path} = {v:g} is not a valid model: {msg}")
        levels[f.name] = (float(lo), float(value), float(hi))
    for i, r in enumerate(cfg.responses):
        if r.pantograph > len(base.train.pantograph_offsets_m):
            problems.append(f"{path}: responses[{i}].pantograph: {r.pantograph} but the train has "
                            f"{len(base.train.pantograph_offsets_m)}")
        if r.window_m is not None:
            a, b = r.window_m
            run = base.run
            end = base.catenary.length_m if run.end_position_m is None else run.end_position_m
            lead_end = end - base.train.pantograph_offsets_m[r.pantograph - 1] if r.pantograph <= len(
                base.train.pantograph_offsets_m) else end
            if a < run.start_position_m or b > lead_end:
                problems.append(f"{path}: responses[{i}].window_m: [{a:g}, {b:g}] m is not all run over: the base "
                                f"config's pantograph {r.pantograph} runs from {run.start_position_m:g} to "
                                f"{lead_end:g} m")
            anchors = [(n, x) for n, x in getattr(base.catenary, "anchors_m", []) if a + 1e-3 < x < b - 1e-3]
            if anchors:
                problems.append(f"{path}: responses[{i}].window_m: [{a:g}, {b:g}] m holds the anchor of section "
                                f"{anchors[0][0]} at {anchors[0][1]:g} m; put the window on the overlap's spans")
    if problems:
        raise ConfigError(problems)
    return Study(path=path, text=text, config=cfg, base=base, base_path=base_path, levels=levels)
