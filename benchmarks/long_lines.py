"""Benchmark: the seed case on longer lines (13, 26, 52 and 104 spans of the same line; the
pantograph travels the whole line), one core, each in a fresh process: the catenary's build, its
factorisation (with the dropper columns), the time loop, the whole run as ``panto simulate`` does
it (post-processing and writing the CSV files included) and the process's peak resident memory.
Each line is solved whole (exact) and with ``run.moving_window: {}`` (the defaults: 400 m behind
and 500 m ahead of the pantograph, the far field left out); the window's statistics are printed against
the whole line's, with the window's horizon (:func:`pantocli.simulation.window_horizon_m`: up to
there the window is the whole line's to round-off, past it approximate) against the evaluation
window's end. Then the time loop per metre travelled against the 13-span whole line, and the
longest line's solve time against the 13-span line's. ``--edges fixed``: the window's fixed ends.

    python benchmarks/long_lines.py [--spans 13 26 52 104] [--modes whole window] [--config s50-1-305.yaml]
    python benchmarks/long_lines.py --lines 13:whole 104:window --repeat 5

``--lines``: the runs as SPANS:MODE pairs instead of every mode of every span (the issue's
figure: the 104-span line windowed against the 13-span line solved whole). ``--repeat N``: the
whole list N times over, in turn (the machine's speed drifts within minutes: each round's ratio
compares runs made one after the other), then the median of each figure and of the rounds'
ratios.

``--config re330-330.yaml``: the stitched Re330 in the renumbered-band form.

Not a test: nothing here asserts on time.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

CHILD = r"""
import json, os, resource, sys, tempfile, time
os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})
sys.path.insert(0, sys.argv[1])
from pantocli.config.loader import load_config
from pantocli.model.catenary import build_catenary
from pantocli.model.system import build_system
from pantocli.solve.common import Integrator
from pantocli.solve.fast import factorise, simulate_batch
from pantocli.api import simulate
from pantocli.simulation import window_horizon_m
n = int(sys.argv[2])
over = {"catenary.n_spans": n, **({"run.moving_window": {"edges": sys.argv[5]}} if sys.argv[3] == "window" else {})}
cfg = load_config(os.path.join(sys.argv[1], "configs", sys.argv[4]), over)
t0 = time.perf_counter(); cat = build_catenary(cfg.catenary, cfg.run); t_build = time.perf_counter() - t0
v = cfg.run.speeds_km_h[0]
system = build_system(cfg, v, cat)
it = Integrator.from_run(cfg.run.integrator, cfg.run.hht_alpha, cfg.run.time_step_s)
t_factor = float("nan")      # a stitched line's renumbered band is factorised inside its solve
if system.cat.banded:
    t0 = time.perf_counter(); factorise(system, it); t_factor = time.perf_counter() - t0
simulate_batch([build_system(load_config(os.path.join(sys.argv[1], "configs", sys.argv[4])), v)])  # compile
t0 = time.perf_counter(); res = simulate_batch([system])[0]; t_solve = time.perf_counter() - t0
t0 = time.perf_counter()
sim = simulate(cfg)
sim.write(tempfile.mkdtemp())
t_whole = time.perf_counter() - t0
st = sim.statistics.iloc[0]
print(json.dumps({"spans": n, "mode": sys.argv[3], "Fm_N": float(st["mean_contact_force_N"]),
                  "sd_N": float(st["std_contact_force_N"]), "unknowns": system.n, "steps": len(res.t_s) - 1, "build_s": t_build,
                  "factor_s": t_factor, "loop_s": res.loop_time_s, "solve_s": t_solve, "whole_s": t_whole,
                  "travel_m": float(res.position_m[-1, 0] - res.position_m[0, 0]),
                  "horizon_m": window_horizon_m(cfg, v), "evaluation_end_m": cfg.window_m()[1],
                  "peak_MiB": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}))
