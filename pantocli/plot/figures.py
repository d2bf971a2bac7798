"""Matplotlib figures (Agg backend) from result tables; no result is computed here.

Every function takes what the result files hold (pandas frames, the dicts of summary.json,
rsm.json, optimum.json) and returns a Figure; :func:`pantocli.io.figures.save_figure` writes it.
"""

from __future__ import annotations

import itertools
from typing import Any

import matplotlib

from pantocli.study.rsm import ResponseSurface

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator

from pantocli.config.schema import SimulationConfig
from pantocli.post.statistics import EN50119_MAX_N, window_m

SIM_SIZE_IN = (11.0, 8.0)
SMALL_SIZE_IN = (8.0, 5.0)
DPI = 100


def _fig(size=SMALL_SIZE_IN, rows=1, cols=1, **kw):
    fig, axes = plt.subplots(rows, cols, figsize=size, dpi=DPI, **kw)
    return fig, axes


def simulation_figure(summary: dict[str, Any], speed: dict[str, Any], th: pd.DataFrame, uplift: pd.DataFrame,
                      p: int = 0) -> Figure:
    """Contact force against position (raw, filtered, window, Fm +/- 3 sigma, EN 50119 limit), head
    displacement and contact-wire uplift at the supports underneath."""
    cfg = summary["config"]
    sim = SimulationConfig.model_validate(cfg)
    sup = sim.catenary.support_positions_m
    win_a, win_b = window_m(sim)
    n_pan = len(speed["pantographs"])
    sfx = f"_p{p + 1}" if n_pan > 1 else ""
    st = speed["pantographs"][p]["statistics"]
    x = th[f"position_m{sfx}"].to_numpy()
    on_line = (x >= 0) & (x <= sup[-1])
    fig, (a1, a2, a3) = _fig(SIM_SIZE_IN, 3, 1, sharex=True, gridspec_kw={"height_ratios": [2.2, 1, 1]})
    a1.plot(x[on_line], th[f"contact_force_N{sfx}"].to_numpy()[on_line], color="0.7", lw=0.6, label="contact force")
    a1.plot(x[on_line], th[f"contact_force_filtered_N{sfx}"].to_numpy()[on_line], color="C0", lw=1.2,
            label=f"filtered 0-{cfg['run']['filter_cutoff_Hz']:g} Hz")
    a1.axvspan(win_a, win_b, color="C2", alpha=0.12, label=f"window ({sim.run.window_label()})")
    wires = [c[len("contact_force_N_"):len(c) - len(sfx)] for c in th.columns
             if c.startswith("contact_force_N_") and c.endswith(sfx) and not c.startswith("contact_force_N_p")]
    for k, name in enumerate(wires):   # a line of tension sections: each wire's share (unfiltered)
        a1.plot(x[on_line], th[f"contact_force_N_{name}{sfx}"].to_numpy()[on_line], color=f"C{5 + k}", lw=0.7,
                label=f"wire {name}")
    fm, sd = st["mean_contact_force_N"], st["std_contact_force_N"]
    a1.axhline(fm, color="C1", lw=1.2, label=f"Fm = {fm:.1f} N")
    for v in (fm + 3 * sd, fm - 3 * sd):
        a1.axhline(v, color="C1", lw=1.0, ls="--")
    a1.axhline(EN50119_MAX_N, color="C3", lw=1.2, label="EN 50119: Fm + 3 sigma < 350 N")
    a1.axhline(0.0, color="k", lw=0.6)
    raw = th[f"contact_force_N{sfx}"].to_numpy()[on_line]
    top = max(1.15 * EN50119_MAX_N, 1.3 * (fm + 3 * sd))
    a1.set_ylim(min(-20.0, 1.1 * float(np.min(raw))), top)
    if float(np.max(raw)) > top:  # the run-out at the far anchor can spike far above the window's forces
        a1.annotate(f"clipped: max {float(np.max(raw)):.0f} N", (0.01, 0.95), xycoords="axes fraction", fontsize=7)
    a1.set_ylabel("contact force [N]")
    a1.set_title(f"{cfg['name']}: {speed['speed_km_h']:g} km/h, pantograph {p + 1} -- sigma = {sd:.1f} N, "
                 f"Fm +/- 3 sigma = {fm + 3 * sd:.0f} / {fm - 3 * sd:.0f} N")
    a1.legend(loc="upper right", fontsize=7, ncol=3)
    a2.plot(x[on_line], 1e3 * th[f"head_displacement_m{sfx}"].to_numpy()[on_line], color="C4", lw=1.0,
            label="head" if wires else None)
    for k, name in enumerate(wires):
        h = 1e3 * th[f"wire_height_m_{name}{sfx}"].to_numpy()[on_line]
        a2.plot(x[on_line], h, color=f"C{5 + k}", lw=0.8, ls="--", label=f"wire {name}")
    if wires:
        a2.set_ylim(-50.0, max(150.0, 1.2e3 * float(np.nanmax(th[f"head_displacement_m{sfx}"].to_numpy()))))
        a2.legend(loc="upper right", fontsize=7, ncol=3)
    a2.set_ylabel("head height [mm]" if not wires else "height [mm]")
    lead_x = th["position_m" + ("_p1" if n_pan > 1 else "")].to_numpy()
    for c in uplift.columns[1:]:
        a3.plot(lead_x, uplift[c].to_numpy(), lw=0.8)
    a3.set_ylabel("uplift at supports [mm]")
    a3.set_xlabel("position of the leading pantograph [m]" if n_pan > 1 else "pantograph position [m]")
    for ax in (a1, a2, a3):
        for xs in sup:
            ax.axvline(xs, color="0.85", lw=0.6, ls=":", zorder=0)
        ax.grid(alpha=0.2)
    a1.set_xlim(0, sup[-1])
    fig.tight_layout()
    return fig


