"""The local workers started ahead of a study's first runs (pantocli.study.workers)."""

from __future__ import annotations

import os

import joblib.externals.loky.reusable_executor as reusable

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


def test_one_job_starts_nothing(monkeypatch):
    monkeypatch.setattr(workers, "_warming", None)
    workers.start_workers(1)
    assert workers._warming is None
    workers.wait_for_workers()      # nothing to wait for