"""


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--spans", type=int, nargs="+", default=[13, 26, 52, 104])
    ap.add_argument("--modes", nargs="+", choices=["whole", "window"], default=["whole", "window"])
    ap.add_argument("--config", default="s50-1-305.yaml", help="a shipped config (configs/): the line made longer")
    ap.add_argument("--lines", nargs="+", default=None, metavar="SPANS:MODE",
                    help="the runs as spans:mode pairs (instead of --spans x --modes)")
    ap.add_argument("--repeat", type=int, default=1, help="run the list this many times in turn; medians")
    ap.add_argument("--edges", choices=["absorbing", "fixed"], default="absorbing", help="the moving window's ends")
    args = ap.parse_args()
    if args.lines:
        args.runs = [(int(a), b) for a, b in (x.split(":") for x in args.lines)]
    else:
        args.runs = [(n, mode) for n in args.spans for mode in args.modes]
    env = {**os.environ, **{v: "1" for v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS",
                                              "NUMBA_NUM_THREADS")}}
    print(f"{'spans':>5s}{'mode':>8s}{'unknowns':>10s}{'steps':>8s}{'build [s]':>10s}{'factor [s]':>11s}"
          f"{'loop [s]':>10s}{'solve [s]':>10s}{'whole [s]':>10s}{'peak [MiB]':>11s}{'loop/m vs 13':>13s}"
          f"{'Fm, sd vs whole':>22s}")
    rounds: list[dict[tuple[int, str], dict]] = []
    for _ in range(args.repeat):
        rows = {}
        rounds.append(rows)
        _one_round(args, env, rows)
    if args.repeat > 1:
        _medians(args, rounds)


def _one_round(args, env, rows: dict[tuple[int, str], dict]) -> None:
    """Each line of the list in a fresh process, one after the other; the ratios of this round."""
    first = None
    for n, mode in args.runs:
        out = subprocess.run([sys.executable, "-c", CHILD, str(ROOT), str(n), mode, args.config, args.edges],
                             capture_output=True, text=True, check=True, env=env)
        r = json.loads(out.stdout.strip().splitlines()[-1])
        rows[n, mode] = r
        first = first or r
        per_m = r["loop_s"] / r["travel_m"] / (first["loop_s"] / first["travel_m"])
        ref = rows.get((n, "whole"))
        diff = (f"{100 * (r['Fm_N'] / ref['Fm_N'] - 1):+.5f}%, {100 * (r['sd_N'] / ref['sd_N'] - 1):+.5f}%"
                if ref is not None and mode == "window" else "")
        print(f"{r['spans']:5d}{mode:>8s}{r['unknowns']:10d}{r['steps']:8d}{r['build_s']:10.2f}"
              f"{r['factor_s']:11.2f}{r['loop_s']:10.2f}{r['solve_s']:10.2f}{r['whole_s']:10.2f}"
              f"{r['peak_MiB']:11.1f}{per_m:12.2f}x{diff:>22s}", flush=True)
        if mode == "window":
            where = "within" if r["evaluation_end_m"] <= r["horizon_m"] else "PAST"
            print(f"{'':13s}the window exact up to x = {r['horizon_m']:.0f} m (its horizon); the evaluation window "
                  f"ends at {r['evaluation_end_m']:g} m, {where} it; the run travels {r['travel_m']:.0f} m", flush=True)
    for b in _longest(args, rows):
        print(f"{b['spans']} spans ({b['mode']}) against {first['spans']} spans ({first['mode']}): solve "
              f"{b['solve_s'] / first['solve_s']:.1f}x, loop {b['loop_s'] / first['loop_s']:.1f}x for "
              f"{b['travel_m'] / first['travel_m']:.1f}x the distance travelled")


def _longest(args, rows: dict[tuple[int, str], dict]) -> list[dict]:
    """The runs of the longest line (other than the first run, the baseline)."""
    top = max(n for n, _ in args.runs)
    return [rows[k] for k in args.runs if k[0] == top and k != args.runs[0]]


def _medians(args, rounds: list[dict[tuple[int, str], dict]]) -> None:
    """The median of each line's loop and solve time over the rounds, and of the rounds' ratios of
    the longest line's solve to the first run's."""
    med = statistics.median
    print(f"\nmedians of {len(rounds)} rounds:")
    for key in args.runs:
        rs = [r[key] for r in rounds]
        print(f"{key[0]:5d}{key[1]:>8s}  loop {med(r['loop_s'] for r in rs):7.2f} s  solve "
              f"{med(r['solve_s'] for r in rs):7.2f} s  peak {max(r['peak_MiB'] for r in rs):7.1f} MiB")
    a = args.runs[0]
    for b in _longest(args, rounds[0]):
        key = (b["spans"], b["mode"])
        ratios = sorted(r[key]["solve_s"] / r[a]["solve_s"] for r in rounds)
        print(f"{key[0]} spans ({key[1]}) against {a[0]} spans ({a[1]}), solve: median {med(ratios):.1f}x "
              f"(rounds, sorted: {', '.join(f'{x:.1f}' for x in ratios)})")


if __name__ == "__main__":
    main()
