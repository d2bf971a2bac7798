"""Studies on a real Dask cluster: a ``dask scheduler`` and a ``dask worker --nworkers 2`` started as
separate processes (as on a cluster, where a worker's parent is its nanny, never the study), the
study itself a third process. The runs must equal the local ones; a worker killed mid-study must
not hang or change the result; a batch that keeps killing its workers comes back as failed rows; a
lost scheduler ends the study with an error within a minute."""

from __future__ import annotations

import contextlib
import json
import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pandas as pd
import pytest
import yaml

from tests.conftest import DATA, ROOT

distributed = pytest.importorskip("distributed", reason="the dask extra is not installed")

ENV = {**os.environ, "PYTHONPATH": str(ROOT)}


@contextlib.contextmanager
def cluster(tmp_path: Path, env: dict[str, str] | None = None) -> Iterator[tuple[str, subprocess.Popen, subprocess.Popen]]:
    """A scheduler and two worker processes on the loopback, each its own OS process."""
    env = {**ENV, **(env or {})}
    sched_file = tmp_path / "scheduler.json"
    sched = subprocess.Popen([sys.executable, "-m", "dask", "scheduler", "--host", "127.0.0.1", "--port", "0",
                              "--no-dashboard", "--scheduler-file", str(sched_file)], env=env, cwd=tmp_path,
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    worker = None
    try:
        deadline = time.time() + 60
        while not sched_file.is_file() and time.time() < deadline:
            time.sleep(0.1)
        address = json.loads(sched_file.read_text())["address"]
        worker = subprocess.Popen([sys.executable, "-m", "dask", "worker", address, "--nworkers", "2", "--nthreads", "1",
                                   "--host", "127.0.0.1", "--no-dashboard"], env=env, cwd=tmp_path,
                                  stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
        with distributed.Client(address, timeout="30s") as client:
            client.wait_for_workers(2, timeout=60)
        yield address, sched, worker
    finally:
        for p in (worker, sched):
            if p is not None and p.poll() is None:
                with contextlib.suppress(ProcessLookupError):
                    os.killpg(p.pid, signal.SIGKILL)
                p.wait()


def worker_pids(address: str) -> list[int]:
    with distributed.Client(address, timeout="30s") as client:
        return sorted(client.run(os.getpid).values())


def _study(tmp_path: Path) -> Path:
    """A CCD of 15 runs on a finer tiny line (each run about a second), one run per task."""
    run = yaml.safe_load((DATA / "tiny.yaml").read_text())
    run["catenary"]["n_spans"] = 5
    run["run"]["element_length_m"] = 0.5
    run["run"]["time_step_s"] = 0.001
    run["run"]["window_spans"] = [2, 4]
    (tmp_path / "line.yaml").write_text(yaml.safe_dump(run))
    study = yaml.safe_load((DATA / "tiny-study.yaml").read_text())
    study["base_config"] = "line.yaml"
    study["steps"] = [{"type": "ccd", "name": "ccd", "factors": ["M1", "K1", "C2"]}]
    p = tmp_path / "study.yaml"
    p.write_text(yaml.safe_dump(study))
    return p


def _panto(*args: str) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "pantocli.cli", *args], env=ENV, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)


def _wait_rows(runs_csv: Path, n: int, proc: subprocess.Popen, timeout_s: float = 180) -> int:
    deadline = time.time() + timeout_s
    while time.time() < deadline and proc.poll() is None:
        if runs_csv.is_file():
            try:
                got = len(pd.read_csv(runs_csv))
            except (pd.errors.EmptyDataError, pd.errors.ParserError):
                got = 0
            if got >= n:
                return got
        time.sleep(0.05)
    return 0


def _strip(df: pd.DataFrame) -> pd.DataFrame:
    return df.drop(columns=["wall_time_s"]).sort_values("run_id").reset_index(drop=True)


