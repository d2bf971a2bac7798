"""Writing figures: PNG and SVG, each to a temporary file renamed into place.

Inside :func:`figures_in_parallel` (the plots at a study's end, ``panto plot``), each figure is
written by a child process forked from this one while this one goes on drawing the next figure:
the child has the drawn figure in its memory, so it neither imports matplotlib nor reads a result
file again, and the rendering to PNG and SVG (three quarters of the plots' time) runs on the cores
that the study's workers leave idle once their runs are done. Where ``fork`` is not to be had
(Windows, macOS: ``os.fork`` and Cocoa do not mix), or on one core, the figures are written here,
one after another, with the same bytes. Measured (the plots at the end of ``panto study paper``,
in turn with them written here, six pairs): 3.5 - 5.3 s against 5.5 - 6.7 s (0.55 - 0.79x); each
fork takes 4 - 8 ms, and the drawing left in this process (the figures' layout) and the waits for
the two slowest figures (the contour maps) are the rest.
"""

from __future__ import annotations

import contextlib
import gc
import io
import os
import signal
import sys
import threading
import warnings
from collections.abc import Iterator
from pathlib import Path

from pantocli.io.writers import atomic_write_bytes

FORMATS = ("png", "svg")

# (pid, read end of the child's error pipe, the files it writes); set inside figures_in_parallel
_children: list[tuple[int, int, list[Path]]] | None = None
_max_children = 0


def figure_bytes(fig, fmt: str = "png") -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format=fmt)
    return buf.getvalue()


def _write(fig, paths: list[Path]) -> None:
    for path in paths:
        atomic_write_bytes(path, figure_bytes(fig, path.suffix[1:]))


def save_figure(fig, stem: Path, formats: tuple[str, ...] = FORMATS) -> list[Path]:
    """Save ``fig`` as stem.png and stem.svg (in a child process inside :func:`figures_in_parallel`);
    closes it. Returns the paths (written, or being written by a child until the block ends)."""
    # deferred: matplotlib loads only when a figure is saved
    import matplotlib.pyplot as plt

    paths = [Path(f"{stem}.{fmt}") for fmt in formats]
    try:
        if _children is None or threading.current_thread() is not threading.main_thread():
            _write(fig, paths)      # (signal handlers, which a child resets, are the main thread's)
        else:
            _fork_write(fig, paths)
    finally:
        plt.close(fig)
    return paths


def _fork_write(fig, paths: list[Path]) -> None:
    assert _children is not None
    while len(_children) >= _max_children:
        _reap(_children.pop(0))
    r, w = os.pipe()
    sys.stdout.flush()
    sys.stderr.flush()
    # the signals that end a study are held across the fork: the child must never run this
    # process's handlers (the command line's Ctrl-C and SIGTERM stop the workers), only die of them
    stops = {signal.SIGINT, signal.SIGTERM, signal.SIGHUP}
    held = signal.pthread_sigmask(signal.SIG_BLOCK, stops)
    try:
        with warnings.catch_warnings():     # Python 3.12+ warns of fork() beside threads: the child takes no lock
            warnings.simplefilter("ignore", DeprecationWarning)
            pid = os.fork()
        if pid == 0:                        # the child: write, report a failure through the pipe, exit at once
            code = 1
            try:
                for sig in stops:
                    signal.signal(sig, signal.SIG_DFL)
                signal.pthread_sigmask(signal.SIG_SETMASK, held)
                gc.disable()    # a collection would walk (and copy, page by page) every object of the parent
                os.close(r)
                _write(fig, paths)
                code = 0
            except BaseException as exc:    # everything goes back to the parent
                with contextlib.suppress(BaseException):
                    os.write(w, f"{type(exc).__name__}: {exc}".encode(errors="replace")[:4000])
            finally:
                os._exit(code)
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, held)
    os.close(w)
    _children.append((pid, r, paths))


def _reap(child: tuple[int, int, list[Path]]) -> None:
    pid, r, paths = child
    try:
        _, status = os.waitpid(pid, 0)
        chunks = []
        while chunk := os.read(r, 4096):
            chunks.append(chunk)
    finally:
        os.close(r)
    code = os.waitstatus_to_exitcode(status)
    if code != 0:
        msg = b"".join(chunks).decode(errors="replace") or f"the process that wrote it exited with {code}"
        raise OSError(f"{paths[0].with_suffix('')}: the figure was not written ({msg})")


def _parallel_children() -> int:
    """How many figures are written at once by children: one per core, none where fork is not safe."""
    if not sys.platform.startswith("linux") or not hasattr(os, "fork"):
        return 0
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
    return cores if cores > 1 else 0


@contextlib.contextmanager
def figures_in_parallel(children: int | None = None) -> Iterator[None]:
    """Within the block, :func:`save_figure` hands each figure to a forked child (at most
    ``children`` at a time: by default one per core; 0 writes them here); every figure is on disk
    when the block ends, and a figure that could not be written raises there."""
    global _children, _max_children
    n = _parallel_children() if children is None else children
    if n <= 0 or _children is not None:
        yield
        return
    _children, _max_children = [], n
    try:
        yield
    except BaseException:
        for child in _children:
            with contextlib.suppress(OSError):
                _reap(child)
        raise
    else:
        errors = []
        for child in _children:
            try:
                _reap(child)
            except OSError as exc:
                errors.append(exc)
        if errors:
            raise errors[0]
    finally:
        _children = None
