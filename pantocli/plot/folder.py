"""Redraw the plots of any result folder from its files (`panto plot DIR`), nothing rerun."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd

from pantocli.errors import ConfigError
from pantocli.io.figures import save_figure
from pantocli.plot import figures

MARKERS = ("summary.json", "effects.csv", "rsm.json", "history.csv", "sweep.csv", "receptance.csv")


def _registered_markers() -> dict[str, object]:
    """The marker file of each registered step type that draws its own plots (morris.csv, ...)."""
    from pantocli.study.registry import all_types

    return {t.marker: t for t in all_types().values() if t.marker and t.plots and t.read}


def _markers() -> tuple[str, ...]:
    return MARKERS + tuple(_registered_markers())


def _need(folder: Path, name: str, why: str) -> Path:
    p = folder / name
    if not p.is_file():
        raise ConfigError(f"{p}: missing ({why})")
    return p


def simulation_plots(folder: Path) -> list[Path]:
    summary = json.loads(_need(folder, "summary.json", "the simulation's summary").read_text())
    out = []
    for sp in summary["speeds"]:
        th = pd.read_csv(_need(folder, sp["time_history_file"], "named in summary.json"))
        up_name = sp.get("support_uplift_file", "support_uplift.csv")
        up = pd.read_csv(_need(folder, up_name, "named in summary.json"))
        multi = len(summary["speeds"]) > 1
        for p in range(len(sp["pantographs"])):
            stem = "contact_force" + (f"_{sp['speed_km_h']:g}kmh" if multi else "")
            stem += f"_p{p + 1}" if len(sp["pantographs"]) > 1 else ""
            out += save_figure(figures.simulation_figure(summary, sp, th, up, p), folder / stem)
    return out


def study_step_plots(folder: Path) -> list[Path]:
    out: list[Path] = []
    if (folder / "effects.csv").is_file():
        eff = pd.read_csv(folder / "effects.csv")
        for r in eff["response"].unique():
            out += save_figure(figures.pareto_figure(eff, r), folder / f"pareto_{r}")
    if (folder / "rsm.json").is_file():
        models = json.loads((folder / "rsm.json").read_text())["models"]
        fit = pd.read_csv(_need(folder, "fit.csv", "predicted vs simulated of the design runs"))
        opt = _optimum_near(folder)
        for name, m in models.items():
            x = opt if opt and set(opt) == set(m["factors"]) else None
            at = np.array([x[n] for n in m["factors"]]) if x else None
            out += save_figure(figures.main_effects_figure(m, at), folder / f"main_effects_{name}")
            out += save_figure(figures.contour_figure(m, x), folder / f"contours_{name}")
            out += save_figure(figures.predicted_vs_simulated_figure(fit, name), folder / f"predicted_vs_simulated_{name}")
    if (folder / "history.csv").is_file():
        opt = json.loads(_need(folder, "optimum.json", "the optimiser's result beside history.csv").read_text())
        out += save_figure(figures.de_history_figure(pd.read_csv(folder / "history.csv"), opt["response"]),
                           folder / "de_history")
    if (folder / "sweep.csv").is_file():
        out += save_figure(figures.sweep_figure(pd.read_csv(folder / "sweep.csv")), folder / "sweep")
    for marker, entry in _registered_markers().items():
        if (folder / marker).is_file():
            out += entry.plots(entry.read(folder), folder)
    return out


def _optimum_near(folder: Path) -> dict[str, float] | None:
    """The optimum of a DE step of the same study that used this surface, if any."""
    for sib in sorted(folder.parent.iterdir()) if folder.parent.is_dir() else []:
        f = sib / "optimum.json"
        if f.is_file():
            o = json.loads(f.read_text())
            if o.get("objective") == "surface":
                return o["x"]
    return None


def receptance_plots(folder: Path) -> list[Path]:
    t = pd.read_csv(_need(folder, "receptance.csv", "the receptance table"))
    meta = json.loads(_need(folder, "receptance.json", "the receptance's resonances").read_text())
    H = t["magnitude_m_N"].to_numpy() * np.exp(1j * np.radians(t["phase_deg"].to_numpy()))
    measured = pd.read_csv(folder / "measured.csv") if (folder / "measured.csv").is_file() else None
    fitted = None
    if "fitted_magnitude_m_N" in t:
        fitted = t["fitted_magnitude_m_N"].to_numpy() * np.exp(1j * np.radians(t["fitted_phase_deg"].to_numpy()))
    return save_figure(figures.receptance_figure(t["frequency_Hz"].to_numpy(), H, meta["resonances_Hz"],
                                                 meta["title"], measured, fitted), folder / "receptance")


def plot_folder(folder: Path | str) -> list[Path]:
    """Redraw every plot of a result folder; a study folder is walked step by step."""
    folder = Path(folder)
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
            out += plot_folder(d)
    return out


def plot_study(folder: Path | str) -> list[Path]:
    """After a study: the plots of every step folder that has something to plot (none is no error)."""
    folder = Path(folder)
    out: list[Path] = []
    markers = _markers()
    for d in sorted(p for p in folder.iterdir() if p.is_dir()):
        if any((d / m).is_file() for m in markers):
            out += plot_folder(d)
    return out
