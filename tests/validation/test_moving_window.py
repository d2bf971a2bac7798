"""``run.moving_window``: each step solves only the line from ``behind_m`` behind the last head to
``ahead_m`` ahead of the first, the rest left out (absorbing ends: the wires cut there, each ended
in a dashpot; fixed ends: the rest held at its static state).

Two kinds of claim, two kinds of test:

- **Exact parts.** The state in deviation from the static start, the leading block's factor and
  the refactorised rows at the window's start (:func:`pantocli.solve.kernels.patch_factor`) are
  exact: the patched factor equals SciPy's factor of the trailing block to round-off, and the
  lanes of a windowed batch equal their single windowed runs to the batch tests' 1e-9.
- **The approximation.** Leaving the far field out changes the answer once what the run sends
  out can come back from the window's ends: up to the window's horizon
  (:func:`pantocli.simulation.window_horizon_m`) the run is the whole line's to round-off, past it
  approximate (on long runs far off: README, "Long lines"). The issue's criterion is the window
  statistics within 0.1 % of the whole line's, the tolerance here, over evaluation windows inside
  the horizon. Measured with the defaults (400 m behind the last pantograph, 500 m ahead of the
  first): every statistic equal to the whole line's within 5e-7 relative in every case below
  (through an overlap of two tension sections: 3.8e-12 over the overlap, 6.0e-13 in the second
  section once the window has left the first behind; both measured with fixed ends). Shorter
  windows miss: on the seed line at 305 km/h 100 m ahead gives sigma 6.8 % off, 150 m 0.07 %; on
  the EN 50318 line at 250 km/h 300 m ahead 0.5 % (a statistic), two pantographs 300 m either
  side 0.7 %; 100 - 150 m behind 1 - 30 %.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sla
import yaml

from pantocli.config.loader import load_config
from pantocli.errors import ModelError
from pantocli.model import beam
from pantocli.model.system import build_system
from pantocli.post.statistics import statistics
from pantocli.simulation import batch_key, check_solver, evaluate, window_horizon_m
from pantocli.solve import fast as fast_module
from pantocli.solve import kernels as kn
from pantocli.solve.common import Integrator, window_rows
from pantocli.solve.fast import factorise, row_positions_m, simulate_batch, simulate_fast
from pantocli.solve.sparse import BandedFactor, W, _patch, node_order
from tests.conftest import CONFIGS

WITHIN = 1e-3        # the criterion for the moving window: window statistics within 0.1 %
REL = 1e-9           # a lane against its single run (tests/validation/test_batch.py)


def _statistics(cfg):
    v = cfg.run.speeds_km_h[0]
    return evaluate(cfg, v, simulate_fast(build_system(cfg, v)), 0.0, 0.0).pantographs


def _agree(config: str, over: dict, edges: str = "absorbing") -> None:
    whole = load_config(CONFIGS / config, over)
    window = whole.updated({"run.moving_window": {"edges": edges}})
    a, b = whole.window_m()
    mw = window.run.moving_window
    # the window cuts the line on both sides all through the evaluation window, which ends before
    # the window's horizon (past it the statistics are approximate: see the horizon's test below)
    assert a - max(whole.train.pantograph_offsets_m) - mw.behind_m > 0.0
    assert b + mw.ahead_m < whole.catenary.length_m
    assert b <= window_horizon_m(window, whole.run.speeds_km_h[0])
    for pw, pf in zip(_statistics(window), _statistics(whole), strict=True):
        for name, ref in pf.statistics.as_dict().items():
            got = pw.statistics.as_dict()[name]
            assert abs(got - ref) <= WITHIN * abs(ref) + 1e-12, (name, got, ref)


# the seed case on a line of 24 spans (1.2 km), the evaluation window over spans 11-12 (500 - 600 m):
# the moving window (900 m) is cut from the line on both sides all through it
SEED_LONG = {"catenary.n_spans": 24, "run.window_spans": [11, 12], "run.end_position_m": 700.0}
EN50318_LONG = {"catenary.n_spans": 20, "run.window_spans": [9, 10], "run.end_position_m": 700.0}


def test_the_default_window_gives_the_whole_lines_statistics():
    _agree("s50-1-305.yaml", SEED_LONG)


# the stitched Re330 (65 m spans) on 24 spans (1.56 km), the evaluation window over spans 11-12
# (650 - 780 m): the renumbered-band form's window (900 m) is cut from the line on both sides
RE330_LONG = {"catenary.n_spans": 24, "run.window_spans": [11, 12], "run.end_position_m": 850.0}


def test_the_default_window_on_a_stitched_line():
    # a coarser mesh and step than the shipped line's (the same model solved whole and windowed):
    # measured 1e-11 relative on the worst statistic
    _agree("re330-330.yaml", {**RE330_LONG, "run.element_length_m": 1.0, "run.time_step_s": 0.002}, edges="fixed")


@pytest.mark.slow
def test_the_default_window_on_the_stitched_line_as_shipped():
    # the shipped mesh and step: measured 1e-11 relative (loop 14.0 s windowed, 20.2 s whole)
    _agree("re330-330.yaml", RE330_LONG, edges="fixed")


def test_the_renumbered_bands_refactorised_rows_are_the_trailing_blocks_factor():
    """The stitched line's window: the rows after its start refactorised (``sparse._patch``) are
    the Cholesky factor of the renumbered A's trailing block (SciPy's, to 1e-13), and from where
    the patch ends the whole line's rows are that factor's too (the recursion has forgotten the
    edge); putting them back restores the whole line's factor exactly."""
    cfg = load_config(CONFIGS / "re330-330.yaml")
    system = build_system(cfg, cfg.run.speeds_km_h[0])
    it = Integrator.from_run(cfg.run.integrator, cfg.run.hht_alpha, cfg.run.time_step_s)
    M, C, K, _ = system.block_matrices()
    lu = BandedFactor((it.a0 * M + it.w1 * (it.a1 * C + K)).tocsr(), node_order(system))
    Lr, Lc, dinv, _, _ = lu.rows_and_columns()
    whole = [x.copy() for x in (Lr, Lc, dinv)]
    ncat, lo = system.cat.n, 6400
    at = np.zeros(2, dtype=np.int64)
    _patch(lu.band_by_rows(), Lr, Lc, dinv, *whole, at, lo, ncat)
    m = int(at[1])
    assert at[0] == lo and W <= m < 200
    ref = sla.cholesky_banded(lu.ab[:, lo:ncat], lower=True)          # ref[k, j] = L[j + k, j]
    ends = lo + m + 40
    for k in range(lu.bandwidth + 1):
        got = Lr[lo + k:ends, k]                                       # L[i, i - k], i from lo + k
        want = ref[k, :ends - lo - k]
        assert np.max(np.abs(got - want)) <= 1e-13 * np.max(np.abs(ref[0]))
        assert np.array_equal(Lc[lo:ends - k, k], got)
    _patch(lu.band_by_rows(), Lr, Lc, dinv, *whole, at, 0, ncat)          # back to the whole line
    assert all(np.array_equal(a, b) for a, b in zip((Lr, Lc, dinv), whole, strict=True))


