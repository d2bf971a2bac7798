"""The ``nsga2`` step: the Pareto front of two or more objectives, with pymoo's NSGA-II.

Objectives are responses (a response with ``aggregate: each`` gives one objective per speed:
sigma at 305 and at 380 km/h); constraints are responses with a max or min (the EN 50119 limits at
every listed speed: Fm + 3 sigma, max over the speeds, <= 350 N; Fm - 3 sigma, min, >= 0).
pymoo handles them by constrained domination (feasible first, then the smaller violation). Each
generation's population is evaluated as one batch; on the FE model every point is a run recorded
in runs.csv, and a resumed step reuses them by input hash (the same seed asks for the same points).

Writes ``evaluations.csv`` (every point, its generation, objectives, constraints, feasibility),
``pareto.csv`` (the non-dominated feasible set), ``hypervolume.csv`` (per generation, against a
fixed reference point), ``nsga2.json``; the original design (and a DE optimum of the study, if
any) evaluated beside them, for the Pareto plot.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pandas as pd
from numpy.typing import NDArray

FAILED = 1e30      # objective and violation of a point that did not evaluate: dominated by every other


def _reference_point(F: NDArray) -> NDArray:
    worst, best = F.max(axis=0), F.min(axis=0)
    span = np.where(worst > best, worst - best, np.abs(worst) + 1e-12)
    return worst + 0.1 * span


def optimise(evaluate, names: list[str], lo: NDArray, hi: NDArray, objectives: list[tuple[str, bool]],
             constraints: list[tuple[str, float | None, float | None]], population: int, generations: int,
             seed: int, reference_point: list[float] | None = None, label: str = "nsga2") -> dict[str, Any]:
    """Run NSGA-II; objectives (output, minimise), constraints (output, min, max). Returns the tables."""
    # deferred: pymoo (about 1 s to import) loads only when the method runs
    from pymoo.algorithms.moo.nsga2 import NSGA2
    from pymoo.core.callback import Callback
    from pymoo.core.problem import Problem
    from pymoo.indicators.hv import HV
    from pymoo.optimize import minimize

    records: list[dict[str, Any]] = []
    generation = [0]
    n_con = sum((lo_ is not None) + (hi_ is not None) for _, lo_, hi_ in constraints)

    def fg(X: NDArray) -> tuple[NDArray, NDArray | None]:
        generation[0] += 1
        res = evaluate(X, label=f"{label} generation {generation[0]}")
        F = np.empty((len(X), len(objectives)))
        G = np.empty((len(X), n_con))
        for j, (out, minimise) in enumerate(objectives):
            F[:, j] = res.values[out] if minimise else -res.values[out]
        c = 0
        for out, lo_, hi_ in constraints:
            if hi_ is not None:
                G[:, c] = res.values[out] - hi_
                c += 1
            if lo_ is not None:
                G[:, c] = lo_ - res.values[out]
                c += 1
        bad = ~res.ok | ~np.isfinite(F).all(axis=1) | ~np.isfinite(G).all(axis=1)
        F[bad] = FAILED
        G[bad] = FAILED
        for i, x in enumerate(X):
            row = {"generation": generation[0], **dict(zip(names, map(float, x), strict=True)),
                   "status": "ok" if not bad[i] else "failed", "message": res.messages[i]}
            row.update({o: float(v[i]) for o, v in res.values.items()})
            row["feasible"] = bool(not bad[i] and (n_con == 0 or (G[i] <= 0).all()))
            records.append(row)
        return F, (G if n_con else None)

    class _Problem(Problem):
        def __init__(self):
            super().__init__(n_var=len(names), n_obj=len(objectives), n_ieq_constr=n_con, xl=lo, xu=hi)

        def _evaluate(self, X, out, *args, **kwargs):
            F, G = fg(X)
            out["F"] = F
            if G is not None:
                out["G"] = G

    hv_rows: list[dict[str, Any]] = []
    ref: list[NDArray | None] = [None if reference_point is None else np.asarray(reference_point, float)]

    class _History(Callback):
        def notify(self, algorithm):
            opt = algorithm.opt
            F = opt.get("F")
            feas = opt.get("CV").ravel() <= 0
            F = F[feas & (F < FAILED / 10).all(axis=1)]
            if ref[0] is None and len(F):
                ref[0] = _reference_point(F)
            hv = float(HV(ref_point=ref[0])(F)) if (ref[0] is not None and len(F)) else 0.0
            hv_rows.append({"generation": algorithm.n_gen, "hypervolume": hv, "front_size": len(F),
                            "evaluations": int(algorithm.evaluator.n_eval)})

    res = minimize(_Problem(), NSGA2(pop_size=population), ("n_gen", generations), seed=seed, verbose=False,
                   callback=_History())
    evaluations = pd.DataFrame(records)
    opt = res.opt
    feas = opt.get("CV").ravel() <= 0 if opt is not None else np.zeros(0, bool)
    pareto = pd.DataFrame()
    if opt is not None and feas.any():
        X = opt.get("X")[feas]
        key = evaluations[names].to_numpy()
        rows = []
        for x in X:
            k = int(np.argmin(np.abs(key - x).sum(axis=1)))
            rows.append(evaluations.iloc[k].to_dict())
        pareto = pd.DataFrame(rows).drop(columns=["generation"]).sort_values(objectives[0][0]).reset_index(drop=True)
    return {"evaluations": evaluations, "pareto": pareto, "hypervolume": pd.DataFrame(hv_rows),
            "reference_point": None if ref[0] is None else ref[0].tolist(), "feasible_found": bool(len(pareto))}
