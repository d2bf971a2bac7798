"""Study steps: designs and their runs, screening effects, response surfaces, DE, speed sweeps.

Each step works in its own subfolder of the study's output folder and reads earlier steps' files
(``<design>/runs.csv``, ``<fit>/rsm.json``, ``<de>/optimum.json``). Steps return result objects and
report through the ``log`` callback the CLI gives them; files go through :mod:`pantocli.io`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from pantocli.errors import ConfigError, StudyError
from pantocli.io.study_io import RunsTable, now_iso, read_json, write_manifest, write_table
from pantocli.io.writers import write_json
from pantocli.study import designs, rsm
from pantocli.study.columns import at_speed, stat_column
from pantocli.study.load import Study
from pantocli.study.optimise import DEResult, DESettings, SurfaceObjective, minimise, penalised
from pantocli.study.responses import add_responses, outputs_of, speeds_of, windows_of
from pantocli.study.runner import Runner, RunSpec, execute
from pantocli.study.schema import (
    CCDStep,
    FitRSMStep,
    OptimiseDEStep,
    PlackettBurmanStep,
    Response,
    SweepStep,
)
from pantocli.study.text import table as text_table


@dataclass
class StudyContext:
    study: Study
    out: Path
    runner: Runner
    resume: bool = False
    log: Callable[[str], None] = field(default=lambda s: None)
    failures: int = 0
    state: dict[str, Any] = field(default_factory=dict)   # step name -> its outcome, in memory
    types: Callable[[str], Any] | None = None             # the step registry's lookup (set by run_step)

    def outcome(self, name: str) -> Any:
        """The outcome of an earlier step: in memory when this run made it, else read from its folder
        (a resumed or single-step run) through the step type's reader."""
        if name not in self.state:
            step = next(s for s in self.study.config.steps if s.folder == name)
            if self.types is None:
                raise StudyError(f"{self.out / name}: no step registry to read step '{name}' with (run steps through "
                                 "pantocli.study.registry.run_step)")
            reader = self.types(step.type).read
            if reader is None:
                raise StudyError(f"{self.out / name}: the outcome of step '{name}' cannot be read back; run it first")
            self.state[name] = reader(self.out / name)
        return self.state[name]

    @property
    def base_dict(self) -> dict[str, Any]:
        return self.study.base.model_dump(mode="json")

    def folder(self, step) -> Path:
        return self.out / step.folder


def _responses(ctx: StudyContext, names: list[str] | None) -> list[Response]:
    cfg = ctx.study.config
    return [cfg.response(n) for n in names] if names else list(cfg.responses)


def _speeds(responses: list[Response]) -> tuple[float, ...]:
    return speeds_of(responses)


def _spec(ctx: StudyContext, run_id: str, values: dict[str, float], speeds: tuple[float, ...],
          extra_meta: dict[str, Any] | None = None) -> RunSpec:
    cfg = ctx.study.config
    overrides = {cfg.factor(n).path: float(v) for n, v in values.items()}
    return RunSpec(run_id=run_id, base=ctx.base_dict, overrides=overrides, speeds_km_h=speeds, solver=cfg.solver,
                   meta={**(extra_meta or {}), **{n: float(v) for n, v in values.items()}},
                   windows_m=windows_of(cfg.responses))


def run_specs(ctx: StudyContext, folder: Path, specs: list[RunSpec], responses: list[Response],
              label: str) -> pd.DataFrame:
    """Run the specs not yet recorded (with --resume), streaming each row into runs.csv."""
    table = RunsTable(folder / "runs.csv", [s.run_id for s in specs], ctx.resume)
    known = table.known_hashes()
    todo = [s for s in specs if s.input_hash not in known]
    for rid in [r for r, row in table.rows.items() if row["input_hash"] not in {s.input_hash for s in specs}]:
        table.rows.pop(rid)          # recorded with other inputs: rerun
    if ctx.resume and len(todo) < len(specs):
        ctx.log(f"{label}: {len(specs) - len(todo)} of {len(specs)} runs already recorded, {len(todo)} to run")
    ctx.runner.run(todo, on_result=lambda rows: table.add([add_responses(r, responses) for r in rows]), label=label)
    table.write()
    df = table.frame()
    failed = df[df["status"] != "ok"] if len(df) else df
    ctx.failures += len(failed)
    for _, r in failed.iterrows():
        ctx.log(f"{label}: run {r['run_id']} failed: {r['message']}")
    return df


