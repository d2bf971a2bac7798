"""The README's "Overlaps" figures, printed from the model (not a test; nothing here is timed).

The seed case's line built as two tension sections with a three-span overlap
(configs/s50-1-overlap-305.yaml) against the plain line (configs/s50-1-305.yaml), the seed
paper's pantograph at 305 km/h, over the overlap's three spans (350 - 500 m), its middle span
where the head passes from one wire to the other (400 - 450 m), and a stretch before it
(200 - 350 m): the statistics of the total contact force, the EN 50119 verdicts, each wire's share,
and the static forces on the two wires at the middle of the overlap. Draws the README figure
(docs/figures/overlap-contact-forces.png): each wire's force and height through the overlap, and
the total, beside the plain line's.

    python benchmarks/overlaps.py [--figure PATH]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from pantocli.config.loader import load_config  # noqa: E402
from pantocli.model.system import build_system  # noqa: E402
from pantocli.post.statistics import checks, statistics  # noqa: E402
from pantocli.simulation import simulate  # noqa: E402
from pantocli.solve.common import contact_matrix, static_state  # noqa: E402

WINDOWS = {"before the overlap (200 - 350 m)": (200.0, 350.0), "the overlap (350 - 500 m)": (350.0, 500.0),
           "its middle span (400 - 450 m)": (400.0, 450.0)}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--figure", default=str(ROOT / "docs" / "figures" / "overlap-contact-forces.png"))
    args = ap.parse_args()
    over = load_config(ROOT / "configs" / "s50-1-overlap-305.yaml")
    plain = load_config(ROOT / "configs" / "s50-1-305.yaml", {"run.window_spans": [8, 10]})
    runs = {"plain line": simulate(plain).speeds[0], "overlap": simulate(over).speeds[0]}
    cfgs = {"plain line": plain, "overlap": over}
    v = over.run.speeds_km_h[0]
    print(f"seed pantograph at {v:g} km/h; statistics of the total contact force (0-20 Hz), EN 50119 verdict")
    print(f"{'window':34s} {'line':11s} {'Fm':>7s} {'sigma':>7s} {'Fm+3s':>7s} {'Fm-3s':>7s} {'max':>7s} "
          f"{'min':>7s} {'uplift':>7s}  EN 50119")
    table = {}
    for wname, win in WINDOWS.items():
        for name, sp in runs.items():
            st = statistics(cfgs[name], sp.result, sp.filtered_N, 0, window=win)
            ok = checks(cfgs[name], st, v)["en50119_pass"]
            table[(wname, name)] = st
            print(f"{wname:34s} {name:11s} {st.mean_contact_force_N:7.1f} {st.std_contact_force_N:7.1f} "
                  f"{st.stat_max_contact_force_N:7.1f} {st.stat_min_contact_force_N:7.1f} {st.max_contact_force_N:7.1f} "
                  f"{st.min_contact_force_N:7.1f} {st.max_support_uplift_mm:7.1f}  {'pass' if ok else 'FAIL'}")
        a, b = table[(wname, "plain line")], table[(wname, "overlap")]
        print(f"{'':34s} {'change':11s} {b.mean_contact_force_N - a.mean_contact_force_N:+7.1f} "
              f"{100 * (b.std_contact_force_N / a.std_contact_force_N - 1):+6.1f}% "
              f"{b.stat_max_contact_force_N - a.stat_max_contact_force_N:+7.1f} "
              f"{b.stat_min_contact_force_N - a.stat_min_contact_force_N:+7.1f} "
              f"{b.max_contact_force_N - a.max_contact_force_N:+7.1f} {b.min_contact_force_N - a.min_contact_force_N:+7.1f}")
    res = runs["overlap"].result
    x = res.position_m[:, 0]
    both = (res.wire_force_N[:, 0, :] > 0).all(axis=1)
    print(f"the head touches both wires from {x[both].min():.1f} to {x[both].max():.1f} m "
          f"({both.sum()} steps, {100 * both.mean():.1f} % of the run); raw loss of contact in the middle span: "
          f"{table[('its middle span (400 - 450 m)', 'overlap')].loss_of_contact_percent:.1f} % "
          f"(plain line {table[('its middle span (400 - 450 m)', 'plain line')].loss_of_contact_percent:.1f} %)")
    for xs in (415.0, 425.0, 435.0):
        c = over.updated({"run.start_position_m": xs, "run.end_position_m": xs + 1.0, "run.window_spans": None,
                          "run.window_m": [xs, xs + 1.0]})
        s = build_system(c, v)
        u = static_state(s)
        f = c.run.contact_stiffness_N_m * np.maximum(
            contact_matrix(s, s.positions_m(0.0)) @ u - s.contact_gap_m(s.positions_m(0.0)), 0.0)
        print(f"static, pantograph standing at {xs:g} m: wire A {f[0]:6.2f} N, wire B {f[1]:6.2f} N, sum {f.sum():.6f} N "
              f"(static uplift {c.pantograph.static_force_N:g} N)")
    _figure(runs, Path(args.figure))
    print(f"figure: {args.figure}")


def _figure(runs, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    res, pl = runs["overlap"].result, runs["plain line"]
    x = res.position_m[:, 0]
    on = (x >= 320.0) & (x <= 530.0)
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(10, 6.5), sharex=True, gridspec_kw={"height_ratios": [2, 1]})
    a1.plot(pl.result.position_m[on, 0], pl.filtered_N[on, 0], color="0.6", lw=1.0, label="plain line: total (0-20 Hz)")
    a1.plot(x[on], runs["overlap"].filtered_N[on, 0], color="k", lw=1.3, label="overlap: total (0-20 Hz)")
    for w, name in enumerate(res.wire_names):
        a1.plot(x[on], res.wire_force_N[on, 0, w], color=f"C{w}", lw=0.7, label=f"overlap: wire {name} (raw)")
    a1.axvspan(350, 500, color="C2", alpha=0.08, label="overlap's three spans")
    a1.axhline(0.0, color="k", lw=0.5)
    a1.set_ylabel("contact force [N]")
    a1.legend(fontsize=7, ncol=3, loc="upper left")
    a1.set_title("seed pantograph at 305 km/h through a three-span overlap (configs/s50-1-overlap-305.yaml)")
    a2.plot(x[on], 1e3 * res.head_displacement_m[on, 0], color="k", lw=1.0, label="head")
    for w, name in enumerate(res.wire_names):
        a2.plot(x[on], 1e3 * res.wire_height_m[on, 0, w], color=f"C{w}", lw=0.9, ls="--",
                label=f"wire {name} where the head passes")
    a2.set_ylim(-20, 200)
    a2.set_ylabel("height [mm]")
    a2.set_xlabel("pantograph position [m]")
    a2.legend(fontsize=7, ncol=3, loc="upper left")
    for ax in (a1, a2):
        for xs in range(350, 551, 50):
            ax.axvline(xs, color="0.85", lw=0.6, ls=":")
        ax.grid(alpha=0.2)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)


if __name__ == "__main__":
    main()
