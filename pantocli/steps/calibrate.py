"""The ``calibrate`` step: unknown config values fitted to measured statistics by DE on the simulator,
and how well the measurement pins each down (the method: :mod:`pantocli.study.calibrate`;
``runs.csv``, ``calibration.json``, ``residuals.csv``, ``spread.csv``, ``calibration_history.csv``,
``calibrated_<piece>.yaml``)."""

from __future__ import annotations

import json
import textwrap
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import yaml

from pantocli.config.yamlio import clip
from pantocli.errors import ConfigError
from pantocli.io.figures import save_figure  # (the figures' module is imported where they are drawn: matplotlib only then)
from pantocli.io.records import read_record
from pantocli.io.study_io import RunsTable, need_file, write_table
from pantocli.io.writers import atomic_write, write_json
from pantocli.post.compare import band_powers, compare, welch_psd
from pantocli.simulation import simulate
from pantocli.steps.context import record_runs
from pantocli.steps.entry import StepType
from pantocli.steps.evaluate import minimise_on_simulator
from pantocli.study.calibrate import PINNED, TRADE_CORRELATION, Misfit, verdict, words
from pantocli.study.optimise import DESettings
from pantocli.study.outcomes import CalibrationOutcome
from pantocli.study.preflight import DE_STRATEGIES, corners
from pantocli.study.schema import CalibrateStep, Target
from pantocli.study.text import table as text_table


def targets_from_record(ctx, step) -> list[Any]:
    """Targets from a measured record: compare's statistics (and band powers) of the record."""

    m = step.measured
    path = (ctx.study.path.parent / m.file).resolve()
    base = ctx.study.base
    rec = read_record(path, m.speed_km_h, None, base.run.filter_cutoff_Hz, base.run.element_length_m)
    cfg = base.updated({"run.speeds_km_h": [rec.speed_km_h]})
    cmp = compare(cfg, simulate(cfg).speeds[0], rec, {})
    meas = {r["statistic"]: r["measured"] for r in cmp.rows}
    out = [Target(statistic=s, speed_km_h=rec.speed_km_h, value=meas[s], weight=m.weight,
                  uncertainty_percent=m.uncertainty_percent) for s in m.statistics]
    if m.bands_Hz:
        a, b = cmp.window_m
        pos = rec.position_m + cmp.offset_m
        inside = (pos >= a) & (pos <= b) & np.isfinite(cmp.record_filtered)
        f, p = welch_psd(cmp.record_filtered[inside], rec.sampling_Hz)
        for band, value in zip(m.bands_Hz, band_powers(f, p, m.bands_Hz), strict=True):
            out.append(Target(band_Hz=tuple(band), speed_km_h=rec.speed_km_h, value=value, weight=m.weight,
                              uncertainty_percent=m.uncertainty_percent))
    return out


