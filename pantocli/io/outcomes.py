"""The files of the global steps (morris, sobol, nsga2, uncertainty): one writer and one reader per
file. The readers give back the step's outcome object, for ``--resume``, later steps, ``panto
plot`` and ``panto report``."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from pantocli.errors import ConfigError
from pantocli.io.study_io import write_table
from pantocli.io.writers import write_json
from pantocli.study.outcomes import (
    CalibrationOutcome,
    MorrisOutcome,
    NSGA2Outcome,
    SobolOutcome,
    UncertaintyOutcome,
)


def _need(path: Path) -> Path:
    if not path.is_file():
        raise ConfigError(f"{path}: missing (run the step first)")
    return path


def _points(folder: Path, X: np.ndarray, factors: list[str], name: str = "design.csv") -> None:
    write_table(folder / name, pd.DataFrame(X, columns=factors))


# morris.csv, design.csv, morris.json ---------------------------------------------------------------

def write_morris(outcome, folder: Path) -> None:
    _points(folder, outcome.X, outcome.factors)
    write_table(folder / "morris.csv", outcome.table)
    write_json(folder / "morris.json", outcome.info)


def read_morris(folder: Path):
    info = json.loads(_need(folder / "morris.json").read_text())
    X = pd.read_csv(_need(folder / "design.csv"))[info["factors"]].to_numpy(float)
    return MorrisOutcome(folder=folder, factors=info["factors"], X=X, table=pd.read_csv(_need(folder / "morris.csv")),
                         info=info)


# sobol.csv, sobol_second_order.csv, design.csv, sobol.json -----------------------------------------

def write_sobol(outcome, folder: Path) -> None:
    _points(folder, outcome.X, outcome.factors)
    write_table(folder / "sobol.csv", outcome.table)
    if outcome.second is not None:
        write_table(folder / "sobol_second_order.csv", outcome.second)
    write_json(folder / "sobol.json", outcome.info)


def read_sobol(folder: Path):
    info = json.loads(_need(folder / "sobol.json").read_text())
    X = pd.read_csv(_need(folder / "design.csv"))[info["factors"]].to_numpy(float)
    second = pd.read_csv(folder / "sobol_second_order.csv") if (folder / "sobol_second_order.csv").is_file() else None
    return SobolOutcome(folder=folder, factors=info["factors"], X=X, table=pd.read_csv(_need(folder / "sobol.csv")),
                        second=second, info=info)


# evaluations.csv, pareto.csv, hypervolume.csv, nsga2.json ------------------------------------------

def write_nsga2(outcome, folder: Path) -> None:
    write_table(folder / "evaluations.csv", outcome.evaluations)
    write_table(folder / "pareto.csv", outcome.pareto)
    write_table(folder / "hypervolume.csv", outcome.hypervolume)
    write_json(folder / "nsga2.json", outcome.info)


def read_nsga2(folder: Path):
    return NSGA2Outcome(folder=folder, evaluations=pd.read_csv(_need(folder / "evaluations.csv")),
                        pareto=_read_maybe_empty(_need(folder / "pareto.csv")),
                        hypervolume=pd.read_csv(_need(folder / "hypervolume.csv")),
                        info=json.loads(_need(folder / "nsga2.json").read_text()))


def _read_maybe_empty(path: Path) -> pd.DataFrame:
    try:
        return pd.read_csv(path)
    except pd.errors.EmptyDataError:
        return pd.DataFrame()


# samples.csv, uncertainty.csv, uncertainty.json --------------------------------------------------

def write_uncertainty(outcome, folder: Path) -> None:
    write_table(folder / "samples.csv", outcome.samples)
    write_table(folder / "uncertainty.csv", outcome.table)
    write_json(folder / "uncertainty.json", outcome.info)


def read_uncertainty(folder: Path):
    return UncertaintyOutcome(folder=folder, samples=pd.read_csv(_need(folder / "samples.csv")),
                              table=pd.read_csv(_need(folder / "uncertainty.csv")),
                              info=json.loads(_need(folder / "uncertainty.json").read_text()))


# calibration.json, residuals.csv, spread.csv, calibrated_<piece>.yaml --------------------------------

def write_calibration(outcome, folder: Path, pieces: dict[str, tuple[str, dict[str, Any]]]) -> None:
    import yaml

    from pantocli.io.writers import atomic_write

    write_table(folder / "residuals.csv", outcome.residuals)
    write_table(folder / "spread.csv", outcome.spread)
    for kind, (header, data) in pieces.items():
        text = header + yaml.safe_dump(data, sort_keys=False)
        atomic_write(folder / f"calibrated_{kind}.yaml", lambda fh, text=text: fh.write(text))
    write_json(folder / "calibration.json", outcome.info)


def read_calibration(folder: Path):
    info = json.loads(_need(folder / "calibration.json").read_text())
    return CalibrationOutcome(folder=folder, best=info["best"], residuals=pd.read_csv(_need(folder / "residuals.csv")),
                              spread=pd.read_csv(_need(folder / "spread.csv")), info=info)