@pytest.mark.slow
@pytest.mark.parametrize("config, over", [
    ("s50-1-305.yaml", {**SEED_LONG, "run.speeds_km_h": [410.0]}),
    ("s50-1-305.yaml", {**SEED_LONG, "run.integrator": "hht"}),
    ("en50318.yaml", {**EN50318_LONG, "run.speeds_km_h": [250.0]}),
    ("en50318.yaml", {**EN50318_LONG, "run.speeds_km_h": [300.0]}),
    ("en50318-multiple-traction.yaml", {"catenary.n_spans": 24, "run.window_spans": [12, 13],
                                        "run.end_position_m": 1000.0}),
], ids=["410km_h", "hht", "en50318_250km_h", "en50318_300km_h", "two_pantographs"])
def test_the_default_window_at_other_speeds_integrators_lines_and_trains(config, over):
    _agree(config, over)


def test_the_refactorised_rows_are_the_trailing_blocks_factor(tiny_path):
    system = build_system(load_config(tiny_path, {"catenary.n_spans": 6}), 250.0)
    it = Integrator.from_run("newmark", 0.0, system.config.run.time_step_s)
    f = factorise(system, it)
    cat = system.cat
    n = cat.n
    A = (it.a0 * cat.M + it.w1 * (it.a1 * cat.C + cat.K)).tocsr()
    Ab = np.zeros((n, kn.BAND + 1))
    ab = np.zeros((kn.BAND + 1, n))
    for k in range(kn.BAND + 1):
        Ab[k:, k] = A.diagonal(-k)
        ab[k, :n - k] = A.diagonal(-k)
    for lo in (401, 640):
        U, dinv = f.U.copy(), f.dinv.copy()
        m = kn._patch_one(Ab, U, dinv, f.U, f.dinv, lo)
        assert 5 <= m < 200          # the recursion meets the whole line's rows within some 30 rows
        Lt = sla.cholesky_banded(ab[:, lo:].copy(), lower=True)      # the trailing block A[lo:, lo:]
        d = Lt[0] ** 2
        assert np.allclose(1.0 / dinv[lo:n], d, rtol=1e-13, atol=0)
        for k in range(1, kn.BAND + 1):
            ref = Lt[k, : n - lo - k] / Lt[0, : n - lo - k]     # L[i, i - k] for i = lo + k ..
            assert np.allclose(U[lo + k:n, k], ref, rtol=1e-12, atol=1e-12 * np.max(np.abs(ref)))
            assert np.all(U[lo:lo + k, k] == 0.0)             # nothing reaches behind the window's start
        assert np.array_equal(U[lo + m:], f.U[lo + m:])     # past the patch: the whole line's rows as they are