def pareto_figure(effects: pd.DataFrame, response: str) -> Figure:
    """Pareto chart of the main effects on one response (the paper's Fig. 7): |coded coefficient|
    sorted, the sign by colour, the cumulative share as a line."""
    t = effects[(effects["response"] == response) & (effects["factor"] != "intercept")].copy()
    t["size"] = t["coef_coded"].abs()
    t = t.sort_values("size", ascending=False)
    fig, ax = _fig()
    colors = ["C3" if v > 0 else "C0" for v in t["coef_coded"]]
    ax.bar(t["factor"], t["size"], color=colors)
    ax.set_ylabel(f"|main effect| on {response} (per half-range)")
    ax.set_title(f"Plackett-Burman screening: {response} (red raises it, blue lowers it)")
    ax2 = ax.twinx()
    total = t["size"].sum()
    ax2.plot(t["factor"], 100 * t["size"].cumsum() / total if total > 0 else t["size"] * 0, "k.-")
    ax2.set_ylim(0, 105)
    ax2.set_ylabel("cumulative share [%]")
    fig.tight_layout()
    return fig


def _predict(model: dict[str, Any], x: np.ndarray) -> np.ndarray:

    return ResponseSurface.from_dict(model).predict(x)


def main_effects_figure(model: dict[str, Any], at: np.ndarray | None = None) -> Figure:
    """The fitted surface along each factor through the centre (or ``at``), within the factor range."""
    names, lo, hi = model["factors"], np.array(model["low"]), np.array(model["high"])
    base = (lo + hi) / 2 if at is None else np.asarray(at, float)
    k = len(names)
    fig, axes = _fig((3.0 * k, 3.2), 1, k, sharey=True, squeeze=False)
    for i, n in enumerate(names):
        xs = np.linspace(lo[i], hi[i], 50)
        pts = np.tile(base, (50, 1))
        pts[:, i] = xs
        axes[0, i].plot(xs, _predict(model, pts), color="C0")
        axes[0, i].set_xlabel(n)
        axes[0, i].grid(alpha=0.3)
    axes[0, 0].set_ylabel(model["response"])
    fig.suptitle(f"response surface of {model['response']}: main effects ({'optimum' if at is not None else 'centre'})")
    fig.tight_layout()
    return fig