@pytest.fixture(scope="module")
def local_runs(tmp_path_factory) -> pd.DataFrame:
    tmp = tmp_path_factory.mktemp("local")
    p = _study(tmp)
    res = subprocess.run([sys.executable, "-m", "pantocli.cli", "study", str(p), "--out", str(tmp / "out"), "--jobs", "2",
                          "--quiet"], env=ENV, capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stdout + res.stderr
    return pd.read_csv(tmp / "out" / "ccd" / "runs.csv")


@pytest.mark.slow
def test_study_survives_a_worker_killed_mid_study(tmp_path, local_runs):
    """The nanny restarts the killed worker and the scheduler moves its batch: the study finishes
    with every run equal to the local runs'. (Before the fix every worker exited a second into its
    first batch, because its parent is the nanny, and the study never finished.)"""
    p = _study(tmp_path)
    with cluster(tmp_path) as (address, _, _):
        before = worker_pids(address)
        proc = _panto("study", str(p), "--out", str(tmp_path / "d"), "--backend", "dask", "--scheduler", address,
                      "--batch", "1", "--quiet")
        got = _wait_rows(tmp_path / "d" / "ccd" / "runs.csv", 2, proc)
        assert 2 <= got < 15, "the kill must land mid-study"
        os.kill(before[0], signal.SIGKILL)
        out, _ = proc.communicate(timeout=300)
        assert proc.returncode == 0, out
        after = worker_pids(address)
    assert before[0] not in after and len(after) == 2, "the killed worker was replaced by its nanny"
    dask_runs = pd.read_csv(tmp_path / "d" / "ccd" / "runs.csv")
    assert (dask_runs["status"] == "ok").all()
    pd.testing.assert_frame_equal(_strip(dask_runs), _strip(local_runs))


@pytest.mark.slow
def test_batch_that_kills_its_workers_is_failed_rows_not_a_hang(tmp_path, local_runs):
    """With the scheduler allowed no worker deaths per task, killing a worker mid-batch fails the
    batches it held (KilledWorker): they come back as failed rows naming the reason, the other
    runs finish and equal the local ones, and the study exits 1 (failed runs) instead of waiting."""
    p = _study(tmp_path)
    with cluster(tmp_path, env={"DASK_DISTRIBUTED__SCHEDULER__ALLOWED_FAILURES": "0"}) as (address, _, _):
        proc = _panto("study", str(p), "--out", str(tmp_path / "d"), "--backend", "dask", "--scheduler", address,
                      "--batch", "1", "--quiet")
        got = _wait_rows(tmp_path / "d" / "ccd" / "runs.csv", 2, proc)
        assert 2 <= got < 15, "the kill must land mid-study"
        os.kill(worker_pids(address)[0], signal.SIGKILL)
        out, _ = proc.communicate(timeout=300)
    assert proc.returncode == 1, out
    runs = pd.read_csv(tmp_path / "d" / "ccd" / "runs.csv")
    assert len(runs) == 15
    failed = runs[runs["status"] == "failed"]
    assert len(failed) >= 1
    assert failed["message"].str.contains("Dask workers running this run died").all()
    ok = _strip(runs[runs["status"] == "ok"]).set_index("run_id").drop(columns="message")
    ref = _strip(local_runs).set_index("run_id").loc[ok.index].drop(columns="message")
    # the failed rows came first (columns in another order) and hold NaN statistics (integer columns read as float)
    pd.testing.assert_frame_equal(ok[ref.columns], ref, check_dtype=False)


@pytest.mark.slow
def test_lost_scheduler_ends_the_study_within_a_minute(tmp_path):
    p = _study(tmp_path)
    with cluster(tmp_path) as (address, sched, _):
        proc = _panto("study", str(p), "--out", str(tmp_path / "d"), "--backend", "dask", "--scheduler", address,
                      "--batch", "1", "--quiet")
        got = _wait_rows(tmp_path / "d" / "ccd" / "runs.csv", 1, proc)
        assert 1 <= got < 15, "the scheduler must be lost mid-study"
        os.killpg(sched.pid, signal.SIGKILL)
        t0 = time.time()
        out, _ = proc.communicate(timeout=120)
        waited = time.time() - t0
    assert proc.returncode != 0, out
    assert waited < 60, f"the study took {waited:.0f} s to notice the lost scheduler"
    assert "lost the Dask scheduler" in out and "Traceback" not in out, out
    assert len(pd.read_csv(tmp_path / "d" / "ccd" / "runs.csv")) >= got   # what was recorded is kept
