"""Benchmark: the seed case with both solvers in one process, on one core.

Prints the time loop and whole-run times of `fast` and `reference` and their ratio, for the
shipped seed case (configs/s50-1-305.yaml, 13 spans) and for the paper's own 10-span line
(start at x = 0, window spans 5-6), then the wall time of the whole
`panto simulate configs/s50-1-305.yaml` process with warm caches (best of 3). Then the single run
on an irregular seed line (dropper-length errors sd 5 mm and a 1.5 mm rms waviness over 1 - 10 m)
against the regular one, both measured here, whole solve and time loop (best of 6 each,
alternated, each first in turn). Then the overlap: the seed case's line as two tension sections
with a three-span overlap (configs/s50-1-overlap-305.yaml): the time loop per step while the head
runs under both wires (350 - 500 m: two contacts per step, each with its own column) against the
same model's steps under one wire (100 - 250 m, the other section absent), and per step and per
unknown-step against the plain line over the same stretch (best of 5 each, alternated).

    python benchmarks/bench_simulate.py [--skip-reference] [--overlap-only]

Not a test: nothing here asserts on time.
"""

from __future__ import annotations

import os

for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ[var] = "1"

import argparse  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from pantocli.config.loader import load_config  # noqa: E402
from pantocli.model.system import build_system  # noqa: E402
from pantocli.solve.fast import simulate_fast  # noqa: E402
from pantocli.solve.reference import simulate_reference  # noqa: E402

CASES = {
    "seed case (13 spans, configs/s50-1-305.yaml)": {},
    "paper's 10-span line (start 0 m, window 5-6)": {"catenary.n_spans": 10, "run.start_position_m": 0.0,
                                                    "run.window_spans": [5, 6]},
}


def _time(fn, system, repeat):
    best_loop = best_total = float("inf")
    res = None
    for _ in range(repeat):
        t0 = time.perf_counter()
        res = fn(system)
        best_total = min(best_total, time.perf_counter() - t0)
        best_loop = min(best_loop, res.loop_time_s)
    return res, best_loop, best_total


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--skip-reference", action="store_true")
    ap.add_argument("--overlap-only", action="store_true")
    args = ap.parse_args()
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})
    if not args.overlap_only:
        _seed_and_irregular(args)
    _overlap()


def _overlap() -> None:
    over = load_config(ROOT / "configs" / "s50-1-overlap-305.yaml")
    plain = load_config(ROOT / "configs" / "s50-1-305.yaml")
    v = over.run.speeds_km_h[0]

    def stretch(cfg, a, b):
        return build_system(cfg.updated({"run.start_position_m": a, "run.end_position_m": b,
                                         "run.window_spans": None, "run.window_m": [a, b]}), v)

    runs = {"overlap line, under both wires (350 - 500 m)": stretch(over, 350.0, 500.0),
            "overlap line, under one wire (100 - 250 m)": stretch(over, 100.0, 250.0),
            "plain line (350 - 500 m)": stretch(plain, 350.0, 500.0)}
    for s_ in runs.values():
        simulate_fast(s_)      # compile or load the numba cache
    best = dict.fromkeys(runs, float("inf"))
    two = {}
    for k in range(5):
        order = list(runs.items()) if k % 2 == 0 else list(runs.items())[::-1]
        for name, s_ in order:
            res = simulate_fast(s_)
            best[name] = min(best[name], res.loop_time_s / (len(res.t_s) - 1))
            if res.wire_force_N is not None:
                two[name] = int(((res.wire_force_N[:, 0, :] > 0).sum(axis=1) == 2).sum())
    print("overlap (configs/s50-1-overlap-305.yaml, single run, one core, time loop per step, best of 5):")
    names = list(runs)
    for name in names:
        s_ = runs[name]
        extra = f", both wires in contact on {two[name]} steps" if name in two else ""
        print(f"  {name}: {best[name] * 1e6:6.1f} us/step, {s_.n} unknowns "
              f"({best[name] / s_.n * 1e9:5.2f} ns per unknown-step){extra}")
    b, o, pl = (best[n] for n in names)
    print(f"  ratio under both wires / under one wire (same model): {b / o:.2f}x per step")
    print(f"  ratio overlap line / plain line over 350 - 500 m: {b / pl:.2f}x per step, "
          f"{(b / runs[names[0]].n) / (pl / runs[names[2]].n):.2f}x per unknown-step")