def contour_figure(model: dict[str, Any], optimum: dict[str, float] | None = None) -> Figure:
    """Contours of the surface over every pair of factors, the others at the optimum (or centre),
    on one colour scale (the same colour is the same value in every panel, so the pairs that move
    the response most stand out; one colour bar: half the axes to draw of a bar per panel)."""
    names, lo, hi = model["factors"], np.array(model["low"]), np.array(model["high"])
    base = (lo + hi) / 2 if not optimum else np.array([optimum[n] for n in names])
    pairs = list(itertools.combinations(range(len(names)), 2))
    cols = min(5, len(pairs))
    rows = int(np.ceil(len(pairs) / cols))
    fig, axes = _fig((3.2 * cols + 0.8, 3.0 * rows), rows, cols, squeeze=False)
    for ax in axes.ravel()[len(pairs):]:
        ax.axis("off")
    grids = []
    for i, j in pairs:
        gi, gj = np.meshgrid(np.linspace(lo[i], hi[i], 40), np.linspace(lo[j], hi[j], 40))
        pts = np.tile(base, (gi.size, 1))
        pts[:, i], pts[:, j] = gi.ravel(), gj.ravel()
        grids.append((gi, gj, _predict(model, pts).reshape(gi.shape)))
    zlo, zhi = min(float(z.min()) for *_, z in grids), max(float(z.max()) for *_, z in grids)
    levels = np.linspace(zlo, zhi, 15) if zhi > zlo else 14
    cs = None
    for ax, (i, j), (gi, gj, z) in zip(axes.ravel(), pairs, grids, strict=False):
        cs = ax.contourf(gi, gj, z, levels=levels, cmap="viridis")
        if optimum:
            ax.plot(optimum[names[i]], optimum[names[j]], "r*", ms=12, mec="w")
        ax.set_xlabel(names[i])
        ax.set_ylabel(names[j])
        ax.xaxis.set_major_locator(MaxNLocator(4))
    fig.suptitle(f"{model['response']} over pairs of factors" + (" (optimum marked)" if optimum else ""))
    right = 1.0 - 1.2 / fig.get_figwidth()     # 1.2 in at the right for the colour bar and its labels
    fig.tight_layout(rect=(0.0, 0.0, right, 1.0))
    if cs is not None:
        fig.colorbar(cs, cax=fig.add_axes((right, 0.12, 0.15 / fig.get_figwidth(), 0.76)), label=model["response"])
    return fig


def predicted_vs_simulated_figure(fit: pd.DataFrame, response: str) -> Figure:
    t = fit[fit["response"] == response]
    fig, ax = _fig((5.5, 5.0))
    ax.plot(t["observed"], t["predicted"], "o", color="C0")
    lo, hi = float(min(t["observed"].min(), t["predicted"].min())), float(max(t["observed"].max(), t["predicted"].max()))
    ax.plot([lo, hi], [lo, hi], "k--", lw=1)
    ax.set_xlabel(f"simulated {response}")
    ax.set_ylabel(f"predicted {response}")
    ax.set_title("response surface: design runs")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    return fig


def de_history_figure(history: pd.DataFrame, response: str) -> Figure:
    fig, ax = _fig()
    ax.plot(history["generation"], history["best_f"], "C0.-")
    ax.set_xlabel("generation")
    ax.set_ylabel(f"best objective ({response})")
    ax.set_title("differential evolution: best value per generation")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    return fig


