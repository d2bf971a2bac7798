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

from pydantic import BaseModel, ValidationError

from pantocli.config.overrides import apply_overrides
from pantocli.config.schema import CatenaryConfig, LineConfig, PantographConfig, SimulationConfig
from pantocli.config.tables import read_csv
from pantocli.config.yamlio import clip, parse_yaml, read_yaml_mapping
from pantocli.errors import ConfigError
from pantocli.resources import piece_file

_PIECES = {"catenary": CatenaryConfig, "pantograph": PantographConfig}


def read_yaml(path: Path) -> dict[str, Any]:
    """Read a YAML mapping strictly (:mod:`pantocli.config.yamlio`); a clear ConfigError naming
    the file for anything else."""
    return read_yaml_mapping(path)


def _deep_merge(base: dict[str, Any], over: dict[str, Any]) -> dict[str, Any]:
    out = copy.deepcopy(base)
    for k, v in over.items():
        if isinstance(v, dict) and isinstance(out.get(k), dict):
            out[k] = _deep_merge(out[k], v)
        else:
            out[k] = copy.deepcopy(v)
    return out


def inline_profile(cat: Any, base_dir: Path, where: str) -> None:
    """Replace ``irregularity.profile_csv: FILE`` of a catenary mapping by the profile it holds
    (``irregularity.profile``: source, position_m, deviation_mm), read from FILE beside the file
    that named it. FILE is a plain relative path inside that folder (no absolute path, no ..)."""
    irr = cat.get("irregularity") if isinstance(cat, dict) else None
    if not isinstance(irr, dict) or "profile_csv" not in irr:
        return
    name = irr["profile_csv"]
    field = f"{where}: catenary.irregularity.profile_csv" if where else "irregularity.profile_csv"
    if not isinstance(name, str) or not name.strip():
        raise ConfigError(f"{field}: expected the name of a CSV file (columns position_m, deviation_mm), given "
                          f"{clip(name)}")
    rel = Path(name)
    if rel.is_absolute() or ".." in rel.parts:
        raise ConfigError(f"{field}: {clip(name)} must be a file beside the file that names it (a relative path "
                          "without ..), not an absolute path or one that climbs out")
    if "profile" in irr:
        raise ConfigError(f"{field}: give profile_csv or profile, not both")
    csv = base_dir / rel
    df = read_csv(csv, "height profile", required=["position_m", "deviation_mm"], min_rows=2)
    rest = {k: v for k, v in irr.items() if k != "profile_csv"}
    cat["irregularity"] = {**rest, "profile": {"source": str(csv), "position_m": df["position_m"].tolist(),
                                               "deviation_mm": df["deviation_mm"].tolist()}}