def test_the_dropper_columns_on_their_own_rows_are_the_whole_lines():
    # factorise solves each chunk of droppers on the rows around it only; against the columns
    # solved over the whole line (SciPy's banded solve) and cut at the same relative TAIL, on a
    # line long enough that the chunks' rows are a small part of it: the same columns, to round-off
    # (SciPy's solve is another LAPACK path: not bit for bit)
    system = build_system(load_config(CONFIGS / "s50-1-305.yaml", {"catenary.n_spans": 26}), 305.0)
    it = Integrator.from_run("newmark", 0.0, system.config.run.time_step_s)
    f = factorise(system, it)
    cat = system.cat
    n, nd = cat.n, len(cat.dropper_m)
    A = (it.a0 * cat.M + it.w1 * (it.a1 * cat.C + cat.K)).tocsr()
    ab = np.zeros((kn.BAND + 1, n))
    for k in range(kn.BAND + 1):
        ab[k, :n - k] = A.diagonal(-k)
    rhs = np.zeros((n, nd))
    rhs[cat.dropper_m, np.arange(nd)] = 1.0
    rhs[cat.dropper_c, np.arange(nd)] = -1.0
    Z = sla.solveh_banded(ab, rhs, lower=True)
    Z = np.where(np.abs(Z) > kn.TAIL * np.max(np.abs(Z), axis=0), Z, 0.0)
    assert np.all(f.hi - f.lo < n // 10)            # each column kept on a small part of the line
    for j in range(nd):
        zj = np.zeros(n)
        zj[f.lo[j]:f.hi[j]] = f.Zd[j, :f.hi[j] - f.lo[j]]
        assert np.allclose(zj, Z[:, j], rtol=1e-12, atol=1e-14 * np.max(np.abs(Z[:, j])))
    assert np.allclose(f.DZ, Z[cat.dropper_m] - Z[cat.dropper_c], rtol=1e-12, atol=1e-14 * np.max(np.abs(f.DZ)))


@pytest.mark.parametrize("edges", ["absorbing", "fixed"])
def test_windowed_lanes_equal_their_single_runs(tiny_path, edges):
    # eight spans of 60 m with short windows (60 m either side), so that the window's ends move and
    # are refactorised all along; lanes of their own catenaries (per-lane factors; with absorbing
    # ends the tension variant's dashpots differ too)
    base = {"catenary.n_spans": 8, "run.window_spans": [4, 5], "run.start_position_m": 60.0,
            "run.moving_window": {"behind_m": 60.0, "ahead_m": 60.0, "edges": edges}}
    variants = [{}, {"catenary.contact_wire.tension_N": 22_000.0}, {"pantograph.masses_kg[0]": 9.0},
                {"pantograph.static_force_N": 150.0, "catenary.dropper_stiffness_N_m": 50_000.0}]
    systems = []
    for v in variants:
        cfg = load_config(tiny_path, {**base, **v})
        systems.append(build_system(cfg, cfg.run.speeds_km_h[0]))
    batch = simulate_batch(systems)
    for s, got in zip(systems, batch, strict=True):
        one = simulate_fast(s)
        scale = np.max(np.abs(one.contact_force_N))
        assert got.contact_force_N.shape == one.contact_force_N.shape
        assert np.max(np.abs(got.contact_force_N - one.contact_force_N)) <= REL * scale
        assert np.allclose(got.support_height_m, one.support_height_m, rtol=0, atol=1e-12)


def test_the_droppers_found_by_bisection_are_those_of_the_full_scan(tiny_path, monkeypatch):
    # each step finds the droppers in its rows by bisection of their sorted first rows; with the
    # sort flag taken away it looks at every dropper of the line, as before: the same runs to the
    # bit, through a short window that moves along the whole line (droppers entering and leaving
    # it every few steps), one lane with a high uplift to slacken the droppers around its head
    base = {"catenary.n_spans": 8, "run.window_spans": [4, 5], "run.start_position_m": 60.0,
            "run.moving_window": {"behind_m": 60.0, "ahead_m": 60.0}}
    systems = []
    for v in ({}, {"pantograph.static_force_N": 260.0}, {"catenary.contact_wire.tension_N": 22_000.0}):
        cfg = load_config(tiny_path, {**base, **v})
        systems.append(build_system(cfg, cfg.run.speeds_km_h[0]))
    from pantocli.solve import fast

    assert fast._sorted_rows(factorise(systems[0], Integrator.from_run(
        systems[0].config.run.integrator, systems[0].config.run.hht_alpha, systems[0].config.run.time_step_s)).lo)
    bisected = simulate_batch(systems)
    monkeypatch.setattr(fast, "_sorted_rows", lambda rows: False)
    scanned = simulate_batch(systems)
    for a, b in zip(bisected, scanned, strict=True):
        assert np.array_equal(a.contact_force_N, b.contact_force_N)
        assert np.array_equal(a.support_height_m, b.support_height_m)
        assert a.active_set_iterations == b.active_set_iterations


def test_windowed_lanes_at_other_speeds_are_other_batches(tiny_path):
    # a batch's window covers every lane's heads: a faster lane would widen a slower one's
    over = {"run.moving_window": {}}
    a = load_config(tiny_path, over)
    b = load_config(tiny_path, {**over, "run.speeds_km_h": [300.0]})
    assert batch_key(a, 250.0) != batch_key(b, 300.0)
    assert batch_key(a.updated({"run.moving_window": None}), 250.0) == batch_key(b.updated({"run.moving_window": None}), 300.0)
    with pytest.raises(ValueError, match="moving window"):
        simulate_batch([build_system(a, 250.0), build_system(b, 300.0)])


# a line of two tension sections: the unknowns are numbered section after section, and the window's
# rows are the rows between the first one not behind its rear edge and the last one not ahead of its
# front edge (on such a line that takes in the rows of the sections' ends that lie between)
OVERLAP = CONFIGS / "s50-1-overlap-305.yaml"


def test_the_window_rows_on_a_line_of_sections():
    system = build_system(load_config(OVERLAP), 305.0)
    rx = row_positions_m(system)
    assert np.any(np.diff(rx) < 0.0)            # section B's rows start again from its first anchor
    rear = np.arange(-20.0, 700.0, 7.0)
    front = rear + 180.0
    lo, hi = window_rows(rx, rear, front)
    for r0, r1, a, b in zip(rear, front, lo, hi, strict=True):
        assert np.all(rx[:a] < r0)             # every row before the window is behind it
        assert np.all(rx[b:] > r1)             # every row after it ahead of it
        inside = np.flatnonzero((rx >= r0) & (rx <= r1))
        assert inside.size == 0 or (inside.min() >= a and inside.max() < b)
        assert a == len(rx) or rx[a] >= r0     # and it starts at the first row not behind
    seed = row_positions_m(build_system(load_config(CONFIGS / "s50-1-305.yaml"), 305.0))
    lo, hi = window_rows(seed, rear, front)     # rows in one order along the line: plain searches
    assert np.array_equal(lo, np.searchsorted(seed, rear, side="left"))
    assert np.array_equal(hi, np.searchsorted(seed, front, side="right"))


def test_windowed_lanes_through_an_overlap_equal_their_single_runs():
    # a short window (50 m behind, 80 m ahead) moving through both sections of the shipped overlap
    # line: its start crosses from section A's rows into section B's
    base = load_config(OVERLAP).updated({"run.start_position_m": 250.0, "run.end_position_m": 630.0,
                                          "run.window_spans": None, "run.window_m": [400.0, 460.0],
                                          "run.moving_window": {"behind_m": 50.0, "ahead_m": 80.0}})
    variants = [base.updated({"pantograph.masses_kg[0]": m, "pantograph.static_force_N": f0})
                for m, f0 in ((7.2, 145.0), (5.0, 120.0), (9.0, 170.0))]
    systems = [build_system(c, 305.0) for c in variants]
    rx = row_positions_m(systems[0])
    end_of_a = int(np.flatnonzero(np.diff(rx) < 0.0)[0])      # section A's last row
    lo, _ = window_rows(rx, np.array([630.0 - 50.0]), np.array([630.0 + 80.0]))
    assert lo[0] > end_of_a + 1000                            # at the end the window is all in section B
    batch = simulate_batch(systems)
    for s, r in zip(systems, batch, strict=True):
        one = simulate_fast(s)
        scale = np.max(np.abs(one.contact_force_N))
        assert np.max(np.abs(r.wire_force_N - one.wire_force_N)) <= REL * scale
        # both wires were touched
        assert np.any(one.wire_force_N[:, 0, 0] > 0) and np.any(one.wire_force_N[:, 0, 1] > 0)


@pytest.mark.slow
def test_the_default_window_through_an_overlap(tmp_path):
    """The shipped overlap line lengthened to 14 + 3 spans (section A, 0 - 850 m) and 3 + 24
    (section B, 600 - 1950 m), the pantograph from 50 to 1450 m: over the overlap (spans 14 - 16,
    650 - 800 m) and over section B after the window has left section A behind (1300 - 1400 m) the
    default window is cut from the line on both sides, and its statistics are the whole line's."""
    line = yaml.safe_load((CONFIGS / "catenary" / "s50-1-overlap.yaml").read_text())
    a, b = line["sections"][0]["catenary"], line["sections"][1]["catenary"]
    a["spans"] = [{"length_m": 50.0} for _ in range(6)] + a["spans"]      # 8 + 3 spans -> 14 + 3
    b["spans"] = b["spans"] + [{"length_m": 50.0} for _ in range(20)]     # 3 + 4 spans -> 3 + 24
    line["sections"][1]["start_m"] += 300.0
    data = yaml.safe_load(OVERLAP.read_text())
    data["catenary"] = line
    data["run"].update({"window_spans": [14, 16], "end_position_m": 1450.0})
    (tmp_path / "long.yaml").write_text(yaml.safe_dump(data))
    whole = load_config(tmp_path / "long.yaml")
    assert [s.end_m for s in whole.catenary.sections] == [850.0, 1950.0]
    window = whole.updated({"run.moving_window": {}})
    mw = window.run.moving_window
    v = whole.run.speeds_km_h[0]
    runs = [evaluate(c, v, simulate_fast(build_system(c, v)), 0.0, 0.0) for c in (whole, window)]
    for a_m, b_m in ((650.0, 800.0), (1300.0, 1400.0)):
        assert a_m - mw.behind_m > 0.0 and b_m + mw.ahead_m < whole.catenary.length_m
        ref, got = (statistics(c, r.result, r.filtered_N, 0, window=(a_m, b_m)).as_dict()
                    for c, r in zip((whole, window), runs, strict=True))
        for name, value in ref.items():
            assert abs(got[name] - value) <= WITHIN * abs(value) + 1e-12, (a_m, name, got[name], value)
    # the rear edge passed section A's far anchor (850 m) before the second window
    assert 1300.0 - mw.behind_m > 850.0
    # which lies past the window's horizon (907 m): within 0.1 % here all the same (the waves
    # coming back from its ends have had some 6 s to build up), not exact
    assert window_horizon_m(window, v) < 1300.0


# the seed line on 40 spans (2 km), the pantograph from 0 to 1700 m (20 s), a window 200 m behind
# the pantograph and 3 km ahead (its front beyond the line's end all through: the rear edge alone)
REAR_ONLY = {"catenary.n_spans": 40, "run.window_spans": [30, 31], "run.end_position_m": 1700.0,
             "run.moving_window": {"behind_m": 200.0, "ahead_m": 3000.0}}


@pytest.mark.slow
def test_a_window_is_exact_up_to_its_horizon_and_absorbing_edges_reflect_less():
    """Up to :func:`~pantocli.simulation.window_horizon_m` (here x = 451 m: the rear edge enters
    the line at 200 m, and the fastest wave, the messenger's 152 m/s, takes 3.0 s there and back)
    the windowed run is the whole line's to round-off, whichever its edges; past it the waves the
    edge reflects (fixed) or leaves out (absorbing) reach the pantograph. Measured over the run's
    last 10 s (x > 850 m): 5.8 N rms off the whole line's contact force with fixed edges, 0.8 N with
    absorbing ones (the pantograph's own sigma is 44 N)."""
    base = load_config(CONFIGS / "s50-1-305.yaml", REAR_ONLY)
    ref = simulate_fast(build_system(base.updated({"run.moving_window": None}), 305.0)).contact_force_N[:, 0]
    scale = float(np.max(np.abs(ref)))
    off = {}
    for edges in ("absorbing", "fixed"):
        cfg = base.updated({"run.moving_window.edges": edges})
        horizon = window_horizon_m(cfg, 305.0)
        assert 440.0 < horizon < 460.0
        r = simulate_fast(build_system(cfg, 305.0))
        x, d = r.position_m[:, 0], np.abs(r.contact_force_N[:, 0] - ref)
        assert np.max(d[x <= horizon]) <= 1e-9 * scale, edges          # round-off: measured 1e-10 N
        off[edges] = float(np.sqrt(np.mean(d[x > 850.0] ** 2)))
    assert off["fixed"] > 1.0                                           # the reflection is back
    assert off["absorbing"] < 0.25 * off["fixed"], off
    # the front end alone (200 m ahead, the rear beyond the line's start all through): its horizon
    # at x = 373 m (the run starts at 50 m; its first waves meet the end after 3.0 s, what it sends
    # back is at the pantograph 0.8 s later), exact up to there too
    cfg = base.updated({"run.moving_window": {"behind_m": 3000.0, "ahead_m": 200.0}})
    horizon = window_horizon_m(cfg, 305.0)
    assert 365.0 < horizon < 380.0
    r = simulate_fast(build_system(cfg, 305.0))
    x, d = r.position_m[:, 0], np.abs(r.contact_force_N[:, 0] - ref)
    assert np.max(d[x <= horizon]) <= 1e-9 * scale
    assert np.max(d) > 1.0                                              # and not past it


def test_absorbing_edges_are_refused_on_a_stitched_line():
    cfg = load_config(CONFIGS / "re330-330.yaml", {"run.moving_window": {}})
    with pytest.raises(ModelError, match=r"edges.*fixed"):
        check_solver(cfg, "fast")
    check_solver(cfg.updated({"run.moving_window.edges": "fixed"}), "fast")


def test_an_absorbing_windows_matrices_and_factor_are_the_cut_lines(tiny_path, monkeypatch):
    """At the end of a run whose window is cut at both ends: the window's A (its band), M and C
    (their ELL rows) on the rows solved are the whole line's less every wire element across an
    end, plus a dashpot sqrt(T mu) on each cut wire's last height (assembled here from the elements
    on their own), and the factor the run has patched and refactorised as its ends moved is that
    block's LDL^T (NumPy's Cholesky, to 1e-12)."""
    cfg = load_config(tiny_path, {"catenary.n_spans": 8, "run.window_spans": [3, 4], "run.end_position_m": 300.0,
                                  "run.moving_window": {"behind_m": 60.0, "ahead_m": 60.0}})
    system = build_system(cfg, cfg.run.speeds_km_h[0])
    seen = {}
    window = fast_module._window

    def spy(*args):
        seen["win"], seen["cat"] = out = window(*args)
        return out

    monkeypatch.setattr(fast_module, "_window", spy)
    simulate_batch([system])
    win, cat = seen["win"], seen["cat"]
    lo, hi, n = int(win.lo[-1]), int(win.hi[-1]), system.cat.n
    assert 0 < lo < hi < n and win.cur[0] >= 0 and win.cur[1] >= 0     # both ends cut
    it = Integrator.from_run("newmark", 0.0, cfg.run.time_step_s)
    run = cfg.run
    M, C = system.cat.M.toarray(), system.cat.C.toarray()
    A = it.a0 * M + it.w1 * (it.a1 * C + system.cat.K.toarray())
    el = system.cat.elements
    for e in range(len(el.h_m)):
        d = el.dofs[e]
        for c in (lo, hi):
            if d[d >= 0].min() < c <= d[d >= 0].max():
                keep = [a for a in range(4) if d[a] >= 0 and lo <= d[a] < hi]
                me = beam.consistent_mass(el.h_m[e:e + 1], el.line_density_kg_m[e])[0]
                ke = beam.stiffness(el.h_m[e:e + 1], el.EI_Nm2[e], el.tension_N[e])[0]
                ce = run.rayleigh_mass_1_s * me + run.rayleigh_stiffness_s * ke
                for a in keep:
                    for b in keep:
                        M[d[a], d[b]] -= me[a, b]
                        C[d[a], d[b]] -= ce[a, b]
                        A[d[a], d[b]] -= it.a0 * me[a, b] + it.w1 * (it.a1 * ce[a, b] + ke[a, b])
                    if a in (0, 2):
                        z = np.sqrt(el.tension_N[e] * el.line_density_kg_m[e])
                        C[d[a], d[a]] += z
                        A[d[a], d[a]] += it.w1 * it.a1 * z
    rows = np.arange(lo, hi)
    band = np.zeros((hi - lo, hi - lo))
    for k in range(kn.BAND + 1):
        i = rows[k:]
        band[i - lo, i - k - lo] = band[i - k - lo, i - lo] = win.Ab[i, k]
    assert np.max(np.abs(band - A[lo:hi, lo:hi])) <= 1e-12 * np.max(np.abs(A))
    for values, want in ((cat.Mv, M), (cat.Cv, C)):
        got = np.zeros((hi - lo, hi - lo))
        for r in rows:
            for k in range(cat.cols.shape[1]):
                j = cat.cols[r, k]
                if lo <= j < hi and (k == 0 or cat.cols[r, k] != cat.cols[r, k - 1]):
                    got[r - lo, j - lo] += values[r, k]
        assert np.max(np.abs(got - want[lo:hi, lo:hi])) <= 1e-12 * np.max(np.abs(want)), values is cat.Cv
    chol = np.linalg.cholesky(A[lo:hi, lo:hi])
    diag = np.diag(chol)
    unit = chol / diag
    assert np.allclose(cat.dinv[lo:hi], 1.0 / diag**2, rtol=1e-12, atol=0.0)
    for k in range(1, kn.BAND + 1):
        i = rows[k:]
        assert np.max(np.abs(cat.U[i, k] - unit[i - lo, i - k - lo])) <= 1e-12
