"""The local worker processes (loky, through joblib): their one configuration, and their start
ahead of the first runs.

A worker's start -- a new interpreter, then the solver's modules (numba, SciPy's sparse
matrices, the config schema: some 0.7 s) -- used to fall on the first batch of a study, after the
command had loaded the study in its own process (the step types, the plotting library: some 1 s), one core
idle all that time. :func:`start_workers` starts them in a background thread as a study command
begins, so the two overlap; the first runs wait for it (:func:`wait_for_workers`) and find the
workers ready. The pool is joblib's reusable one: the same processes serve every later
``Parallel`` call with :data:`LOKY` and the same worker count.
"""

from __future__ import annotations

import contextlib
import os
import threading

LOKY = {"backend": "loky", "inner_max_num_threads": 1}   # every local Parallel call's configuration

_warming: threading.Thread | None = None
_leak_check: bool | None = None     # in a worker started ahead: loky's leak check, held off until its first run


def _hold_leak_reference() -> None:
    """In a worker, during its start: keep loky from taking its memory reference now. loky checks
    its workers for leaks against their memory after their first task (a worker grown 300 MB
    past it is replaced, with a warning, when more work is queued); after the start (imports
    only) that reference is too low: a first batch that compiles the solver on a new machine, or
    builds a long line, grows past it, and the worker would be replaced, its catenaries and
    factorisations lost (seen in CI, and reproduced). Held off, the reference is taken after the
    first run, as without a start ahead (:func:`task_begins`)."""
    global _leak_check
    from joblib.externals.loky import process_executor as pe

    if _leak_check is None and isinstance(getattr(pe, "_USE_PSUTIL", None), bool):
        _leak_check = pe._USE_PSUTIL
        pe._USE_PSUTIL = False


def task_begins() -> None:
    """In a worker, as a task begins: loky's leak check as loky set it, once a start ahead is over."""
    global _leak_check
    if _leak_check is not None:
        from joblib.externals.loky import process_executor as pe

        pe._USE_PSUTIL = _leak_check
        _leak_check = None


class Task:
    """``fn`` run in a worker after :func:`task_begins` (a map's function, picklable)."""

    def __init__(self, fn):
        self.fn = fn

    def __call__(self, x):
        task_begins()
        return self.fn(x)


def _start() -> int:
    """In a worker: import what its first batch needs (the solver stack, the statistics, the
    config schema: what the runner imports, less the runner's own few lines), on every core but
    the first, which is left to the command's own process (its loading of the study is what the
    first runs wait for): on 2 cores the first step began 0.4 s sooner so (1.9 against 2.3 s into
    ``panto study paper``). The worker's cores are given back before it takes any run."""
    _hold_leak_reference()
    cores = os.sched_getaffinity(0) if hasattr(os, "sched_getaffinity") else set()
    if len(cores) > 1:
        os.sched_setaffinity(0, sorted(cores)[1:])
    try:
        import pantocli.config.loader
        import pantocli.post.compare
        import pantocli.simulation  # noqa: F401
    finally:
        if len(cores) > 1:
            os.sched_setaffinity(0, cores)
    return os.getpid()


def start_workers(n_jobs: int) -> None:
    """Start ``n_jobs`` local workers in the background (nothing for one job, or if they are
    being started already). Best effort: a start that fails leaves the first ``Parallel`` call to
    start them as it always did."""
    global _warming
    if n_jobs <= 1 or _warming is not None:
        return

    def run() -> None:
        with contextlib.suppress(BaseException):
            import joblib

            with joblib.parallel_config(**LOKY):
                joblib.Parallel(n_jobs=n_jobs)(joblib.delayed(_start)() for _ in range(n_jobs))

    _warming = threading.Thread(target=run, name="pantocli-start-workers", daemon=True)
    _warming.start()


def wait_for_workers() -> None:
    """Before the first runs: let the workers' start finish (one pool, one caller at a time)."""
    if _warming is not None:
        _warming.join()