def _crossings(ctx, obj: Misfit, table, x, lo, hi, names: list[str], profiles: list[pd.DataFrame], bound: float,
               rounds: int) -> list[tuple[float, float, bool, bool]]:
    """Where each profile (the unknown swept, the others at their best) leaves the consistent set:
    from the profile's grid, brackets either side of the best value, each halved ``rounds``
    times on the simulator (every open bracket's midpoint in one batch a round), the crossing then
    interpolated linearly in the worst residual. Returns per unknown (low end, high end, low end is
    the range's, high end is the range's)."""

    # per unknown and side: [inside value, its worst residual, outside value, its worst residual]
    brackets: dict[tuple[int, int], list[float]] = {}
    ends: dict[tuple[int, int], float] = {}
    for j, n in enumerate(names):
        pts = sorted({(float(v), float(w)) for v, w in zip(profiles[j][n], profiles[j]["worst"], strict=True)}
                     | {(float(x[j]), float(profiles[j]["best_worst"].iloc[0]))})
        vals = [v for v, _ in pts]
        k0 = vals.index(float(x[j]))
        for side, step in ((0, -1), (1, 1)):
            k = k0
            while 0 <= k + step < len(pts) and pts[k + step][1] <= bound:
                k += step
            if not 0 <= k + step < len(pts):
                ends[(j, side)] = pts[k][0]                  # consistent to the end of the range
            else:
                brackets[(j, side)] = [pts[k][0], pts[k][1], pts[k + step][0], pts[k + step][1]]
    for rnd in range(rounds):
        if not brackets:
            break
        specs, keys = [], []
        for (j, side), (vin, _, vout, _) in brackets.items():
            xv = np.array(x, dtype=float)
            xv[j] = 0.5 * (vin + vout)
            specs.append(obj.spec(xv, f"crossing-{names[j]}-{'low' if side == 0 else 'high'}-{rnd + 1}"))
            keys.append((j, side, xv[j]))
        todo, by_hash = record_runs(ctx.runner, table, specs, [], "crossings")
        ctx.failures += sum(by_hash[sp.input_hash].get("status") != "ok" for sp in todo)
        for sp, (j, side, v) in zip(specs, keys, strict=True):
            w = obj.worst(by_hash[sp.input_hash])
            br = brackets[(j, side)]
            if w <= bound:
                br[0], br[1] = v, w
            else:
                br[2], br[3] = v, w
    for (j, side), (vin, win, vout, wout) in brackets.items():
        t = (bound - win) / (wout - win) if np.isfinite(wout) and wout > win else 0.0
        ends[(j, side)] = vin + min(max(t, 0.0), 1.0) * (vout - vin)
    out = []
    for j in range(len(names)):
        out.append((min(ends[(j, 0)], ends[(j, 1)]), max(ends[(j, 0)], ends[(j, 1)]),
                    (j, 0) not in brackets and np.isclose(ends[(j, 0)], lo[j]),
                    (j, 1) not in brackets and np.isclose(ends[(j, 1)], hi[j])))
    return out


def run(ctx, step) -> CalibrationOutcome:
    cfg = ctx.study.config
    folder = ctx.folder(step)
    targets = list(step.targets) + (targets_from_record(ctx, step) if step.measured else [])
    names = list(step.unknowns)
    lo, hi, _ = ctx.factor_table(names)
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
    residuals = pd.DataFrame([{"target": t.label, "measured": t.value, "uncertainty": t.sigma, "simulated": s,
                               "weight": t.weight, "relative_residual": (s - t.value) / abs(t.value),
                               "residual_in_uncertainties": (s - t.value) / t.sigma}
                              for t, s in zip(targets, sim, strict=True)])
    # what the measurement pins down: the values consistent with it, every target within its
    # uncertainty. Along a profile (each unknown swept across its range, the others at their best)
    # the interval's ends are located by bisection on the simulator; over the search's consistent
    # runs the valley shows in every direction at once (two unknowns that compensate each other
    # each look sharp on their own profile: a trade)
    z_best = obj.worst(best_row) if best_row else float("inf")
    bound = 1.0 if z_best <= 1.0 else z_best + 1.0
    profile = _profiles(ctx, obj, table, res.x, lo, hi, step.profile_points, names)
    ends = _crossings(ctx, obj, table, res.x, lo, hi, names, profile, bound, step.refine_rounds)
    rows = list(table.rows.values())
    misfits = np.array([obj.of(r) for r in rows])
    worst = np.array([obj.worst(r) for r in rows])
    for r, m, zw in zip(rows, misfits, worst, strict=True):
        r["misfit"] = m
        r["worst_residual_in_uncertainties"] = zw
    table.write()
    values = pd.DataFrame([{n: float(r.get(n, np.nan)) for n in names} for r in rows])
    near = values[worst <= bound]
    pop = res.population if res.population is not None else np.atleast_2d(res.x)   # physical values
    spread = []
    for j, n in enumerate(names):
        rng = hi[j] - lo[j]
        a_, b_, open_lo, open_hi = ends[j]
        profile_share = float((b_ - a_) / rng)
        runs_lo = float(near[n].min()) if len(near) else best[n]
        runs_hi = float(near[n].max()) if len(near) else best[n]
        runs_share = float((runs_hi - runs_lo) / rng)
        share = max(profile_share, runs_share)
        partner, corr = "", float("nan")
        if runs_share > max(2.0 * profile_share, PINNED) and len(near) >= 5:
            for k, m_ in enumerate(names):
                if k == j or near[m_].std() == 0 or near[n].std() == 0:
                    continue
                c = float(np.corrcoef(near[n], near[m_])[0, 1])
                if abs(c) >= TRADE_CORRELATION and (not partner or abs(c) > abs(corr)):
                    partner, corr = m_, c
        spread.append({"unknown": n, "path": cfg.factor(n).path, "best": best[n], "low": lo[j], "high": hi[j],
                       "consistent_low": a_, "consistent_high": b_, "to_range_low": open_lo, "to_range_high": open_hi,
                       "profile_share_of_range": profile_share, "consistent_runs": len(near),
                       "runs_consistent_low": runs_lo, "runs_consistent_high": runs_hi,
                       "runs_share_of_range": runs_share, "share_of_range": share,
                       "trades_with": partner, "trade_correlation": corr,
                       "population_min": float(pop[:, j].min()), "population_max": float(pop[:, j].max()),
                       "verdict": verdict(share, partner)})
    spread_df = pd.DataFrame(spread)
    said = [words(sd, bound) for sd in spread]
    if z_best > 1.0:
        said.insert(0, f"the best fit misses the measurement: a target is {z_best:.2f} uncertainties off; the "
                        f"intervals below are of the runs within {bound:.2f} uncertainties (the model, or the targets' "
                        "uncertainties, do not meet the record)")
    info = {"kind": "calibrate", "unknowns": names, "best": best, "misfit": res.fun, "fe_runs": len(rows),
            "generations": res.nit, "targets": [{**t.model_dump(), "sigma": t.sigma} for t in targets],
            "verdicts": said, "worst_residual_in_uncertainties": z_best, "consistency_bound": bound,
            "seed": cfg.seed}
    history = pd.DataFrame([{"generation": g, "best_misfit": f, **dict(zip(names, xv, strict=True))}
                            for g, f, xv in res.history])
    pieces = {kind: header + yaml.safe_dump(data, sort_keys=False)
              for kind, (header, data) in calibrated_pieces(ctx, best, targets, step, info).items()}
    out = CalibrationOutcome(folder=folder, best=best, residuals=residuals, spread=spread_df, info=info,
                             history=history, pieces=pieces)
    return out


