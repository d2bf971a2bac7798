"""Every lane of a batch gives the single run of the same design point.

The lanes of a batch run the same compiled stages as a single run (the batch of one), each with its
own active set; only the order of a few operations differs (vector against scalar code), so a lane
must equal its single run to round-off. The bound is the issue's, 1e-9 relative to the largest
contact force (seen: 0, bit for bit, until the sweeps stopped at the line's front, below 1e-18
of the smallest lane's peak: a lane now sweeps as far as the batch's front, so it carries values
its single run dropped, far below round-off).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from pantocli.config.loader import load_config
from pantocli.errors import ConvergenceError
from pantocli.model.pantograph import chain_matrix
from pantocli.model.system import build_system
from pantocli.solve.fast import simulate_batch, simulate_fast
from pantocli.solve.reference import simulate_reference

REL = 1e-9

# loss of contact and slack droppers: 400 km/h with a high static force on the short line
HARD = {"run.speeds_km_h": [400.0], "pantograph.static_force_N": 200.0}

CASES = {
    "loss_and_slack": HARD,
    "hht": {**HARD, "run.integrator": "hht", "run.hht_alpha": 0.1},
    "two_pantographs": {**HARD, "train.pantograph_offsets_m": [0.0, 60.0]},
}

PANTOGRAPH_VARIANTS = [
    {},
    {"pantograph.masses_kg[0]": 5.0},
    {"pantograph.stiffnesses_N_m[0]": 6000.0, "pantograph.dampings_Ns_m[1]": 40.0},
    {"pantograph.static_force_N": 150.0},
    {"run.contact_stiffness_N_m": 80_000.0},
    {"pantograph.aerodynamic.a_N_s2_m2": 0.004},
    {"pantograph.masses_kg[1]": 20.0, "pantograph.static_force_N": 230.0},
    {"pantograph.masses_kg[0]": 9.0},
    {"pantograph.dampings_Ns_m[0]": 30.0},
]

CATENARY_VARIANTS = [
    {},
    {"catenary.contact_wire.tension_N": 22_000.0},
    {"catenary.messenger_wire.tension_N": 14_000.0, "catenary.dropper_stiffness_N_m": 50_000.0},
    {"catenary.steady_arm.stiffness_N_m": 600.0},
    {"catenary.contact_wire.line_density_kg_m": 1.2, "pantograph.masses_kg[0]": 6.0},
    {"run.rayleigh_mass_1_s": 0.02},
]


def _systems(tiny_path, case, variants):
    out = []
    for v in variants:
        cfg = load_config(tiny_path, {**CASES[case], **v})
        out.append(build_system(cfg, cfg.run.speeds_km_h[0]))
    return out


def _assert_lane_equals_single(lane, single):
    scale = np.max(np.abs(single.contact_force_N))
    assert np.max(np.abs(lane.contact_force_N - single.contact_force_N)) <= REL * scale
    assert np.allclose(lane.head_displacement_m, single.head_displacement_m, rtol=0, atol=1e-12)
    assert np.allclose(lane.support_height_m, single.support_height_m, rtol=0, atol=1e-12)
    assert lane.active_set_iterations == single.active_set_iterations


@pytest.mark.parametrize("case", list(CASES))
def test_pantograph_lanes_equal_single_runs(tiny_path, case):
    systems = _systems(tiny_path, case, PANTOGRAPH_VARIANTS)    # 9 lanes: one group of 16, 7 of them padding
    lanes = simulate_batch(systems)
    for sys_, lane in zip(systems, lanes, strict=True):
        _assert_lane_equals_single(lane, simulate_fast(sys_))
    # the lanes really differ, and the active set changed during the runs
    assert np.max(np.abs(lanes[1].contact_force_N - lanes[0].contact_force_N)) > 1.0
    assert np.mean(lanes[0].contact_force_N == 0.0) > 0.005


@pytest.mark.parametrize("case", ["loss_and_slack", "hht"])
def test_catenary_lanes_carry_their_own_factors(tiny_path, case):
    systems = _systems(tiny_path, case, CATENARY_VARIANTS)
    lanes = simulate_batch(systems)
    for sys_, lane in zip(systems, lanes, strict=True):
        _assert_lane_equals_single(lane, simulate_fast(sys_))
    assert np.max(np.abs(lanes[1].contact_force_N - lanes[0].contact_force_N)) > 1.0


@pytest.mark.parametrize("variants", [CATENARY_VARIANTS[:2],                      # tensions: M shared, C and f per lane
                                      [{}, {"catenary.dropper_stiffness_N_m": 50_000.0}]])   # M, C, f shared
def test_catenary_lanes_share_what_they_have_in_common(tiny_path, variants):
    """Lanes with their own factors read a matrix or load that all their catenaries have in
    common once (shared, not per lane); each lane still equals its single run."""
    systems = _systems(tiny_path, "loss_and_slack", variants * 3)
    lanes = simulate_batch(systems)
    for sys_, lane in zip(systems, lanes, strict=True):
        _assert_lane_equals_single(lane, simulate_fast(sys_))
    assert np.max(np.abs(lanes[1].contact_force_N - lanes[0].contact_force_N)) > 0.1


def test_lanes_with_different_active_set_passes(tiny_path):
    """Lanes that need different numbers of active-set passes leave each other alone."""
    systems = _systems(tiny_path, "loss_and_slack", [{}, {"pantograph.static_force_N": 90.0},
                                                      {"pantograph.static_force_N": 300.0}])
    lanes = simulate_batch(systems)
    iters = [lane.active_set_iterations for lane in lanes]
    assert len(set(iters)) == 3
    for sys_, lane in zip(systems, lanes, strict=True):
        _assert_lane_equals_single(lane, simulate_fast(sys_))


def test_a_diverging_lane_fails_alone(tiny_path):
    """A pantograph with strongly negative frame damping (an unstable design the config schema
    refuses, built here on the model) blows up; its lane is an error, the others are exact."""
    good = _systems(tiny_path, "loss_and_slack", [{}, {"pantograph.masses_kg[0]": 5.0}])
    bad = dataclasses.replace(good[0], pan=dataclasses.replace(good[0].pan, C=chain_matrix([10.0, -2e4])))
    lanes = simulate_batch([good[0], bad, good[1]])
    assert isinstance(lanes[1], ConvergenceError)
    assert "diverged" in str(lanes[1])
    for sys_, lane in ((good[0], lanes[0]), (good[1], lanes[2])):
        one = simulate_fast(sys_).contact_force_N
        assert np.max(np.abs(lane.contact_force_N - one)) <= REL * np.max(np.abs(one))


def test_a_lane_without_static_start_fails_alone(tiny_path):
    good = _systems(tiny_path, "loss_and_slack", [{}])[0]
    bad = dataclasses.replace(good, contact_stiffness_N_m=-1e5)   # no consistent contact state
    lanes = simulate_batch([bad, good])
    assert isinstance(lanes[0], ConvergenceError)
    one = simulate_fast(good).contact_force_N
    assert np.max(np.abs(lanes[1].contact_force_N - one)) <= REL * np.max(np.abs(one))


def test_batch_agrees_with_reference(tiny_path):
    """The reference solver (plain SciPy) against a lane of a catenary-variant batch (1e-6, as for
    the single run: both solve the same equations exactly per step)."""
    systems = _systems(tiny_path, "hht", CATENARY_VARIANTS[:3])
    lanes = simulate_batch(systems)
    ref = simulate_reference(systems[2])
    scale = np.max(np.abs(ref.contact_force_N))
    assert np.max(np.abs(lanes[2].contact_force_N - ref.contact_force_N)) <= 1e-6 * scale


def test_incompatible_lanes_are_refused(tiny_path):
    a = _systems(tiny_path, "loss_and_slack", [{}])[0]
    cfg = load_config(tiny_path, {**HARD, "run.time_step_s": 0.0005})
    with pytest.raises(ValueError, match="another batch"):
        simulate_batch([a, build_system(cfg, 400.0)])


MIXED_SPEEDS_KM_H = [400.0, 250.0, 330.0, 300.0, 380.0]


def _at_speeds(tiny_path, case, speeds, variants=None):
    out = []
    for k, v in enumerate(speeds):
        cfg = load_config(tiny_path, {**CASES[case], **((variants or [{}])[k % len(variants or [{}])]),
                                      "run.speeds_km_h": [v]})
        out.append(build_system(cfg, v))
    return out


@pytest.mark.parametrize("case", list(CASES))
def test_lanes_at_different_speeds_equal_single_runs(tiny_path, case):
    """Lanes at different speeds in one batch (one factorisation, their own head positions and
    numbers of steps on the shared time grid): each equals its single run, and ends where its
    own run ends."""
    systems = _at_speeds(tiny_path, case, MIXED_SPEEDS_KM_H)
    lanes = simulate_batch(systems)
    for sys_, lane in zip(systems, lanes, strict=True):
        single = simulate_fast(sys_)
        assert len(lane.t_s) == len(single.t_s)
        assert np.array_equal(lane.position_m, single.position_m)
        _assert_lane_equals_single(lane, single)
    steps = [len(lane.t_s) for lane in lanes]
    assert steps[1] > steps[3] > steps[2] > steps[4] > steps[0]     # slower runs take more steps


def test_lanes_at_different_speeds_with_their_own_catenaries(tiny_path):
    """Per-lane factors and per-lane positions together (18 lanes: two groups of 16)."""
    speeds = [*MIXED_SPEEDS_KM_H, 260.0, 310.0, 360.0, 390.0] * 2
    systems = _at_speeds(tiny_path, "loss_and_slack", speeds, CATENARY_VARIANTS)
    lanes = simulate_batch(systems)
    for sys_, lane in zip(systems, lanes, strict=True):
        _assert_lane_equals_single(lane, simulate_fast(sys_))


def test_raw_pointer_loads_read_the_flat_element():
    """simd.bload (a float64 value in every lane) and simd.iat (an int64), which the fused pass
    reads its shared arrays through, read the element at a C array's flat index."""
    from numba import njit

    from pantocli.solve.simd import LaneWidth, bload, iat, store

    @njit
    def read(w, a, ia, out):
        store(out, 0, bload(w, a, 7))
        return iat(ia, 5)

    a = np.arange(12.0).reshape(3, 4)
    ia = np.arange(10, 22, dtype=np.int64).reshape(3, 4)
    out = np.zeros(4)
    assert read(LaneWidth(4), a, ia, out) == ia.flat[5]
    assert np.array_equal(out, np.full(4, a.flat[7]))


