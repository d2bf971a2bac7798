"""Redraw the plots of any result folder from its files (`panto plot DIR`), nothing rerun: a
simulation, a receptance, a study step (through its type: the type whose marker file the folder
holds reads the outcome back and draws it), or a whole study, step by step."""

from __future__ import annotations

from pathlib import Path

from pantocli.errors import ConfigError
from pantocli.io.figures import figures_in_parallel
from pantocli.plot.folder import receptance_plots, simulation_plots
from pantocli.steps.entry import StepType
from pantocli.steps.registry import all_types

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
