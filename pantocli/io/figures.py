"""Writing figures: PNG and SVG, each to a temporary file renamed into place.

Inside :func:`figures_in_parallel` (``panto plot``; a study step's plots, drawn by their own child
while the study goes on: :class:`pantocli.steps.folders.StudyPlots`), each figure is written
by a child process forked from this one while this one goes on drawing the next figure:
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
import pickle
import signal
import sys
import threading
import warnings
from collections.abc import Callable, Iterator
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
    pid, r = fork_child(lambda: _write(fig, paths))
    _children.append((pid, r, paths))


def _stop_child(signum, frame):
    raise SystemExit(128 + signum)


def fork_child(fn: Callable[[], object], *, freeze: bool = False, nice: int = 0, stop_raises: bool = False) \
        -> tuple[int, int]:
    """Run ``fn`` in a child forked from this process; returns its pid and the read end of the
    pipe that brings back what it raised (:func:`wait_child`). The child exits at once when
    ``fn`` returns (no exit handler of this process runs there), status 0, or 1 with the pickled
    exception in the pipe. The signals that end a study are held across the fork: the child never
    runs this process's handlers (the command line's Ctrl-C and SIGTERM stop the workers), it
    only dies of them. A collection in the child would walk (and copy, page by page) every object
    of the parent: a short child runs with the collector off, a longer one (``freeze``) with this
    process's objects frozen out of its collections. ``nice``: the child's priority below this
    process's (a lower one for work that should take what the runs leave idle). ``stop_raises``:
    a stop signal ends the child by an exception (SystemExit, 128 + the signal) rather than at once,
    so that what it was writing is cleaned up (a temporary file removed) before it exits."""
    r, w = os.pipe()
    sys.stdout.flush()
    sys.stderr.flush()
    stops = {signal.SIGINT, signal.SIGTERM, signal.SIGHUP}
    held = signal.pthread_sigmask(signal.SIG_BLOCK, stops)
    try:
        with warnings.catch_warnings():     # Python 3.12+ warns of fork() beside threads: the child takes no lock they hold
            warnings.simplefilter("ignore", DeprecationWarning)
            pid = os.fork()
        if pid == 0:                        # the child: run, report a failure through the pipe, exit at once
            code = 1
            try:
                for sig in stops:
                    signal.signal(sig, _stop_child if stop_raises else signal.SIG_DFL)
                signal.pthread_sigmask(signal.SIG_SETMASK, held)
                if freeze:
                    gc.freeze()
                else:
                    gc.disable()
                if nice:
                    with contextlib.suppress(OSError):
                        os.nice(nice)
                os.close(r)
                fn()
                code = 0
            except BaseException as exc:    # everything goes back to the parent
                with contextlib.suppress(BaseException):    # its text, then the exception itself if it pickles
                    data = f"{type(exc).__name__}: {exc}".encode(errors="replace")[:4000].replace(b"\0", b" ") + b"\0"
                    with contextlib.suppress(Exception):
                        data += pickle.dumps(exc)
                    while data:
                        data = data[os.write(w, data):]
            finally:
                os._exit(code)
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, held)
    os.close(w)
    return pid, r


def wait_child(pid: int, r: int) -> tuple[int, BaseException | None, str]:
    """Wait for a child of :func:`fork_child`: its exit code (negative: the signal it died of),
    what it raised (rebuilt here, or an OSError of its text; None when it exited 0 or died of a
    signal) and that exception's text ("Type: message"; empty if none)."""
    chunks = []
    try:
        while chunk := os.read(r, 65536):   # to the end first: a child never blocks on a full pipe
            chunks.append(chunk)
    finally:
        os.close(r)
        _, status = os.waitpid(pid, 0)
    code = os.waitstatus_to_exitcode(status)
    text, _, data = b"".join(chunks).partition(b"\0")
    exc = None
    if code != 0 and text:
        try:
            exc = pickle.loads(data)
        except Exception:       # not picklable, or not to be rebuilt here: its text
            exc = OSError(text.decode(errors="replace"))
    return code, exc, text.decode(errors="replace")


def _reap(child: tuple[int, int, list[Path]]) -> None:
    pid, r, paths = child
    code, _, text = wait_child(pid, r)
    if code != 0:
        msg = text or f"the process that wrote it exited with {code}"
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
