"""The outcome objects of the study steps: plain, frozen data (what a step computed), below the
step types that make, write and read them (:mod:`pantocli.steps`)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
from numpy.typing import NDArray

from pantocli.study.optimise import DEResult
from pantocli.study.rsm import ResponseSurface


@dataclass(frozen=True)
class DesignOutcome:
    """A design's runs (plackett-burman, ccd); a screening adds its ranked main effects."""

    folder: Path
    factors: list[str]
    coded: NDArray[np.float64]
    design: pd.DataFrame            # run_id, coded_<factor>..., <factor>... (physical)
    runs: pd.DataFrame
    info: dict                      # design.json
    effects: pd.DataFrame | None = None   # response, factor, coef_coded, effect, coef_physical, rank


@dataclass(frozen=True)
class FitOutcome:
    folder: Path
    surfaces: dict[str, ResponseSurface]
    source: str = ""                                 # the runs table fitted
    coefficients: pd.DataFrame | None = None
    anova: pd.DataFrame | None = None
    fit: pd.DataFrame | None = None                  # response, run_id, observed, predicted


@dataclass(frozen=True)
class OptimiseOutcome:
    folder: Path
    factors: list[str]
    result: DEResult | None        # None when read back from optimum.json
    optimum: dict
    history: pd.DataFrame | None = None             # generation, best_f, <factor>...
    verification: pd.DataFrame | None = None


@dataclass(frozen=True)
class SweepOutcome:
    folder: Path
    table: pd.DataFrame
    admissible: dict[str, float | None]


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
    history: pd.DataFrame | None = None       # generation, best_misfit, <unknown>...
    pieces: dict[str, str] | None = None       # calibrated_<kind>.yaml -> its text
