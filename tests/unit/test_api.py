"""The public Python API: the objects the command line uses, nothing else public, no file written
by simulate."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys

import pandas as pd
import pytest
from click.testing import CliRunner

import pantocli
from pantocli.cli import main
from pantocli.errors import ConfigError
from tests.conftest import DATA


def test_the_public_names():
    assert sorted(pantocli.__all__) == ["Simulation", "StepResult", "__version__", "load_config", "run_study",
                                        "simulate"]
    assert dir(pantocli) == sorted(pantocli.__all__)
    with pytest.raises(AttributeError):
        pantocli.build_system     # noqa: B018 -- internals are not reachable from the package


def test_load_config_with_overrides_and_a_bad_one():
    cfg = pantocli.load_config(DATA / "tiny.yaml", {"pantograph.static_force_N": 100.0})
    assert cfg.pantograph.static_force_N == 100.0
    with pytest.raises(ConfigError, match=r"pantograph\.static_force_N"):
        pantocli.load_config(DATA / "tiny.yaml", {"pantograph.static_force_N": -5.0})


def test_simulate_gives_what_the_command_writes(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    run = pantocli.simulate(DATA / "tiny.yaml", speeds_km_h=[200.0, 250.0])
    assert list(tmp_path.iterdir()) == []                       # simulate wrote nothing
    st = run.statistics
    assert list(st["speed_km_h"]) == [200.0, 250.0] and list(st["pantograph"]) == [1, 1]
    res = CliRunner().invoke(main, ["simulate", str(DATA / "tiny.yaml"), "--speed-km-h", "200", "--speed-km-h", "250",
                                    "--quiet", "--out", str(tmp_path / "cli")])
    assert res.exit_code == 0, res.output
    summary = json.loads((tmp_path / "cli" / "summary.json").read_text())
    for k, sp in enumerate(summary["speeds"]):
        for name, value in sp["pantographs"][0]["statistics"].items():
            assert st.loc[k, name] == pytest.approx(value, rel=1e-12), name
    th = run.time_history(250.0)
    cli = pd.read_csv(tmp_path / "cli" / "time_history_250kmh.csv")
    assert list(th.columns) == list(cli.columns)
    pd.testing.assert_frame_equal(th, cli, rtol=1e-8, check_dtype=False)
    assert set(run.checks.columns) >= {"en50119_pass", "en50367_mean_below_upper_limit"}
    with pytest.raises(ConfigError, match="was not simulated"):
        run.time_history(300.0)
    files = run.write(tmp_path / "written")
    assert {f.name for f in files} >= {"summary.json", "time_history_250kmh.csv"}
    assert all(f.is_file() for f in files)
    assert run.window_horizon_m(250.0) is None                  # the whole line: no horizon
    assert summary["speeds"][1]["moving_window_horizon_m"] is None


def test_a_windowed_simulation_gives_its_horizon():
    run = pantocli.simulate(pantocli.load_config(DATA / "tiny.yaml", {
        "catenary.n_spans": 8, "run.window_spans": [4, 5], "run.moving_window": {"behind_m": 60.0, "ahead_m": 80.0}}))
    # the fastest wave of the EN 50318 line and 250 km/h: the front end answers first (README, "Long lines")
    assert 120.0 < run.window_horizon_m() < 140.0


def test_run_study_returns_each_step_with_its_tables(tmp_path):
    shutil.copy(DATA / "tiny.yaml", tmp_path / "tiny.yaml")
    shutil.copy(DATA / "tiny-study.yaml", tmp_path / "study.yaml")
    out = pantocli.run_study(tmp_path / "study.yaml", steps=["screening"], jobs=1, out=tmp_path / "out")
    assert list(out) == ["screening"]
    step = out["screening"]
    assert step.type == "plackett-burman" and step.folder == tmp_path / "out" / "screening"
    pd.testing.assert_frame_equal(step.tables["effects"], pd.read_csv(step.folder / "effects.csv"))
    assert len(step.tables["runs"]) == 4 and (step.tables["runs"]["status"] == "ok").all()   # 3 factors: 4 runs
    with pytest.raises(ConfigError, match="unknown step 'nope'"):
        pantocli.run_study(tmp_path / "study.yaml", steps=["nope"], out=tmp_path / "out2")


def test_a_study_without_plots_never_loads_matplotlib(tmp_path):
    """matplotlib (some 0.3 s to import) loads only where figures are drawn: not for a study run
    from the API, nor for ``panto study --no-report``; with the report it does (in the study's own
    process, before any plotting child is forked). Seen in the import log of each process."""
    shutil.copy(DATA / "tiny.yaml", tmp_path / "tiny.yaml")
    shutil.copy(DATA / "tiny-study.yaml", tmp_path / "study.yaml")
    study = str(tmp_path / "study.yaml")
    api = ["-c", f"import pantocli; pantocli.run_study({study!r}, steps=['screening'], jobs=1, out={str(tmp_path / 'a')!r})"]
    cli = ["-m", "pantocli.cli", "study", study, "--steps", "screening", "--jobs", "1", "--quiet", "--out"]
    loaded = {}
    for name, args in [("api", api), ("no report", [*cli, str(tmp_path / "b"), "--no-report"]),
                       ("report", [*cli, str(tmp_path / "c")])]:
        res = subprocess.run([sys.executable, "-X", "importtime", *args], capture_output=True, text=True, cwd=tmp_path,
                             timeout=300)
        assert res.returncode == 0, res.stderr[-2000:]
        loaded[name] = any(line.split("|")[-1].strip() == "matplotlib" for line in res.stderr.splitlines())
    assert loaded == {"api": False, "no report": False, "report": True}
    assert (tmp_path / "c" / "report.html").is_file() and not (tmp_path / "b" / "report.html").exists()
