"""The ``calibrate`` step: fit what the drawings do not say to what was measured.

Unknowns are factors of the study (any config paths, within their ranges). Targets are measured
values: statistics at a speed, and optionally the power of the filtered force in frequency bands
(a table in the study file, or taken from a measured record through the same filter, window,
alignment and statistics as ``panto compare``). Differential evolution on the simulator minimises
the weighted mean of the squared relative residuals,

    misfit = sum_i w_i ((simulated_i - measured_i) / measured_i)^2 / sum_i w_i,

each generation's runs batched through the solver (and reused by input hash on ``--resume``).

What the data pin down: a run is near-optimal when its misfit is at most (1 + ``near_optimal``)
times the best, plus ``misfit_floor`` (a relative residual of 1 % rms: the noise of measured
statistics). An unknown's near-optimal values span a share of its range, the larger of: along a
profile (the unknown swept across its range, the others at their best, ``profile_points`` runs:
it finds directions the data do not see), and over the near-optimal runs of the search (they
sample the valley in every direction: two unknowns that compensate each other each look sharp
on a profile). Under 20 %: pinned down; over 50 %: not identifiable from these targets;
between: weakly determined. Four statistics
at one speed identify at most a few unknowns, and only those they respond to; the verdicts say
which.

Writes ``calibration.json`` (the best values, misfit, verdicts in words), ``residuals.csv``,
``spread.csv``, ``runs.csv``, ``calibration_history.csv``, and the calibrated pieces as YAML ready for
``configs/catenary/`` or ``configs/pantograph/`` (``calibrated_catenary.yaml``), labelled as
calibrated: a separate file, never a replacement of the documented assumptions.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from pantocli.study.registry import StepType, register

PINNED, WEAK = 0.20, 0.50


@dataclass(frozen=True)
class CalibrationOutcome:
    folder: Path
    best: dict[str, float]
    residuals: pd.DataFrame
    spread: pd.DataFrame
    info: dict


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

    def spec(self, x: np.ndarray, run_id: str):
        from pantocli.study.runner import RunSpec

        vals = {n: float(v) for (n, _), v in zip(self.unknowns, x, strict=True)}
        return RunSpec(run_id=run_id, base=self.base, overrides={p: vals[n] for n, p in self.unknowns},
                       speeds_km_h=self.speeds, solver=self.solver, meta=vals, bands_Hz=self.bands)

    def simulated(self, row: dict[str, Any]) -> list[float]:
        from pantocli.study.runner import band_column, stat_column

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


def targets_from_record(ctx, step) -> list[Any]:
    """Targets from a measured record: compare's statistics (and band powers) of the record."""
    from pantocli.io.records import read_record
    from pantocli.post.compare import band_powers, compare, welch_psd
    from pantocli.simulation import simulate
    from pantocli.study.schema import Target

    m = step.measured
    path = (ctx.study.path.parent / m.file).resolve()
    base = ctx.study.base
    rec = read_record(path, m.speed_km_h, None, base.run.filter_cutoff_Hz, base.run.element_length_m)
    cfg = base.updated({"run.speeds_km_h": [rec.speed_km_h]})
    cmp = compare(cfg, simulate(cfg).speeds[0], rec, {})
    meas = {r["statistic"]: r["measured"] for r in cmp.rows}
    out = [Target(statistic=s, speed_km_h=rec.speed_km_h, value=meas[s], weight=m.weight) for s in m.statistics]
    if m.bands_Hz:
        a, b = cmp.window_m
        pos = rec.position_m + cmp.offset_m
        inside = (pos >= a) & (pos <= b) & np.isfinite(cmp.record_filtered)
        f, p = welch_psd(cmp.record_filtered[inside], rec.sampling_Hz)
        for band, value in zip(m.bands_Hz, band_powers(f, p, m.bands_Hz), strict=True):
            out.append(Target(band_Hz=tuple(band), speed_km_h=rec.speed_km_h, value=value, weight=m.weight))
    return out


def verdict(share: float) -> str:
    if share <= PINNED:
        return "pinned down"
    if share <= WEAK:
        return "weakly determined"
    return "not identifiable from these targets"


