"""The ``calibrate`` step: fit what the drawings do not say to what was measured.

Unknowns are factors of the study (any config paths, within their ranges). Targets are measured
values: statistics at a speed, and optionally the power of the filtered force in frequency bands
(a table in the study file, or taken from a measured record through the same filter, window,
alignment and statistics as ``panto compare``). Differential evolution on the simulator minimises
the weighted mean of the squared relative residuals,

    misfit = sum_i w_i ((simulated_i - measured_i) / measured_i)^2 / sum_i w_i,

each generation's runs batched through the solver (and reused by input hash on ``--resume``).

What the data pin down comes from the measurement's own uncertainty: each target carries an
absolute uncertainty (``uncertainty``, or by default ``uncertainty_percent`` = 5 % of its value,
at least 1 N for a force statistic), and a run is consistent with the measurement when every
target lies within its uncertainty. An unknown's consistent values are found two ways: along a
profile (the unknown swept across its range, the others at their best, ``profile_points`` runs;
where the profile leaves the consistent set is then located by ``refine_rounds`` rounds of
bisection on the simulator, not read off the grid), and over the search's consistent runs (they
sample the valley in every direction: two unknowns that compensate each other each look sharp on
their own profile, and spread wide together: a *trade*, called so when they correlate by 0.8 or
more over those runs). The verdict takes the wider: consistent over at most 20 % of the range,
pinned down; over 50 %, not identifiable from these targets; between, weakly determined; each
stated as an interval in the unknown's units. When even the best run misses a target by more than
its uncertainty, the verdicts say so and widen to one more uncertainty than the best. Four
statistics at one speed identify at most a few unknowns, and only those they respond to.

Writes ``calibration.json`` (the best values, misfit, verdicts in words), ``residuals.csv``,
``spread.csv``, ``runs.csv``, ``calibration_history.csv``, and the calibrated pieces as YAML ready for
``configs/catenary/`` or ``configs/pantograph/`` (``calibrated_catenary.yaml``), labelled as
calibrated: a separate file, never a replacement of the documented assumptions.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from pantocli.study.columns import band_column, stat_column
from pantocli.study.points import PointRuns
from pantocli.study.runner import RunSpec

PINNED, WEAK = 0.20, 0.50
TRADE_CORRELATION = 0.8   # |correlation| of two unknowns over the consistent runs that calls them a trade


@dataclass(frozen=True)
class Misfit:
    """The calibration objective on the simulator (picklable, like the DE objective)."""

    base: dict[str, Any]
    unknowns: tuple[tuple[str, str], ...]        # (name, path)
    targets: tuple[Any, ...]                     # pantocli.study.schema.Target
    solver: str = "fast"
    responses: tuple = ()                         # (the DE map adds these to a row; none here)

    @property
    def speeds(self) -> tuple[float, ...]:
        return tuple(sorted({t.speed_km_h for t in self.targets}))

    @property
    def bands(self) -> tuple[tuple[float, float], ...]:
        return tuple(sorted({tuple(t.band_Hz) for t in self.targets if t.band_Hz is not None}))

    def spec(self, x: np.ndarray, run_id: str) -> RunSpec:
        points = PointRuns(base=self.base, paths=self.unknowns, speeds_km_h=self.speeds, solver=self.solver,
                           bands_Hz=self.bands)
        return points.spec(run_id, points.values(x))

    def simulated(self, row: dict[str, Any]) -> list[float]:
        out = []
        for t in self.targets:
            col = stat_column(t.statistic, t.speed_km_h) if t.statistic else band_column(*t.band_Hz, t.speed_km_h)
            out.append(float(row.get(col, np.nan)))
        return out

    def of(self, row: dict[str, Any]) -> float:
        if row.get("status") != "ok":
            return float("inf")
        sim = np.array(self.simulated(row))
        meas = np.array([t.value for t in self.targets])
        w = np.array([t.weight for t in self.targets])
        r = (sim - meas) / np.abs(meas)
        return float(np.sum(w * r**2) / np.sum(w)) if np.all(np.isfinite(r)) else float("inf")

    def from_row(self, row: dict[str, Any]) -> float:   # the interface of the DE map
        return self.of(row)

    def worst(self, row: dict[str, Any]) -> float:
        """The largest |simulated - measured| / uncertainty over the targets (inf for a failed run):
        at most 1, the run is consistent with the measurement."""
        if row.get("status") != "ok":
            return float("inf")
        sim = np.array(self.simulated(row))
        z = np.abs(sim - np.array([t.value for t in self.targets])) / np.array([t.sigma for t in self.targets])
        return float(np.max(z)) if np.all(np.isfinite(z)) else float("inf")


def verdict(share: float, partner: str = "") -> str:
    """In words: pinned down (consistent over at most 20 % of its range), weakly determined (50 %),
    or not identifiable; with a trade partner, say so (pinned only given the other)."""
    word = "pinned down" if share <= PINNED else "weakly determined" if share <= WEAK else \
        "not identifiable from these targets"
    return f"{word}; trades off against {partner}" if partner else word


def words(s: dict[str, Any], bound: float) -> str:
    def end(v, open_):
        return f"{v:.6g}" + (" (the end of its range)" if open_ else "")

    within = "every target within its uncertainty" if bound == 1.0 else f"every target within {bound:.2f} uncertainties"
    text = (f"{s['unknown']} ({s['path']}): {s['verdict']} -- best {s['best']:.6g}; consistent with the measurement "
            f"({within}) from {end(s['consistent_low'], s['to_range_low'])} to "
            f"{end(s['consistent_high'], s['to_range_high'])} with the others at their best "
            f"({100 * s['profile_share_of_range']:.0f} % of its range [{s['low']:.6g}, {s['high']:.6g}]); over the "
            f"search's {s['consistent_runs']} consistent runs from {s['runs_consistent_low']:.6g} to "
            f"{s['runs_consistent_high']:.6g} ({100 * s['runs_share_of_range']:.0f} %)")
    if s["trades_with"]:
        text += (f"; it trades off against {s['trades_with']} (correlation {s['trade_correlation']:+.2f} over the "
                 "consistent runs): pinned only if that one is known")
    return text
