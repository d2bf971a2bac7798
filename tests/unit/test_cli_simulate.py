"""`panto simulate` and `panto validate` through click's CliRunner on a tiny, fast config."""

from __future__ import annotations

import json

import pandas as pd
from click.testing import CliRunner

from pantocli.cli import main
from pantocli.io.results import TIME_HISTORY_COLUMNS
from pantocli.post.statistics import STATISTIC_NAMES


def test_simulate_writes_time_history_and_summary(tiny_path, tmp_path):
    res = CliRunner().invoke(main, ["simulate", str(tiny_path), "--out", str(tmp_path)])
    assert res.exit_code == 0, res.output
    assert "Fm [N]" in res.output and "EN 50119" in res.output
    th = pd.read_csv(tmp_path / "time_history.csv")
    assert tuple(th.columns) == TIME_HISTORY_COLUMNS
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert len(th) == summary["speeds"][0]["n_steps"] + 1
    assert th["time_s"].diff().dropna().round(12).eq(0.002).all()
    sp = summary["speeds"][0]
    assert sp["speed_km_h"] == 250.0
    stats = sp["pantographs"][0]["statistics"]
    assert set(stats) == set(STATISTIC_NAMES)
    assert abs(stats["mean_contact_force_N"] - 120.0) < 15.0
    assert set(sp["pantographs"][0]["checks"]) >= {"en50119_pass", "en50367_mean_below_upper_limit",
                                                   "speed_over_wave_speed", "wave_speed_warning"}
    assert summary["config"]["catenary"]["n_spans"] == 3
    assert summary["packages"]["numpy"] and summary["version"] and summary["wall_time_s"] > 0
    assert sp["wave_speed_m_s"] > 100
    # nothing half-written left behind
    assert not list(tmp_path.glob(".*.tmp"))


def test_simulate_with_a_moving_window(tiny_path, tmp_path):
    # eight spans of 60 m, windows of 60 m either side: the run says what it solved and records it
    res = CliRunner().invoke(main, ["simulate", str(tiny_path), "--set", "catenary.n_spans=8", "--set",
                                    "run.window_spans=[4,5]", "--set", "run.moving_window={behind_m: 60, ahead_m: 80}",
                                    "--out", str(tmp_path)])
    assert res.exit_code == 0, res.output
    assert "solving 60 m behind to 80 m ahead of the pantographs (moving window)" in res.output
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["config"]["run"]["moving_window"] == {"behind_m": 60.0, "ahead_m": 80.0, "edges": "absorbing"}
    # so short a window is exact only up to x = 129 m (the evaluation window is 180 - 300 m): said
    horizon = summary["speeds"][0]["moving_window_horizon_m"]
    assert 120.0 < horizon < 140.0
    assert f"past x = {horizon:.0f} m the moving window's ends can reach the pantographs" in res.output
    whole = CliRunner().invoke(main, ["simulate", str(tiny_path), "--set", "catenary.n_spans=8", "--set",
                                      "run.window_spans=[4,5]", "--out", str(tmp_path / "whole")])
    assert whole.exit_code == 0 and "moving window" not in whole.output
    whole_summary = json.loads((tmp_path / "whole" / "summary.json").read_text())
    assert whole_summary["config"]["run"]["moving_window"] is None
    assert whole_summary["speeds"][0]["moving_window_horizon_m"] is None and "past x" not in whole.output


def test_several_speeds_and_pantographs(tiny_path, tmp_path):
    res = CliRunner().invoke(main, ["simulate", str(tiny_path), "--speed-km-h", "200", "--speed-km-h", "250",
                                    "--set", "train.pantograph_offsets_m=[0, 30]", "--out", str(tmp_path)])
    assert res.exit_code == 0, res.output
    files = sorted(p.name for p in tmp_path.glob("time_history_*.csv"))
    assert files == ["time_history_200kmh.csv", "time_history_250kmh.csv"]
    th = pd.read_csv(tmp_path / "time_history_200kmh.csv")
    assert {"contact_force_N_p1", "contact_force_N_p2", "position_m_p2"} <= set(th.columns)
    # the CSV carries 9 significant digits: positions up to 180 m come back to 1e-6 m
    assert ((th["position_m_p1"] - th["position_m_p2"]) - 30.0).abs().max() < 1e-6
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert [s["speed_km_h"] for s in summary["speeds"]] == [200.0, 250.0]
    assert [len(s["pantographs"]) for s in summary["speeds"]] == [2, 2]


def test_reference_solver_option(tiny_path, tmp_path):
    res = CliRunner().invoke(main, ["simulate", str(tiny_path), "--solver", "reference", "--quiet",
                                    "--set", "catenary.n_spans=2", "--set", "run.window_spans=[1,2]",
                                    "--out", str(tmp_path)])
    assert res.exit_code == 0, res.output
    assert res.output == ""
    assert json.loads((tmp_path / "summary.json").read_text())["solver"] == "reference"


def test_validate_fails_with_exit_1_when_a_range_is_missed(tmp_path):
    """A deliberately wrong model (half the static force) must not be accepted."""
    res = CliRunner().invoke(main, ["validate", "en50318", "--set", "pantograph.static_force_N=60",
                                    "--set", "run.element_length_m=1.0", "--set", "run.time_step_s=0.002"])
    assert res.exit_code == 1, res.output
    assert "FAIL" in res.output and "NOT accepted" in res.output


def test_validate_accepts_the_reference_case(tmp_path):
    res = CliRunner().invoke(main, ["validate", "en50318", "--out", str(tmp_path)])
    assert res.exit_code == 0, res.output
    assert "16 of 16 inside their ranges: accepted" in res.output
    assert res.output.count(" pass") == 16
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert [s["speed_km_h"] for s in summary["speeds"]] == [250.0, 300.0]