def _factor_table(ctx: StudyContext, names: list[str]) -> tuple[np.ndarray, np.ndarray, list[dict[str, Any]]]:
    lv = ctx.study.levels
    lo = np.array([lv[n][0] for n in names])
    hi = np.array([lv[n][2] for n in names])
    info = [{"name": n, "path": ctx.study.config.factor(n).path, "low": lv[n][0], "base": lv[n][1],
             "high": lv[n][2]} for n in names]
    return lo, hi, info


def open_manifest(ctx: StudyContext, step) -> tuple[Path, str]:
    """A step's folder and start time, with its manifest written as begun (not ended)."""
    folder, started = ctx.folder(step), now_iso()
    write_manifest(folder, ctx.study, step.folder, ctx.study.config.seed, ctx.runner.n_jobs, started, None)
    return folder, started


def close_manifest(ctx: StudyContext, step, started: str) -> None:
    """The step's manifest, ended now."""
    write_manifest(ctx.folder(step), ctx.study, step.folder, ctx.study.config.seed, ctx.runner.n_jobs, started,
                   now_iso())


def step_factors(ctx: StudyContext, step) -> tuple[list[str], np.ndarray, np.ndarray]:
    """The factors a step varies (default: all) and their low and high levels."""
    names = step.factors or [f.name for f in ctx.study.config.factors]
    lo, hi, _ = _factor_table(ctx, names)
    return names, lo, hi


@dataclass(frozen=True)
class DesignOutcome:
    folder: Path
    factors: list[str]
    coded: np.ndarray
    runs: pd.DataFrame
    info: dict[str, Any]


def run_design(ctx: StudyContext, step, kind: str, coded: np.ndarray, names: list[str],
               info: dict[str, Any]) -> DesignOutcome:
    folder = ctx.folder(step)
    started = now_iso()
    responses = _responses(ctx, step.responses)
    lo, hi, finfo = _factor_table(ctx, names)
    phys = designs.to_physical(coded, lo, hi)
    ids = [f"{step.folder}-{i + 1:03d}" for i in range(len(coded))]
    design = pd.DataFrame({"run_id": ids})
    for j, n in enumerate(names):
        design[f"coded_{n}"] = coded[:, j]
    for j, n in enumerate(names):
        design[n] = phys[:, j]
    write_table(folder / "design.csv", design)
    dinfo = {"kind": kind, "n_runs": len(coded), "factors": finfo, "responses": [r.model_dump() for r in responses],
             **info}
    write_json(folder / "design.json", dinfo)
    write_manifest(folder, ctx.study, step.folder, ctx.study.config.seed, ctx.runner.n_jobs, started, None)
    specs = [_spec(ctx, rid, dict(zip(names, phys[i], strict=True)), _speeds(responses),
                   {f"coded_{n}": float(coded[i, j]) for j, n in enumerate(names)})
             for i, rid in enumerate(ids)]
    runs = run_specs(ctx, folder, specs, responses, label=step.folder)
    write_manifest(folder, ctx.study, step.folder, ctx.study.config.seed, ctx.runner.n_jobs, started, now_iso())
    return DesignOutcome(folder=folder, factors=names, coded=coded, runs=runs, info=dinfo)


