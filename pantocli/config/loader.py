"""Load run files, resolve their catenary and pantograph, apply dotted overrides, report errors.

A run file (``configs/*.yaml``)::

    name: en50318                      # optional, default: the file's stem
    catenary: en50318-2002             # configs/catenary/en50318-2002.yaml (or a path)
    pantograph:                        # a name, or a mapping with `base` and fields to override
      base: en50318-2002
      static_force_N: 120.0
    train: {pantograph_offsets_m: [0.0]}
    run: {speeds_km_h: [250, 300], window_spans: [5, 6], ...}

Every problem in a file is reported at once, each naming the file and the dotted field.
"""

from __future__ import annotations

import copy
import difflib
import re
from pathlib import Path
from typing import Any

import yaml
from pydantic import BaseModel, ValidationError

from pantocli.config.schema import CatenaryConfig, PantographConfig, SimulationConfig
from pantocli.errors import ConfigError

CONFIG_ROOT = Path(__file__).resolve().parents[2] / "configs"
_PIECES = {"catenary": CatenaryConfig, "pantograph": PantographConfig}
_TOKEN = re.compile(r"([^.\[\]]+)|\[(\d+)\]")


def read_yaml(path: Path) -> dict[str, Any]:
    """Read a YAML mapping; a clear ConfigError when the file is missing or not a mapping."""
    try:
        text = Path(path).read_text()
    except OSError as exc:
        raise ConfigError(f"{path}: cannot read file ({exc.strerror})") from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ConfigError(f"{path}: not valid YAML: {exc}".replace("\n", " ")) from None
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: expected a mapping of fields at the top, got {type(data).__name__}")
    return data


def _find_piece(kind: str, ref: str, base_dir: Path) -> Path:
    cand = [Path(ref), base_dir / ref, base_dir / kind / f"{ref}.yaml", base_dir / kind / ref,
            CONFIG_ROOT / kind / f"{ref}.yaml"]
    for c in cand:
        if c.is_file():
            return c
    known = sorted(p.stem for d in {base_dir / kind, CONFIG_ROOT / kind} if d.is_dir() for p in d.glob("*.yaml"))
    hint = difflib.get_close_matches(ref, known, n=1)
    msg = f"{kind}: no {kind} file named '{ref}' (known: {', '.join(known) or 'none'})"
    if hint:
        msg += f"; did you mean '{hint[0]}'?"
    raise ConfigError(msg)


def _deep_merge(base: dict[str, Any], over: dict[str, Any]) -> dict[str, Any]:
    out = copy.deepcopy(base)
    for k, v in over.items():
        if isinstance(v, dict) and isinstance(out.get(k), dict):
            out[k] = _deep_merge(out[k], v)
        else:
            out[k] = copy.deepcopy(v)
    return out


def resolve_run_dict(path: Path) -> tuple[dict[str, Any], dict[str, Path]]:
    """Read a run file and inline its catenary and pantograph pieces.

    Returns the resolved mapping and, for error messages, the file each top-level piece came from.
    """
    path = Path(path)
    data = read_yaml(path)
    sources: dict[str, Path] = {}
    problems: list[str] = []
    data.setdefault("name", path.stem)
    for kind in _PIECES:
        ref = data.get(kind)
        if ref is None:
            continue
        overrides: dict[str, Any] = {}
        if isinstance(ref, dict):
            if "base" not in ref:
                # a fully inline piece
                sources[kind] = path
                continue
            overrides = {k: v for k, v in ref.items() if k != "base"}
            ref = ref["base"]
        if not isinstance(ref, str):
            problems.append(f"{path}: {kind}: expected a file name or a mapping, got {ref!r}")
            continue
        try:
            piece_path = _find_piece(kind, ref, path.parent)
        except ConfigError as exc:
            problems.append(f"{path}: {exc}")
            continue
        data[kind] = _deep_merge(read_yaml(piece_path), overrides)
        sources[kind] = piece_path if not overrides else path
    if problems:
        raise ConfigError(problems)
    return data, sources


def _parse_value(text: str) -> Any:
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError:
        return text


