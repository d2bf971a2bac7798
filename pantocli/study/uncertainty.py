"""The ``uncertainty`` step: how a design holds up when its parameters scatter in production.

Around a named design (the original, a DE optimum, a point of a Pareto front, or given values),
the line's installation tolerances (``line:``) draw a different line per sample -- dropper-length
errors (normal, sd in mm) and a random contact-wire waviness (rms over a wavelength band), each
sample from its own seed (``SeedSequence(seed).spawn``), recorded in its row as ``line_seed`` --
and each factor with a tolerance scatters: ``normal: {sd_percent}`` (a normal distribution, its
standard deviation in % of the design value, below 25 %, cut at +/- 4 sd so that no draw is
non-physical: 6e-5 of a normal's draws lie beyond, and are moved to the cut) or ``uniform: {percent}`` (+/- % of the value).
Samples by Latin hypercube (``scipy.stats.qmc``, the default: even coverage of each factor's
distribution) or plain Monte Carlo, seeded. Per response: mean, standard deviation, P5, P50, P95;
on the FE model also the probability of failing each EN 50119 check (Fm + 3 sigma >= 350 N,
Fm - 3 sigma <= 0) at every speed run, with a 95 % Wilson interval. A sample whose run failed (a
design that diverges) counts as failing the check: the probability is an upper bound then, and the
table says how many of its failures are failed runs.

Writes ``samples.csv`` (inputs and outputs), ``uncertainty.csv``, ``uncertainty.json``, ``runs.csv``.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pandas as pd
from numpy.typing import NDArray
from scipy import special

from pantocli.post.statistics import EN50119_MAX_N
from pantocli.study.columns import stat_column

# the normal distribution's cdf and its inverse as scipy.stats.norm computes them (special.ndtr,
# ndtri), without importing scipy.stats (0.4 s) with every study
NORMAL_CUT = (float(special.ndtr(-4.0)), float(special.ndtr(4.0)))


def draw(center: dict[str, float], tolerances: list[Any], n: int, method: str, seed: int) -> pd.DataFrame:
    """n samples of every factor of ``center``: the toleranced ones scattered, the rest held."""
    d = len(tolerances)
    if d == 0:
        return pd.DataFrame({k: np.full(n, float(v)) for k, v in center.items()}, index=range(n))
    if method == "latin-hypercube":
        from scipy.stats import qmc  # deferred: scipy.stats costs 0.4 s to import

        u = qmc.LatinHypercube(d=d, seed=seed).random(n)
    else:
        u = np.random.default_rng(seed).random((n, d))
    cols = {k: np.full(n, float(v)) for k, v in center.items()}
    for j, t in enumerate(tolerances):
        x0 = center[t.factor]
        if t.normal is not None:
            z = special.ndtri(np.clip(u[:, j], NORMAL_CUT[0], NORMAL_CUT[1]))    # cut at +/- 4 sd
            cols[t.factor] = x0 * (1.0 + t.normal.sd_percent / 100.0 * z)
        else:
            cols[t.factor] = x0 * (1.0 + t.uniform.percent / 100.0 * (2.0 * u[:, j] - 1.0))
    return pd.DataFrame(cols)


def line_seeds(seed: int, n: int) -> list[int]:
    """One seed per sample for its line, from the study's seed (independent streams)."""
    return [int(c.generate_state(1, dtype=np.uint64)[0] >> np.uint64(1)) for c in np.random.SeedSequence(seed).spawn(n)]


def line_overrides(line: Any, seed: int) -> dict[str, Any]:
    """The catenary overrides that make sample ``seed``'s line."""
    out: dict[str, Any] = {}
    if line.dropper_length_sd_mm is not None:
        out["catenary.irregularity.droppers.sd_mm"] = line.dropper_length_sd_mm
        out["catenary.irregularity.droppers.seed"] = seed
    if line.waviness is not None:
        w = line.waviness
        out.update({"catenary.irregularity.random.rms_mm": w.rms_mm,
                    "catenary.irregularity.random.wavelength_min_m": w.wavelength_min_m,
                    "catenary.irregularity.random.wavelength_max_m": w.wavelength_max_m,
                    "catenary.irregularity.random.seed": (seed + 1) % 2**63})
    return out


def wilson(k: int, n: int, z: float = 1.959964) -> tuple[float, float]:
    """95 % Wilson score interval of a proportion k / n."""
    if n == 0:
        return (float("nan"), float("nan"))
    p = k / n
    den = 1 + z**2 / n
    mid = (p + z**2 / (2 * n)) / den
    half = z * np.sqrt(p * (1 - p) / n + z**2 / (4 * n**2)) / den
    return (max(0.0, mid - half), min(1.0, mid + half))


def summarise(values: dict[str, NDArray], ok: NDArray) -> pd.DataFrame:
    rows = []
    for out, v in values.items():
        v = v[ok & np.isfinite(v)]
        rows.append({"response": out, "n": len(v), "mean": float(np.mean(v)) if len(v) else np.nan,
                     "std": float(np.std(v, ddof=1)) if len(v) > 1 else np.nan,
                     "p5": float(np.percentile(v, 5)) if len(v) else np.nan,
                     "p50": float(np.percentile(v, 50)) if len(v) else np.nan,
                     "p95": float(np.percentile(v, 95)) if len(v) else np.nan})
    return pd.DataFrame(rows)


def en50119_risk(rows: list[dict[str, Any]] | None, speeds: tuple[float, ...]) -> list[dict[str, Any]]:
    """The probability of failing each EN 50119 check at each speed, from the runs' rows."""

    if not rows:
        return []
    failed = np.array([r.get("status") != "ok" for r in rows])
    out = []
    for v in speeds:
        hi = np.array([float(r.get(stat_column("stat_max_contact_force_N", v), np.nan)) for r in rows])
        lo = np.array([float(r.get(stat_column("stat_min_contact_force_N", v), np.nan)) for r in rows])
        for check, fails in (("Fm + 3 sigma >= 350 N", hi >= EN50119_MAX_N), ("Fm - 3 sigma <= 0", lo <= 0.0)):
            k = int(np.sum(fails | failed))      # a failed run counts as failing: an upper bound
            a, b = wilson(k, len(rows))
            out.append({"speed_km_h": v, "check": check, "failures": k, "of_which_failed_runs": int(failed.sum()),
                        "runs": len(rows), "probability": k / len(rows), "ci_low": a, "ci_high": b})
    return out