def plackett_burman_step(ctx: StudyContext, step: PlackettBurmanStep) -> tuple[DesignOutcome, pd.DataFrame]:
    names = step.factors or [f.name for f in ctx.study.config.factors]
    try:
        coded = designs.plackett_burman(len(names), step.runs)
    except ValueError as exc:
        raise ConfigError(f"{ctx.study.path}: steps ({step.folder}).runs: {exc}") from None
    out = run_design(ctx, step, "plackett-burman", coded, names, {})
    ok = out.runs["status"] == "ok"
    if int(ok.sum()) < len(names) + 1:
        raise StudyError(f"{out.folder / 'runs.csv'}: only {int(ok.sum())} of {len(ok)} runs succeeded; the main effects "
                         f"of {len(names)} factors need at least {len(names) + 1} (see the failed rows' messages)")
    lo, hi, _ = _factor_table(ctx, names)
    c, d = (lo + hi) / 2, (hi - lo) / 2
    rows = []
    for name in outputs_of(_responses(ctx, step.responses)):
        y = out.runs.loc[ok, name].to_numpy(float)
        beta, _ = rsm.main_effects(out.coded[ok.to_numpy()], y)
        b = beta[1:]
        order = np.argsort(-np.abs(b))
        rank = np.empty(len(b), int)
        rank[order] = np.arange(1, len(b) + 1)
        rows.append({"response": name, "factor": "intercept", "coef_coded": beta[0], "effect": float("nan"),
                     "coef_physical": beta[0] - float(np.sum(b * c / d)), "rank": 0})
        for j, n in enumerate(names):
            rows.append({"response": name, "factor": n, "coef_coded": b[j], "effect": 2 * b[j],
                         "coef_physical": b[j] / d[j], "rank": int(rank[j])})
    effects = pd.DataFrame(rows)
    write_table(out.folder / "effects.csv", effects)
    return out, effects


def ccd_step(ctx: StudyContext, step: CCDStep) -> DesignOutcome:
    names = step.factors or [f.name for f in ctx.study.config.factors]
    coded, info = designs.central_composite(len(names), step.alpha, step.variant, step.center_points)
    return run_design(ctx, step, "ccd", coded, names,
                      {"alpha": info.alpha, "alpha_rule": info.alpha_rule, "variant": info.variant,
                       "n_factorial": info.n_factorial, "n_star": info.n_star, "n_center": info.n_center})


@dataclass(frozen=True)
class FitOutcome:
    folder: Path
    surfaces: dict[str, rsm.ResponseSurface]


def fit_runs(runs: pd.DataFrame, design_info: dict[str, Any], responses: list[str], folder: Path,
             source: str) -> FitOutcome:
    """Fit a full quadratic to each response of a runs table; write rsm.json, coefficients.csv, anova.csv."""
    names = [f["name"] for f in design_info["factors"]]
    lo = [f["low"] for f in design_info["factors"]]
    hi = [f["high"] for f in design_info["factors"]]
    missing = [c for c in names + responses if c not in runs.columns]
    if missing:
        known = [c for c in runs.columns if c not in ("run_id", "input_hash", "status", "message")]
        raise ConfigError(f"{source}: no column '{missing[0]}' (columns: {', '.join(known[:20])}...)")
    ok = runs["status"] == "ok" if "status" in runs.columns else np.ones(len(runs), bool)
    surfaces, coef_rows, anova_rows, fit_rows = {}, [], [], []
    for name in responses:
        sub = runs[ok & runs[name].notna()]
        try:
            s = rsm.fit(name, names, sub[names].to_numpy(float), sub[name].to_numpy(float), lo, hi)
        except rsm.TooFewRunsError as exc:
            raise ConfigError(f"{source}: response {name}: {exc}") from None
        surfaces[name] = s
        st = s.stats
        for t, term in enumerate(s.terms):
            coef_rows.append({"response": name, "term": term, "coef_coded": s.coef_coded[t],
                              "std_error": st["std_error"][t], "t": st["t"][t], "p": st["p"][t],
                              "coef_physical": s.coef_physical[t]})
        for a in st["anova"]:
            anova_rows.append({"response": name, **a})
        pred = s.predict(sub[names].to_numpy(float))
        for rid, yo, yp in zip(sub["run_id"], sub[name], pred, strict=True):
            fit_rows.append({"response": name, "run_id": rid, "observed": yo, "predicted": yp})
    write_json(folder / "rsm.json", {"source": source, "models": {k: v.to_dict() for k, v in surfaces.items()}})
    write_table(folder / "coefficients.csv", coef_rows)
    write_table(folder / "anova.csv", anova_rows)
    write_table(folder / "fit.csv", fit_rows)
    return FitOutcome(folder=folder, surfaces=surfaces)


