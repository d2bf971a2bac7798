"""Benchmark: the 43-run central composite design of studies/ccd.yaml on the seed case, with
--jobs 2 and --jobs 1 in the same process; prints the wall times and the speed-up.

    python benchmarks/bench_study.py

Not a test: nothing here asserts on time. Uses a temporary output folder.
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from pantocli.study.load import load_study  # noqa: E402
from pantocli.study.runner import Runner  # noqa: E402
from pantocli.study.steps import StudyContext, run_step  # noqa: E402


def timed(jobs: int) -> tuple[float, int]:
    study = load_study(ROOT / "studies" / "ccd.yaml")
    step = next(s for s in study.config.steps if s.type == "ccd")
    ctx = StudyContext(study=study, out=Path(tempfile.mkdtemp()), runner=Runner(jobs=jobs, quiet=True))
    t0 = time.perf_counter()
    out = run_step(ctx, step)
    return time.perf_counter() - t0, int((out.runs["status"] == "ok").sum())


def main() -> None:
    t2, ok2 = timed(2)
    print(f"43-run CCD, --jobs 2: {t2:6.1f} s wall ({ok2} runs ok)")
    t1, ok1 = timed(1)
    print(f"43-run CCD, --jobs 1: {t1:6.1f} s wall ({ok1} runs ok)")
    print(f"speed-up of --jobs 2 over --jobs 1: {t1 / t2:.2f}x")


if __name__ == "__main__":
    main()
