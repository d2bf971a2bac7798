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


def test_the_files_say_what_their_runs_say(smoke_out):
    """The tables are recomputed here from the runs they came from: a screening whose effects are
    not the least-squares fit of its runs, an uncertainty table that is not its samples' spread, or
    a feasibility flag that disagrees with the constraints, fails."""
    import numpy as np

    runs = pd.read_csv(smoke_out / "screening" / "runs.csv")
    eff = pd.read_csv(smoke_out / "screening" / "effects.csv")
    names = ["M1", "M2", "M3", "K1", "K2", "C3"]
    X = np.column_stack([np.ones(len(runs))] + [runs[f"coded_{n}"] for n in names])
    coef, *_ = np.linalg.lstsq(X, runs["std_contact_force_N@305kmh"].to_numpy(), rcond=None)
    got = eff[eff["response"] == "sigma"].set_index("factor")["coef_coded"]
    # the CSV files hold 9 significant digits: 1e-7 N on forces of some 36 N, and so on the effects
    np.testing.assert_allclose([got["intercept"], *(got[n] for n in names)], coef, rtol=0, atol=1e-6)
    ranks = eff[(eff["response"] == "sigma") & (eff["factor"] != "intercept")].sort_values("rank")
    assert list(ranks["coef_coded"].abs()) == sorted(ranks["coef_coded"].abs(), reverse=True)

    samples = pd.read_csv(smoke_out / "table7" / "samples.csv")
    table = pd.read_csv(smoke_out / "table7" / "uncertainty.csv").set_index("response")
    ok = samples[samples["status"] == "ok"]
    for r in ("sigma", "sigma380", "Fmax3s", "Fmin3s"):
        v = ok[r].to_numpy()
        np.testing.assert_allclose([table.loc[r, "mean"], table.loc[r, "std"], table.loc[r, "p95"]],
                                   [v.mean(), v.std(ddof=1), np.percentile(v, 95)], rtol=1e-6)
    # the scatter is the tolerances': M1 drawn with sd 3 % around 5.4 kg
    assert abs(ok["M1"].mean() / 5.4 - 1) < 0.03 and 0.005 < ok["M1"].std() / 5.4 < 0.06

    ev = pd.read_csv(smoke_out / "front" / "evaluations.csv")
    ok = ev[ev["status"] == "ok"]
    feasible = (ok["Fmax3s"] <= 350.0) & (ok["Fmin3s"] >= 0.0)
    assert (ok["feasible"].astype(bool) == feasible).all()