def load_surfaces(path: Path) -> dict[str, rsm.ResponseSurface]:
    if not path.is_file():
        raise StudyError(f"{path}: no fitted surface here (run the fit-rsm step first)")
    return {k: rsm.ResponseSurface.from_dict(v) for k, v in read_json(path)["models"].items()}


def read_fit(folder: Path) -> FitOutcome:
    return FitOutcome(folder=folder, surfaces=load_surfaces(folder / "rsm.json"))


def fit_rsm_step(ctx: StudyContext, step: FitRSMStep) -> FitOutcome:
    src = ctx.out / step.design
    if not (src / "runs.csv").is_file():
        raise StudyError(f"{src / 'runs.csv'}: missing (run the '{step.design}' step first)")
    info = read_json(src / "design.json")
    cfg = ctx.study.config
    names = outputs_of([cfg.response(n) for n in step.responses]) if step.responses else \
        [o for r in info["responses"] for o in (Response.model_validate(r).outputs)]
    folder = ctx.folder(step)
    started = now_iso()
    out = fit_runs(pd.read_csv(src / "runs.csv"), info, names, folder, str(src / "runs.csv"))
    write_manifest(folder, ctx.study, step.folder, ctx.study.config.seed, 1, started, now_iso())
    return out


@dataclass(frozen=True)
class SimulatorObjective:
    """Penalised objective straight from the simulator (picklable: carries the base config)."""

    base: dict[str, Any]
    factors: tuple[tuple[str, str], ...]          # (name, path)
    responses: tuple[Response, ...]
    response: str
    minimise: bool
    constraints: tuple[tuple[str, float | None, float | None], ...]
    penalty: float
    solver: str = "fast"

    def spec(self, x: np.ndarray, run_id: str) -> RunSpec:
        vals = {n: float(v) for (n, _), v in zip(self.factors, x, strict=True)}
        return RunSpec(run_id=run_id, base=self.base, overrides={p: vals[n] for n, p in self.factors},
                       speeds_km_h=_speeds(list(self.responses)), solver=self.solver, meta=vals,
                       windows_m=windows_of(self.responses))

    def from_row(self, row: dict[str, Any]) -> float:
        if row["status"] != "ok":
            return float("inf")
        add_responses(row, list(self.responses))
        return penalised({r.name: row[r.name] for r in self.responses}, self.response, self.minimise,
                         list(self.constraints), self.penalty)

    def __call__(self, x: np.ndarray) -> float:
        return self.from_row(execute(self.spec(np.asarray(x), "de")))


@dataclass
class SimulatorMap:
    """``workers=`` for scipy: a generation's trial vectors run through the study runner, each row
    recorded in runs.csv; energies are the objective of each row (what ``func(x)`` would give)."""

    objective: SimulatorObjective
    runner: Runner
    table: RunsTable
    counter: int = 0
    failed: int = 0         # trial vectors whose run failed (each counts in the study's failures)

    def __call__(self, func, xs) -> list[float]:
        specs = []
        for x in xs:
            self.counter += 1
            specs.append(self.objective.spec(np.asarray(x), f"de-{self.counter:05d}"))
        for s in specs:
            self.table.order.setdefault(s.run_id, len(self.table.order))
        # with --resume, rows recorded by an earlier (killed) run with the same inputs are reused:
        # the same seed asks for the same trial vectors in the same order
        known = {str(r["input_hash"]): r for r in self.table.rows.values()}
        todo = [s for s in specs if s.input_hash not in known]
        self.runner.run(todo, on_result=lambda rows: self.table.add([add_responses(r, list(self.objective.responses))
                                                                    for r in rows]),
                        label="de generation")
        by_hash = {str(r["input_hash"]): r for r in self.table.rows.values()}
        self.failed += sum(by_hash[s.input_hash].get("status") != "ok" for s in specs)
        return [self.objective.from_row(dict(by_hash[s.input_hash])) for s in specs]