def _profiles(ctx, obj: Misfit, table, x, lo, hi, points: int, names: list[str]) -> list[pd.DataFrame]:
    """Each unknown swept over ``points`` values across its range, the others at the best values;
    all the runs in one batch, recorded in runs.csv with the search's."""

    specs, where = [], []
    for j in range(len(names)):
        for v in np.linspace(lo[j], hi[j], points):
            xv = np.array(x, dtype=float)
            xv[j] = v
            specs.append(obj.spec(xv, f"profile-{names[j]}-{len(specs) + 1:03d}"))
            where.append(j)
    todo, by_hash = record_runs(ctx.runner, table, specs, [], "profiles")
    ctx.failures += sum(by_hash[s.input_hash].get("status") != "ok" for s in todo)
    best_worst = obj.worst(by_hash.get(obj.spec(np.asarray(x, dtype=float), "best").input_hash, {}))
    out = []
    for j, n in enumerate(names):
        rows = [by_hash[s.input_hash] for s, w in zip(specs, where, strict=True) if w == j]
        out.append(pd.DataFrame({n: [float(r[n]) for r in rows], "misfit": [obj.of(r) for r in rows],
                                 "worst": [obj.worst(r) for r in rows], "best_worst": best_worst}))
    return out


def calibrated_pieces(ctx, best: dict[str, float], targets, step, info: dict[str, Any] | None = None) \
        -> dict[str, tuple[str, dict[str, Any]]]:
    """The catenary and/or pantograph with the calibrated values, labelled, as YAML-ready data; the
    header says what was fitted to what, how well, and each value's verdict (the step writes it:
    a shipped calibrated file is this file as written)."""

    cfg = ctx.study.config
    changed = ctx.study.base.updated({cfg.factor(n).path: v for n, v in best.items()})
    base = ctx.study.base
    out = {}
    for kind in ("catenary", "pantograph"):
        names = [n for n in best if cfg.factor(n).path.startswith(kind + ".")]
        if not names:
            continue
        paths = [cfg.factor(n).path for n in names]
        piece = getattr(changed, kind).model_dump(mode="json", exclude_defaults=False)
        piece["name"] = f"{piece['name']} -- calibrated to measured data"
        lines = [f"CALIBRATED, not the documented assumptions: {', '.join(paths)} of {getattr(base, kind).name!r} "
                 f"fitted by the calibrate step '{step.folder}' of {ctx.study.path.name} (DE on the FE model) to the "
                 "measured targets (value +/- uncertainty): " + "; ".join(
                     f"{t.label} {t.value:.6g} +/- {t.sigma:.3g}" for t in targets) + "."]
        if info is not None:
            lines.append(f"{info['fe_runs']} FE runs; misfit {info['misfit']:.3g} (weighted mean squared relative "
                         f"residual); the best run's worst target is {info['worst_residual_in_uncertainties']:.2f} "
                         "uncertainties off.")
            for n in names:
                was = base.model_dump(mode="json")
                for tok in cfg.factor(n).path.replace("]", "").replace("[", ".").split("."):
                    was = was[int(tok)] if isinstance(was, list) else was[tok]
                said = next((v for v in info["verdicts"] if v.startswith(f"{n} (")), "")
                lines.append(f"{cfg.factor(n).path} = {best[n]:.6g} (was {was:g}): " + said.split(": ", 1)[-1])
        lines.append("Everything else is the base config's. Misfit and each value's identifiability: "
                     "calibration.json and spread.csv beside the study's output.")
        header = "".join("\n".join(textwrap.wrap(line, 100, initial_indent="# ", subsequent_indent="#   ")) + "\n"
                         for line in lines)
        out[kind] = (header, piece)
    return out


