"""Benchmark: the 43-run central composite design of studies/ccd.yaml on the seed case, one run at
a time (``--batch 1``, today's path before batching) and batched, both with ``--jobs 2``, in the
same process; the speed sweep of studies/speed-sweep.yaml (16 runs: 2 variants at 8 speeds, which
share batches since lanes may run at different speeds) both ways; then ``panto study paper`` end to
end both ways (subprocesses, warm caches).

    python benchmarks/bench_study.py [--skip-paper] [--rounds N]

With ``--rounds N`` each comparison runs N times in turn (the order swapped every round), and the
medians and the median of the rounds' ratios are printed: the speed sweep's two runs are 1 - 4 s,
so one pair of them swings with the machine's phase.

Not a test: nothing here asserts on time. Uses temporary output folders.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from pantocli.steps.context import StudyContext  # noqa: E402
from pantocli.steps.registry import run_step  # noqa: E402
from pantocli.study.load import load_study  # noqa: E402
from pantocli.study.runner import Runner  # noqa: E402


def timed(jobs: int, batch: int | None, study_file: str = "ccd.yaml", step_type: str = "ccd") \
        -> tuple[float, int, object]:
    study = load_study(ROOT / "studies" / study_file)
    step = next(s for s in study.config.steps if s.type == step_type)
    ctx = StudyContext(study=study, out=Path(tempfile.mkdtemp()), runner=Runner(jobs=jobs, quiet=True, batch=batch))
    t0 = time.perf_counter()
    out = run_step(ctx, step)
    wall = time.perf_counter() - t0
    table = out.runs if hasattr(out, "runs") else out.table
    return wall, int((table["status"] == "ok").sum()), table


def _compare(label: str, study_file: str, step_type: str, rounds: int, sigma: str) -> None:
    """``label``'s step run with ``--batch 1`` and batched, ``rounds`` times in turn (the order
    swapped every round, so that both see the machine's phase alike); each round's ratio printed,
    then the medians and the median of the rounds' ratios."""
    timed(2, None, study_file, step_type)   # warm the workers' compile caches
    walls: dict[str, list[float]] = {"--batch 1": [], "batched": []}
    tables = {}
    for i in range(rounds):
        for how in ("--batch 1", "batched") if i % 2 == 0 else ("batched", "--batch 1"):
            wall, ok, tables[how] = timed(2, 1 if how == "--batch 1" else None, study_file, step_type)
            walls[how].append(wall)
            print(f"{label}, --jobs 2 {how:9s}: {wall:6.2f} s wall ({ok} runs ok)", flush=True)
        if rounds > 1:
            print(f"  round {i + 1}: speed-up of batching {walls['--batch 1'][-1] / walls['batched'][-1]:.2f}x", flush=True)
    ratios = [a / b for a, b in zip(walls["--batch 1"], walls["batched"], strict=True)]
    if rounds > 1:
        print(f"{label}: median {statistics.median(walls['--batch 1']):.2f} s with --batch 1, "
              f"{statistics.median(walls['batched']):.2f} s batched")
    print(f"speed-up of batching, {label}: {statistics.median(ratios):.2f}x"
          + (f" (median of {rounds} rounds, {min(ratios):.2f} - {max(ratios):.2f})" if rounds > 1 else ""))
    diff = float((tables["--batch 1"][sigma] - tables["batched"][sigma]).abs().max())
    print(f"largest difference in sigma between the two: {diff:.2e} N")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--skip-paper", action="store_true")
    ap.add_argument("--rounds", type=int, default=1,
                    help="each comparison this many times in turn, the order swapped every round (medians)")
    args = ap.parse_args()
    _compare("43-run CCD", "ccd.yaml", "ccd", args.rounds, "sigma")
    _compare("16-run speed sweep (8 speeds)", "speed-sweep.yaml", "sweep", args.rounds, "std_contact_force_N")
    if args.skip_paper:
        return
    panto = Path(sys.executable).with_name("panto")
    walls: dict[str, list[float]] = {"--batch 1": [], "batched": []}
    for i in range(args.rounds):
        for label in ("--batch 1", "batched") if i % 2 == 0 else ("batched", "--batch 1"):
            extra = ["--batch", "1"] if label == "--batch 1" else []
            cmd = [str(panto), "study", "paper", "--quiet", "--jobs", "2", "--out", tempfile.mkdtemp(), *extra]
            t0 = time.perf_counter()
            subprocess.run(cmd, cwd=ROOT, check=True)
            walls[label].append(time.perf_counter() - t0)
            print(f"panto study paper {label}: {walls[label][-1]:6.2f} s wall (73 FE runs, plots, report)", flush=True)
    ratios = [a / b for a, b in zip(walls["--batch 1"], walls["batched"], strict=True)]
    print(f"speed-up of batching, whole study: {statistics.median(ratios):.2f}x"
          + (f" (median of {args.rounds} rounds; batched median {statistics.median(walls['batched']):.2f} s)"
             if args.rounds > 1 else ""))


if __name__ == "__main__":
    main()
