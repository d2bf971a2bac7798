"""Benchmark: a moving window's statistics against the whole line's on a long run, with the
window's horizon and its time loop against the whole line's (one process).

Up to its horizon (:func:`pantocli.simulation.window_horizon_m`) a windowed run is the whole
line's to round-off; past it what the run sends out comes back from the window's ends, or is
missing from the line beyond them, and the statistics are approximate. This prints, for each
window, how far off they are over an evaluation window of your choosing: the check to make once
on a line of your own before trusting a window over a run as long as the one you mean to make.

    python benchmarks/window_accuracy.py --spans 80 --window-spans 70 71 --end-m 3700 \\
        --windows 400/500 1000/1200 1200/1200
    python benchmarks/window_accuracy.py --spans 104 --window-spans 99 100 --end-m 5100 \\
        --windows 400/500 1000/1500 1500/2000
    python benchmarks/window_accuracy.py --edges fixed ...

Not a test: nothing here asserts (the claims are tests/validation/test_moving_window.py's).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from pantocli.config.loader import load_config  # noqa: E402
from pantocli.model.system import build_system  # noqa: E402
from pantocli.simulation import evaluate, window_horizon_m  # noqa: E402
from pantocli.solve.fast import simulate_fast  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--config", default="s50-1-305.yaml", help="a shipped config (configs/)")
    ap.add_argument("--spans", type=int, default=80, help="the line made this many spans long")
    ap.add_argument("--window-spans", type=int, nargs=2, default=[70, 71], help="the evaluation window")
    ap.add_argument("--end-m", type=float, default=3700.0, help="the leading pantograph's last position [m]")
    ap.add_argument("--speed-km-h", type=float, default=None, help="the speed (default: the config's first)")
    ap.add_argument("--windows", nargs="+", default=["400/500"], metavar="BEHIND/AHEAD",
                    help="the windows, behind_m/ahead_m")
    ap.add_argument("--edges", choices=["absorbing", "fixed"], default="absorbing")
    args = ap.parse_args()
    whole = load_config(ROOT / "configs" / args.config, {
        "catenary.n_spans": args.spans, "run.window_spans": list(args.window_spans), "run.end_position_m": args.end_m})
    v = args.speed_km_h or whole.run.speeds_km_h[0]

    def run(cfg):
        r = simulate_fast(build_system(cfg, v))
        return r.loop_time_s, evaluate(cfg, v, r, 0.0, 0.0).pantographs[0].statistics.as_dict()

    t_whole, ref = run(whole)
    a, b = whole.window_m()
    print(f"{args.config} on {args.spans} spans at {v:g} km/h, evaluation window {a:g} - {b:g} m: "
          f"the whole line's loop {t_whole:.2f} s", flush=True)
    print(f"{'window [m]':>14s}{'edges':>11s}{'loop [s]':>10s}{'vs whole':>10s}{'horizon [m]':>13s}"
          f"{'sigma off':>12s}{'worst statistic off':>34s}")
    for w in args.windows:
        behind, ahead = (float(x) for x in w.split("/"))
        cfg = whole.updated({"run.moving_window": {"behind_m": behind, "ahead_m": ahead, "edges": args.edges}})
        t, got = run(cfg)
        worst, name = max((abs(got[k] / ref[k] - 1.0), k) for k in ref if abs(ref[k]) > 1e-12)
        sigma = got["std_contact_force_N"] / ref["std_contact_force_N"] - 1.0
        print(f"{w:>14s}{args.edges:>11s}{t:10.2f}{t / t_whole:9.2f}x{window_horizon_m(cfg, v):13.0f}"
              f"{sigma:+12.2e}{worst:>10.2e} ({name})", flush=True)


if __name__ == "__main__":
    main()
