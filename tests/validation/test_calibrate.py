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
    from pantocli.study.columns import band_column
    from pantocli.study.runner import RunSpec, execute_many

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


# --- verdicts from the measurement's uncertainty (issue 16, item 5) ------------------------------------
def _tiny_run(tmp, **run):
    data = yaml.safe_load((DATA / "tiny.yaml").read_text())
    data["catenary"]["n_spans"] = 5
    data["run"].update({"element_length_m": 0.5, "time_step_s": 0.002, "window_spans": [3, 3], **run})
    (tmp / "run.yaml").write_text(yaml.safe_dump(data))
    return load_config(tmp / "run.yaml")


def _calibrate(tmp, factors, unknowns, targets=None, measured=None, **step):
    study = {"name": "cal", "base_config": "run.yaml", "seed": 5, "factors": factors,
             "responses": [{"name": "sigma", "statistic": "std_contact_force_N", "speed_km_h": 250}],
             "steps": [{"type": "calibrate", "name": "cal", "unknowns": unknowns, "popsize": 8, "maxiter": 6,
                        **({"targets": targets} if targets else {}), **({"measured": measured} if measured else {}),
                        **step}]}
    (tmp / "study.yaml").write_text(yaml.safe_dump(study))
    res = CliRunner().invoke(main, ["study", str(tmp / "study.yaml"), "--out", str(tmp / "out"), "--jobs", "2",
                                    "--quiet"])
    assert res.exit_code == 0, res.output
    folder = tmp / "out" / "cal"
    return json.loads((folder / "calibration.json").read_text()), pd.read_csv(folder / "spread.csv").set_index("unknown")


STATS = ("mean_contact_force_N", "std_contact_force_N", "stat_max_contact_force_N", "stat_min_contact_force_N")


def _targets(cfg, **extra):
    st = simulate(cfg).speeds[0].pantographs[0].statistics.as_dict()
    return [{"statistic": s, "speed_km_h": 250, "value": float(st[s]), **extra} for s in STATS]


@pytest.mark.slow
def test_two_unknowns_that_compensate_are_a_trade(tmp_path):
    """The static force and the aerodynamic force's constant act on the same mass: only their sum
    shows in the contact force. Each is sharp on its own profile (the other held), both spread
    wide over the consistent runs, correlated -1: a trade, and the sum comes back."""
    cfg = _tiny_run(tmp_path)
    hidden = cfg.updated({"pantograph.static_force_N": 120.0, "pantograph.aerodynamic.c_N": 10.0})
    info, spread = _calibrate(tmp_path, [
        {"name": "F0", "path": "pantograph.static_force_N", "low": 100.0, "high": 160.0},
        {"name": "c", "path": "pantograph.aerodynamic.c_N", "low": -30.0, "high": 30.0}], ["F0", "c"],
        targets=_targets(hidden))
    for n, other in (("F0", "c"), ("c", "F0")):
        assert spread.loc[n, "trades_with"] == other, spread.loc[n].to_dict()
        assert spread.loc[n, "trade_correlation"] < -0.9
        assert spread.loc[n, "runs_share_of_range"] > 2 * spread.loc[n, "profile_share_of_range"]
        assert "trades off against" in spread.loc[n, "verdict"]
    assert info["best"]["F0"] + info["best"]["c"] == pytest.approx(130.0, abs=0.05 * 130.0)


@pytest.mark.slow
def test_a_weakly_determined_unknown_and_its_located_interval(tmp_path):
    """The contact wire's tension against statistics known to 15 %: the step's interval ends are where
    the worst residual reaches one uncertainty (checked by running the model there), and its
    verdict matches an independent scan of 37 points."""
    from pantocli.study.calibrate import verdict

    cfg = _tiny_run(tmp_path)
    hidden = cfg.updated({"catenary.contact_wire.tension_N": 20_000.0})
    targets = _targets(hidden, uncertainty_percent=15.0)
    lo, hi = 12_000.0, 30_000.0
    _, spread = _calibrate(tmp_path, [{"name": "T", "path": "catenary.contact_wire.tension_N", "low": lo,
                                          "high": hi}], ["T"], targets=targets)
    row = spread.loc["T"]
    sig = [max(0.15 * abs(t["value"]), 1.0) for t in targets]

    def worst(tensions):
        """The worst residual in uncertainties at each tension."""
        outs = [simulate(cfg.updated({"catenary.contact_wire.tension_N": float(T)})).speeds[0] for T in tensions]
        return np.array([max(abs(o.pantographs[0].statistics.as_dict()[t["statistic"]] - t["value"]) / s
                             for t, s in zip(targets, sig, strict=True)) for o in outs])

    ends = [e for e, is_range_end in ((row["consistent_low"], row["to_range_low"]),
                                      (row["consistent_high"], row["to_range_high"])) if not is_range_end]
    # located by bisection to 1/16 of the profile's step and interpolated: within 0.1 of the bound
    np.testing.assert_allclose(worst(ends), 1.0, atol=0.1)
    scan = np.linspace(lo, hi, 37)
    inside = scan[worst(scan) <= 1.0]
    share_scan = (inside.max() - inside.min()) / (hi - lo)
    # the scan's resolution is 1/36 of the range: its interval is short by up to a step at each end
    assert row["profile_share_of_range"] == pytest.approx(share_scan, abs=2 / 36)
    assert 0.2 < share_scan <= 0.5 and row["verdict"] == verdict(row["share_of_range"]) == "weakly determined"
    assert row["consistent_low"] <= 20_000.0 <= row["consistent_high"]


@pytest.mark.slow
def test_a_record_from_a_finer_model_is_within_the_interval(tmp_path):
    """The measured record made on a finer mesh and time step (0.25 m, 1 ms) than the fit (0.5 m,
    2 ms): the hidden tension lies inside the interval the step states."""
    cfg = _tiny_run(tmp_path)
    fine = cfg.updated({"run.element_length_m": 0.25, "run.time_step_s": 0.001,
                        "catenary.contact_wire.tension_N": 22_500.0})
    sp = simulate(fine).speeds[0]
    df = pd.DataFrame({"time_s": sp.result.t_s, "position_m": sp.result.position_m[:, 0],
                       "contact_force_N": sp.result.contact_force_N[:, 0]})
    with open(tmp_path / "line-test.csv", "w") as fh:
        fh.write("# speed_km_h: 250\n# sampling_Hz: 1000\n")
        df.to_csv(fh, index=False)
    info, spread = _calibrate(tmp_path, [{"name": "T", "path": "catenary.contact_wire.tension_N", "low": 16_000.0,
                                          "high": 26_000.0}], ["T"], measured={"file": "line-test.csv"})
    row = spread.loc["T"]
    assert row["consistent_low"] <= 22_500.0 <= row["consistent_high"], row.to_dict()
    assert info["best"]["T"] == pytest.approx(22_500.0, rel=0.05)
    assert info["worst_residual_in_uncertainties"] <= 1.0
