"""The plots of a simulation's and a receptance's result folders, drawn from their files (a study
step's plots are its type's: :func:`pantocli.steps.folders.plot_folder` walks any folder)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd

from pantocli.errors import ConfigError
from pantocli.io.figures import save_figure
from pantocli.plot import figures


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
