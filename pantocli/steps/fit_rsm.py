"""The ``fit-rsm`` step: a full quadratic response surface of each response of a design's runs,
with ANOVA (``rsm.json``, ``coefficients.csv``, ``anova.csv``, ``fit.csv``)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from pantocli.errors import ConfigError, StudyError
from pantocli.io.figures import save_figure  # (the figures' module is imported where they are drawn: matplotlib only then)
from pantocli.io.study_io import read_json, write_table
from pantocli.io.writers import write_json
from pantocli.steps.context import StudyContext
from pantocli.steps.entry import StepType
from pantocli.study import rsm
from pantocli.study.outcomes import FitOutcome
from pantocli.study.responses import outputs_of
from pantocli.study.schema import FitRSMStep, Response
from pantocli.study.text import table as text_table


def fit_runs(runs: pd.DataFrame, design_info: dict[str, Any], responses: list[str], folder: Path,
             source: str) -> FitOutcome:
    """Fit a full quadratic to each response of a runs table (``design_info``: its design.json)."""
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
    return FitOutcome(folder=folder, surfaces=surfaces, source=source, coefficients=pd.DataFrame(coef_rows),
                      anova=pd.DataFrame(anova_rows), fit=pd.DataFrame(fit_rows))


def write(outcome: FitOutcome, folder: Path) -> None:
    write_json(folder / "rsm.json", {"source": outcome.source,
                                     "models": {k: v.to_dict() for k, v in outcome.surfaces.items()}})
    write_table(folder / "coefficients.csv", outcome.coefficients)
    write_table(folder / "anova.csv", outcome.anova)
    write_table(folder / "fit.csv", outcome.fit)


def load_surfaces(path: Path) -> dict[str, rsm.ResponseSurface]:
    if not path.is_file():
        raise StudyError(f"{path}: no fitted surface here (run the fit-rsm step first)")
    return {k: rsm.ResponseSurface.from_dict(v) for k, v in read_json(path)["models"].items()}


def read(folder: Path) -> FitOutcome:
    surfaces = load_surfaces(folder / "rsm.json")
    tables = {n: pd.read_csv(folder / f"{n}.csv") if (folder / f"{n}.csv").is_file() else None
              for n in ("coefficients", "anova", "fit")}
    return FitOutcome(folder=folder, surfaces=surfaces, source=read_json(folder / "rsm.json").get("source", ""),
                      **tables)


def run(ctx: StudyContext, step: FitRSMStep) -> FitOutcome:
    src = ctx.out / step.design / "runs.csv"
    if not src.is_file():
        raise StudyError(f"{src}: missing (run the '{step.design}' step first)")
    design = ctx.outcome(step.design)
    cfg = ctx.study.config
    names = outputs_of([cfg.response(n) for n in step.responses]) if step.responses else \
        [o for r in design.info["responses"] for o in (Response.model_validate(r).outputs)]
    # the runs as recorded (9 significant digits), as `panto fit-rsm runs.csv` fits them: the step
    # and the command agree to the bit, and so do a run and its --resume
    return fit_runs(pd.read_csv(src), design.info, names, ctx.folder(step), str(src))


def optimum_near(folder: Path) -> dict[str, float] | None:
    """The optimum of a DE step of the same study that used this surface, if any (marked on the plots)."""
    for sib in sorted(folder.parent.iterdir()) if folder.parent.is_dir() else []:
        f = sib / "optimum.json"
        if f.is_file():
            o = json.loads(f.read_text())
            if o.get("objective") == "surface":
                return o["x"]
    return None


def plots(outcome: FitOutcome, folder: Path) -> list[Path]:
    from pantocli.plot import figures
    out: list[Path] = []
    opt = optimum_near(folder)
    if outcome.fit is None:
        raise ConfigError(f"{folder / 'fit.csv'}: missing (predicted vs simulated of the design runs)")
    for name, s in outcome.surfaces.items():
        m = s.to_dict()
        x = opt if opt and set(opt) == set(m["factors"]) else None
        at = np.array([x[n] for n in m["factors"]]) if x else None
        out += save_figure(figures.main_effects_figure(m, at), folder / f"main_effects_{name}")
        out += save_figure(figures.contour_figure(m, x), folder / f"contours_{name}")
        out += save_figure(figures.predicted_vs_simulated_figure(outcome.fit, name),
                           folder / f"predicted_vs_simulated_{name}")
    return out


def report(r, outcome: FitOutcome, context: dict) -> None:
    from pantocli.plot import figures
    d, folder = outcome.folder, context["study_folder"]
    opt = next((read_json(folder / s / "optimum.json")["x"] for s in context["steps"]
                if (folder / s / "optimum.json").is_file()), None)
    plotted = optimum_near(d)
    fit, coef = outcome.fit, outcome.coefficients
    for resp, s in outcome.surfaces.items():
        model = s.to_dict()
        st = model["stats"]
        r.para(f"{resp}: R^2 = {st['r2']:.5f}, adjusted R^2 = {st['r2_adj']:.5f}, predicted R^2 = "
               f"{st['r2_pred']:.5f} ({model['n_runs']} runs, {len(model['terms'])} terms).")
        r.table(pd.DataFrame(st["anova"]), f"ANOVA of {resp}")
        r.table(coef[coef["response"] == resp].drop(columns=["response"]), f"coefficients of {resp}")
        x = opt if opt and set(opt) == set(model["factors"]) else None
        at = np.array([x[n] for n in model["factors"]]) if x else None
        same = x == (plotted if plotted and set(plotted) == set(model["factors"]) else None)
        r.figure(lambda model=model, at=at: figures.main_effects_figure(model, at), f"{d.name}_main_{resp}",
                 f"main effects of {resp}", d / f"main_effects_{resp}.png" if same else None)
        r.figure(lambda model=model, x=x: figures.contour_figure(model, x), f"{d.name}_contours_{resp}",
                 f"contours of {resp}", d / f"contours_{resp}.png" if same else None)
        r.figure(lambda fit=fit, resp=resp: figures.predicted_vs_simulated_figure(fit, resp), f"{d.name}_pvs_{resp}",
                 f"{resp}: predicted against simulated for the design runs", d / f"predicted_vs_simulated_{resp}.png")


def summary(outcome: FitOutcome) -> list[str]:
    lines = []
    for name, s in outcome.surfaces.items():
        st = s.stats
        lines.append(f"{name}: R^2 = {st['r2']:.5f}, adjusted {st['r2_adj']:.5f}, predicted {st['r2_pred']:.5f}")
        lines.append(text_table(pd.DataFrame(st["anova"]).astype(object).fillna(""),
                                ["source", "SS", "DOF", "MS", "F0", "F(0.01)", "p"]))
    return lines


def preflight(study, step: FitRSMStep, where: str, known: dict) -> list[str]:
    """The design has enough runs for a full quadratic in its factors."""
    cfg = study.config
    k = len(next((s.factors for s in cfg.steps if s.folder == step.design and s.factors), None) or cfg.factors)
    terms = 1 + 2 * k + k * (k - 1) // 2
    have = known.get("n_runs", {}).get(step.design)
    if have is not None and have < terms + 1:
        return [f"{where}.design: '{step.design}' has {have} runs; a full quadratic in {k} factors has {terms} terms "
                f"and needs at least {terms + 1} runs (use a ccd step)"]
    return []


STEP = StepType(schema=FitRSMStep, run=run, write=write, read=read, summary=summary, marker="rsm.json", plots=plots,
                report=report, simulates=False, plots_read=("optimise-de",),
                preflight=preflight)