def test_eight_lanes_in_one_vector_give_each_lane_its_own_values():
    """Lanes(8) is one 8-double vector (simd._HALF): loads, stores, arithmetic and the lane
    reductions keep each lane's value, and the vector layout is part of the kernels' cache key."""
    from numba import njit, typeof

    from pantocli.solve import simd
    from pantocli.solve.simd import LaneWidth, absmax, absmin, load, maxabs, splat, store

    @njit
    def f(w, a, out):
        x = load(w, a, 0)
        y = load(w, a, 8)
        store(out, 0, x * splat(w, 2.0) - y)
        store(out, 8, maxabs(x, y))
        return absmax(y), absmin(y)

    a = np.concatenate([np.arange(1.0, 9.0), -np.arange(10.0, 90.0, 10.0)])
    out = np.zeros(16)
    hi, lo = f(LaneWidth(8), a, out)
    assert np.array_equal(out[:8], 2.0 * a[:8] - a[8:])
    assert np.array_equal(out[8:], np.maximum(np.abs(a[:8]), np.abs(a[8:])))
    assert (hi, lo) == (80.0, 10.0)
    assert f"vectors of {min(8, simd._HALF)}" in str(typeof(LaneWidth(8)))


def test_batch_plan_weighs_the_lane_layouts(tiny_path):
    """plan_batches cuts a worker's share into the batch sizes that cost it least by the solver's
    lane layouts (a group of 16 lanes costs 1.55 groups of 8): the paper's 43-run CCD on 2 workers
    is 16 + 16 + 6 + 5 (2.55 group-steps a worker) where equal batches of at most 8 took three
    rounds (3.0); every run is planned once, in order of speed."""
    from pantocli.config.loader import load_config
    from pantocli.solve.lanes import batch_cost, lane_layout
    from pantocli.study.runner import Runner, RunSpec, plan_batches, worker_batch_sizes

    assert [lane_layout(n) for n in (1, 2, 3, 5, 8, 9, 16, 17)] == \
        [(1, 1), (1, 2), (1, 4), (1, 8), (1, 8), (1, 16), (1, 16), (2, 16)]
    assert worker_batch_sizes(22) == (16, 6)
    assert batch_cost(16) + batch_cost(6) < min(3 * batch_cost(8), 2 * batch_cost(11))
    assert worker_batch_sizes(8) == (8,) and worker_batch_sizes(17) == (16, 1)
    base = load_config(tiny_path).model_dump(mode="json")
    speeds = [305.0 + 5 * (k % 7) for k in range(43)]
    specs = [RunSpec(f"r{k}", base, {"pantograph.masses_kg[0]": 6.0 + 0.01 * k}, (v,))
             for k, v in enumerate(speeds)]
    batches = plan_batches(specs, 2, None)
    assert [len(b) for b in batches] == [16, 16, 6, 5]
    flat = [s for b in batches for s in b]
    assert sorted(s.run_id for s in flat) == sorted(s.run_id for s in specs)
    assert [s.speeds_km_h for s in flat] == sorted(s.speeds_km_h for s in specs)
    assert [len(b) for b in plan_batches(specs, 2, 8)] == [8] * 5 + [3]
    assert [len(b) for b in plan_batches(specs[:16], 2, None)] == [8, 8]
    # a Dask cluster (its size unknown to the plan): batches of at most 8, as many as before
    assert max(len(b) for b in Runner(jobs=2, backend="dask").plan(specs)) <= 8
    assert [len(b) for b in Runner(jobs=2).plan(specs)] == [16, 16, 6, 5]