def inline_sections(cat: Any, base_dir: Path, where: str) -> None:
    """Resolve the catenary pieces of a line's sections in place (``sections[i].catenary``: a piece
    name, or a mapping with ``base`` and the fields that differ), found beside the file that names
    them or among the shipped pieces."""
    if not isinstance(cat, dict) or not isinstance(cat.get("sections"), list):
        return
    problems: list[str] = []
    for i, sec in enumerate(cat["sections"]):
        if not isinstance(sec, dict):
            continue
        ref = sec.get("catenary")
        overrides: dict[str, Any] = {}
        if isinstance(ref, dict):
            if "base" not in ref:
                try:
                    inline_profile(ref, base_dir, where)
                except ConfigError as exc:
                    problems += exc.problems
                continue
            overrides = {k: v for k, v in ref.items() if k != "base"}
            ref = ref["base"]
        if not isinstance(ref, str):
            problems.append(f"{where}: sections[{i}].catenary: expected a catenary file name or a mapping, given "
                            f"{clip(ref)}")
            continue
        try:
            try:
                piece_path = piece_file("catenary", ref, base_dir)
            except ConfigError as exc:
                raise ConfigError([f"catenary.sections[{i}].catenary: {m}" for m in exc.problems]) from None
            piece = read_yaml(piece_path)
            if "sections" in piece:
                raise ConfigError(f"sections[{i}].catenary: {ref!r} is itself a line of sections; a section is one "
                                  "catenary")
            inline_profile(piece, piece_path.parent, str(piece_path))
            inline_profile(overrides, base_dir, where)
        except ConfigError as exc:
            problems += [f"{where}: {m}" if not m.startswith(where) else m for m in exc.problems]
            continue
        sec["catenary"] = _deep_merge(piece, overrides)
    if problems:
        raise ConfigError(problems)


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
            problems.append(f"{path}: {kind}: expected a file name or a mapping, got {clip(ref)}")
            continue
        try:
            piece_path = piece_file(kind, ref, path.parent)
        except ConfigError as exc:
            problems.append(f"{path}: {exc}")
            continue
        piece = read_yaml(piece_path)
        if kind == "catenary":
            try:
                inline_profile(piece, piece_path.parent, str(piece_path))
                inline_profile(overrides, path.parent, str(path))
                inline_sections(piece, piece_path.parent, str(piece_path))
                inline_sections(overrides, path.parent, str(path))
            except ConfigError as exc:
                problems += exc.problems
                continue
        data[kind] = _deep_merge(piece, overrides)
        sources[kind] = piece_path if not overrides else path
    if isinstance(data.get("catenary"), dict) and sources.get("catenary") == path and "base" not in (data.get("catenary") or {}):
        try:
            inline_profile(data["catenary"], path.parent, str(path))   # a catenary given inline
            inline_sections(data["catenary"], path.parent, str(path))
        except ConfigError as exc:
            problems += exc.problems
    if problems:
        raise ConfigError(problems)
    return data, sources


def _parse_value(text: str, option: str) -> Any:
    """A command-line value as YAML (``5e-4``, ``[1, 2]``, ``true``); text that is not YAML stays text."""
    try:
        return parse_yaml(text, option)
    except ConfigError:
        return text


def parse_set_options(items: tuple[str, ...] | list[str]) -> dict[str, Any]:
    """``["a.b=1", ...]`` -> ``{"a.b": 1}``; a clear error for an item without '='."""
    out: dict[str, Any] = {}
    for item in items:
        if "=" not in item:
            raise ConfigError(f"--set: {clip(item)} must look like key=value (e.g. run.time_step_s=5e-4)")
        k, v = item.split("=", 1)
        out[k.strip()] = _parse_value(v, f"--set {k.strip()}")
    return out


def _dotted(loc: list[Any] | tuple[Any, ...]) -> str:
    out = ""
    for p in loc:
        out += f"[{p}]" if isinstance(p, int) else (f".{p}" if out else str(p))
    return out


def _covers(key: str, field: str) -> bool:
    """True when an override of ``key`` may have caused an error at ``field`` (one is inside the other)."""
    return bool(field) and (key == field or key.startswith((field + ".", field + "["))
                            or field.startswith((key + ".", key + "[")))


def blame(field: str, path: Path | str, sources: dict[str, Path] | None = None,
          overridden: dict[str, str] | None = None) -> tuple[str, str]:
    """Where a value came from: the command-line option that set it (``--set key``), the piece
    file it was read from (with the field relative to it), or the run file. Returns (where, field)."""
    for key, option in (overridden or {}).items():
        if _covers(key, field):
            where = f"{option} {key}" if option == "--set" else option
            return where, ("" if key == field and option == "--set" else field)
    top = field.split(".")[0].split("[")[0]
    if sources and top in sources and Path(sources[top]) != Path(path):
        rest = field[len(top):].lstrip(".")
        return str(sources[top]), rest
    return str(path), field


_LEADING_FIELD = re.compile(r"^([A-Za-z_][A-Za-z0-9_]*(?:\[\d+\])*(?:\.[A-Za-z_][A-Za-z0-9_]*(?:\[\d+\])*)*): ")


