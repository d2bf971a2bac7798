"""Benchmark: batched design points on the seed case, against the single run, in one process.

Prints, on one core: the single run (the batch of one); batches of 4, 8 and 16 pantograph variants
(masses, stiffnesses, dampings and static force scattered +/- 10 %: they share the catenary's
factorisation); a batch of 8 catenary variants (tensions and dropper stiffness: every lane its own
factors); a batch of 8 irregular lines (the seed line with dropper-length errors of sd 5 mm and a
1.5 mm rms waviness over 1 - 10 m, each from its own seed: they change no matrix, so they share
one factorisation and carry their own loads, dropper extensions and contact-gap offsets). For
each: the time loop and the whole solve (factorisation, static starts, loop),
microseconds per variant-step, and the throughput ratio against the single run measured here.
Then the peak resident memory of a process that runs one batch of 16 (a fresh subprocess per
figure, so the peak is that batch's).

    python benchmarks/bench_batch.py
    python benchmarks/bench_batch.py --rounds 5

``--rounds N``: the single run, the batches of 8 (pantograph, catenary, irregular-line and
mixed-speed variants) and the batch of 16 pantograph variants timed once each, in turn, N times
over; the medians, and the median of each round's ratio to that round's single run. On a machine
whose speed drifts within minutes (this one: up to 2.5x) these ratios hold where the default
run's (each case timed minutes apart) swing.

Not a test: nothing here asserts on time.
"""

from __future__ import annotations

import os

for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ[var] = "1"

import argparse  # noqa: E402
import resource  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from pantocli.config.loader import load_config  # noqa: E402
from pantocli.model.catenary import build_catenary  # noqa: E402
from pantocli.model.system import build_system  # noqa: E402
from pantocli.solve.fast import simulate_batch  # noqa: E402
from pantocli.solve.kernels import STAGES  # noqa: E402

SPEED = 305.0
PANTOGRAPH = {"pantograph.masses_kg[0]": 6.0, "pantograph.masses_kg[1]": 12.0, "pantograph.masses_kg[2]": 10.0,
              "pantograph.stiffnesses_N_m[0]": 12340.0, "pantograph.dampings_Ns_m[2]": 64.9,
              "pantograph.static_force_N": 145.0}
CATENARY = {"catenary.contact_wire.tension_N": 20000.0, "catenary.messenger_wire.tension_N": 14000.0,
            "catenary.dropper_stiffness_N_m": 1e5}


def irregular(k: int) -> dict:
    return {"catenary.irregularity": {
        "droppers": {"sd_mm": 5.0, "seed": 1000 + k},
        "random": {"rms_mm": 1.5, "wavelength_min_m": 1.0, "wavelength_max_m": 10.0, "seed": 2000 + k}}}


MIXED_SPEEDS = (305.0, 320.0, 335.0, 350.0, 365.0, 380.0, 395.0, 410.0)


def variants(cfg, kind: str, n: int, seed: int = 1):
    if kind == "mixed-speed":      # the seed pantograph at 8 speeds in one batch (one factorisation)
        cat = build_catenary(cfg.catenary, cfg.run)
        return [build_system(cfg, v, cat) for v in MIXED_SPEEDS[:n]]
    if kind == "irregular-line":
        return [build_system(cfg.updated(irregular(k)), SPEED) for k in range(n)]
    rng = np.random.default_rng(seed)
    base = PANTOGRAPH if kind == "pantograph" else CATENARY
    cat = build_catenary(cfg.catenary, cfg.run) if kind == "pantograph" else None
    out = []
    for _ in range(n):
        c = cfg.updated({k: v * (1 + 0.1 * rng.uniform(-1, 1)) for k, v in base.items()})
        out.append(build_system(c, SPEED, cat))
    return out


def timed(systems, repeat: int):
    best_loop = best_total = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        res = simulate_batch(systems)
        total = time.perf_counter() - t0
        if res[0].loop_time_s * len(systems) < best_loop:
            stages = [v * len(systems) for v in res[0].stage_time_s]
        best_total = min(best_total, total)
        best_loop = min(best_loop, res[0].loop_time_s * len(systems))
    return best_loop, best_total, res, stages


def breakdown(label: str, stages: list[float], n: int, steps: int) -> str:
    """The loop's time by stage, in microseconds per variant-step."""
    return f"  {label:26s}" + "".join(f"{v / n / steps * 1e6:10.1f}" for v in stages)


def memory(n: int) -> None:
    cfg = load_config(ROOT / "configs" / "s50-1-305.yaml")
    systems = variants(cfg, "pantograph", n)
    simulate_batch(systems)
    print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)   # kB on Linux


