"""Benchmark: where `panto simulate configs/s50-1-305.yaml` spends the time outside its time loop.

Each stage is timed in a fresh interpreter (so an import is not already cached by an earlier
one), best of 3, one core: the interpreter itself; importing numpy; numba and the numpy support
it registers (imported with pantocli's kernels module less the kernels' load); scipy's sparse and
linear algebra; pydantic, yaml and click; then, in one process, importing pantocli, loading the
config, building the catenary, loading the compiled kernels, the run less its time loop, the time
loop, and writing the CSV and JSON (the kernels are loaded by a tiny run first, so the seed run's figures are its own).
Prints each figure and its share of the whole process's wall time measured here.

    python benchmarks/bench_startup.py

Not a test: nothing here asserts on time.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
ENV = {**os.environ, "PYTHONPATH": str(ROOT), "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}

IMPORTS = {
    "python itself": "pass",
    "numpy": "import numpy",
    "numba (import only; its registries load at the first call)": "import numpy, numba",
    "scipy.sparse + scipy.linalg": "import numpy, scipy.sparse, scipy.sparse.linalg, scipy.linalg",
    "pydantic + yaml + click": "import pydantic, yaml, click",
}

STAGES = """
import time, tempfile
t0 = time.perf_counter()
from pantocli.config.loader import load_config
from pantocli.model.catenary import build_catenary
from pantocli.model.system import build_system
from pantocli.solve.fast import simulate_fast
from pantocli.simulation import simulate
from pantocli.io.results import write_simulation
t1 = time.perf_counter()
cfg = load_config("configs/s50-1-305.yaml")
t2 = time.perf_counter()
cat = build_catenary(cfg.catenary, cfg.run)
t3 = time.perf_counter()
tiny = load_config("tests/data/tiny.yaml")
simulate_fast(build_system(tiny, 250.0))           # loading the compiled kernels (a tiny 3-span run)
t4 = time.perf_counter()
out = simulate(cfg)
t5 = time.perf_counter()
write_simulation(out, tempfile.mkdtemp(), "configs/s50-1-305.yaml")
t6 = time.perf_counter()
loop = out.speeds[0].result.loop_time_s
print(t1 - t0, t2 - t1, t3 - t2, t4 - t3, (t5 - t4) - loop, loop, t6 - t5)
"""


def best_of(cmd: list[str], n: int = 3) -> float:
    walls = []
    for _ in range(n):
        t0 = time.perf_counter()
        subprocess.run(cmd, cwd=ROOT, env=ENV, check=True, capture_output=True)
        walls.append(time.perf_counter() - t0)
    return min(walls)


def main() -> None:
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})
    base = best_of([sys.executable, "-c", "pass"])
    rows = [("python itself", base)]
    for label, code in list(IMPORTS.items())[1:]:
        rows.append((label, best_of([sys.executable, "-c", code]) - base))
    best = None
    for _ in range(3):
        r = subprocess.run([sys.executable, "-c", STAGES], cwd=ROOT, env=ENV, check=True, capture_output=True, text=True)
        vals = [float(v) for v in r.stdout.split()]
        best = vals if best is None else [min(a, b) for a, b in zip(best, vals, strict=True)]
    labels = ["importing pantocli's simulate path (all of the above and pantocli)", "loading the config",
              "building the catenary", "loading the compiled kernels (a tiny 3-span run)",
              "the full run less its time loop (static start, filter, statistics)", "the time loop",
              "writing the CSV and JSON"]
    panto = Path(sys.executable).with_name("panto")
    whole = best_of([str(panto), "simulate", "configs/s50-1-305.yaml", "--quiet", "--out", tempfile.mkdtemp()])
    print(f"whole `panto simulate configs/s50-1-305.yaml` process (warm caches, best of 3): {whole:.2f} s")
    print(f"{'stage':72s}{'s':>7s}{'share':>8s}")
    print("each import alone, in a fresh interpreter (beyond the interpreter's own start):")
    for label, v in rows:
        print(f"  {label:70s}{v:7.3f}{100 * v / whole:7.1f}%")
    print("one process, stage by stage (the imports above overlap the first line):")
    for label, v in zip(labels, best, strict=True):
        print(f"  {label:70s}{v:7.3f}{100 * v / whole:7.1f}%")
    print(f"{'outside the time loop':72s}{whole - best[5]:7.3f}{100 * (whole - best[5]) / whole:7.1f}%")


if __name__ == "__main__":
    main()
