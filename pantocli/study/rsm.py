"""Full quadratic response surfaces: least squares, ANOVA, R^2, adjusted and predicted R^2.

Model in coded units z (z = (x - centre) / half-range)::

    y = b0 + sum_i b_i z_i + sum_i b_ii z_i^2 + sum_{i<j} b_ij z_i z_j

with p = 1 + 2k + k(k-1)/2 terms. ANOVA: SSR = sum (yhat - ybar)^2 on p - 1 degrees of freedom,
SSE = sum (y - yhat)^2 on n - p, SST on n - 1; F0 = MSR / MSE against F(0.01; p-1, n-p).
Predicted R^2 from PRESS = sum (e_i / (1 - h_ii))^2. The physical-unit coefficients are the same
polynomial expanded in x (exact algebra, no refit).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy import special


def term_names(factors: list[str]) -> list[str]:
    k = len(factors)
    names = ["1", *factors, *[f"{f}^2" for f in factors]]
    names += [f"{factors[i]}*{factors[j]}" for i, j in itertools.combinations(range(k), 2)]
    return names


def model_matrix(z: NDArray[np.float64]) -> NDArray[np.float64]:
    """Columns: 1, z_i, z_i^2, z_i z_j (i < j); shape (n, p)."""
    z = np.atleast_2d(np.asarray(z, dtype=float))
    n, k = z.shape
    cols = [np.ones(n)] + [z[:, i] for i in range(k)] + [z[:, i] ** 2 for i in range(k)]
    cols += [z[:, i] * z[:, j] for i, j in itertools.combinations(range(k), 2)]
    return np.column_stack(cols)


@dataclass(frozen=True)
class ResponseSurface:
    """A fitted quadratic surface of one response; loadable again from its dict."""

    response: str
    factors: list[str]
    low: list[float]
    high: list[float]
    coef_coded: list[float]
    coef_physical: list[float]
    n_runs: int
    stats: dict[str, Any]

    @property
    def terms(self) -> list[str]:
        return term_names(self.factors)

    def coded(self, x: NDArray[np.float64]) -> NDArray[np.float64]:
        lo, hi = np.asarray(self.low), np.asarray(self.high)
        return (np.asarray(x, dtype=float) - (lo + hi) / 2) / ((hi - lo) / 2)

    def predict(self, x_physical: NDArray[np.float64]) -> NDArray[np.float64]:
        """Prediction at physical points, shape (n, k) or (k,)."""
        x = np.asarray(x_physical, dtype=float)
        # a row-wise sum, not a matrix product: a point predicts the same bits alone or in a batch
        out = (model_matrix(self.coded(np.atleast_2d(x))) * np.asarray(self.coef_coded)).sum(axis=1)
        return out if x.ndim == 2 else out[0]

    def to_dict(self) -> dict[str, Any]:
        return {"response": self.response, "factors": self.factors, "low": self.low, "high": self.high,
                "terms": self.terms, "coef_coded": self.coef_coded, "coef_physical": self.coef_physical,
                "n_runs": self.n_runs, "stats": self.stats}

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> ResponseSurface:
        return cls(response=d["response"], factors=list(d["factors"]), low=list(d["low"]), high=list(d["high"]),
                   coef_coded=list(d["coef_coded"]), coef_physical=list(d["coef_physical"]),
                   n_runs=int(d["n_runs"]), stats=d["stats"])


class TooFewRunsError(ValueError):
    pass


def coded_to_physical(coef: NDArray[np.float64], low: NDArray[np.float64], high: NDArray[np.float64]) -> NDArray[np.float64]:
    """Expand the coded polynomial in physical units (same term order)."""
    k = len(low)
    lo, hi = np.asarray(low, float), np.asarray(high, float)
    c, d = (lo + hi) / 2, (hi - lo) / 2
    b0, b = coef[0], coef[1:1 + k]
    B = np.diag(coef[1 + k:1 + 2 * k]).astype(float)
    for t, (i, j) in enumerate(itertools.combinations(range(k), 2)):
        B[i, j] = B[j, i] = coef[1 + 2 * k + t] / 2
    Q = B / np.outer(d, d)
    g = b / d
    out = [b0 - g @ c + c @ Q @ c, *(g - 2 * Q @ c), *np.diag(Q)]
    out += [2 * Q[i, j] for i, j in itertools.combinations(range(k), 2)]
    return np.asarray(out)


def fit(response: str, factors: list[str], x_physical: NDArray[np.float64], y: NDArray[np.float64],
        low: list[float], high: list[float]) -> ResponseSurface:
    """Least-squares fit of the full quadratic; raises TooFewRunsError when n < p."""
    x = np.asarray(x_physical, dtype=float)
    y = np.asarray(y, dtype=float)
    lo, hi = np.asarray(low, float), np.asarray(high, float)
    z = (x - (lo + hi) / 2) / ((hi - lo) / 2)
    X = model_matrix(z)
    n, p = X.shape
    if n < p:
        raise TooFewRunsError(f"a full quadratic in {len(factors)} factors has {p} terms; {n} runs are too few "
                              f"(a central composite design of {len(factors)} factors has "
                              f"{2 ** len(factors) + 2 * len(factors) + 1})")
    if np.linalg.matrix_rank(X) < p:
        raise TooFewRunsError(f"the design cannot separate the {p} terms of a full quadratic (rank "
                              f"{np.linalg.matrix_rank(X)}); a two-level design fits main effects only")
    XtX_inv = np.linalg.inv(X.T @ X)
    beta = XtX_inv @ X.T @ y
    yhat = X @ beta
    resid = y - yhat
    ybar = y.mean()
    sst = float(np.sum((y - ybar) ** 2))
    sse = float(np.sum(resid**2))
    ssr = float(np.sum((yhat - ybar) ** 2))
    df_r, df_e, df_t = p - 1, n - p, n - 1
    msr = ssr / df_r
    mse = sse / df_e if df_e > 0 else float("nan")
    f0 = msr / mse if df_e > 0 and mse > 0 else float("inf") if df_e > 0 else float("nan")
    # the F and t distributions' quantile and tails by the functions scipy.stats.f and .t call
    # (special.fdtri, fdtrc, stdtr), without importing scipy.stats (0.4 s) with every study
    f_crit = float(special.fdtri(df_r, df_e, 0.99)) if df_e > 0 else float("nan")
    p_val = float(special.fdtrc(df_r, df_e, f0)) if df_e > 0 and np.isfinite(f0) else (0.0 if df_e > 0 else float("nan"))
    h = np.einsum("ij,jk,ik->i", X, XtX_inv, X)
    with np.errstate(divide="ignore", invalid="ignore"):
        press = float(np.sum((resid / (1 - h)) ** 2)) if np.all(h < 1 - 1e-12) else float("nan")
    se = np.sqrt(np.diag(XtX_inv) * mse) if df_e > 0 else np.full(p, np.nan)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = beta / se
    p_t = 2 * special.stdtr(df_e, -np.abs(t)) if df_e > 0 else np.full(p, np.nan)
    r2 = 1 - sse / sst if sst > 0 else float("nan")
    r2_adj = 1 - (sse / df_e) / (sst / df_t) if df_e > 0 and sst > 0 else float("nan")
    r2_pred = 1 - press / sst if sst > 0 and np.isfinite(press) else float("nan")
    st = {
        "anova": [
            {"source": "regression", "SS": ssr, "DOF": df_r, "MS": msr, "F0": f0, "F(0.01)": f_crit, "p": p_val},
            {"source": "residual", "SS": sse, "DOF": df_e, "MS": mse},
            {"source": "total", "SS": sst, "DOF": df_t},
        ],
        "r2": r2, "r2_adj": r2_adj, "r2_pred": r2_pred, "press": press,
        "std_error": se.tolist(), "t": np.asarray(t).tolist(), "p": np.asarray(p_t).tolist(),
        "residual_max_abs": float(np.max(np.abs(resid))),
    }
    return ResponseSurface(response=response, factors=list(factors), low=[float(v) for v in lo],
                           high=[float(v) for v in hi], coef_coded=beta.tolist(),
                           coef_physical=coded_to_physical(beta, lo, hi).tolist(), n_runs=n, stats=st)


def main_effects(x_coded: NDArray[np.float64], y: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Linear model y = b0 + sum b_i z_i by the pseudo-inverse (the seed paper's screening).

    Returns the coefficients (b0, b_1..b_k) and the fitted values.
    """
    X = np.column_stack([np.ones(len(y)), np.asarray(x_coded, float)])
    beta = np.linalg.pinv(X) @ np.asarray(y, float)
    return beta, X @ beta