def plots(outcome: CalibrationOutcome, folder: Path) -> list[Path]:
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


def summary(outcome: CalibrationOutcome) -> list[str]:
    i = outcome.info
    return [f"best: {', '.join(f'{k} = {v:.6g}' for k, v in i['best'].items())}; misfit {i['misfit']:.4g} "
            f"({i['fe_runs']} FE runs)",
            text_table(outcome.residuals, ["target", "measured", "simulated", "relative_residual", "weight"]),
            *(f"  {line}" for line in i["verdicts"])]


def write(outcome: CalibrationOutcome, folder: Path) -> None:
    write_table(folder / "calibration_history.csv", outcome.history)
    write_table(folder / "residuals.csv", outcome.residuals)
    write_table(folder / "spread.csv", outcome.spread)
    for kind, text in (outcome.pieces or {}).items():
        atomic_write(folder / f"calibrated_{kind}.yaml", lambda fh, text=text: fh.write(text))
    write_json(folder / "calibration.json", outcome.info)


def read(folder: Path) -> CalibrationOutcome:
    info = json.loads(need_file(folder / "calibration.json").read_text())
    history = folder / "calibration_history.csv"
    pieces = {p.stem.removeprefix("calibrated_"): p.read_text() for p in sorted(folder.glob("calibrated_*.yaml"))}
    return CalibrationOutcome(folder=folder, best=info["best"], residuals=pd.read_csv(need_file(folder / "residuals.csv")),
                              spread=pd.read_csv(need_file(folder / "spread.csv")), info=info,
                              history=pd.read_csv(history) if history.is_file() else None, pieces=pieces)


def preflight(study, step: CalibrateStep, where: str, known: dict) -> list[str]:
    """DE's strategy, the measured record readable, the corners of the unknowns' box valid models."""
    problems = []
    if step.strategy not in DE_STRATEGIES:
        problems.append(f"{where}.strategy: {clip(step.strategy)} is not a DE strategy of scipy")
    speeds = sorted({t.speed_km_h for t in step.targets})
    if step.measured is not None:
        try:
            rec = read_record((study.path.parent / step.measured.file), step.measured.speed_km_h, None,
                              study.base.run.filter_cutoff_Hz, study.base.run.element_length_m)
            speeds.append(rec.speed_km_h)
        except ConfigError as exc:
            problems += [f"{where}.measured.file: {p}" for p in exc.problems]
    return problems + corners(study, list(step.unknowns), sorted(set(speeds)), where, "the unknowns' box")


STEP = StepType(schema=CalibrateStep, run=run, write=write, read=read, summary=summary, marker="calibration.json",
                plots=plots, report=report,
                preflight=preflight)
