"""The study report: one self-contained HTML page (figures embedded) and a Markdown version, built
from a study's output folder alone: the study file and model from the first manifest, then each
step's section from its type (:attr:`StepType.report`, given the outcome its reader gets back)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pandas as pd
import yaml

from pantocli.errors import ConfigError
from pantocli.plot.report import Report, model_data
from pantocli.steps.registry import all_types


def _read_json(p: Path) -> Any:
    return json.loads(p.read_text())


def build_report(folder: Path) -> Report:
    folder = Path(folder)
    manifests = sorted(folder.glob("*/manifest.json"))
    if not manifests:
        raise ConfigError(f"{folder}: no study steps here (no */manifest.json): give a study's output folder")
    first = _read_json(manifests[0])
    study = yaml.safe_load(first["study_text"])
    kinds = {(s.get("name") or s["type"]): s["type"] for s in study.get("steps", [])}
    steps = [s for s in kinds if (folder / s / "manifest.json").is_file()]
    types = all_types()
    outcomes: dict[str, Any] = {}

    def outcome(name: str) -> Any:
        """The outcome of a step of this study, read back from its folder (once)."""
        if name not in outcomes:
            outcomes[name] = types[kinds[name]].read(folder / name)
        return outcomes[name]

    context = {"study_folder": folder, "study": study, "steps": steps, "kinds": kinds, "outcome": outcome}
    r = Report(title=f"Study report: {study.get('name', folder.name)}")
    r.para(f"Output folder: {folder}. Steps: {', '.join(steps)}.")
    r.heading("Study file")
    r.pre(first["study_text"])
    r.heading("Model")
    model_data(r, first["base_config"])
    for name in steps:
        m = _read_json(folder / name / "manifest.json")
        kind = kinds[name]
        r.heading(f"{name} ({kind})")
        entry = types.get(kind)
        if entry is not None and entry.report is not None:
            entry.report(r, outcome(name), context)
        r.para(f"Step ran {m['started']} to {m['ended']} with {m['jobs']} job(s).")
    r.heading("Provenance")
    prov = {k: first[k] for k in ("tool", "version", "python", "study_file", "study_sha256", "base_config_file",
                                   "seed", "host", "cores_available") if k in first}
    prov.update({f"package {k}": v for k, v in first["packages"].items()})
    r.table(pd.DataFrame(list(prov.items()), columns=["item", "value"]))
    return r