def sweep_figure(sweep: pd.DataFrame) -> Figure:
    """sigma, Fm + 3 sigma and Fm - 3 sigma against speed per variant (the paper's Figs. 8-9), with
    the EN 50119 limits and 70 % of the contact wire's wave speed."""
    fig, (a1, a2) = _fig((11.0, 4.8), 1, 2)
    ok = sweep[sweep["status"] == "ok"]
    for i, (name, t) in enumerate(ok.groupby("variant", sort=False)):
        t = t.sort_values("speed_km_h")
        a1.plot(t["speed_km_h"], t["std_contact_force_N"], "o-", color=f"C{i}", label=name)
        a2.plot(t["speed_km_h"], t["stat_max_contact_force_N"], "o-", color=f"C{i}", label=f"{name}: Fm + 3 sigma")
        a2.plot(t["speed_km_h"], t["stat_min_contact_force_N"], "s--", color=f"C{i}", label=f"{name}: Fm - 3 sigma")
    a2.axhline(EN50119_MAX_N, color="C3", lw=1.2, label="EN 50119 limits")
    a2.axhline(0.0, color="C3", lw=1.2)
    if len(ok):
        r = ok.iloc[0]
        c_kmh = r["speed_km_h"] / r["speed_over_wave_speed"]
        for ax in (a1, a2):
            ax.axvline(0.7 * c_kmh, color="0.4", ls=":", label=f"70 % of wave speed ({0.7 * c_kmh:.0f} km/h)")
    a1.set_ylabel("sigma [N]")
    a2.set_ylabel("statistical max / min [N]")
    for ax in (a1, a2):
        ax.set_xlabel("speed [km/h]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle("speed sweep")
    fig.tight_layout()
    return fig


def receptance_figure(freq_Hz: np.ndarray, H: np.ndarray, resonances_Hz: list[float], title: str,
                      measured: pd.DataFrame | None = None, fitted: np.ndarray | None = None) -> Figure:
    """Magnitude and phase of the head receptance (the paper's Fig. 2)."""
    fig, (a1, a2) = _fig((8.0, 6.0), 2, 1, sharex=True)
    a1.semilogy(freq_Hz, np.abs(H), color="C0", label="model")
    a2.plot(freq_Hz, np.degrees(np.angle(H)), color="C0")
    if measured is not None:
        a1.semilogy(measured["frequency_Hz"], measured["magnitude_m_N"], "k.", ms=3, label="measured")
        if "phase_deg" in measured:
            a2.plot(measured["frequency_Hz"], measured["phase_deg"], "k.", ms=3)
    if fitted is not None:
        a1.semilogy(freq_Hz, np.abs(fitted), color="C3", ls="--", label="fitted")
        a2.plot(freq_Hz, np.degrees(np.angle(fitted)), color="C3", ls="--")
    for f in resonances_Hz:
        a1.axvline(f, color="0.6", ls=":")
        a1.annotate(f"{f:.2f} Hz", (f, a1.get_ylim()[1]), fontsize=7, va="top", rotation=90)
    a1.set_ylabel("|head displacement / force| [m/N]")
    a2.set_ylabel("phase [deg]")
    a2.set_xlabel("frequency [Hz]")
    a1.set_title(title)
    a1.legend(fontsize=8)
    for ax in (a1, a2):
        ax.grid(alpha=0.3)
    fig.tight_layout()
    return fig


# --- global steps: Morris, Sobol', NSGA-II, uncertainty -------------------------------------------

def morris_figure(table: pd.DataFrame, response: str) -> Figure:
    """mu* against sigma (Morris): far right is influential, high up interacting or non-linear."""
    t = table[table["response"] == response]
    fig, ax = _fig((6.5, 5.0))
    ax.errorbar(t["mu_star"], t["sigma"], xerr=t["mu_star_conf"],
                yerr=[t["sigma"] - t["sigma_lo"], t["sigma_hi"] - t["sigma"]], fmt="o", color="C0", ecolor="0.6",
                capsize=3)
    for _, r in t.iterrows():
        ax.annotate(r["factor"], (r["mu_star"], r["sigma"]), textcoords="offset points", xytext=(5, 5))
    lim = max(float(t["mu_star"].max()), float(t["sigma"].max()), 1e-12) * 1.15
    ax.plot([0, lim], [0, lim], "k:", lw=1, label="sigma = mu*")
    ax.set_xlim(0, lim)
    ax.set_ylim(0, lim)
    ax.set_xlabel(f"mu* (mean |elementary effect| of {response}, per unit scaled range)")
    ax.set_ylabel("sigma (spread of the elementary effects)")
    ax.set_title(f"Morris screening of {response}")
    ax.legend(loc="upper left")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    return fig


def sobol_figure(table: pd.DataFrame, response: str) -> Figure:
    """First-order and total Sobol' indices with their confidence intervals, ranked by ST."""
    t = table[table["response"] == response].sort_values("ST", ascending=False)
    fig, ax = _fig((7.0, 4.5))
    x = np.arange(len(t))
    ax.bar(x - 0.2, t["S1"], 0.4, yerr=t["S1_conf"], capsize=3, label="S1 (alone)", color="C0")
    ax.bar(x + 0.2, t["ST"], 0.4, yerr=t["ST_conf"], capsize=3, label="ST (with interactions)", color="C1")
    ax.set_xticks(x, t["factor"])
    ax.set_ylabel("share of the variance")
    ax.set_title(f"Sobol' indices of {response}")
    ax.axhline(0, color="k", lw=0.8)
    ax.legend()
    ax.grid(alpha=0.3, axis="y")
    fig.tight_layout()
    return fig


def pareto_front_figure(outcome) -> Figure:
    """Two objectives: every evaluated point, the feasible ones and the front, the reference designs
    marked. More: parallel coordinates of the front (each objective scaled to its range)."""
    info, ev, front = outcome.info, outcome.evaluations, outcome.pareto
    objs = [o["output"] for o in info["objectives"]]
    marked = pd.DataFrame(info.get("marked") or [])
    if len(objs) == 2:
        fig, ax = _fig((6.5, 5.2))
        ok = ev[ev["status"] == "ok"]
        feas = ok[ok["feasible"].astype(bool)]
        ax.plot(ok[objs[0]], ok[objs[1]], ".", color="0.75", label="evaluated, infeasible" if len(feas) < len(ok)
                else "evaluated")
        if len(feas) < len(ok):
            ax.plot(feas[objs[0]], feas[objs[1]], ".", color="C0", label="evaluated, feasible")
        if len(front):
            f = front.sort_values(objs[0])
            ax.plot(f[objs[0]], f[objs[1]], "o-", color="C3", label="Pareto front")
        for k, (_, m) in enumerate(marked.iterrows()):
            if m.get("status") == "ok":
                ax.plot(m[objs[0]], m[objs[1]], "*" if k == 0 else "D", ms=13 if k == 0 else 8, mec="k",
                        color="gold" if k == 0 else "C2", label=m["design"])
        ax.set_xlabel(objs[0])
        ax.set_ylabel(objs[1])
        ax.legend(fontsize=8)
        ax.grid(alpha=0.3)
        ax.set_title("NSGA-II: the Pareto front" + ("" if len(front) else " (no feasible design)"))
    else:
        fig, ax = _fig((7.5, 4.8))
        data = front if len(front) else ev[ev["status"] == "ok"]
        lo, hi = data[objs].min(), data[objs].max()
        span = (hi - lo).replace(0, 1.0)
        for _, r in data.iterrows():
            ax.plot(range(len(objs)), ((r[objs] - lo) / span).to_numpy(float), "-", color="C3", alpha=0.5)
        for _, m in marked.iterrows():
            if m.get("status") == "ok":
                ax.plot(range(len(objs)), ((m[objs] - lo) / span).to_numpy(float), "k--", lw=2, label=m["design"])
        ax.set_xticks(range(len(objs)), objs, rotation=20)
        ax.set_ylabel("scaled to the front's range")
        ax.set_title("NSGA-II: the Pareto front in parallel coordinates")
        if len(marked):
            ax.legend(fontsize=8)
        ax.grid(alpha=0.3)
    fig.tight_layout()
    return fig


def hypervolume_figure(hv: pd.DataFrame) -> Figure:
    fig, ax = _fig((6.0, 4.0))
    ax.plot(hv["generation"], hv["hypervolume"], "o-")
    ax.set_xlabel("generation")
    ax.set_ylabel("hypervolume of the front")
    ax.set_title("NSGA-II convergence")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    return fig


def uncertainty_figure(outcome) -> Figure:
    outs = list(outcome.table["response"])
    cols = min(3, max(1, len(outs)))
    rows = int(np.ceil(len(outs) / cols))
    fig, axes = _fig((4.2 * cols, 3.4 * rows), rows, cols, squeeze=False)
    ok = outcome.samples[outcome.samples["status"] == "ok"]
    for ax in axes.ravel()[len(outs):]:
        ax.axis("off")
    for ax, (_, r) in zip(axes.ravel(), outcome.table.iterrows(), strict=False):
        v = ok[r["response"]].to_numpy(float)
        ax.hist(v[np.isfinite(v)], bins=min(40, max(8, len(v) // 8)), color="C0", alpha=0.8)
        for q, style in (("p5", ":"), ("p50", "-"), ("p95", ":")):
            ax.axvline(r[q], color="k", ls=style, lw=1)
        ax.set_title(f"{r['response']}: {r['mean']:.4g} +/- {r['std']:.2g}", fontsize=9)
        ax.grid(alpha=0.3)
    fig.suptitle(f"uncertainty of the {outcome.info['design']} ({outcome.info['samples']} samples)")
    fig.tight_layout()
    return fig


# --- comparison with a measured record ------------------------------------------------------------

def comparison_figure(cmp) -> Figure:
    """Force against position: the record and the model, filtered, over the window and a span
    either side; and their power spectral densities and histograms over the window."""
    a, b = cmp.window_m
    fig, axes = plt.subplots(3, 1, figsize=(10.0, 10.0), dpi=DPI)
    ax = axes[0]
    pos = cmp.record.position_m + cmp.offset_m
    span = (b - a)
    view = (pos >= a - span / 2) & (pos <= b + span / 2)
    mview = (cmp.model_position_m >= a - span / 2) & (cmp.model_position_m <= b + span / 2)
    ax.plot(cmp.model_position_m[mview], cmp.model_filtered_N[mview], color="C0", lw=1.2, label="model (0-20 Hz)")
    ax.plot(pos[view], cmp.record_filtered[view], color="C3", lw=1.0, alpha=0.85, label="measured (0-20 Hz)")
    gaps = ~cmp.record.valid & view
    if gaps.any():
        ax.plot(pos[gaps], np.full(int(gaps.sum()), float(np.nanmin(cmp.record_filtered[view]))), "k|", ms=6,
                label="missing samples")
    ax.axvspan(a, b, color="0.93", zorder=0)
    ax.set_xlabel("position [m]")
    ax.set_ylabel("contact force [N]")
    ax.set_title(f"measured beside the model, offset {cmp.offset_m:+.2f} m ({cmp.offset_source})")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    ax = axes[1]
    ax.semilogy(cmp.psd["f_simulated"], cmp.psd["simulated"], color="C0", label="model")
    ax.semilogy(cmp.psd["f_measured"], cmp.psd["measured"], color="C3", label="measured")
    ax.set_xlim(0, 25)
    band = np.concatenate([cmp.psd["simulated"][cmp.psd["f_simulated"] <= 25], cmp.psd["measured"][cmp.psd["f_measured"] <= 25]])
    top = float(np.nanmax(band)) if band.size else 1.0
    ax.set_ylim(top * 1e-5, top * 3)      # the filter's stop band would stretch the axis over 20 decades
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel("PSD [N^2/Hz]")
    ax.set_title("power spectral density over the window (Welch)")
    ax.legend()
    ax.grid(alpha=0.3, which="both")
    ax = axes[2]
    rin = (pos >= a) & (pos <= b) & cmp.record.valid & np.isfinite(cmp.record_filtered)
    min_ = (cmp.model_position_m >= a) & (cmp.model_position_m <= b)
    bins = np.linspace(min(np.nanmin(cmp.record_filtered[rin]), cmp.model_filtered_N[min_].min()),
                       max(np.nanmax(cmp.record_filtered[rin]), cmp.model_filtered_N[min_].max()), 40)
    ax.hist(cmp.model_filtered_N[min_], bins=bins, density=True, alpha=0.6, color="C0", label="model")
    ax.hist(cmp.record_filtered[rin], bins=bins, density=True, alpha=0.6, color="C3", label="measured")
    ax.set_xlabel("contact force (0-20 Hz) [N]")
    ax.set_ylabel("density")
    ax.set_title("distribution over the window")
    ax.legend()
    ax.grid(alpha=0.3)
    fig.tight_layout()
    return fig


def calibration_figure(outcome, runs: pd.DataFrame | None) -> Figure:
    """The misfit of every run against each unknown: a sharp valley where the data pin a value
    down, a flat floor where they cannot tell."""
    names = list(outcome.info["unknowns"])
    fig, axes = _fig((4.2 * len(names), 3.6), 1, len(names), squeeze=False)
    if runs is not None and "misfit" in runs.columns:
        for ax, n in zip(axes.ravel(), names, strict=True):
            ok = runs[np.isfinite(runs["misfit"])]
            ax.semilogy(ok[n], ok["misfit"], ".", color="C0", alpha=0.6)
            ax.axvline(outcome.best[n], color="C3", lw=1.5, label="best")
            ax.set_xlabel(n)
            ax.set_ylabel("misfit")
            row = outcome.spread[outcome.spread["unknown"] == n].iloc[0]
            if "consistent_low" in row:
                ax.axvspan(row["consistent_low"], row["consistent_high"], color="C2", alpha=0.15,
                           label="consistent with the measurement")
            ax.set_title(f"{n}: {row['verdict']}", fontsize=9)
            ax.grid(alpha=0.3, which="both")
    fig.suptitle("calibration: misfit of every run")
    fig.tight_layout()
    return fig


def elasticity_figure(el, title: str) -> Figure:
    """Elasticity along the line, with each span's max, min and uniformity."""
    fig, ax = _fig(SIM_SIZE_IN)
    ax.plot(el.position_m, el.elasticity_mm_N, color="C0", lw=1.2)
    for s in el.spans:
        ax.axvline(s.start_m, color="0.8", lw=0.6, ls=":")
        ax.plot([s.max_at_m], [s.max_mm_N], "v", color="C3", ms=5)
        ax.plot([s.min_at_m], [s.min_mm_N], "^", color="C2", ms=5)
        ax.annotate(f"u = {s.uniformity:.2f}", ((s.start_m + s.end_m) / 2, s.max_mm_N), ha="center", va="bottom",
                    fontsize=7)
    slack = el.slack_droppers > 0
    if np.any(slack):
        ax.plot(el.position_m[slack], el.elasticity_mm_N[slack], ".", color="C1", ms=3, label="a dropper slack")
        ax.legend(fontsize=7)
    ax.set_xlabel("position of the force [m]")
    ax.set_ylabel("elasticity [mm/N]")
    ax.set_title(f"{title}: static elasticity under {el.force_N:g} N")
    ax.set_ylim(0, 1.12 * float(np.max(el.elasticity_mm_N)))
    ax.grid(alpha=0.2)
    fig.tight_layout()
    return fig
