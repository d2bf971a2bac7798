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


def _start() -> int:
    """In a worker: import what its first batch needs (the solver stack, the statistics, the
    config schema: what the runner imports, less the runner's own few lines), on every core but
    the first, which is left to the command's own process (its loading of the study is what the
    first runs wait for): on 2 cores the first step began 0.4 s sooner so (1.9 against 2.3 s into
    ``panto study paper``). The worker's cores are given back before it takes any run."""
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
