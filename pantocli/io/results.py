"""Result folders of `panto simulate`: time histories (CSV) and summary.json."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

import numpy as np

from pantocli.io.writers import sha256_file, versions, write_csv, write_json
from pantocli.simulation import SimulationOutcome, SpeedOutcome, stagger_m, window_horizon_m

TIME_HISTORY_COLUMNS = ("time_s", "position_m", "contact_force_N", "contact_force_filtered_N",
                        "head_displacement_m", "lateral_position_m")


def time_history_frame(outcome: SimulationOutcome, sp: SpeedOutcome) -> dict[str, Any]:
    """One row per step; with several pantographs every column but time gets a suffix _p1, _p2, ..."""
    res = sp.result
    n_pan = res.position_m.shape[1]
    cols: dict[str, Any] = {"time_s": res.t_s}
    for p in range(n_pan):
        sfx = f"_p{p + 1}" if n_pan > 1 else ""
        cols[f"position_m{sfx}"] = res.position_m[:, p]
        cols[f"contact_force_N{sfx}"] = res.contact_force_N[:, p]
        cols[f"contact_force_filtered_N{sfx}"] = sp.filtered_N[:, p]
        cols[f"head_displacement_m{sfx}"] = res.head_displacement_m[:, p]
        cols[f"lateral_position_m{sfx}"] = stagger_m(outcome.config, res.position_m[:, p])
        # a line of tension sections: each wire's share of the force and its height under the head
        # (empty where the wire does not reach the head)
        for w, name in enumerate(res.wire_names):
            cols[f"contact_force_N_{name}{sfx}"] = res.wire_force_N[:, p, w]
        for w, name in enumerate(res.wire_names):
            cols[f"wire_height_m_{name}{sfx}"] = res.wire_height_m[:, p, w]
    return cols


def time_history_name(outcome: SimulationOutcome, speed_km_h: float, stem: str = "time_history") -> str:
    if len(outcome.speeds) == 1:
        return f"{stem}.csv"
    return f"{stem}_{speed_km_h:g}kmh.csv"


def support_uplift_frame(sp: SpeedOutcome) -> dict[str, Any]:
    """Contact-wire rise above its static position at each recorded steady arm [mm] (those in the
    evaluation window, or all of them: ``run.support_uplift``); on a line of tension sections one
    column per wire at every support, named by its section (``uplift_mm_at_400m_A``: an overlap's
    supports hold both wires)."""
    res = sp.result
    cols: dict[str, Any] = {"time_s": res.t_s}
    wire = res.support_wire or ("",) * len(res.support_x_m)
    for j, x in enumerate(res.support_x_m):
        sfx = f"_{wire[j]}" if wire[j] else ""
        cols[f"uplift_mm_at_{x:g}m{sfx}"] = (res.support_height_m[:, j] - res.support_height_m[0, j]) * 1e3
    return cols


def summary_dict(outcome: SimulationOutcome, config_path: Path | str | None) -> dict[str, Any]:
    speeds = []
    for sp in outcome.speeds:
        speeds.append({
            "speed_km_h": sp.speed_km_h,
            "wave_speed_m_s": sp.wave_speed_m_s,
            "time_history_file": time_history_name(outcome, sp.speed_km_h),
            "support_uplift_file": time_history_name(outcome, sp.speed_km_h, "support_uplift"),
            "n_steps": int(len(sp.result.t_s) - 1),
            # a moving window's horizon: up to there the run is the whole line's (null: no window)
            "moving_window_horizon_m": (window_horizon_m(outcome.config, sp.speed_km_h)
                                        if outcome.config.run.moving_window is not None else None),
            "active_set_iterations": sp.result.active_set_iterations,
            "solve_time_s": sp.solve_time_s,
            "wall_time_s": sp.wall_time_s,
            "pantographs": [
                {"index": p.index, "offset_m": p.offset_m, "statistics": p.statistics.as_dict(),
                 "checks": p.checks}
                for p in sp.pantographs
            ],
        })
    out: dict[str, Any] = {
        **versions(),
        "solver": outcome.solver,
        "config_file": str(config_path) if config_path else None,
        "config_sha256": sha256_file(config_path) if config_path and Path(config_path).is_file() else None,
        "wave_speed_m_s": outcome.config.catenary.contact_wire.wave_speed_m_s,
        "wall_time_s": outcome.wall_time_s,
        "speeds": speeds,
        "config": outcome.config.model_dump(mode="json"),
    }
    return out


def write_simulation(outcome: SimulationOutcome, out_dir: Path | str, config_path: Path | str | None,
                     time_histories: bool = True) -> list[Path]:
    """Write the time histories and summary.json; returns the files written."""
    out_dir = Path(out_dir)
    files = []
    if time_histories:
        for sp in outcome.speeds:
            files.append(write_csv(out_dir / time_history_name(outcome, sp.speed_km_h),
                                   time_history_frame(outcome, sp)))
            files.append(write_csv(out_dir / time_history_name(outcome, sp.speed_km_h, "support_uplift"),
                                   support_uplift_frame(sp)))
    files.append(write_json(out_dir / "summary.json", summary_dict(outcome, config_path)))
    return files


def write_comparison(cmp, out_dir: Path) -> list[Path]:
    """comparison.csv, comparison.json, psd.csv and aligned.csv of a record (its plot:
    :func:`pantocli.plot.figures.comparison_figure`, drawn by the caller)."""
    # deferred: pandas stays off the start-up of `panto simulate` (only a comparison needs it)
    import pandas as pd

    out_dir = Path(out_dir)
    files = [write_csv(out_dir / "comparison.csv", pd.DataFrame(cmp.rows))]
    rec = cmp.record
    files.append(write_json(out_dir / "comparison.json", {
        **versions(), "record": rec.source, "speed_km_h": rec.speed_km_h, "sampling_Hz": rec.sampling_Hz,
        "offset_m": cmp.offset_m, "offset_source": cmp.offset_source, "correlation": cmp.correlation,
        "window_m": list(cmp.window_m), "notes": cmp.notes, "statistics": cmp.rows,
        "failed": [r["statistic"] for r in cmp.failed],
    }))
    psd = pd.concat([pd.DataFrame({"source": "measured", "frequency_Hz": cmp.psd["f_measured"],
                                   "psd_N2_Hz": cmp.psd["measured"]}),
                     pd.DataFrame({"source": "simulated", "frequency_Hz": cmp.psd["f_simulated"],
                                   "psd_N2_Hz": cmp.psd["simulated"]})])
    files.append(write_csv(out_dir / "psd.csv", psd))
    pos = rec.position_m + cmp.offset_m
    files.append(write_csv(out_dir / "aligned.csv", {
        "position_m": pos, "measured_N": rec.force_N, "measured_filtered_N": cmp.record_filtered,
        "measured_valid": rec.valid.astype(float),
        "simulated_filtered_N": np.interp(pos, cmp.model_position_m, cmp.model_filtered_N)}))
    return files


def write_elasticity(el, config, config_path: Path | str, out_dir: Path) -> list[Path]:
    """elasticity.csv (position_m, uplift_mm, elasticity_mm_N, slack_droppers), elasticity.json
    (per span: max, min, mean, uniformity and where the max and min lie)."""
    out_dir = Path(out_dir)
    files = [write_csv(out_dir / "elasticity.csv", {
        "position_m": el.position_m, "uplift_mm": el.uplift_m * 1e3, "elasticity_mm_N": el.elasticity_mm_N,
        "slack_droppers": el.slack_droppers})]
    spans = [{**dataclasses.asdict(s), "uniformity": s.uniformity} for s in el.spans]
    slack = el.position_m[el.slack_droppers > 0]
    files.append(write_json(out_dir / "elasticity.json", {
        "catenary": config.catenary.name, "force_N": el.force_N, "spans": spans,
        "positions_with_slack_droppers": len(slack),
        "slack_droppers_from_m": float(slack[0]) if len(slack) else None,
        "slack_droppers_to_m": float(slack[-1]) if len(slack) else None,
        "config": config.model_dump(mode="json"), "config_file": str(config_path),
        "config_sha256": sha256_file(config_path), "versions": versions()}))
    return files
