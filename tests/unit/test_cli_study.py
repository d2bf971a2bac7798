"""Every study command through click's CliRunner on a tiny, fast config; bad study files; resume;
the Dask backend on a local cluster."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest
import yaml
from click.testing import CliRunner

from pantocli.cli import main
from pantocli.study.load import load_study
from tests.conftest import DATA, ROOT

STUDIES = ROOT / "studies"


@pytest.fixture
def tiny_study(tmp_path) -> Path:
    shutil.copy(DATA / "tiny.yaml", tmp_path / "tiny.yaml")
    shutil.copy(DATA / "tiny-study.yaml", tmp_path / "tiny-study.yaml")
    return tmp_path / "tiny-study.yaml"


@pytest.mark.parametrize("path", [*sorted(STUDIES.glob("*.yaml")), DATA / "tiny-study.yaml"], ids=lambda p: p.name)
def test_every_study_file_loads(path):
    study = load_study(path)
    assert study.config.steps
    for name, (lo, _base, hi) in study.levels.items():
        assert lo < hi, name


def test_study_end_to_end(tiny_study, tmp_path):
    out = tmp_path / "out"
    res = CliRunner().invoke(main, ["study", str(tiny_study), "--out", str(out), "--jobs", "2"])
    assert res.exit_code == 0, res.output
    for f in ["screening/design.csv", "screening/runs.csv", "screening/effects.csv", "ccd/design.json",
              "fit/rsm.json", "fit/anova.csv", "fit/coefficients.csv", "de/optimum.json", "de/history.csv",
              "de/verification.csv", "sweep/sweep.csv", "sweep/sweep.json"]:
        assert (out / f).is_file(), f
    for step in ["screening", "ccd", "fit", "de", "sweep"]:
        m = json.loads((out / step / "manifest.json").read_text())
        assert m["study_sha256"] and m["ended"] and m["packages"]["numpy"] and m["seed"] == 7
    runs = pd.read_csv(out / "screening" / "runs.csv")
    assert len(runs) == 4 and (runs["status"] == "ok").all()
    assert {"M1", "K1", "C2", "Fm", "sigma", "input_hash", "std_contact_force_N@250kmh"} <= set(runs.columns)
    eff = pd.read_csv(out / "screening" / "effects.csv")
    assert sorted(eff[eff["response"] == "sigma"]["rank"]) == [0, 1, 2, 3]
    design = json.loads((out / "ccd" / "design.json").read_text())
    assert design["alpha"] == 1.0 and design["n_runs"] == 9
    opt = json.loads((out / "de" / "optimum.json").read_text())
    assert set(opt) >= {"x", "f", "nfev", "generations", "success", "message"}
    lo, hi = 7.2 * 0.9, 7.2 * 1.1
    assert lo - 1e-9 <= opt["x"]["M1"] <= hi + 1e-9
    ver = pd.read_csv(out / "de" / "verification.csv")
    # the surface's prediction at the optimum is checked by an FE run
    assert abs(ver.loc[0, "optimum_predicted"] - ver.loc[0, "optimum_simulated"]) < 0.5
    sweep = json.loads((out / "sweep" / "sweep.json").read_text())
    assert set(sweep["highest_admissible_speed_km_h"]) == {"original", "optimum"}
    assert "highest admissible speed" in res.output and "main effects on sigma" in res.output


def test_single_commands_and_fit_rsm(tiny_study, tmp_path):
    out = tmp_path / "o"
    r = CliRunner()
    res = r.invoke(main, ["plackett-burman", str(tiny_study), "--out", str(out), "--jobs", "1"])
    assert res.exit_code == 0, res.output
    assert "rank" in res.output
    res = r.invoke(main, ["ccd", str(tiny_study), "--out", str(out), "--jobs", "2", "--quiet"])
    assert res.exit_code == 0 and res.output == ""
    res = r.invoke(main, ["fit-rsm", str(out / "ccd" / "runs.csv"), "--response", "sigma", "--out", str(out / "f")])
    assert res.exit_code == 0, res.output
    assert "R^2" in res.output and (out / "f" / "rsm.json").is_file()
    anova = pd.read_csv(out / "f" / "anova.csv")
    assert list(anova["source"]) == ["regression", "residual", "total"]
    res = r.invoke(main, ["optimise-de", str(tiny_study), "--out", str(out), "--rsm", str(out / "f" / "rsm.json")])
    assert res.exit_code == 0, res.output
    assert (out / "de" / "optimum.json").is_file()
    # too few runs for the model: a Plackett-Burman table cannot carry a quadratic
    res = r.invoke(main, ["fit-rsm", str(out / "screening" / "runs.csv"), "--response", "sigma"])
    assert res.exit_code == 2
    assert "too few" in res.output or "cannot separate" in res.output


def _bad(tmp_path, tiny_study, edit) -> Path:
    data = yaml.safe_load(tiny_study.read_text())
    edit(data)
    p = tmp_path / "bad.yaml"
    p.write_text(yaml.safe_dump(data))
    return p


BAD = {
    "unknown_factor_path": (lambda d: d["factors"][0].__setitem__("path", "pantograph.mass_kg[0]"),
                            "factors[0].path: 'pantograph.mass_kg[0]' is not a field of the base config"),
    "low_not_below_high": (lambda d: d["factors"][2].update({"low": 120.0, "high": 80.0}),
                           "low (120) must be below high (80); did you swap them?"),
    "unknown_response": (lambda d: d["steps"][3].__setitem__("response", "sigmaa"),
                         "unknown response 'sigmaa'"),
    "unknown_statistic": (lambda d: d["responses"][0].__setitem__("statistic", "mean_force_N"),
                          "responses[0].statistic"),
    "too_few_runs": (lambda d: d["steps"][2].__setitem__("design", "screening"), "needs at least"),
}


@pytest.mark.parametrize("case", list(BAD))
def test_bad_study_files_exit_2(tmp_path, tiny_study, case):
    edit, expected = BAD[case]
    path = _bad(tmp_path, tiny_study, edit)
    res = CliRunner().invoke(main, ["study", str(path), "--out", str(tmp_path / "o"), "--jobs", "1", "--quiet"])
    assert res.exit_code == 2, res.output
    errors = [ln for ln in res.output.splitlines() if ln.startswith("error:")]
    assert len(errors) == 1 and expected in errors[0], res.output
    assert "Traceback" not in res.output


def test_invalid_design_points_are_refused_before_any_run(tiny_study, tmp_path):
    data = yaml.safe_load(tiny_study.read_text())
    data["factors"][2].update({"low": -50.0, "high": 110.0})   # a negative damper is not a valid model
    data["steps"] = [{"type": "ccd", "name": "ccd", "factors": ["M1", "C2"]}]
    p = tmp_path / "fail.yaml"
    p.write_text(yaml.safe_dump(data))
    res = CliRunner().invoke(main, ["study", str(p), "--out", str(tmp_path / "o"), "--jobs", "1"])
    assert res.exit_code == 2 and "factors[2].low" in res.output       # caught before any run
    data["factors"][2].update({"low": 0.0, "high": 110.0})             # valid levels, but the star point at -alpha is not
    p.write_text(yaml.safe_dump(data))
    res = CliRunner().invoke(main, ["study", str(p), "--out", str(tmp_path / "o"), "--jobs", "1"])
    assert res.exit_code == 2, res.output
    assert "steps[0] (ccd): 1 of 9 design points are not valid models; run 7" in res.output
    assert "dampings_Ns_m" in res.output and not (tmp_path / "o").exists()


def test_failed_run_is_a_row_and_exit_1(tiny_study, tmp_path):
    """A design point that passes every check up front but whose model cannot be built (the star
    point of a pre-sag factor puts droppers in compression) is a failed row; the study goes on."""
    data = yaml.safe_load(tiny_study.read_text())
    data["factors"][2] = {"name": "S", "path": "catenary.presag_m", "low": 0.10, "high": 0.25}
    data["steps"] = [{"type": "ccd", "name": "ccd", "factors": ["M1", "S"]}]
    p = tmp_path / "fail.yaml"
    p.write_text(yaml.safe_dump(data))
    res = CliRunner().invoke(main, ["study", str(p), "--out", str(tmp_path / "o"), "--jobs", "1"])
    assert res.exit_code == 1, res.output
    runs = pd.read_csv(tmp_path / "o" / "ccd" / "runs.csv")
    failed = runs[runs["status"] == "failed"]
    assert len(failed) == 1 and "in compression" in failed["message"].iloc[0]
    assert (runs["status"] == "ok").sum() == len(runs) - 1
    res = CliRunner().invoke(main, ["study", str(p), "--out", str(tmp_path / "o"), "--jobs", "1", "--resume",
                                    "--allow-failures"])
    assert res.exit_code == 0, res.output


def _strip(df: pd.DataFrame) -> pd.DataFrame:
    return df.drop(columns=["wall_time_s"]).reset_index(drop=True)


@pytest.mark.slow
def test_killed_study_resumes_without_rerunning(tiny_study, tmp_path):
    """Kill a study part-way (SIGKILL), resume it: finished runs are not rerun (their rows, wall time
    included, are unchanged) and the table equals an uninterrupted run's. Batches of 3 (the rows of
    a batch are recorded as it ends; by default the 9 runs on one job would be one batch of 9)."""
    data = yaml.safe_load(tiny_study.read_text())
    data["steps"] = [{"type": "ccd", "name": "ccd", "factors": ["M1", "K1"]}]
    p = tmp_path / "resume.yaml"
    p.write_text(yaml.safe_dump(data))
    out = tmp_path / "killed"
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.Popen([sys.executable, "-m", "pantocli.cli", "study", str(p), "--out", str(out), "--jobs", "1",
                             "--batch", "3", "--quiet"], env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    runs_csv = out / "ccd" / "runs.csv"
    deadline = time.time() + 120
    n_before = 0
    while time.time() < deadline:
        if runs_csv.is_file():
            try:
                n_before = len(pd.read_csv(runs_csv))
            except (pd.errors.EmptyDataError, pd.errors.ParserError):
                n_before = 0
            if n_before >= 3:
                break
        if proc.poll() is not None:
            break
        time.sleep(0.05)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    before = pd.read_csv(runs_csv)
    assert 3 <= len(before) < 9, "the kill must land part-way"
    res = CliRunner().invoke(main, ["study", str(p), "--out", str(out), "--jobs", "1", "--batch", "3", "--resume"])
    assert res.exit_code == 0, res.output
    assert f"{len(before)} of 9 runs already recorded" in res.output
    after = pd.read_csv(runs_csv)
    assert len(after) == 9
    kept = after.set_index("run_id").loc[before["run_id"]]
    assert (kept["wall_time_s"].to_numpy() == before["wall_time_s"].to_numpy()).all()   # not rerun
    res = CliRunner().invoke(main, ["study", str(p), "--out", str(tmp_path / "clean"), "--jobs", "1", "--batch", "3",
                                    "--quiet"])
    clean = pd.read_csv(tmp_path / "clean" / "ccd" / "runs.csv")
    pd.testing.assert_frame_equal(_strip(after), _strip(clean))


def test_dask_backend_on_local_cluster(tiny_study, tmp_path):
    distributed = pytest.importorskip("distributed", reason="the dask extra is not installed")
    data = yaml.safe_load(tiny_study.read_text())
    data["steps"] = [{"type": "plackett-burman", "name": "screening"}]
    p = tmp_path / "dask.yaml"
    p.write_text(yaml.safe_dump(data))
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cl:
        res = CliRunner().invoke(main, ["study", str(p), "--out", str(tmp_path / "d"), "--backend", "dask",
                                        "--scheduler", cl.scheduler_address, "--quiet"])
    assert res.exit_code == 0, res.output
    dask_runs = pd.read_csv(tmp_path / "d" / "screening" / "runs.csv")
    res = CliRunner().invoke(main, ["study", str(p), "--out", str(tmp_path / "l"), "--jobs", "1", "--quiet"])
    local_runs = pd.read_csv(tmp_path / "l" / "screening" / "runs.csv")
    pd.testing.assert_frame_equal(_strip(dask_runs), _strip(local_runs))


def test_de_on_the_simulator_same_seed_serial_or_parallel(tiny_study, tmp_path):
    """optimise-de straight on the FE model: each generation's runs go through the runner and are
    recorded in runs.csv; with the same seed, --jobs 1 and --jobs 2 give the same optimum."""
    data = yaml.safe_load(tiny_study.read_text())
    data["steps"] = [{"type": "optimise-de", "name": "de", "objective": "simulator", "factors": ["C2"],
                      "response": "sigma", "popsize": 5, "maxiter": 2, "tol": 0.0}]
    p = tmp_path / "desim.yaml"
    p.write_text(yaml.safe_dump(data))
    opts = {}
    for jobs in ("1", "2"):
        res = CliRunner().invoke(main, ["optimise-de", str(p), "--out", str(tmp_path / jobs), "--jobs", jobs, "--quiet"])
        assert res.exit_code == 0, res.output
        opts[jobs] = json.loads((tmp_path / jobs / "de" / "optimum.json").read_text())
        runs = pd.read_csv(tmp_path / jobs / "de" / "runs.csv")
        trials = runs[runs["run_id"].str.startswith("de-")]
        assert len(trials) == opts[jobs]["nfev"] and (runs["status"] == "ok").all()
        # the original design is simulated beside the optimum (verification.csv)
        assert list(runs["run_id"]).count("original") == 1 and opts[jobs]["fe_runs"] == len(runs)
        ver = {v["response"]: v for v in opts[jobs]["verification"]}
        assert ver["sigma"]["optimum_simulated"] == pytest.approx(opts[jobs]["f"])
        assert 70.0 <= opts[jobs]["x"]["C2"] <= 110.0
        assert trials["sigma"].min() == pytest.approx(opts[jobs]["f"])
    assert opts["1"]["x"] == opts["2"]["x"] and opts["1"]["f"] == opts["2"]["f"]


def test_de_on_the_simulator_resumes(tiny_study, tmp_path):
    """A resumed simulator DE reuses every recorded run (same seed, same trial vectors)."""
    data = yaml.safe_load(tiny_study.read_text())
    data["steps"] = [{"type": "optimise-de", "name": "de", "objective": "simulator", "factors": ["C2"],
                      "response": "sigma", "popsize": 5, "maxiter": 2, "tol": 0.0}]
    p = tmp_path / "desim.yaml"
    p.write_text(yaml.safe_dump(data))
    args = ["optimise-de", str(p), "--out", str(tmp_path / "o"), "--jobs", "1", "--quiet"]
    assert CliRunner().invoke(main, args).exit_code == 0
    first = pd.read_csv(tmp_path / "o" / "de" / "runs.csv")
    opt1 = json.loads((tmp_path / "o" / "de" / "optimum.json").read_text())
    assert CliRunner().invoke(main, [*args, "--resume"]).exit_code == 0
    again = pd.read_csv(tmp_path / "o" / "de" / "runs.csv")
    assert (again["wall_time_s"].to_numpy() == first["wall_time_s"].to_numpy()).all()   # nothing rerun
    assert json.loads((tmp_path / "o" / "de" / "optimum.json").read_text())["x"] == opt1["x"]


def test_study_check_en50119_lists_failing_speeds(tiny_study, tmp_path):
    data = yaml.safe_load(tiny_study.read_text())
    data["steps"] = [{"type": "sweep", "name": "sweep", "speeds_km_h": [200, 400],
                      "variants": [{"name": "original"}, {"name": "pushy", "set": {"pantograph.static_force_N": 400.0}}]}]
    p = tmp_path / "check.yaml"
    p.write_text(yaml.safe_dump(data))
    res = CliRunner().invoke(main, ["study", str(p), "--out", str(tmp_path / "o"), "--jobs", "1", "--quiet",
                                    "--no-report", "--check", "en50119"])
    sweep = pd.read_csv(tmp_path / "o" / "sweep" / "sweep.csv")
    bad = sweep[~sweep["en50119_pass"]]
    assert len(bad) > 0 and res.exit_code == 1
    for _, r in bad.iterrows():
        assert f"{r['variant']} {r['speed_km_h']:g} km/h" in res.output
    # a study without a sweep step cannot be checked: refused up front
    data["steps"] = [{"type": "plackett-burman", "name": "screening"}]
    p.write_text(yaml.safe_dump(data))
    res = CliRunner().invoke(main, ["study", str(p), "--out", str(tmp_path / "o2"), "--check", "en50119"])
    assert res.exit_code == 2 and "runs no sweep step" in res.output


def _failing_runs(monkeypatch, fails):
    """Make the in-process runner (--jobs 1) fail the runs ``fails(run_id)`` picks, as a diverged run would."""
    import pantocli.study.runner as runner

    real = runner.execute_many

    def patched(specs, max_batch=None, parent_pid=None):
        rows = real(specs, max_batch, parent_pid)
        for r in rows:
            if fails(r["run_id"]):
                for k in list(r):
                    if "@" in k:
                        r[k] = float("nan")
                r["status"], r["message"] = "failed", "FloatingPointError: the run diverged (test)"
        return rows

    monkeypatch.setattr(runner, "execute_many", patched)


def test_failed_trials_of_de_on_the_simulator_count(tiny_study, tmp_path, monkeypatch):
    """A failed trial is inf to DE and a failed run of the study: exit 1 unless --allow-failures;
    if every trial fails there is no optimum (exit 1, no optimum.json). Before, both exited 0."""
    data = yaml.safe_load(tiny_study.read_text())
    data["steps"] = [{"type": "optimise-de", "name": "de", "objective": "simulator", "factors": ["C2"],
                      "response": "sigma", "popsize": 5, "maxiter": 1, "tol": 0.0}]
    p = tmp_path / "desim.yaml"
    p.write_text(yaml.safe_dump(data))
    _failing_runs(monkeypatch, lambda rid: rid in ("de-00002", "de-00003"))
    res = CliRunner().invoke(main, ["optimise-de", str(p), "--out", str(tmp_path / "a"), "--jobs", "1", "--quiet"])
    assert res.exit_code == 1 and "2 run(s) failed" in res.output, res.output
    res = CliRunner().invoke(main, ["optimise-de", str(p), "--out", str(tmp_path / "b"), "--jobs", "1", "--quiet",
                                    "--allow-failures"])
    assert res.exit_code == 0, res.output
    _failing_runs(monkeypatch, lambda rid: rid.startswith("de-"))
    res = CliRunner().invoke(main, ["optimise-de", str(p), "--out", str(tmp_path / "c"), "--jobs", "1", "--quiet",
                                    "--allow-failures"])
    assert res.exit_code == 1 and "every trial run failed" in res.output, res.output
    assert not (tmp_path / "c" / "de" / "optimum.json").exists()


def test_a_windowed_study_warns_past_the_horizon(tiny_study, tmp_path):
    # the tiny line at 8 spans, a short window (60 m behind, 80 m ahead): exact only up to x = 134 m
    # at 250 km/h, and the base config's evaluation window ends at 300 m
    cfg = yaml.safe_load((tmp_path / "tiny.yaml").read_text())
    cfg["catenary"]["n_spans"] = 8
    cfg["run"].update({"window_spans": [4, 5], "moving_window": {"behind_m": 60.0, "ahead_m": 80.0}})
    (tmp_path / "tiny.yaml").write_text(yaml.safe_dump(cfg))
    res = CliRunner().invoke(main, ["plackett-burman", str(tiny_study), "--out", str(tmp_path / "o"), "--jobs", "1"])
    assert res.exit_code == 0, res.output
    assert "250 km/h: the moving window's ends can reach the pantographs before the evaluation ends (300 m)" \
        in res.output


def test_the_console_script_exits_at_once_with_the_commands_status_and_cleans_up(tiny_study, tmp_path):
    """``panto`` ends a finished command without the interpreter's teardown (cli._quick_exit): the
    status is the command's, its output is complete, and the worker pool's clean-up has run (a
    pool left to the resource tracker warns of leaked folders or semaphores on stderr)."""
    panto = Path(sys.executable).with_name("panto")
    if not panto.is_file():
        pytest.skip("the console script is not installed beside this interpreter")
    out = tmp_path / "out"
    res = subprocess.run([str(panto), "study", str(tiny_study), "--steps", "screening", "--out", str(out), "--jobs", "2"],
                         capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr
    assert "study tiny-study: 1 step(s)" in res.stdout
    assert (out / "screening" / "effects.csv").is_file()
    assert "leaked" not in res.stderr and "Traceback" not in res.stderr, res.stderr
    bad = subprocess.run([str(panto), "simulate", str(tmp_path / "none.yaml")], capture_output=True, text=True, timeout=60)
    assert bad.returncode == 2
    assert "no such run file" in bad.stderr


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_a_study_a_signal_ends_exits_with_the_shells_status_for_it(sig, tmp_path):
    """SIGTERM (a CI job cancelled) and Ctrl-C end a study with 128 + the signal, as a shell
    reports a process the signal killed, not with a failure's 1 (click's "Aborted!"): a script
    or a CI system can tell a cancelled study from a failed one. The workers are stopped."""
    panto = Path(sys.executable).with_name("panto")
    if not panto.is_file():
        pytest.skip("the console script is not installed beside this interpreter")
    # Ctrl-C's default handling restored for the study: a shell starts a background job (a test run
    # as `cmd &`, or under nohup) with SIGINT ignored, and an inherited ignored SIGINT stays ignored
    proc = subprocess.Popen([str(panto), "study", "paper", "--out", str(tmp_path / "out"), "--jobs", "2"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    for line in proc.stderr:          # the first step has begun: its runs are under way
        if line.startswith("step screening"):
            break
    proc.send_signal(sig)
    err = proc.stderr.read()
    assert proc.wait(timeout=60) == 128 + sig, err
    assert "Aborted!" in err and "Traceback" not in err and "leaked" not in err, err