def run(ctx, step) -> CalibrationOutcome:
    from pantocli.io.outcomes import write_calibration
    from pantocli.io.study_io import RunsTable, write_table
    from pantocli.study.optimise import DESettings
    from pantocli.study.steps import _factor_table, close_manifest, minimise_on_simulator, open_manifest

    cfg = ctx.study.config
    folder, started = open_manifest(ctx, step)
    targets = list(step.targets) + (targets_from_record(ctx, step) if step.measured else [])
    names = list(step.unknowns)
    lo, hi, _ = _factor_table(ctx, names)
    obj = Misfit(base=ctx.base_dict, unknowns=tuple((n, cfg.factor(n).path) for n in names), targets=tuple(targets),
                 solver=cfg.solver)
    table = RunsTable(folder / "runs.csv", None, ctx.resume)
    settings = DESettings(strategy=step.strategy, mutation=step.mutation, recombination=step.recombination,
                          popsize=step.popsize, maxiter=step.maxiter, tol=step.tol, polish=False, seed=cfg.seed)
    res = minimise_on_simulator(ctx, obj, list(zip(lo, hi, strict=True)), settings, table, step,
                                "the best misfit is not finite; no calibrated piece is written")
    best = {n: float(v) for n, v in zip(names, res.x, strict=True)}
    rows = list(table.rows.values())
    by_hash = {str(r["input_hash"]): r for r in rows}
    best_row = by_hash.get(obj.spec(res.x, "best").input_hash, {})
    sim = obj.simulated(best_row) if best_row else [np.nan] * len(targets)
    residuals = pd.DataFrame([{"target": t.label, "measured": t.value, "simulated": s, "weight": t.weight,
                               "relative_residual": (s - t.value) / abs(t.value)} for t, s in zip(targets, sim,
                                                                                                  strict=True)])
    # the spread of each unknown: over the final population, over every near-optimal run of the
    # search, and along a profile (each unknown swept across its range, the others at their best):
    # the profile decides, since it asks exactly "does the misfit notice this value?"
    misfits = np.array([obj.of(r) for r in rows])
    threshold = (1.0 + step.near_optimal) * res.fun + step.misfit_floor
    profile = _profiles(ctx, obj, table, res.x, lo, hi, step.profile_points, names)
    rows = list(table.rows.values())
    misfits = np.array([obj.of(r) for r in rows])
    for r, m in zip(rows, misfits, strict=True):
        r["misfit"] = m
    table.write()
    values = pd.DataFrame([{n: float(r.get(n, np.nan)) for n in names} for r in rows])
    near = values[misfits <= threshold]
    pop = res.population if res.population is not None else np.atleast_2d(res.x)   # physical values
    spread = []
    for j, n in enumerate(names):
        rng = hi[j] - lo[j]
        prof = profile[j]
        ok = [*prof[prof["misfit"] <= threshold][n].tolist(), best[n]]
        profile_share = float((max(ok) - min(ok)) / rng)
        # near-optimal runs of the search sample the valley in every direction at once: two
        # unknowns that compensate each other each look sharp on their own profile
        runs_share = float((near[n].max() - near[n].min()) / rng) if len(near) > 1 else 0.0
        share = max(profile_share, runs_share)
        spread.append({"unknown": n, "path": cfg.factor(n).path, "best": best[n], "low": lo[j], "high": hi[j],
                       "population_min": float(pop[:, j].min()), "population_max": float(pop[:, j].max()),
                       "population_std": float(pop[:, j].std()), "near_optimal_runs": len(near),
                       "near_optimal_min": float(near[n].min()) if len(near) else best[n],
                       "near_optimal_max": float(near[n].max()) if len(near) else best[n],
                       "profile_near_optimal_min": min(ok), "profile_near_optimal_max": max(ok),
                       "profile_share_of_range": profile_share, "runs_share_of_range": runs_share,
                       "near_optimal_share_of_range": share, "verdict": verdict(share)})
    spread_df = pd.DataFrame(spread)
    words = [f"{s['unknown']} ({s['path']}): {s['verdict']} -- best {s['best']:.6g}; near-optimal from "
             f"{min(s['near_optimal_min'], s['profile_near_optimal_min']):.6g} to "
             f"{max(s['near_optimal_max'], s['profile_near_optimal_max']):.6g}: "
             f"{100 * s['near_optimal_share_of_range']:.0f} % of its range [{s['low']:.6g}, {s['high']:.6g}] "
             f"({100 * s['profile_share_of_range']:.0f} % with the others held at their best, "
             f"{100 * s['runs_share_of_range']:.0f} % over the search's near-optimal runs)" for s in spread]
    info = {"kind": "calibrate", "unknowns": names, "best": best, "misfit": res.fun, "fe_runs": len(rows),
            "generations": res.nit, "targets": [t.model_dump() for t in targets], "verdicts": words,
            "near_optimal": step.near_optimal, "misfit_floor": step.misfit_floor,
            "near_optimal_threshold": threshold, "seed": cfg.seed}
    out = CalibrationOutcome(folder=folder, best=best, residuals=residuals, spread=spread_df, info=info)
    write_table(folder / "calibration_history.csv", [{"generation": g, "best_misfit": f, **dict(zip(names, xv, strict=True))}
                                         for g, f, xv in res.history])
    write_calibration(out, folder, calibrated_pieces(ctx, best, targets, step))
    close_manifest(ctx, step, started)
    return out


