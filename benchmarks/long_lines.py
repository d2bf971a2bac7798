"""Benchmark: the seed case on longer lines (13, 26, 52 and 104 spans of the same line; the
pantograph travels the whole line), one core, each in a fresh process: the catenary's build, its
factorisation (with the dropper columns), the time loop, the whole run as ``panto simulate`` does
it (post-processing and writing the CSV files included) and the process's peak resident memory.
Then the time loop per metre travelled against the 13-span line.

    python benchmarks/long_lines.py [--spans 13 26 52 104]

Not a test: nothing here asserts on time.
"""

from __future__ import annotations

import argparse
import json
import os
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
n = int(sys.argv[2])
cfg = load_config(os.path.join(sys.argv[1], "configs", "s50-1-305.yaml"), {"catenary.n_spans": n})
t0 = time.perf_counter(); cat = build_catenary(cfg.catenary, cfg.run); t_build = time.perf_counter() - t0
system = build_system(cfg, 305.0, cat)
it = Integrator.from_run(cfg.run.integrator, cfg.run.hht_alpha, cfg.run.time_step_s)
t0 = time.perf_counter(); factorise(system, it); t_factor = time.perf_counter() - t0
simulate_batch([build_system(load_config(os.path.join(sys.argv[1], "configs", "s50-1-305.yaml")), 305.0)])  # compile
t0 = time.perf_counter(); res = simulate_batch([system])[0]; t_solve = time.perf_counter() - t0
t0 = time.perf_counter()
sim = simulate(cfg)
sim.write(tempfile.mkdtemp())
t_whole = time.perf_counter() - t0
print(json.dumps({"spans": n, "unknowns": system.n, "steps": len(res.t_s) - 1, "build_s": t_build,
                  "factor_s": t_factor, "loop_s": res.loop_time_s, "solve_s": t_solve, "whole_s": t_whole,
                  "travel_m": float(res.position_m[-1, 0] - res.position_m[0, 0]),
                  "peak_MiB": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}))
"""


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--spans", type=int, nargs="+", default=[13, 26, 52, 104])
    args = ap.parse_args()
    env = {**os.environ, **{v: "1" for v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS",
                                              "NUMBA_NUM_THREADS")}}
    rows = []
    print(f"{'spans':>5s}{'unknowns':>10s}{'steps':>8s}{'build [s]':>10s}{'factor [s]':>11s}{'loop [s]':>10s}"
          f"{'solve [s]':>10s}{'whole [s]':>10s}{'peak [MiB]':>11s}{'loop/m vs 13':>13s}")
    for n in args.spans:
        out = subprocess.run([sys.executable, "-c", CHILD, str(ROOT), str(n)], capture_output=True, text=True,
                             check=True, env=env)
        r = json.loads(out.stdout.strip().splitlines()[-1])
        rows.append(r)
        per_m = r["loop_s"] / r["travel_m"] / (rows[0]["loop_s"] / rows[0]["travel_m"])
        print(f"{r['spans']:5d}{r['unknowns']:10d}{r['steps']:8d}{r['build_s']:10.2f}{r['factor_s']:11.2f}"
              f"{r['loop_s']:10.2f}{r['solve_s']:10.2f}{r['whole_s']:10.2f}{r['peak_MiB']:11.1f}{per_m:12.2f}x")
    if len(rows) > 1:
        a, b = rows[0], rows[-1]
        print(f"{b['spans']} spans against {a['spans']}: solve {b['solve_s'] / a['solve_s']:.1f}x for "
              f"{b['travel_m'] / a['travel_m']:.1f}x the distance travelled")


if __name__ == "__main__":
    main()
