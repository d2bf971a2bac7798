"""The step contract: a step type defined and registered in this file alone runs through `panto
study`, `panto plot` and `panto report`; a config is validated once per run."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Literal

import pandas as pd
import pytest
import yaml
from click.testing import CliRunner

from pantocli.cli import main
from pantocli.config.schema import SimulationConfig
from pantocli.io.figures import save_figure
from pantocli.io.study_io import write_table
from pantocli.steps import registry
from pantocli.steps.context import StudyContext, run_specs
from pantocli.steps.entry import StepType
from pantocli.study.load import load_study
from pantocli.study.runner import Runner
from pantocli.study.schema import StepSchema
from tests.conftest import DATA


class TwoPointStep(StepSchema):
    """The study's responses at one factor's low and high level (a one-factor screening)."""

    type: Literal["two-point"]
    factor: str

    def cross_checks(self, where, factors, responses):
        return [], ([] if self.factor in factors else [f"{where}.factor: unknown factor '{self.factor}'"])

    @classmethod
    def smoke(cls, data):
        return {}


@dataclasses.dataclass(frozen=True)
class TwoPointOutcome:
    folder: Path
    table: pd.DataFrame      # level, <factor>, <response>...


def _run(ctx: StudyContext, step: TwoPointStep) -> TwoPointOutcome:
    responses = ctx.responses(None)
    lo, _base, hi = ctx.study.levels[step.factor]
    points = ctx.point_runs([step.factor], responses)
    specs = [points.spec(f"{step.folder}-{lvl}", {step.factor: v}) for lvl, v in (("low", lo), ("high", hi))]
    runs = run_specs(ctx, ctx.folder(step), specs, responses, label=step.folder)
    table = pd.DataFrame({"level": ["low", "high"], step.factor: [lo, hi],
                          **{r.name: runs[r.name].to_numpy(float) for r in responses}})
    return TwoPointOutcome(folder=ctx.folder(step), table=table)


def _write(outcome: TwoPointOutcome, folder: Path) -> None:
    write_table(folder / "two_point.csv", outcome.table)


def _read(folder: Path) -> TwoPointOutcome:
    return TwoPointOutcome(folder=folder, table=pd.read_csv(folder / "two_point.csv"))


def _figure(outcome: TwoPointOutcome):
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots()
    t = outcome.table
    ax.plot(t.iloc[:, 1], t.iloc[:, 2], "o-")
    return fig


def _plots(outcome: TwoPointOutcome, folder: Path) -> list[Path]:
    return save_figure(_figure(outcome), folder / "two_point")


def _report(r, outcome: TwoPointOutcome, context: dict) -> None:
    r.table(outcome.table, "the response at the two levels")
    r.figure(lambda: _figure(outcome), f"{outcome.folder.name}_two_point", "two-point response",
             outcome.folder / "two_point.png")


def _summary(outcome: TwoPointOutcome) -> list[str]:
    t = outcome.table
    return [f"two-point: {t.columns[2]} from {t.iloc[0, 2]:.4g} to {t.iloc[1, 2]:.4g}"]


@pytest.fixture
def two_point():
    entry = registry.register(StepType(schema=TwoPointStep, run=_run, write=_write, read=_read, summary=_summary,
                                       marker="two_point.csv", plots=_plots, report=_report))
    yield entry
    registry.unregister("two-point")


def _study(tmp_path: Path, steps: list[dict]) -> Path:
    (tmp_path / "tiny.yaml").write_text((DATA / "tiny.yaml").read_text())
    study = {"name": "contract", "base_config": "tiny.yaml", "seed": 3,
             "factors": [{"name": "M1", "path": "pantograph.masses_kg[0]", "percent": 10},
                         {"name": "K1", "path": "pantograph.stiffnesses_N_m[0]", "percent": 10}],
             "responses": [{"name": "sigma", "statistic": "std_contact_force_N", "speed_km_h": 250.0}],
             "steps": steps}
    p = tmp_path / "contract.yaml"
    p.write_text(yaml.safe_dump(study))
    return p


def test_a_step_type_defined_in_a_test_runs_through_study_plot_and_report(tmp_path, two_point):
    path, out = _study(tmp_path, [{"type": "two-point", "name": "mass", "factor": "M1"}]), tmp_path / "out"
    r = CliRunner()
    res = r.invoke(main, ["study", str(path), "--out", str(out), "--jobs", "1"])
    assert res.exit_code == 0, res.output
    assert "== two-point: mass" in res.output and "two-point: sigma from" in res.output
    table = pd.read_csv(out / "mass" / "two_point.csv")
    runs = pd.read_csv(out / "mass" / "runs.csv")
    assert table["sigma"].tolist() == runs["sigma"].tolist() and (runs["status"] == "ok").all()
    assert table["sigma"].iloc[0] != table["sigma"].iloc[1]
    assert (out / "mass" / "manifest.json").is_file() and (out / "mass" / "two_point.png").is_file()
    html = (out / "report.html").read_text()
    assert "mass (two-point)" in html and "the response at the two levels" in html
    # panto plot and panto report read the outcome back from the folder through the type
    (out / "mass" / "two_point.png").unlink()
    res = r.invoke(main, ["plot", str(out)])
    assert res.exit_code == 0, res.output
    assert (out / "mass" / "two_point.png").is_file() and (out / "mass" / "two_point.svg").is_file()
    (out / "report.html").unlink()
    res = r.invoke(main, ["report", str(out)])
    assert res.exit_code == 0, res.output
    assert "the response at the two levels" in (out / "report.html").read_text()
    # its schema's own checks run when the study is loaded
    bad = _study(tmp_path, [{"type": "two-point", "factor": "X9"}])
    res = r.invoke(main, ["study", str(bad), "--out", str(tmp_path / "bad")])
    assert res.exit_code == 2 and "factor: unknown factor 'X9'" in res.output


def test_an_unregistered_step_type_is_an_unknown_type(tmp_path):
    res = CliRunner().invoke(main, ["study", str(_study(tmp_path, [{"type": "two-point", "factor": "M1"}])),
                                    "--out", str(tmp_path / "o")])
    assert res.exit_code == 2 and "two-point" in res.output and "plackett-burman" in res.output


def test_a_config_is_validated_once_per_run(tmp_path, monkeypatch):
    """A design step's runs: each config validated once, for its batch plan and its run together
    (the study's load and its preflight check the factors' levels and the design points before)."""
    study = load_study(_study(tmp_path, [{"type": "ccd", "name": "ccd", "factors": ["M1", "K1"]}]))
    ctx = StudyContext(study=study, out=tmp_path / "out", runner=Runner(jobs=1, quiet=True), types=registry.step_type)
    calls: list[int] = []
    validate = SimulationConfig.model_validate.__func__

    def counted(cls, obj, *args, **kwargs):
        calls.append(1)
        return validate(cls, obj, *args, **kwargs)

    monkeypatch.setattr(SimulationConfig, "model_validate", classmethod(counted))
    out = registry.run_step(ctx, study.config.steps[0])
    assert len(out.runs) == 9 and (out.runs["status"] == "ok").all()
    assert len(calls) == 9
    # and a spec's config is the one its run used
    spec = ctx.point_runs(["M1"], list(study.config.responses)).spec("x", {"M1": 7.0})
    assert spec.config.pantograph.masses_kg[0] == 7.0 and spec.config is spec.config
    assert len(calls) == 10