def minimise_on_simulator(ctx, objective, bounds, settings: DESettings, table: RunsTable, step, what: str):
    """DE with every generation's trial vectors run through the study's runner (``SimulatorMap``);
    failed trials count as failed runs of the study, and a search whose every trial failed is an
    error (``what`` says what it leaves unwritten)."""
    trials = SimulatorMap(objective, ctx.runner, table)
    res = minimise(objective, bounds, settings, workers=trials)
    ctx.failures += trials.failed       # a failed trial is inf to DE, and a failed run of the study
    if not np.isfinite(res.fun):
        raise StudyError(f"{ctx.study.path}: steps ({step.folder}): every trial run failed (see status and message "
                         f"in {table.path}): {what}")
    return res


def _de_settings(step: OptimiseDEStep, seed: int) -> DESettings:
    return DESettings(strategy=step.strategy, mutation=step.mutation, recombination=step.recombination,
                      popsize=step.popsize, maxiter=step.maxiter, tol=step.tol, polish=step.polish, seed=seed)


@dataclass(frozen=True)
class OptimiseOutcome:
    folder: Path
    factors: list[str]
    result: DEResult | None        # None when read back from optimum.json
    optimum: dict[str, Any]


def read_optimum(folder: Path) -> OptimiseOutcome:
    path = folder / "optimum.json"
    if not path.is_file():
        raise StudyError(f"{path}: missing (run the optimise-de step first)")
    opt = read_json(path)
    return OptimiseOutcome(folder=folder, factors=list(opt["x"]), result=None, optimum=opt)


def optimise_step(ctx: StudyContext, step: OptimiseDEStep, surface_path: Path | None = None) -> OptimiseOutcome:
    cfg = ctx.study.config
    folder = ctx.folder(step)
    started = now_iso()
    cons = tuple((c.response, c.min, c.max) for c in step.constraints)
    settings = _de_settings(step, cfg.seed)
    write_manifest(folder, ctx.study, step.folder, cfg.seed, ctx.runner.n_jobs, started, None)
    predicted: dict[str, float] = {}
    if step.objective == "surface":
        path = surface_path or (ctx.out / str(step.surface) / "rsm.json")
        surfaces = load_surfaces(path)
        need = [step.response] + [c.response for c in step.constraints]
        absent = [n for n in need if n not in surfaces]
        if absent:
            raise StudyError(f"{path}: no surface for response '{absent[0]}' (fitted: {', '.join(surfaces)})")
        s0 = surfaces[step.response]
        names = s0.factors
        if step.factors and list(step.factors) != names:
            raise ConfigError(f"{ctx.study.path}: steps ({step.folder}).factors: the surface's factors are {names}")
        objective = SurfaceObjective({n: surfaces[n] for n in need}, step.response, step.minimise, cons, step.penalty)
        bounds = list(zip(s0.low, s0.high, strict=True))
        res = minimise(objective, bounds, settings, workers=1)
        predicted = objective.values(res.x)
    else:
        names = step.factors or [f.name for f in cfg.factors]
        lo, hi, _ = _factor_table(ctx, names)
        responses = [cfg.response(n) for n in dict.fromkeys([step.response] + [c.response for c in step.constraints])]
        sim = SimulatorObjective(ctx.base_dict, tuple((n, cfg.factor(n).path) for n in names), tuple(responses),
                                 step.response, step.minimise, cons, step.penalty, cfg.solver)
        table = RunsTable(folder / "runs.csv", None, ctx.resume)
        res = minimise_on_simulator(ctx, sim, list(zip(lo, hi, strict=True)), settings, table, step, "no optimum")
    x = {n: float(v) for n, v in zip(names, res.x, strict=True)}
    optimum: dict[str, Any] = {
        "objective": step.objective, "response": step.response, "minimise": step.minimise, "x": x, "f": res.fun,
        "nfev": res.nfev, "generations": res.nit, "success": res.success, "message": res.message,
        "seed": cfg.seed, "settings": settings.__dict__ | {"mutation": settings.mutation},
        "constraints": [c.model_dump() for c in step.constraints],
        "paths": {n: cfg.factor(n).path for n in names},
        "original": {n: ctx.study.levels[n][1] for n in names},
    }
    if predicted:
        optimum["predicted"] = predicted
    write_table(folder / "history.csv", [{"generation": g, "best_f": f, **dict(zip(names, xv, strict=True))}
                                         for g, f, xv in res.history])
    if step.objective == "surface" and step.verify:
        responses = [cfg.response(n) for n in dict.fromkeys([step.response] + [c.response for c in step.constraints])]
        specs = [_spec(ctx, "original", {n: ctx.study.levels[n][1] for n in names}, _speeds(responses)),
                 _spec(ctx, "optimum", x, _speeds(responses))]
        runs = run_specs(ctx, folder, specs, responses, label=f"{step.folder} verification")
        ver = []
        for r in responses:
            row = {"response": r.name}
            for _, rr in runs.iterrows():
                row[f"{rr['run_id']}_simulated"] = rr.get(r.name, float("nan"))
            orig_pred = objective.values(np.array([ctx.study.levels[n][1] for n in names])).get(r.name)
            row["original_predicted"] = orig_pred
            row["optimum_predicted"] = predicted.get(r.name)
            ver.append(row)
        write_table(folder / "verification.csv", ver)
        optimum["verification"] = ver
    if step.objective == "simulator":
        # the optimum is a simulated point already; simulate the original beside it
        orig = _spec(ctx, "original", {n: ctx.study.levels[n][1] for n in names}, _speeds(responses))
        if orig.input_hash not in table.known_hashes():
            ctx.runner.run([orig], on_result=lambda rows: table.add([add_responses(r, responses) for r in rows]),
                           label=f"{step.folder} original")
        by_hash = {str(r["input_hash"]): r for r in table.rows.values()}
        best = by_hash.get(sim.spec(res.x, "best").input_hash, {})
        first = by_hash.get(orig.input_hash, {})
        ver = [{"response": r.name, "original_simulated": first.get(r.name, float("nan")),
                "optimum_simulated": best.get(r.name, float("nan"))} for r in responses]
        write_table(folder / "verification.csv", ver)
        optimum["verification"] = ver
        optimum["fe_runs"] = len(table.rows)
    write_json(folder / "optimum.json", optimum)
    write_manifest(folder, ctx.study, step.folder, cfg.seed, ctx.runner.n_jobs, started, now_iso())
    return OptimiseOutcome(folder=folder, factors=names, result=res, optimum=optimum)


