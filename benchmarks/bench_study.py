"""Benchmark: the 43-run central composite design of studies/ccd.yaml on the seed case, one run at
a time (``--batch 1``, today's path before batching) and batched, both with ``--jobs 2``, in the
same process; the speed sweep of studies/speed-sweep.yaml (16 runs: 2 variants at 8 speeds, which
share batches since lanes may run at different speeds) both ways; then ``panto study paper`` end to
end both ways (subprocesses, warm caches).

    python benchmarks/bench_study.py [--skip-paper]

Not a test: nothing here asserts on time. Uses temporary output folders.
"""

from __future__ import annotations

import argparse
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


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--skip-paper", action="store_true")
    args = ap.parse_args()
    timed(2, None)   # warm the workers' compile caches
    t1, ok1, runs1 = timed(2, 1)
    print(f"43-run CCD, --jobs 2 --batch 1: {t1:6.2f} s wall ({ok1} runs ok)")
    tb, okb, runsb = timed(2, None)
    print(f"43-run CCD, --jobs 2, batched : {tb:6.2f} s wall ({okb} runs ok)")
    print(f"speed-up of batching: {t1 / tb:.2f}x")
    diff = (runs1["sigma"] - runsb["sigma"]).abs().max()
    print(f"largest difference in sigma between the two: {diff:.2e} N")
    sweep = ("speed-sweep.yaml", "sweep")
    timed(2, None, *sweep)
    s1, sok1, sruns1 = timed(2, 1, *sweep)
    print(f"16-run speed sweep (8 speeds), --jobs 2 --batch 1: {s1:6.2f} s wall ({sok1} runs ok)")
    sb, sokb, srunsb = timed(2, None, *sweep)
    print(f"16-run speed sweep (8 speeds), --jobs 2, batched : {sb:6.2f} s wall ({sokb} runs ok)")
    print(f"speed-up of batching, mixed speeds: {s1 / sb:.2f}x")
    sd = float((sruns1["std_contact_force_N"] - srunsb["std_contact_force_N"]).abs().max())
    print(f"largest difference in sigma between the two: {sd:.2e} N")
    if args.skip_paper:
        return
    panto = Path(sys.executable).with_name("panto")
    walls = {}
    for label, extra in (("--batch 1", ["--batch", "1"]), ("batched", [])):
        cmd = [str(panto), "study", "paper", "--quiet", "--jobs", "2", "--out", tempfile.mkdtemp(), *extra]
        t0 = time.perf_counter()
        subprocess.run(cmd, cwd=ROOT, check=True)
        walls[label] = time.perf_counter() - t0
        print(f"panto study paper {label}: {walls[label]:6.2f} s wall (73 FE runs, plots, report)")
    print(f"speed-up of batching, whole study: {walls['--batch 1'] / walls['batched']:.2f}x")


if __name__ == "__main__":
    main()