def _profiles(ctx, obj: Misfit, table, x, lo, hi, points: int, names: list[str]) -> list[pd.DataFrame]:
    """Each unknown swept over ``points`` values across its range, the others at the best values;
    all the runs in one batch, recorded in runs.csv with the search's."""
    from pantocli.study.responses import add_responses

    specs, where = [], []
    for j in range(len(names)):
        for v in np.linspace(lo[j], hi[j], points):
            xv = np.array(x, dtype=float)
            xv[j] = v
            specs.append(obj.spec(xv, f"profile-{names[j]}-{len(specs) + 1:03d}"))
            where.append(j)
    known = table.known_hashes()
    todo = [s for s in specs if s.input_hash not in known]
    ctx.runner.run(todo, on_result=lambda rows: table.add([add_responses(r, []) for r in rows]), label="profiles")
    by_hash = {str(r["input_hash"]): r for r in table.rows.values()}
    ctx.failures += sum(by_hash[s.input_hash].get("status") != "ok" for s in todo)
    out = []
    for j, n in enumerate(names):
        rows = [by_hash[s.input_hash] for s, w in zip(specs, where, strict=True) if w == j]
        out.append(pd.DataFrame({n: [float(r[n]) for r in rows], "misfit": [obj.of(r) for r in rows]}))
    return out


def calibrated_pieces(ctx, best: dict[str, float], targets, step) -> dict[str, tuple[str, dict[str, Any]]]:
    """The catenary and/or pantograph with the calibrated values, labelled, as YAML-ready data."""
    cfg = ctx.study.config
    changed = ctx.study.base.updated({cfg.factor(n).path: v for n, v in best.items()})
    out = {}
    for kind in ("catenary", "pantograph"):
        paths = [cfg.factor(n).path for n in best if cfg.factor(n).path.startswith(kind + ".")]
        if not paths:
            continue
        piece = getattr(changed, kind).model_dump(mode="json", exclude_defaults=False)
        piece["name"] = f"{piece['name']} -- calibrated to measured data"
        what = ", ".join(t.label for t in targets)
        header = (f"# CALIBRATED, not the documented assumptions: {', '.join(paths)} fitted by the calibrate step "
                  f"'{step.folder}' of {ctx.study.path.name}\n# to the measured targets {what}\n"
                  f"# (misfit and the identifiability of each value: calibration.json beside the study's output).\n")
        out[kind] = (header, piece)
    return out


def read(folder: Path) -> CalibrationOutcome:
    from pantocli.io.outcomes import read_calibration

    return read_calibration(folder)


def plots(outcome: CalibrationOutcome, folder: Path) -> list[Path]:
    from pantocli.io.figures import save_figure
    from pantocli.plot.figures import calibration_figure

    runs = pd.read_csv(folder / "runs.csv") if (folder / "runs.csv").is_file() else None
    return save_figure(calibration_figure(outcome, runs), folder / "calibration")


def report(r, outcome: CalibrationOutcome, context: dict) -> None:
    from pantocli.plot.figures import calibration_figure

    i = outcome.info
    r.para(f"Calibration of {', '.join(i['unknowns'])}: {i['fe_runs']} FE runs, {i['generations']} generations, "
           f"misfit {i['misfit']:.4g} (weighted mean squared relative residual).")
    for line in i["verdicts"]:
        r.para(line)
    r.table(outcome.residuals, "residuals at the best values")
    r.table(outcome.spread, "the spread of each unknown")
    runs = pd.read_csv(outcome.folder / "runs.csv") if (outcome.folder / "runs.csv").is_file() else None
    r.figure(lambda: calibration_figure(outcome, runs), f"{outcome.folder.name}_calibration",
             "misfit of every run against each unknown", outcome.folder / "calibration.png")


STEP = register(StepType(type="calibrate", run=run, read=read, plots=plots, report=report, marker="calibration.json"))
