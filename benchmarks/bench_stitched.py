"""Benchmark: the stitched Re330 line (configs/re330-330.yaml: 15,355 unknowns, the stitch wires'
unknowns renumbered beside their nodes, half-bandwidth 8) in the fast solver's renumbered-band
form, against its simple twin (the stitch droppers hung from the messenger: a banded line of the
same spans, the compiled batched loop), in one process on one core: the time loop, the whole
solve (factorisation, dropper columns, static start, loop), microseconds per step and the ratio.
Both with the Newmark and the HHT integrator.

    python benchmarks/bench_stitched.py

Not a test: nothing here asserts on time.
"""

from __future__ import annotations

import os

for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ[var] = "1"

import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from pantocli.config.loader import load_config  # noqa: E402
from pantocli.model.system import build_system  # noqa: E402
from pantocli.solve.fast import simulate_fast  # noqa: E402

SIMPLE = {"catenary.stitch_wire": None,            # as benchmarks/real_lines.py's simple twin
          "catenary.dropper_positions_m": [4.5, 9.0, 18.4, 27.8, 37.2, 46.6, 56.0, 60.5]}


def timed(over: dict, repeat: int = 3):
    cfg = load_config(ROOT / "configs" / "re330-330.yaml", over)
    system = build_system(cfg, cfg.run.speeds_km_h[0])
    simulate_fast(system)           # compile or load the numba cache
    best_loop = best_solve = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        res = simulate_fast(system)
        best_solve = min(best_solve, time.perf_counter() - t0)
        best_loop = min(best_loop, res.loop_time_s)
    return system.n, len(res.t_s) - 1, res.solver, best_loop, best_solve


def main() -> None:
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})
    print(f"{'':34s}{'unknowns':>9s}{'steps':>7s}{'loop [s]':>10s}{'solve [s]':>10s}{'us/step':>9s}  solver")
    for integ in ("newmark", "hht"):
        rows = {}
        for label, over in (("Re330 stitched", {}), ("Re330 made simple", SIMPLE)):
            n, steps, solver, loop, solve = timed({**over, "run.integrator": integ})
            rows[label] = loop / steps
            print(f"{label + ' (' + integ + ')':34s}{n:9d}{steps:7d}{loop:10.3f}{solve:10.3f}"
                  f"{loop / steps * 1e6:9.1f}  {solver}", flush=True)
        print(f"  stitched against simple, per step ({integ}): "
              f"{rows['Re330 stitched'] / rows['Re330 made simple']:.2f}x")


if __name__ == "__main__":
    main()
