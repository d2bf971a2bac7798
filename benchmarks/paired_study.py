"""Benchmark: a whole ``panto`` command of this tree against another revision's, in alternation.

The command (by default ``panto study paper``, into a new temporary folder each time) is run as a
whole process from this tree and from a git worktree of ``--base`` (made in a temporary folder
and removed at the end, its numba cache with it; each tree's cache filled by one run of each
before any timing), A then B, then B then A, ``--pairs`` times over; printed: each run's wall time
and CPU time (user + system of the command and of its children waited for: workers, plotting
children), the median of each tree, and the median of the pairs' ratios B/A (this tree's over the
base's) with their range, for both (the CPU time counts the work whatever order it runs in; the
wall time counts the waiting too). A pair's two runs are seconds apart, so they share the machine's phase: on this
2-core workspace the same study took 7 - 18 s within one day. What ``bench_study.py`` cannot
show (it times one tree, batched against ``--batch 1``): a change outside the solver's loop, a
study's start, its plots, its workers.

    python benchmarks/paired_study.py --base HEAD~1
    python benchmarks/paired_study.py --base d5924fe --pairs 8
    python benchmarks/paired_study.py --base d5924fe --pairs 3 -- study paper --jobs 1

Uncommitted changes of this tree are measured as they are; the base is the committed revision.
Not a test: nothing here asserts on time.
"""

from __future__ import annotations

import argparse
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

CHILD = ("import sys; sys.path.insert(0, sys.argv[1]); import pantocli; "
         "assert pantocli.__file__.startswith(sys.argv[1]), pantocli.__file__; "
         "from pantocli.cli import entry; sys.argv = ['panto'] + sys.argv[2:]; entry()")


def _run(tree: Path, command: list[str], tmp: Path) -> tuple[float, float]:
    """The command's wall time and its CPU time (user + system, over the process and its children
    that have been waited for: the workers, the plotting children)."""
    out = Path(tempfile.mkdtemp(dir=tmp)) / "out"
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    r = subprocess.run([sys.executable, "-c", CHILD, str(tree), *command, "--out", str(out)],
                       capture_output=True, text=True)
    wall = time.perf_counter() - t0
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = r1.ru_utime + r1.ru_stime - r0.ru_utime - r0.ru_stime
    if r.returncode != 0:
        raise SystemExit(f"{tree}: {' '.join(command)} exited with {r.returncode}:\n{r.stderr[-3000:]}")
    return wall, cpu


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--base", default="HEAD", help="the revision to compare against (a git worktree of it)")
    ap.add_argument("--pairs", type=int, default=6)
    ap.add_argument("command", nargs="*", help="the panto command, after -- (default: study paper)")
    args = ap.parse_args()
    command = args.command or ["study", "paper"]
    with tempfile.TemporaryDirectory() as tmp_:
        tmp = Path(tmp_)
        base = tmp / "base"
        subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", "-f", str(base), args.base],
                       check=True, capture_output=True)
        try:
            rev = subprocess.run(["git", "-C", str(base), "rev-parse", "--short", "HEAD"], check=True,
                                 capture_output=True, text=True).stdout.strip()
            trees = {"A": base, "B": ROOT}
            for name, tree in trees.items():     # the numba caches filled (each tree's own), nothing timed
                print(f"warm-up {name}: {_run(tree, command, tmp)[0]:.2f} s", flush=True)
            walls: dict[str, list[float]] = {"A": [], "B": []}
            cpus: dict[str, list[float]] = {"A": [], "B": []}
            for i in range(args.pairs):
                for name in ("A", "B") if i % 2 == 0 else ("B", "A"):
                    wall, cpu = _run(trees[name], command, tmp)
                    walls[name].append(wall)
                    cpus[name].append(cpu)
                a, b = walls["A"][-1], walls["B"][-1]
                print(f"pair {i + 1}: A {a:6.2f} s  B {b:6.2f} s  B/A {b / a:.3f}   "
                      f"CPU A {cpus['A'][-1]:6.2f} s  B {cpus['B'][-1]:6.2f} s", flush=True)
        finally:
            subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(base)], capture_output=True)
    print(f"\n`panto {' '.join(command)}`, A: {args.base} ({rev}), B: this tree; {args.pairs} pairs in alternation")
    for what, times in (("wall", walls), ("CPU", cpus)):
        ratios = [b / a for a, b in zip(times["A"], times["B"], strict=True)]
        print(f"  {what}: A median {statistics.median(times['A']):.2f} s, B median {statistics.median(times['B']):.2f} s, "
              f"B/A {statistics.median(ratios):.3f} ({min(ratios):.3f} - {max(ratios):.3f})")


if __name__ == "__main__":
    main()
