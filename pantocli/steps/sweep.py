"""The ``sweep`` step: variants (the original, a DE optimum, fixed overrides) over a range of speeds,
each judged by EN 50119, and the highest admissible speed of each (``sweep.csv``, ``sweep.json``)."""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from pantocli.errors import StudyError
from pantocli.io.figures import save_figure  # (the figures' module is imported where they are drawn: matplotlib only then)
from pantocli.io.study_io import read_json, write_table
from pantocli.io.writers import write_json
from pantocli.post.statistics import STATISTIC_NAMES
from pantocli.steps.context import StudyContext, run_specs
from pantocli.steps.entry import StepType
from pantocli.study.columns import at_speed, stat_column
from pantocli.study.outcomes import SweepOutcome
from pantocli.study.points import PointRuns
from pantocli.study.preflight import check_point
from pantocli.study.schema import SweepStep
from pantocli.study.text import table as text_table

CRITERION = ("EN 50119: Fm + 3 sigma < 350 N and Fm - 3 sigma > 0 at this and every lower tested speed")


def highest_admissible_speed(speeds: list[float], passes: list[bool]) -> float | None:
    """The highest speed such that it and every lower tested speed pass EN 50119 (None if the lowest fails)."""
    best = None
    for v, ok in sorted(zip(speeds, passes, strict=True)):
        if not ok:
            break
        best = v
    return best


def run(ctx: StudyContext, step: SweepStep) -> SweepOutcome:
    cfg = ctx.study.config
    specs = []
    for var in step.variants:
        overrides = dict(var.set)
        if var.from_optimum:
            if var.from_optimum not in ctx.state and not (ctx.out / var.from_optimum / "optimum.json").is_file():
                raise StudyError(f"{ctx.out / var.from_optimum / 'optimum.json'}: missing (run the "
                                 f"'{var.from_optimum}' step first)")
            opt = ctx.outcome(var.from_optimum).optimum
            overrides.update({opt["paths"][n]: v for n, v in opt["x"].items()})
        for v in step.speeds_km_h:
            point = PointRuns(base=ctx.base_dict, paths=(), speeds_km_h=(float(v),), solver=cfg.solver)
            specs.append(point.spec(at_speed(var.name, v), {}, {"variant": var.name, "speed_km_h": float(v)},
                                    overrides))
    runs = run_specs(ctx, ctx.folder(step), specs, [], label=step.folder)
    rows = []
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
    return SweepOutcome(folder=ctx.folder(step), table=table, admissible=admissible)


def write(outcome: SweepOutcome, folder: Path) -> None:
    write_table(folder / "sweep.csv", outcome.table)
    write_json(folder / "sweep.json", {"highest_admissible_speed_km_h": outcome.admissible, "criterion": CRITERION})


def read(folder: Path) -> SweepOutcome:
    for name in ("sweep.csv", "sweep.json"):
        if not (folder / name).is_file():
            raise StudyError(f"{folder / name}: missing (run the sweep step first)")
    return SweepOutcome(folder=folder, table=pd.read_csv(folder / "sweep.csv"),
                        admissible=read_json(folder / "sweep.json")["highest_admissible_speed_km_h"])


def plots(outcome: SweepOutcome, folder: Path) -> list[Path]:
    from pantocli.plot import figures
    return save_figure(figures.sweep_figure(outcome.table), folder / "sweep")


def report(r, outcome: SweepOutcome, context: dict) -> None:
    from pantocli.plot import figures
    sw, d = outcome.table, outcome.folder
    r.table(sw[["variant", "speed_km_h", "mean_contact_force_N", "std_contact_force_N", "stat_max_contact_force_N",
                "stat_min_contact_force_N", "en50119_pass"]], "speed sweep with the EN 50119 verdict")
    r.table(pd.DataFrame([{"variant": k, "highest admissible speed [km/h]": "none" if v is None else v}
                          for k, v in outcome.admissible.items()]), "highest admissible speed (EN 50119)")
    r.figure(lambda: figures.sweep_figure(sw), f"{d.name}_sweep", "sigma and Fm +/- 3 sigma against speed",
             d / "sweep.png")


def summary(outcome: SweepOutcome) -> list[str]:
    lines = [text_table(outcome.table, ["variant", "speed_km_h", "mean_contact_force_N", "std_contact_force_N",
                                        "stat_max_contact_force_N", "stat_min_contact_force_N", "en50119_pass"])]
    for k, v in outcome.admissible.items():
        lines.append(f"highest admissible speed (EN 50119), {k}: {'none of the tested' if v is None else f'{v:g} km/h'}")
    return lines


def preflight(study, step: SweepStep, where: str, known: dict) -> list[str]:
    """Each variant's overrides a valid model at every speed (the first failing speed named)."""
    problems = []
    for j, var in enumerate(step.variants):
        for v in step.speeds_km_h:
            err = check_point(study, dict(var.set), [v])
            if err:
                problems.append(f"{where}.variants[{j}] ({var.name}): at {v:g} km/h: {err}")
                break
    return problems


STEP = StepType(schema=SweepStep, run=run, write=write, read=read, summary=summary, marker="sweep.csv", plots=plots,
                report=report,
                preflight=preflight)
