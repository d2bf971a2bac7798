"""Benchmark: this tree against another revision, the cases timed in alternation, one core.

Two worker processes stay up for the whole call, one on this tree and one on a git worktree of
``--base`` (made in a temporary folder and removed at the end), each with its own numba cache,
both pinned to the same core; each case is built and compiled in both before any timing. Then
every case is timed once in each worker, A then B, then B then A, ``--pairs`` times over, and
each pair's ratio B/A (this tree's time over the base's) is taken: the two runs of a pair are
seconds apart, so they share the machine's phase, where separate calls (or the rounds of
``bench_batch.py --rounds``, a minute apart) do not: on this 2-core workspace the speed swings by
up to 2.5x within minutes. Printed per case: the median time of each tree (us a variant-step of
the time loop), the median of the pairs' ratios with their range, and the same for the loop's
stages (``pantocli.solve.kernels.STAGES``), so that a change is seen in the stage it moves, and
the batch's set-up (its time outside the loop: static starts, factorisations, results; in ms a
batch, with no static start cached from an earlier batch).

    python benchmarks/paired.py --base HEAD~1
    python benchmarks/paired.py --base a10bebc --pairs 20 --cases pantograph:1 pantograph:8 catenary:8
    python benchmarks/paired.py --base HEAD --cases window:1 --spans 104

Cases are ``KIND:N`` of ``bench_batch.py``'s kinds (pantograph, catenary, irregular-line,
mixed-speed: N variants in one batch; pantograph:1 is the single run) on the seed case, or
``window:1``, the seed case's line made ``--spans`` long and solved in the default moving window.
Uncommitted changes of this tree are measured as they are; the base is the committed revision.

Not a test: nothing here asserts on time.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

CHILD = r"""
import json, os, sys
for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ[var] = "1"
os.sched_setaffinity(0, {int(sys.argv[2])})
root = sys.argv[1]
sys.path.insert(0, os.path.join(root, "benchmarks"))
sys.path.insert(0, root)
from bench_batch import variants, load_config, ROOT
from pantocli.model.system import build_system
from pantocli.solve.fast import simulate_batch
cfg = load_config(ROOT / "configs" / "s50-1-305.yaml")
spans = int(sys.argv[3])
cases = {}
for spec in sys.argv[4:]:
    kind, n = spec.split(":")
    if kind == "window":
        c = load_config(ROOT / "configs" / "s50-1-305.yaml", {"catenary.n_spans": spans, "run.moving_window": {}})
        cases[spec] = [build_system(c, c.run.speeds_km_h[0])] * int(n)
    else:
        cases[spec] = variants(cfg, kind, int(n))
    simulate_batch(cases[spec])          # compiled (or loaded from this tree's cache) before timing
print("ready", flush=True)
import time
import pantocli.solve.common as common
for line in sys.stdin:
    systems = cases[line.strip()]
    getattr(common, "_STATIC", {}).clear()     # no static start cached from an earlier batch (a first batch)
    t0 = time.perf_counter()
    res = simulate_batch(systems)
    total = time.perf_counter() - t0
    steps = len(res[0].t_s) - 1
    print(json.dumps([res[0].loop_time_s / steps * 1e6] + [v / steps * 1e6 for v in res[0].stage_time_s]
                     + [(total - res[0].loop_time_s * len(systems)) * 1e3]), flush=True)
"""


def _worker(root: Path, cache: str, cpu: int, spans: int, cases: list[str]) -> subprocess.Popen:
    p = subprocess.Popen([sys.executable, "-c", CHILD, str(root), str(cpu), str(spans), *cases],
                         stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True,
                         env={**os.environ, "NUMBA_CACHE_DIR": cache})
    if p.stdout.readline().strip() != "ready":
        raise SystemExit(f"the worker on {root} did not start")
    return p


def _ask(p: subprocess.Popen, case: str) -> list[float]:
    p.stdin.write(case + "\n")
    p.stdin.flush()
    return json.loads(p.stdout.readline())


def main() -> None:
    from pantocli.solve.kernels import STAGES

    ap = argparse.ArgumentParser()
    ap.add_argument("--base", default="HEAD", help="the revision to compare against (a git worktree of it)")
    ap.add_argument("--pairs", type=int, default=12)
    ap.add_argument("--cases", nargs="+", default=["pantograph:1", "pantograph:8", "catenary:8"], metavar="KIND:N")
    ap.add_argument("--spans", type=int, default=104, help="the line's length for window:N cases")
    args = ap.parse_args()
    cpu = max(os.sched_getaffinity(0))
    with tempfile.TemporaryDirectory() as tmp:
        base = Path(tmp) / "base"
        subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", "-f", str(base), args.base],
                       check=True, capture_output=True)
        try:
            rev = subprocess.run(["git", "-C", str(base), "rev-parse", "--short", "HEAD"], check=True,
                                 capture_output=True, text=True).stdout.strip()
            a = _worker(base, str(Path(tmp) / "cache-a"), cpu, args.spans, args.cases)
            b = _worker(ROOT, str(Path(tmp) / "cache-b"), cpu, args.spans, args.cases)
            got: dict[str, tuple[list, list]] = {c: ([], []) for c in args.cases}
            for i in range(args.pairs):
                for case in args.cases:
                    first, second = (a, b) if i % 2 == 0 else (b, a)
                    r1, r2 = _ask(first, case), _ask(second, case)
                    ra, rb = (r1, r2) if first is a else (r2, r1)
                    got[case][0].append(ra)
                    got[case][1].append(rb)
            for p in (a, b):
                p.stdin.close()
                p.wait()
        finally:
            subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(base)], capture_output=True)
    print(f"A: {args.base} ({rev}), B: this tree; {args.pairs} pairs in alternation, one core "
          "(us per variant-step of the time loop and its stages; set-up: ms a batch outside the loop, the "
          "static starts, factorisations and results, none cached from an earlier batch; B/A: the median of "
          "the pairs' ratios, their range)")
    names = ["loop"] + [s.split()[0] for s in STAGES] + ["set-up"]
    for case, (ra, rb) in got.items():
        print(f"\n{case}")
        for k, name in enumerate(names):
            ratios = [y[k] / x[k] for x, y in zip(ra, rb, strict=True) if x[k] > 0]
            ma, mb = statistics.median(x[k] for x in ra), statistics.median(y[k] for y in rb)
            print(f"  {name:12s} A {ma:8.2f}  B {mb:8.2f}  B/A {statistics.median(ratios):6.3f} "
                  f"({min(ratios):.2f} - {max(ratios):.2f})")


if __name__ == "__main__":
    main()