def format_validation_error(exc: ValidationError, path: Path | str, model: type[BaseModel],
                            sources: dict[str, Path] | None = None,
                            overridden: dict[str, str] | set[str] | None = None) -> list[str]:
    """One line per problem: ``where: field.path: what (given ...)``, with a 'did you mean'.

    ``where`` is where the value came from (:func:`blame`): a piece file, a command-line option,
    or the run file. Cross-field checks name their field at the start of their message. A given
    value is echoed cut short (:func:`pantocli.config.yamlio.clip`).
    """
    if isinstance(overridden, set):
        overridden = dict.fromkeys(overridden, "--set")
    lines = []
    for err in exc.errors():
        # a tagged union puts its tag in the location (steps[0].sobol.n, catenary.line.sections): leave it
        # out (whatever the step types are: the config layer does not name them)
        full = err["loc"]
        loc = [p for i, p in enumerate(full) if not (i >= 2 and isinstance(full[i - 1], int) and full[i - 2] == "steps"
                                                     and isinstance(p, str))
               and not (i == 1 and full[0] == "catenary" and p in ("section", "line"))]
        msg = err["msg"]
        if msg.startswith("Value error, "):
            msg = msg[len("Value error, "):]
        typ = err["type"]
        parts: list[tuple[str, str]] = []
        if typ == "value_error" and ("\n" in msg or _LEADING_FIELD.match(msg)):
            for line in msg.split("\n"):
                m = _LEADING_FIELD.match(line)
                prefix = _dotted(loc)
                if m:
                    field = f"{prefix}.{m.group(1)}" if prefix else m.group(1)
                    parts.append((field, line[m.end():]))
                else:
                    parts.append((prefix, line))
        else:
            if typ == "extra_forbidden":
                parent_fields = _fields_at(model, err["loc"][:-1])
                hint = difflib.get_close_matches(str(err["loc"][-1]), parent_fields, n=1)
                msg = "unknown field" + (f"; did you mean '{hint[0]}'?" if hint else
                                         f" (allowed: {', '.join(parent_fields)})")
            elif typ == "missing":
                msg = "required field is missing"
            elif "input" in err and typ not in ("model_type",) and not isinstance(err["input"], dict):
                msg += f" (given {clip(err['input'])})"
            parts.append((_dotted(loc), msg))
        for field, text in parts:
            where, rel = blame(field, path, sources, overridden)
            lines.append(f"{where}: {rel}: {text}" if rel else f"{where}: {text}")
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


def load_config(path: Path | str, overrides: dict[str, Any] | None = None,
                option_of: dict[str, str] | None = None) -> SimulationConfig:
    """Load a run file into a validated :class:`SimulationConfig`.

    Parameters
    ----------
    path : path of the run file.
    overrides : dotted-path fields to replace after resolving (``--set``), validated like the file.
    option_of : the command-line option each override came from (default ``--set``), for errors:
        ``{"run.speeds_km_h": "--speed-km-h"}``.
    """
    path = Path(path)
    data, sources = resolve_run_dict(path)
    labels = {k: (option_of or {}).get(k, "--set") for k in (overrides or {})}
    if overrides:
        data = apply_overrides(data, overrides, source="--set")
        inline_profile(data.get("catenary"), Path.cwd(), "--set")
    try:
        return SimulationConfig.model_validate(data)
    except ValidationError as exc:
        raise ConfigError(format_validation_error(exc, path, SimulationConfig, sources, labels)) from None


def load_piece(path: Path | str, kind: str) -> BaseModel:
    """Load a catenary or pantograph file on its own."""
    path = Path(path)
    data = read_yaml(path)
    if kind == "catenary":
        inline_profile(data, path.parent, "")
        inline_sections(data, path.parent, str(path))
        if "sections" in data:
            try:
                return LineConfig.model_validate(data)
            except ValidationError as exc:
                raise ConfigError(format_validation_error(exc, path, LineConfig)) from None
    try:
        return _PIECES[kind].model_validate(data)
    except ValidationError as exc:
        raise ConfigError(format_validation_error(exc, path, _PIECES[kind])) from None
