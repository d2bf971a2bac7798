"""A result folder is whole: the previous run's or this run's, never a mix, never half-written.

Real `panto simulate` processes: two into one folder at once, and runs killed (SIGKILL) at spread
moments, including while they write. After each, the folder is checked to be consistent: its
summary.json names exactly the time histories that are there, all of them readable.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest
from click.testing import CliRunner

from pantocli.cli import main
from pantocli.io.folders import locked
from tests.conftest import DATA, ROOT

ENV = {**os.environ, "PYTHONPATH": str(ROOT)}


def _panto(*args: str, env: dict[str, str] | None = None) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "pantocli.cli", *args], env={**ENV, **(env or {})}, cwd=ROOT,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)


def _state(folder: Path) -> tuple[float, ...] | None:
    """The speeds of the run that wrote the folder (None: no folder), checking it is whole."""
    if not folder.exists():
        return None
    summary = json.loads((folder / "summary.json").read_text())
    expected = {".pantocli", "summary.json"}
    for sp in summary["speeds"]:
        expected |= {sp["time_history_file"], sp["support_uplift_file"]}
        th = pd.read_csv(folder / sp["time_history_file"])
        assert len(th) == sp["n_steps"] + 1            # complete, not truncated
    assert {p.name for p in folder.iterdir()} == expected, "files of another run are mixed in"
    return tuple(sp["speed_km_h"] for sp in summary["speeds"])


def test_a_second_writer_is_refused_while_one_holds_the_folder(tmp_path):
    out = tmp_path / "out"
    with locked(out):
        res = CliRunner().invoke(main, ["simulate", str(DATA / "tiny.yaml"), "--out", str(out)])
    assert res.exit_code == 2
    assert "another panto run is writing this folder" in res.output
    assert not out.exists()


def test_a_finished_run_leaves_nothing_beside_its_folder(tmp_path):
    """No lock file (nor staging or old folder) is left beside --out after a run, and the lock is
    taken again by the next run."""
    out = tmp_path / "out"
    for _ in range(2):
        res = CliRunner().invoke(main, ["simulate", str(DATA / "tiny.yaml"), "--out", str(out), "--quiet"])
        assert res.exit_code == 0, res.output
        assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]
    (tmp_path / ".out.old-x1").mkdir()                # left by a run killed between its two renames
    res = CliRunner().invoke(main, ["simulate", str(DATA / "tiny.yaml"), "--out", str(out), "--quiet"])
    assert res.exit_code == 0 and sorted(p.name for p in tmp_path.iterdir()) == ["out"]


def test_two_runs_into_one_folder_leave_one_run_whole(tmp_path):
    out = tmp_path / "out"
    a = _panto("simulate", str(DATA / "tiny.yaml"), "--out", str(out), "--speed-km-h", "200", "--quiet")
    b = _panto("simulate", str(DATA / "tiny.yaml"), "--out", str(out), "--speed-km-h", "210",
               "--speed-km-h", "220", "--speed-km-h", "230", "--quiet")
    ra, rb = a.wait(timeout=120), b.wait(timeout=120)
    for proc, rc in ((a, ra), (b, rb)):
        err = proc.stderr.read()
        assert rc == 0 or (rc == 2 and "another panto run is writing this folder" in err), err
    assert _state(out) in {(200.0,), (210.0, 220.0, 230.0)}


@pytest.mark.slow
def test_a_killed_run_leaves_the_previous_folder_or_the_new_one(tmp_path):
    out = tmp_path / "out"
    first = _panto("simulate", str(DATA / "tiny.yaml"), "--out", str(out), "--speed-km-h", "200", "--quiet")
    assert first.wait(timeout=120) == 0
    assert _state(out) == (200.0,)
    speeds = ["--speed-km-h", "210", "--speed-km-h", "220", "--speed-km-h", "230", "--speed-km-h", "240"]
    for delay in (0.3, 0.45, 0.6, 0.7, 0.8, 0.9):   # the run takes about 1 s: startup, solve, write
        proc = _panto("simulate", str(DATA / "tiny.yaml"), "--out", str(out), "--quiet", *speeds)
        time.sleep(delay)
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=60)
        state = _state(out)
        assert state in {(200.0,), (210.0, 220.0, 230.0, 240.0)}
    # a staging folder left by a kill is removed by the next run into the folder
    last = _panto("simulate", str(DATA / "tiny.yaml"), "--out", str(out), "--speed-km-h", "200", "--quiet")
    assert last.wait(timeout=120) == 0
    assert _state(out) == (200.0,)
    assert not list(tmp_path.glob(".out.staging-*"))


@pytest.mark.slow
def test_a_kill_between_staging_and_swap_keeps_the_previous_folder(tmp_path):
    """Both outcomes, each asserted rather than hoped for: the run's test hook pauses with its
    staging folder whole and announced; a kill then leaves the previous folder as it was (the
    staging folder beside it, whole, removed by the next run); left alone it swaps in the new one."""
    out, flag = tmp_path / "out", tmp_path / "staged"
    assert _panto("simulate", str(DATA / "tiny.yaml"), "--out", str(out), "--speed-km-h", "200",
                  "--quiet").wait(120) == 0
    env = {"PANTOCLI_TEST_PAUSE_BEFORE_SWAP": str(flag)}
    proc = _panto("simulate", str(DATA / "tiny.yaml"), "--out", str(out), "--speed-km-h", "210", "--quiet", env=env)
    deadline = time.time() + 120
    while not flag.exists() and time.time() < deadline and proc.poll() is None:
        time.sleep(0.02)
    assert flag.exists(), "the run never reached its swap"
    stage = Path(flag.read_text())
    assert _state(stage) == (210.0,)                 # the staging folder is whole
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=60)
    assert _state(out) == (200.0,)                   # killed before the swap: the previous run, untouched
    flag.unlink()
    proc = _panto("simulate", str(DATA / "tiny.yaml"), "--out", str(out), "--speed-km-h", "220", "--quiet", env=env)
    assert proc.wait(timeout=120) == 0               # not killed: the pause ends, the swap happens
    assert _state(out) == (220.0,)
    assert not list(tmp_path.glob(".out.staging-*")) and not list(tmp_path.glob(".out.lock"))


def test_result_files_follow_the_umask(tmp_path):
    old = os.umask(0o022)
    try:
        out = tmp_path / "out"
        assert CliRunner().invoke(main, ["simulate", str(DATA / "tiny.yaml"), "--out", str(out), "--quiet"]).exit_code == 0
    finally:
        os.umask(old)
    assert (out / "summary.json").stat().st_mode & 0o777 == 0o644
    assert out.stat().st_mode & 0o777 == 0o755


def test_rerun_with_other_speeds_leaves_no_stale_files(tmp_path):
    out = tmp_path / "out"
    args = ["simulate", str(DATA / "tiny.yaml"), "--out", str(out), "--quiet"]
    assert CliRunner().invoke(main, [*args, "--speed-km-h", "200", "--speed-km-h", "220"]).exit_code == 0
    assert CliRunner().invoke(main, [*args, "--speed-km-h", "230"]).exit_code == 0
    assert _state(out) == (230.0,)


def test_summary_json_is_strict_json(tmp_path):
    out = tmp_path / "out"
    assert CliRunner().invoke(main, ["simulate", str(DATA / "tiny.yaml"), "--out", str(out), "--quiet"]).exit_code == 0
    json.loads((out / "summary.json").read_text(), parse_constant=lambda c: (_ for _ in ()).throw(ValueError(c)))
