"""The shipped study design-space, in its smoke form: every global step on the FE model (a short
line, a coarse mesh, tiny samples), the plots and the report, through the command line."""

from __future__ import annotations

import json
from html import unescape

import pandas as pd
import pytest
from click.testing import CliRunner

from pantocli.cli import main


@pytest.fixture(scope="module")
def smoke_out(tmp_path_factory):
    out = tmp_path_factory.mktemp("ds") / "out"
    res = CliRunner().invoke(main, ["study", "design-space", "--smoke", "--jobs", "2", "--quiet", "--out", str(out)])
    assert res.exit_code == 0, res.output
    return out


def test_every_step_wrote_its_files(smoke_out):
    for step, files in {"screening": ["effects.csv", "pareto_sigma.png"],
                        "morris": ["morris.csv", "design.csv", "runs.csv", "morris_sigma.png"],
                        "sobol": ["sobol.csv", "design.csv", "runs.csv", "sobol_sigma.png"],
                        "front": ["evaluations.csv", "pareto.csv", "hypervolume.csv", "pareto_front.png",
                                  "hypervolume.png"],
                        "table7": ["samples.csv", "uncertainty.csv", "uncertainty.json", "histograms.png"]}.items():
        for f in files:
            assert (smoke_out / step / f).is_file(), f"{step}/{f}"
    morris = pd.read_csv(smoke_out / "morris" / "morris.csv")
    assert set(morris["factor"]) == {"M1w", "M2w", "M3w", "K1w", "K2w", "C3w"}
    assert len(pd.read_csv(smoke_out / "morris" / "runs.csv")) == 2 * 7          # 2 trajectories of k + 1
    assert len(pd.read_csv(smoke_out / "sobol" / "runs.csv")) == 4 * (5 + 2)     # N (k + 2)
    ev = pd.read_csv(smoke_out / "front" / "evaluations.csv")
    assert len(ev) == 8 * 2 and {"sigma", "sigma380", "Fmax3s", "Fmin3s"} <= set(ev.columns)
    unc = json.loads((smoke_out / "table7" / "uncertainty.json").read_text())
    assert unc["design"] == "given values" and unc["center"]["M1"] == 5.4
    assert {r["speed_km_h"] for r in unc["en50119"]} == {305.0, 380.0}
    table = pd.read_csv(smoke_out / "table7" / "uncertainty.csv").set_index("response")
    assert table.loc["sigma", "std"] > 0            # the scatter reaches the model


def test_report_has_every_step(smoke_out):
    html = unescape((smoke_out / "report.html").read_text())
    for text in ("Morris indices of sigma", "Sobol' indices of sigma beside the screening ranking",
                 "NSGA-II", "hypervolume per generation", "spread of each response",
                 "probability of failing each EN 50119 check"):
        assert text in html, text
    assert html.count("<img ") >= 6


def test_resume_reruns_nothing(smoke_out):
    before = pd.read_csv(smoke_out / "sobol" / "runs.csv")
    res = CliRunner().invoke(main, ["study", "design-space", "--smoke", "--jobs", "1", "--quiet", "--resume",
                                    "--no-report", "--steps", "sobol,front", "--out", str(smoke_out)])
    assert res.exit_code == 0, res.output
    after = pd.read_csv(smoke_out / "sobol" / "runs.csv")
    assert (before["wall_time_s"].to_numpy() == after["wall_time_s"].to_numpy()).all()


def test_plot_redraws_the_global_steps(smoke_out):
    (smoke_out / "front" / "pareto_front.png").unlink()
    res = CliRunner().invoke(main, ["plot", str(smoke_out / "front")])
    assert res.exit_code == 0, res.output
    assert (smoke_out / "front" / "pareto_front.png").is_file()