def test_catenary_key_kept_per_line_is_the_one_computed(tiny_path):
    """The factorisation's key (a hash of a line's matrices and the integrator) is computed once a
    line and integrator and kept while the line lives: the same as computed anew, one for lines of
    equal matrices, another for another integrator or another line's values."""
    from pantocli.model.catenary import build_catenary
    from pantocli.solve import fast
    from pantocli.solve.common import Integrator

    cfg = load_config(tiny_path)
    cat = build_catenary(cfg.catenary, cfg.run)
    a, b = build_system(cfg, 250.0, cat), build_system(cfg.updated({"pantograph.static_force_N": 150.0}), 250.0, cat)
    it = Integrator.from_run(cfg.run.integrator, cfg.run.hht_alpha, cfg.run.time_step_s)
    key = fast.catenary_key(a, it)
    assert fast.catenary_key(b, it) == key
    fast._KEYS.clear()
    assert fast.catenary_key(b, it) == key                      # the same computed anew
    assert fast.catenary_key(build_system(cfg, 250.0), it) == key     # another line object, equal values
    hht = Integrator.from_run("hht", 0.1, cfg.run.time_step_s)
    assert fast.catenary_key(a, hht) != key
    stiffer = cfg.updated({"catenary.dropper_stiffness_N_m": 2.0 * cfg.catenary.dropper_stiffness_N_m})
    assert fast.catenary_key(build_system(stiffer, 250.0), it) != key
