"""The outcome objects of the global steps and of calibrate: plain, frozen data (what a step
computed), below both the steps that make them and the io layer that writes and reads them, so
neither imports the other to name them."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
from numpy.typing import NDArray


@dataclass(frozen=True)
class MorrisOutcome:
    folder: Path
    factors: list[str]
    X: NDArray[np.float64]          # (r (k + 1), k) the points, physical
    table: pd.DataFrame             # response, factor, mu, mu_lo, mu_hi, mu_star, mu_star_conf, sigma, sigma_lo, sigma_hi, rank
    info: dict


@dataclass(frozen=True)
class SobolOutcome:
    folder: Path
    factors: list[str]
    X: NDArray[np.float64]
    table: pd.DataFrame                 # response, factor, S1, S1_conf, ST, ST_conf, rank
    second: pd.DataFrame | None         # response, factor_i, factor_j, S2, S2_conf
    info: dict


@dataclass(frozen=True)
class NSGA2Outcome:
    folder: Path
    evaluations: pd.DataFrame
    pareto: pd.DataFrame
    hypervolume: pd.DataFrame
    info: dict


@dataclass(frozen=True)
class UncertaintyOutcome:
    folder: Path
    samples: pd.DataFrame
    table: pd.DataFrame
    info: dict


@dataclass(frozen=True)
class CalibrationOutcome:
    folder: Path
    best: dict[str, float]
    residuals: pd.DataFrame
    spread: pd.DataFrame
    info: dict