def apply_overrides(data: dict[str, Any], changes: dict[str, Any], source: str) -> dict[str, Any]:
    """Set dotted-path fields (``a.b[2].c``) in a copy of ``data``; strings are parsed as YAML
    scalars when they come from the command line."""
    out = copy.deepcopy(data)
    problems = []
    for key, value in changes.items():
        tokens = [(m.group(1), m.group(2)) for m in _TOKEN.finditer(key)]
        if not tokens:
            problems.append(f"{source}: '{key}': empty field path")
            continue
        node: Any = out
        try:
            for i, (name, idx) in enumerate(tokens):
                last = i == len(tokens) - 1
                if name is not None:
                    if not isinstance(node, dict):
                        raise KeyError(name)
                    if last:
                        node[name] = value
                    else:
                        if name not in node:
                            node[name] = {}
                        node = node[name]
                else:
                    j = int(idx)
                    if not isinstance(node, list) or j >= len(node):
                        raise IndexError(j)
                    if last:
                        node[j] = value
                    else:
                        node = node[j]
        except (KeyError, IndexError):
            problems.append(f"{source}: '{key}': no such field or index")
    if problems:
        raise ConfigError(problems)
    return out


def parse_set_options(items: tuple[str, ...] | list[str]) -> dict[str, Any]:
    """``["a.b=1", ...]`` -> ``{"a.b": 1}``; a clear error for an item without '='."""
    out: dict[str, Any] = {}
    for item in items:
        if "=" not in item:
            raise ConfigError(f"--set: '{item}' must look like key=value (e.g. run.time_step_s=5e-4)")
        k, v = item.split("=", 1)
        out[k.strip()] = _parse_value(v)
    return out


def _dotted(loc: list[Any] | tuple[Any, ...]) -> str:
    out = ""
    for p in loc:
        out += f"[{p}]" if isinstance(p, int) else (f".{p}" if out else str(p))
    return out


def format_validation_error(exc: ValidationError, path: Path | str, model: type[BaseModel],
                            sources: dict[str, Path] | None = None,
                            overridden: set[str] | None = None) -> list[str]:
    """One line per pydantic error: ``file: field.path: what (given ...)``, with a 'did you mean'.

    A field that came from another file (a catenary or pantograph piece) is named in that file; one
    set with ``--set`` is named as such. Cross-field checks put their field first in the message.
    """
    lines = []
    for err in exc.errors():
        loc = [p for p in err["loc"]]
        full = _dotted(loc)
        where: Path | str = Path(path)
        if overridden and full in overridden:
            where = f"{path} (--set)"
        elif sources and loc and loc[0] in sources:
            where = sources[str(loc[0])]
            if where != Path(path):
                loc = loc[1:]
        dotted = _dotted(loc)
        msg = err["msg"]
        if msg.startswith("Value error, "):
            msg = msg[len("Value error, "):]
        typ = err["type"]
        if typ == "extra_forbidden":
            parent_fields = _fields_at(model, err["loc"][:-1])
            hint = difflib.get_close_matches(str(err["loc"][-1]), parent_fields, n=1)
            msg = "unknown field" + (f"; did you mean '{hint[0]}'?" if hint else
                                     f" (allowed: {', '.join(parent_fields)})")
        elif typ == "missing":
            msg = "required field is missing"
        elif "input" in err and typ not in ("model_type",) and not isinstance(err["input"], dict):
            msg += f" (given {err['input']!r})"
        lines.append(f"{where}: {dotted}: {msg}" if dotted else f"{where}: {msg}")
    return lines


def _fields_at(model: type[BaseModel], loc: tuple[Any, ...]) -> list[str]:
    cur: Any = model
    for p in loc:
        if isinstance(p, int):
            continue
        try:
            ann = cur.model_fields[p].annotation
        except (AttributeError, KeyError):
            return []
        for cand in getattr(ann, "__args__", (ann,)):
            if isinstance(cand, type) and issubclass(cand, BaseModel):
                ann = cand
                break
        cur = ann
    try:
        return list(cur.model_fields)
    except AttributeError:
        return []


def load_config(path: Path | str, overrides: dict[str, Any] | None = None) -> SimulationConfig:
    """Load a run file into a validated :class:`SimulationConfig`.

    Parameters
    ----------
    path : path of the run file.
    overrides : dotted-path fields to replace after resolving (``--set``), validated like the file.
    """
    path = Path(path)
    data, sources = resolve_run_dict(path)
    if overrides:
        data = apply_overrides(data, overrides, source=f"{path} (--set)")
    try:
        return SimulationConfig.model_validate(data)
    except ValidationError as exc:
        raise ConfigError(format_validation_error(exc, path, SimulationConfig, sources,
                                                  set(overrides) if overrides else None)) from None


def load_piece(path: Path | str, kind: str) -> BaseModel:
    """Load a catenary or pantograph file on its own."""
    path = Path(path)
    data = read_yaml(path)
    try:
        return _PIECES[kind].model_validate(data)
    except ValidationError as exc:
        raise ConfigError(format_validation_error(exc, path, _PIECES[kind])) from None
