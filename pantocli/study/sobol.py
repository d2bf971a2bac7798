"""The ``sobol`` step: variance-based sensitivity indices (Sobol' 2001, Saltelli 2010) with SALib.

Saltelli's sampling of a scrambled Sobol' sequence, N base points: N (k + 2) evaluations (first
order and total), N (2k + 2) with second order. Per factor and response: S1, the share of the
response's variance the factor explains alone; ST, its total share including every interaction;
S2 for each pair (optional); each with a bootstrap confidence interval (SALib). On the FE model or
on a fitted surface (``objective: surface``), which makes large N cheap.

Writes ``design.csv``, ``runs.csv`` (simulator), ``sobol.csv`` (and ``sobol_second_order.csv``).
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from numpy.typing import NDArray


def problem_of(names: list[str], lo, hi) -> dict:
    return {"num_vars": len(names), "names": names, "bounds": [[float(a), float(b)] for a, b in zip(lo, hi)]}


def sample(names, lo, hi, n: int, second_order: bool, seed: int) -> NDArray:
    # deferred: SALib (about 1 s to import) loads only when the method runs
    from SALib.sample import sobol as salib_sobol

    return salib_sobol.sample(problem_of(names, lo, hi), n, calc_second_order=second_order, scramble=True, seed=seed)


def analyse(names, lo, hi, Y: dict[str, NDArray], second_order: bool, resamples: int, conf_level: float,
            seed: int) -> tuple[pd.DataFrame, pd.DataFrame | None]:
    # deferred: SALib (about 1 s to import) loads only when the method runs
    from SALib.analyze import sobol as salib_sobol

    rows, pairs = [], []
    for out, y in Y.items():
        si = salib_sobol.analyze(problem_of(names, lo, hi), y, calc_second_order=second_order,
                                 num_resamples=resamples, conf_level=conf_level, seed=seed)
        order = np.argsort(-np.asarray(si["ST"]))
        rank = np.empty(len(names), int)
        rank[order] = np.arange(1, len(names) + 1)
        for j, n in enumerate(names):
            rows.append({"response": out, "factor": n, "S1": float(si["S1"][j]), "S1_conf": float(si["S1_conf"][j]),
                         "ST": float(si["ST"][j]), "ST_conf": float(si["ST_conf"][j]), "rank": int(rank[j])})
        if second_order:
            for i in range(len(names)):
                for j in range(i + 1, len(names)):
                    pairs.append({"response": out, "factor_i": names[i], "factor_j": names[j],
                                  "S2": float(si["S2"][i, j]), "S2_conf": float(si["S2_conf"][i, j])})
    return pd.DataFrame(rows), (pd.DataFrame(pairs) if second_order else None)


def runs_needed(k: int, n: int, second_order: bool) -> int:
    return n * (2 * k + 2) if second_order else n * (k + 2)
