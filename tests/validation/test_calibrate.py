"""The calibrate step against a known answer: a synthetic "measured" record made from the model
with hidden values of two catenary parameters, the contact wire's tension (which the force
responds to) and the stagger (geometry only in this model: the force does not depend on it), plus
3 % noise, an unknown offset and gaps. Calibrated from the record's four statistics at one speed,
the tension comes back within 5 % (the issue's bound) and the stagger is reported as not
identifiable."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest
import yaml
from click.testing import CliRunner

from pantocli.cli import main
from pantocli.config.loader import load_config
from pantocli.simulation import simulate
from tests.conftest import DATA

RUN = {"catenary.n_spans": 5, "run.element_length_m": 0.5, "run.time_step_s": 0.002, "run.window_spans": [3, 3]}
HIDDEN_TENSION = 22_500.0
HIDDEN_STAGGER = 0.3


@pytest.fixture(scope="module")
def calibrated(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("cal")
    run = yaml.safe_load((DATA / "tiny.yaml").read_text())
    run["catenary"]["n_spans"] = 5
    run["run"].update({"element_length_m": 0.5, "time_step_s": 0.002, "window_spans": [3, 3]})
    (tmp / "run.yaml").write_text(yaml.safe_dump(run))
    cfg = load_config(DATA / "tiny.yaml", {**RUN, "catenary.contact_wire.tension_N": HIDDEN_TENSION,
                                            "catenary.stagger_m": HIDDEN_STAGGER})
    sp = simulate(cfg).speeds[0]
    f = sp.result.contact_force_N[:, 0]
    meas = f + 0.03 * f.mean() * np.random.default_rng(9).standard_normal(len(f))
    df = pd.DataFrame({"time_s": sp.result.t_s, "position_m": sp.result.position_m[:, 0] - 7.3, "contact_force_N": meas})
    df.loc[600:605, "contact_force_N"] = np.nan
    df = df.drop(index=range(1100, 1110))
    with open(tmp / "line-test.csv", "w") as fh:
        fh.write("# speed_km_h: 250\n# sampling_Hz: 500\n")
        df.to_csv(fh, index=False)
    study = {"name": "cal", "base_config": "run.yaml", "seed": 3,
             "factors": [{"name": "T", "path": "catenary.contact_wire.tension_N", "low": 16000.0, "high": 26000.0},
                         {"name": "stagger", "path": "catenary.stagger_m", "low": 0.0, "high": 0.4}],
             "responses": [{"name": "sigma", "statistic": "std_contact_force_N", "speed_km_h": 250}],
             "steps": [{"type": "calibrate", "name": "cal", "unknowns": ["T", "stagger"],
                        "measured": {"file": "line-test.csv"}, "popsize": 8, "maxiter": 8}]}
    (tmp / "study.yaml").write_text(yaml.safe_dump(study))
    res = CliRunner().invoke(main, ["study", str(tmp / "study.yaml"), "--out", str(tmp / "out"), "--jobs", "2",
                                    "--quiet"])
    assert res.exit_code == 0, res.output
    return tmp / "out" / "cal"


def test_the_identifiable_parameter_comes_back(calibrated):
    info = json.loads((calibrated / "calibration.json").read_text())
    assert info["best"]["T"] == pytest.approx(HIDDEN_TENSION, rel=0.05)
    spread = pd.read_csv(calibrated / "spread.csv").set_index("unknown")
    assert spread.loc["T", "verdict"] in ("pinned down", "weakly determined")
    assert spread.loc["stagger", "verdict"] == "not identifiable from these targets"
    assert any(v.startswith("stagger") and "not identifiable" in v for v in info["verdicts"])


def test_the_calibrated_piece_is_labelled_and_loads(calibrated):
    from pantocli.config.loader import load_piece

    text = (calibrated / "calibrated_catenary.yaml").read_text()
    assert text.startswith("# CALIBRATED, not the documented assumptions")
    piece = load_piece(calibrated / "calibrated_catenary.yaml", "catenary")
    assert piece.contact_wire.tension_N == pytest.approx(json.loads((calibrated / "calibration.json").read_text())
                                                         ["best"]["T"])
    assert "calibrated" in piece.name


def test_residuals_and_runs(calibrated):
    res = pd.read_csv(calibrated / "residuals.csv")
    assert set(res["target"]) == {"mean_contact_force_N@250kmh", "std_contact_force_N@250kmh",
                                  "stat_max_contact_force_N@250kmh", "stat_min_contact_force_N@250kmh"}
    assert (res["relative_residual"].abs() < 0.05).all()
    runs = pd.read_csv(calibrated / "runs.csv")
    assert "misfit" in runs.columns
    assert runs["run_id"].str.startswith("de-").sum() == 8 * 2 * 9     # popsize x unknowns x (1 + maxiter)
    assert runs["run_id"].str.startswith("profile-").sum() == 2 * 7    # the identifiability profiles
    assert (calibrated / "calibration.png").is_file()


def test_a_band_power_target_is_computed(tmp_path):
    """Band powers of the filtered force are added to a run's row when a target asks for one."""
    from pantocli.study.runner import RunSpec, band_column, execute_many

    cfg = load_config(DATA / "tiny.yaml")
    row = execute_many([RunSpec(run_id="b", base=cfg.model_dump(mode="json"), overrides={}, speeds_km_h=(250.0,),
                                bands_Hz=((0.0, 5.0), (5.0, 20.0)))])[0]
    assert row["status"] == "ok"
    lo, hi = row[band_column(0, 5, 250)], row[band_column(5, 20, 250)]
    assert lo > 0 and hi > 0
    # the band powers add up to (nearly) the variance of the filtered force over the window
    assert lo + hi == pytest.approx(row["std_contact_force_N@250kmh"] ** 2, rel=0.15)


def test_a_calibration_whose_runs_all_fail_writes_no_calibrated_piece(calibrated, tmp_path, monkeypatch):
    """Every run failing: the best misfit is inf, so the step ends with an error and writes no piece
    headed CALIBRATED (before, it wrote one and called every unknown not identifiable)."""
    import pantocli.study.runner as runner

    def failing(specs, max_batch=None, parent_pid=None):     # every run fails, as a diverged one does
        return [runner._failed_row(s, "FloatingPointError: the run diverged (test)") for s in specs]

    monkeypatch.setattr(runner, "execute_many", failing)
    study = calibrated.parent.parent / "study.yaml"
    res = CliRunner().invoke(main, ["study", str(study), "--out", str(tmp_path / "out"), "--jobs", "1", "--quiet",
                                    "--allow-failures"])
    assert res.exit_code == 1 and "the best misfit is not finite" in res.output, res.output
    assert not list((tmp_path / "out").rglob("calibrated_*.yaml"))