def highest_admissible_speed(speeds: list[float], passes: list[bool]) -> float | None:
    """The highest speed such that it and every lower tested speed pass EN 50119 (None if the lowest fails)."""
    best = None
    for v, ok in sorted(zip(speeds, passes, strict=True)):
        if not ok:
            break
        best = v
    return best


@dataclass(frozen=True)
class SweepOutcome:
    folder: Path
    table: pd.DataFrame
    admissible: dict[str, float | None]


def sweep_step(ctx: StudyContext, step: SweepStep) -> SweepOutcome:
    cfg = ctx.study.config
    folder = ctx.folder(step)
    started = now_iso()
    write_manifest(folder, ctx.study, step.folder, cfg.seed, ctx.runner.n_jobs, started, None)
    specs, variant_of = [], {}
    base = ctx.base_dict
    for var in step.variants:
        overrides = dict(var.set)
        if var.from_optimum:
            path = ctx.out / var.from_optimum / "optimum.json"
            if not path.is_file():
                raise StudyError(f"{path}: missing (run the '{var.from_optimum}' step first)")
            opt = read_json(path)
            overrides.update({opt["paths"][n]: v for n, v in opt["x"].items()})
        for v in step.speeds_km_h:
            rid = at_speed(var.name, v)
            specs.append(RunSpec(run_id=rid, base=base, overrides=overrides, speeds_km_h=(float(v),),
                                 solver=cfg.solver, meta={"variant": var.name, "speed_km_h": float(v)}))
            variant_of[rid] = var.name
    runs = run_specs(ctx, folder, specs, [], label=step.folder)
    rows = []
    from pantocli.post.statistics import STATISTIC_NAMES

    for _, r in runs.iterrows():
        v = r["speed_km_h"]
        row = {"variant": r["variant"], "speed_km_h": v, "status": r["status"]}
        for s in STATISTIC_NAMES:
            row[s] = r.get(stat_column(s, v), float("nan"))
        ok = r["status"] == "ok"
        row["en50119_pass"] = bool(r.get(stat_column("en50119_pass", v))) if ok else False
        row["en50367_pass"] = bool(r.get(stat_column("en50367_pass", v), True)) if ok else False
        row["speed_over_wave_speed"] = r.get(at_speed("speed_over_wave_speed", v), float("nan"))
        rows.append(row)
    table = pd.DataFrame(rows)
    admissible = {}
    for var in step.variants:
        t = table[table["variant"] == var.name]
        admissible[var.name] = highest_admissible_speed(t["speed_km_h"].tolist(), t["en50119_pass"].tolist())
    write_table(folder / "sweep.csv", table)
    write_json(folder / "sweep.json", {"highest_admissible_speed_km_h": admissible,
                                       "criterion": "EN 50119: Fm + 3 sigma < 350 N and Fm - 3 sigma > 0 at this "
                                                    "and every lower tested speed"})
    write_manifest(folder, ctx.study, step.folder, cfg.seed, ctx.runner.n_jobs, started, now_iso())
    return SweepOutcome(folder=folder, table=table, admissible=admissible)


