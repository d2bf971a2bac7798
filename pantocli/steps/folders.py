"""Redraw the plots of any result folder from its files (`panto plot DIR`), nothing rerun: a
simulation, a receptance, a study step (through its type: the type whose marker file the folder
holds reads the outcome back and draws it), or a whole study, step by step; and a study's plots
drawn while it goes on (:class:`StudyPlots`)."""

from __future__ import annotations

import contextlib
import os
import signal
from pathlib import Path

from pantocli.errors import ConfigError
from pantocli.io import figures
from pantocli.io.figures import figures_in_parallel, fork_child, wait_child
from pantocli.steps.entry import StepType
from pantocli.steps.registry import all_types, step_type

RESULT_MARKERS = ("summary.json", "receptance.csv")     # a simulation's, a receptance's


def _drawn_types() -> dict[str, StepType]:
    """The marker file of each registered step type that draws plots."""
    return {t.marker: t for t in all_types().values() if t.plots is not None}


def _markers() -> tuple[str, ...]:
    return RESULT_MARKERS + tuple(t.marker for t in all_types().values())


def study_step_plots(folder: Path) -> list[Path]:
    out: list[Path] = []
    for marker, entry in _drawn_types().items():
        if (folder / marker).is_file():
            out += entry.plots(entry.read(folder), folder)
    return out


def plot_folder(folder: Path | str) -> list[Path]:
    """Redraw every plot of a result folder; a study folder is walked step by step. The figures
    are written by forked children while the next ones are drawn (:func:`figures_in_parallel`)."""
    with figures_in_parallel():
        return _plot_folder(Path(folder))


def _plot_folder(folder: Path) -> list[Path]:
    from pantocli.plot.folder import receptance_plots, simulation_plots  # (matplotlib: only where drawn)

    if not folder.is_dir():
        raise ConfigError(f"{folder}: no such folder")
    out: list[Path] = []
    if (folder / "summary.json").is_file():
        out += simulation_plots(folder)
    if (folder / "receptance.csv").is_file() or (folder / "receptance.json").is_file():
        out += receptance_plots(folder)
    out += study_step_plots(folder)
    markers = _markers()
    if not any((folder / m).is_file() for m in markers):
        subs = [d for d in sorted(folder.iterdir()) if d.is_dir() and any((d / m).is_file() for m in markers)]
        if not subs:
            raise ConfigError(f"{folder}: no result files here (looked for {', '.join(markers)})")
        for d in subs:
            out += _plot_folder(d)
    return out


def plot_study(folder: Path | str) -> list[Path]:
    """After a study: the plots of every step folder that has something to plot (none is no error),
    written by forked children while the next ones are drawn (:func:`figures_in_parallel`)."""
    folder = Path(folder)
    out: list[Path] = []
    markers = _markers()
    with figures_in_parallel():
        for d in sorted(p for p in folder.iterdir() if p.is_dir()):
            if any((d / m).is_file() for m in markers):
                out += _plot_folder(d)
    return out


# the priority of a study's plotting children below its own (and its workers'): the plots take
# what the runs leave idle, the runs are not slowed by more than they must be
PLOT_NICE = 5


class StudyPlots:
    """A study's plots, drawn while it goes on (``panto study``): each step's folder is drawn by a
    child forked from this process (:func:`pantocli.io.figures.fork_child`, at a lower priority
    than the runs: :data:`PLOT_NICE`) as soon as the step is done and no step still to run is of
    a type its plots read (``StepType.plots_read``: a fit's contours mark the optimum of the DE
    step after it, so they are drawn once that step is done), while this process goes on with the
    next step. :meth:`finish` waits for them (a child's error is raised there, as the plots' own
    error would be), then draws the folders that no step of this run wrote (the steps of an
    earlier run, as :func:`plot_study` would). The same figures, to the byte, as :func:`plot_study`
    draws afterwards. Where fork is not to be had, or on one core, everything is drawn by
    :func:`plot_study` at :meth:`finish`.

    Used as a context manager around the study's steps: leaving it by an exception (the study
    failed, or was stopped) stops the children drawing and waits for them; a child stopped so
    removes the file it was writing (no figure is left half-written)."""

    def __init__(self, folder: Path | str, steps: list) -> None:
        self.folder = Path(folder)
        self.steps = list(steps)
        self.forking = figures._parallel_children() > 0
        if self.forking:
            # matplotlib and the figures' modules loaded here once, before any child is forked,
            # rather than by every child (a study without plots, or run from the API, never loads them)
            import pantocli.plot.figures
            import pantocli.plot.folder  # noqa: F401
        self._done = 0                      # steps done so far
        self._waiting: list = []            # steps done whose plots wait for a later step
        self._children: list[tuple[Path, int, int]] = []
        self._drawn: set[str] = set()       # step folders drawn (or being drawn)

    def __enter__(self) -> StudyPlots:
        return self

    def __exit__(self, kind, exc, tb) -> None:
        if kind is not None:        # the study failed or was stopped: its plots are not drawn
            for _, pid, _r in self._children:
                with contextlib.suppress(OSError):
                    os.kill(pid, signal.SIGTERM)
            for _, pid, r in self._children:
                with contextlib.suppress(OSError):
                    wait_child(pid, r)
            self._children = []

    def step_done(self, step) -> None:
        """``step`` (the next of ``steps``) is done: draw what can be drawn now."""
        self._done += 1
        if not self.forking:
            return
        self._waiting.append(step)
        later = {s.type for s in self.steps[self._done:]}
        for s in list(self._waiting):
            if not later & set(step_type(s.type).plots_read):
                self._waiting.remove(s)
                self._draw(s.folder)

    def _draw(self, name: str) -> None:
        d = self.folder / name
        self._drawn.add(name)
        if not d.is_dir() or not any((d / m).is_file() for m in _markers()):
            return

        def draw() -> None:
            with figures_in_parallel():
                _plot_folder(d)

        pid, r = fork_child(draw, freeze=True, nice=PLOT_NICE, stop_raises=True)
        self._children.append((d, pid, r))

    def finish(self) -> None:
        """Every plot on disk: the children's (the first error among them raised), then the
        folders no step of this run drew."""
        if not self.forking:
            plot_study(self.folder)
            return
        errors: list[BaseException] = []
        children, self._children = self._children, []
        for d, pid, r in children:
            code, exc, _ = wait_child(pid, r)
            if code != 0:
                errors.append(exc if exc is not None else OSError(
                    f"{d}: the plots were not drawn (the process that drew them exited with {code})"))
        if errors:
            raise errors[0]
        markers = _markers()
        rest = [d for d in sorted(p for p in self.folder.iterdir() if p.is_dir())
                if d.name not in self._drawn and any((d / m).is_file() for m in markers)]
        with figures_in_parallel():
            for d in rest:
                _plot_folder(d)
