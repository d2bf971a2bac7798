"""The local workers started ahead of a study's first runs (pantocli.study.workers)."""

from __future__ import annotations

import os
import sys
import time

import joblib.externals.loky.reusable_executor as reusable
import numpy as np
import pytest

from pantocli.study import workers
from pantocli.study.runner import Runner


def _pid(_x) -> int:
    return os.getpid()


def test_the_runs_go_to_the_workers_started_ahead(monkeypatch):
    """Workers started by start_workers serve the runner's next calls: the same processes (a pool
    configured otherwise would be replaced, and its first runs would pay for the start again)."""
    monkeypatch.setattr(workers, "_warming", None)
    workers.start_workers(2)
    assert workers._warming is not None
    workers.wait_for_workers()
    started = set(reusable._executor._processes)
    assert len(started) == 2 and os.getpid() not in started
    used = set(Runner(jobs=2).map(_pid, range(8)))
    assert used <= started, (used, started)
    # the workers started on all cores but the first and gave them back before any run
    for pid in started:
        assert os.sched_getaffinity(pid) == os.sched_getaffinity(0)


def _leak_check_on(_x) -> bool:
    from joblib.externals.loky import process_executor as pe

    return pe._USE_PSUTIL


def _grow_once(_x) -> int:
    """A first run that leaves its worker 350 MB larger (a first compile of the solver on a new
    machine, a long line's factorisation kept), then nothing more."""
    if not hasattr(sys, "_pantocli_test_kept"):
        sys._pantocli_test_kept = np.ones(44_000_000)
    time.sleep(1.1)         # loky checks a worker's memory at most once a second
    return os.getpid()


def test_a_first_run_that_grows_its_worker_keeps_the_worker(monkeypatch):
    """loky replaces a worker grown 300 MB past its memory after its first task (its leak check);
    the start ahead must not be that first task, or a first batch that compiles the solver or
    builds a long line would cost its worker (its caches lost, a warning on the terminal)."""
    from joblib.externals.loky import process_executor as pe

    if not pe._USE_PSUTIL:
        pytest.skip("loky checks its workers' memory only with psutil installed")
    if getattr(reusable, "_executor", None) is not None:      # new workers, as a study command starts them
        reusable._executor.shutdown(wait=True, kill_workers=True)
    monkeypatch.setattr(workers, "_warming", None)
    workers.start_workers(2)
    workers.wait_for_workers()
    started = set(reusable._executor._processes)
    used = set(Runner(jobs=2).map(_grow_once, range(4)))
    assert used <= started and set(reusable._executor._processes) == started, (used, started)
    # and past the first run, loky's check is on again, as loky set it (psutil is installed here)
    assert all(Runner(jobs=2).map(_leak_check_on, range(4)))


def test_one_job_starts_nothing(monkeypatch):
    monkeypatch.setattr(workers, "_warming", None)
    workers.start_workers(1)
    assert workers._warming is None
    workers.wait_for_workers()      # nothing to wait for