# ------------------------------------------------------------------------------------------------
# what the console prints of each seed step (pure: outcome in, lines out)

def plackett_burman_summary(result) -> list[str]:
    out_, effects = result
    lines = [f"{len(out_.runs)} runs ({(out_.runs['status'] == 'ok').sum()} ok)"]
    for resp, t in effects[effects["factor"] != "intercept"].groupby("response", sort=False):
        lines.append(f"main effects on {resp} (coded: change per half-range; ranked by size)")
        lines.append(text_table(t.sort_values("rank"), ["rank", "factor", "coef_coded", "effect", "coef_physical"]))
    return lines


def ccd_summary(result) -> list[str]:
    i = result.info
    return [f"{len(result.runs)} runs: {i['n_factorial']} factorial + {i['n_star']} star + {i['n_center']} centre; "
            f"alpha = {i['alpha']:.4f} ({i['alpha_rule']}, {i['variant']})"]


def fit_summary(result) -> list[str]:
    lines = []
    for name, s in result.surfaces.items():
        st = s.stats
        lines.append(f"{name}: R^2 = {st['r2']:.5f}, adjusted {st['r2_adj']:.5f}, predicted {st['r2_pred']:.5f}")
        lines.append(text_table(pd.DataFrame(st["anova"]).astype(object).fillna(""),
                                ["source", "SS", "DOF", "MS", "F0", "F(0.01)", "p"]))
    return lines


def optimum_summary(result) -> list[str]:
    o = result.optimum
    xs = ", ".join(f"{k} = {v:.5g}" for k, v in o["x"].items())
    lines = [f"optimum on the {o['objective']}: {xs}",
             f"{o['response']} = {o['f']:.4f} ({o['nfev']} evaluations, {o['generations']} generations, "
             f"{'converged' if o['success'] else 'not converged'}: {o['message']})"]
    for v in o.get("verification", []):
        pred = f"predicted {v['optimum_predicted']:.3f} / " if v.get("optimum_predicted") is not None else ""
        lines.append(f"  {v['response']}: original simulated {v.get('original_simulated', float('nan')):.3f}, "
                     f"optimum {pred}simulated {v.get('optimum_simulated', float('nan')):.3f}")
    return lines


def sweep_summary(result) -> list[str]:
    lines = [text_table(result.table, ["variant", "speed_km_h", "mean_contact_force_N", "std_contact_force_N",
                                       "stat_max_contact_force_N", "stat_min_contact_force_N", "en50119_pass"])]
    for k, v in result.admissible.items():
        lines.append(f"highest admissible speed (EN 50119), {k}: {'none of the tested' if v is None else f'{v:g} km/h'}")
    return lines