def in_turn(rounds: int) -> None:
    """The cases timed once each, in turn, ``rounds`` times; medians and the rounds' ratios."""
    import statistics

    cfg = load_config(ROOT / "configs" / "s50-1-305.yaml")
    cases = {"single run": variants(cfg, "pantograph", 1)}
    for kind in ("pantograph", "catenary", "irregular-line", "mixed-speed"):
        cases[f"8 {kind} variants"] = variants(cfg, kind, 8)
    cases["16 pantograph variants"] = variants(cfg, "pantograph", 16)     # one group of 16 lanes
    for systems in cases.values():
        simulate_batch(systems)     # compile or load the numba cache
    us: dict[str, list[float]] = {k: [] for k in cases}
    for _ in range(rounds):
        for label, systems in cases.items():
            loop, _, res, _ = timed(systems, 1)
            us[label].append(loop / len(systems) / (len(res[0].t_s) - 1) * 1e6)
    print(f"seed case, one core, {rounds} rounds in turn (us per variant-step; the mixed speeds per step of "
          f"the slowest lane)")
    print(f"{'':28s}{'median':>9s}{'range':>18s}{'throughput vs single (median of rounds)':>42s}")
    for label, v in us.items():
        ratio = statistics.median(a / b for a, b in zip(us["single run"], v, strict=True))
        print(f"{label:28s}{statistics.median(v):9.1f}{f'{min(v):.1f} - {max(v):.1f}':>18s}{ratio:41.2f}x")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--memory", type=int, default=None, help=argparse.SUPPRESS)
    ap.add_argument("--rounds", type=int, default=None, help="time the main cases in turn, this many rounds")
    args = ap.parse_args()
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})
    if args.memory is not None:
        memory(args.memory)
        return
    if args.rounds is not None:
        in_turn(args.rounds)
        return
    cfg = load_config(ROOT / "configs" / "s50-1-305.yaml")
    single = variants(cfg, "pantograph", 1)
    simulate_batch(single)  # compile or load the numba cache
    loop1, total1, res, stages1 = timed(single, 3)
    steps = len(res[0].t_s) - 1
    rows = [("single run", stages1, 1)]
    print(f"seed case: {single[0].n} unknowns, {steps} steps, one core")
    print(f"{'':28s}{'loop [s]':>9s}{'solve [s]':>10s}{'us/variant-step':>17s}{'loop ratio':>12s}{'solve ratio':>12s}")
    print(f"{'single run':28s}{loop1:9.3f}{total1:10.3f}{loop1 / steps * 1e6:17.1f}{1.0:11.2f}x{1.0:11.2f}x")
    for kind, sizes in (("pantograph", (4, 8, 16)), ("catenary", (8,)), ("irregular-line", (8,))):
        for n in sizes:
            systems = variants(cfg, kind, n)
            simulate_batch(systems)
            loop, total, _, stages = timed(systems, 2)
            rows.append((f"{n} {kind} variants", stages, n))
            if kind == "pantograph" and n == 8:
                loop8 = loop
            extra = f"  ({loop8 / loop:.2f}x the 8 pantograph variants)" if kind == "irregular-line" else ""
            print(f"{f'{n:2d} {kind} variants':28s}{loop:9.3f}{total:10.3f}{loop / n / steps * 1e6:17.1f}"
                  f"{loop1 * n / loop:11.2f}x{total1 * n / total:11.2f}x{extra}")
    # mixed speeds: 8 lanes at 305 - 410 km/h against the same 8 runs one at a time (their own
    # numbers of steps: the ratio is of the runs' total times)
    systems = variants(cfg, "mixed-speed", 8)
    simulate_batch(systems)
    loop, total, res8, stages = timed(systems, 2)
    one_loop = one_total = 0.0
    for s in systems:
        lp, tt, _, _ = timed([s], 1)
        one_loop += lp
        one_total += tt
    steps8 = sum(len(r.t_s) - 1 for r in res8)
    rows.append(("8 speeds, one batch", stages, 8))
    print(f"{' 8 speeds (305-410 km/h)':28s}{loop:9.3f}{total:10.3f}{loop / steps8 * 1e6:17.1f}"
          f"{one_loop / loop:11.2f}x{one_total / total:11.2f}x  (against the 8 runs one at a time: "
          f"{one_loop:.3f} s loop, {one_total:.3f} s solve)")
    print("\nwhere the loop's time goes (us per variant-step; cycle counts of each stage, the last "
          "row per step of a lane that is still running)")
    print(f"  {'':26s}" + "".join(f"{h.split()[0][:9]:>10s}" for h in STAGES))
    for label, st, n in rows[:-1]:
        print(breakdown(label, st, n, steps))
    print(f"  {rows[-1][0]:26s}" + "".join(f"{v / steps8 * 1e6:10.1f}" for v in rows[-1][1]))
    print("  stages: " + "; ".join(STAGES))
    for n in (1, 16):
        out = subprocess.run([sys.executable, __file__, "--memory", str(n)], capture_output=True, text=True, check=True)
        print(f"peak resident memory, a process running {n:2d} pantograph variant(s): "
              f"{int(out.stdout.split()[-1]) / 1024:7.1f} MiB")


if __name__ == "__main__":
    main()