def _seed_and_irregular(args) -> None:
    for label, over in CASES.items():
        cfg = load_config(ROOT / "configs" / "s50-1-305.yaml", over)
        system = build_system(cfg, cfg.run.speeds_km_h[0])
        simulate_fast(system)  # compile or load the numba cache
        fast, f_loop, f_total = _time(simulate_fast, system, 5)
        print(f"{label}: {system.n} unknowns, {len(fast.t_s) - 1} steps")
        print(f"  fast       time loop {f_loop:8.3f} s  ({f_loop / (len(fast.t_s) - 1) * 1e6:6.1f} us/step)"
              f"   whole solve {f_total:7.3f} s")
        if not args.skip_reference:
            ref, r_loop, r_total = _time(simulate_reference, system, 1)
            err = abs(ref.contact_force_N - fast.contact_force_N).max()
            print(f"  reference  time loop {r_loop:8.3f} s  ({r_loop / (len(ref.t_s) - 1) * 1e6:6.1f} us/step)"
                  f"   whole solve {r_total:7.3f} s")
            print(f"  ratio reference / fast: time loop {r_loop / f_loop:6.1f}x, whole solve {r_total / f_total:6.1f}x;"
                  f" max contact-force difference {err:.2e} N")
    panto = Path(sys.executable).with_name("panto")
    cmd = [str(panto), "simulate", "configs/s50-1-305.yaml", "--quiet", "--out", tempfile.mkdtemp()]
    walls = []
    for _ in range(3):
        t0 = time.perf_counter()
        subprocess.run(cmd, cwd=ROOT, check=True)
        walls.append(time.perf_counter() - t0)
    print(f"whole process `panto simulate configs/s50-1-305.yaml` (warm caches): best {min(walls):.2f} s "
          f"of {', '.join(f'{w:.2f}' for w in walls)}")
    cfg = load_config(ROOT / "configs" / "s50-1-305.yaml")
    irr = cfg.updated({"catenary.irregularity": {
        "droppers": {"sd_mm": 5.0, "seed": 1}, "random": {"rms_mm": 1.5, "wavelength_min_m": 1.0,
                                                          "wavelength_max_m": 10.0, "seed": 2}}})
    v = cfg.run.speeds_km_h[0]
    best = {"regular": [float("inf")] * 3, "irregular": [float("inf")] * 3}
    for k in range(6):
        pair = (("regular", cfg), ("irregular", irr))
        for name, c in (pair if k % 2 == 0 else pair[::-1]):     # each first in turn
            t0 = time.perf_counter()
            system = build_system(c, v)           # the catenary built (the irregular line's design included)
            t1 = time.perf_counter()
            res = simulate_fast(system)
            t2 = time.perf_counter()
            b = best[name]
            best[name] = [min(b[0], t2 - t0), min(b[1], t2 - t1), min(b[2], res.loop_time_s)]
    r, i = best["regular"], best["irregular"]
    print("irregular seed line against the regular one (single run, one core, best of 6, each first in turn):")
    print(f"  build + solve {i[0]:.3f} s vs {r[0]:.3f} s ({i[0] / r[0]:.2f}x); solve {i[1]:.3f} s vs {r[1]:.3f} s "
          f"({i[1] / r[1]:.2f}x); time loop {i[2]:.3f} s vs {r[2]:.3f} s ({i[2] / r[2]:.2f}x)")


if __name__ == "__main__":
    main()
