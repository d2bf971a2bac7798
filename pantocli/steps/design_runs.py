"""What the design steps (plackett-burman, ccd) share: a coded design run through the study's
runner (``design.csv``, ``design.json``, ``runs.csv``), read back and reported."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from pantocli.errors import ConfigError
from pantocli.io.study_io import read_json, write_table
from pantocli.io.writers import write_json
from pantocli.steps.context import StudyContext, run_specs
from pantocli.study import designs
from pantocli.study.outcomes import DesignOutcome
from pantocli.study.responses import windows_of


def run_design(ctx: StudyContext, step, kind: str, coded: np.ndarray, names: list[str],
               info: dict[str, Any]) -> DesignOutcome:
    """Run a coded design over the factors ``names`` (``info``: the design's own entries of design.json)."""
    folder = ctx.folder(step)
    responses = ctx.responses(step.responses)
    lo, hi, finfo = ctx.factor_table(names)
    phys = designs.to_physical(coded, lo, hi)
    ids = [f"{step.folder}-{i + 1:03d}" for i in range(len(coded))]
    design = pd.DataFrame({"run_id": ids})
    for j, n in enumerate(names):
        design[f"coded_{n}"] = coded[:, j]
    for j, n in enumerate(names):
        design[n] = phys[:, j]
    dinfo = {"kind": kind, "n_runs": len(coded), "factors": finfo, "responses": [r.model_dump() for r in responses],
             **info}
    # a design's runs evaluate every window the study's responses name (a later fit may use any)
    points = dataclasses.replace(ctx.point_runs(names, responses), windows_m=windows_of(ctx.study.config.responses))
    specs = [points.spec(rid, dict(zip(names, phys[i], strict=True)),
                         {**{f"coded_{n}": float(coded[i, j]) for j, n in enumerate(names)},
                          **{n: float(v) for n, v in zip(names, phys[i], strict=True)}})
             for i, rid in enumerate(ids)]
    runs = run_specs(ctx, folder, specs, responses, label=step.folder)
    return DesignOutcome(folder=folder, factors=names, coded=coded, design=design, runs=runs, info=dinfo)


def write_design(outcome: DesignOutcome, folder: Path) -> None:
    write_table(folder / "design.csv", outcome.design)
    write_json(folder / "design.json", outcome.info)
    if outcome.effects is not None:
        write_table(folder / "effects.csv", outcome.effects)


def read_design(folder: Path) -> DesignOutcome:
    for name in ("design.json", "design.csv", "runs.csv"):
        if not (folder / name).is_file():
            raise ConfigError(f"{folder / name}: missing (run the step first)")
    info = read_json(folder / "design.json")
    design = pd.read_csv(folder / "design.csv")
    names = [f["name"] for f in info["factors"]]
    effects = pd.read_csv(folder / "effects.csv") if (folder / "effects.csv").is_file() else None
    return DesignOutcome(folder=folder, factors=names, coded=design[[f"coded_{n}" for n in names]].to_numpy(float),
                         design=design, runs=pd.read_csv(folder / "runs.csv"), info=info, effects=effects)


def runs_table(runs: pd.DataFrame, design: dict[str, Any]) -> pd.DataFrame:
    names = [f["name"] for f in design["factors"]]
    resp = [x["name"] for x in design["responses"]]
    cols = ["run_id", "status", *[n for n in names if n in runs], *[x for x in resp if x in runs]]
    return runs[cols]


def report_design(r, outcome: DesignOutcome) -> None:
    """The design's factors and runs (the report's tables of a design step)."""
    r.table(pd.DataFrame(outcome.info["factors"]), "factors and levels")
    runs = outcome.runs
    r.table(runs_table(runs, outcome.info), f"runs ({(runs['status'] == 'ok').sum()} of {len(runs)} ok)")
