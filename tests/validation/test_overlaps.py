"""Overlaps: a line of two tension sections, the pantograph in contact with each wire that reaches it.

Known answers (``shared/design/real-lines.md``, issue 14):
- a second section whose wire is raised far above the head changes nothing: the run equals the
  first section's alone to the last bit;
- statically the forces on the two wires add up to the static uplift force (to round-off);
- a mirror-symmetric overlap gives mirrored static force shares on the two wires;
- the reference and fast solvers agree (1e-6 relative) through an overlap where the contact opens
  on either wire; every lane of a batch equals its single run.
"""

from __future__ import annotations

import copy

import numpy as np
import pytest
import yaml

from pantocli.config.loader import load_config
from pantocli.model.system import build_system
from pantocli.solve.common import contact_matrix, static_state
from pantocli.solve.fast import simulate_batch, simulate_fast
from pantocli.solve.reference import simulate_reference
from tests.conftest import CONFIGS

RUN = CONFIGS / "s50-1-overlap-305.yaml"
V = 305.0


def _line() -> dict:
    """The shipped overlap line as a mapping (its sections' pieces resolved by the loader later)."""
    return yaml.safe_load((CONFIGS / "catenary" / "s50-1-overlap.yaml").read_text())


def _config(tmp_path, line: dict, **run):
    data = yaml.safe_load(RUN.read_text())
    data["catenary"] = line
    data["run"].update(run)
    p = tmp_path / "run.yaml"
    p.write_text(yaml.safe_dump(data))
    return load_config(p)


def _static_forces(cfg, x_m: float) -> np.ndarray:
    """Static contact force on each wire with the pantograph standing at x."""
    c = cfg.updated({"run.start_position_m": x_m, "run.end_position_m": x_m + 1.0, "run.window_spans": None,
                     "run.window_m": [x_m, x_m + 1.0]})
    s = build_system(c, V)
    u = static_state(s)
    delta = contact_matrix(s, s.positions_m(0.0)) @ u - s.contact_gap_m(s.positions_m(0.0))
    return c.run.contact_stiffness_N_m * np.maximum(delta, 0.0)


def test_static_forces_add_up_to_the_static_uplift(tmp_path):
    cfg = load_config(RUN)
    f0 = cfg.pantograph.static_force_N
    shares = []
    for x in (380.0, 415.0, 422.5, 425.0, 431.0, 470.0):
        f = _static_forces(cfg, x)
        # a static equilibrium solved exactly by the active set: the sum is the uplift to round-off
        assert f.sum() == pytest.approx(f0, rel=1e-12, abs=0.0), (x, f)
        shares.append(f)
    assert shares[0][1] == 0.0 and shares[-1][0] == 0.0      # outside the transfer: one wire only
    assert all(f.min() > 0.0 for f in shares[1:-1])          # around mid-span of the overlap: both


def test_mirror_symmetric_overlap_gives_mirrored_shares(tmp_path):
    # the shipped line mirrored about 425 m needs B as long as A: 11 spans, 300 - 850 m
    line = _line()
    b = line["sections"][1]["catenary"]
    b["spans"] += [{"length_m": 50.0} for _ in range(4)]
    cfg = _config(tmp_path, line)
    assert [s.end_m for s in cfg.catenary.sections] == [550.0, 850.0]
    for d in (2.5, 7.0, 12.5):
        left, right = _static_forces(cfg, 425.0 - d), _static_forces(cfg, 425.0 + d)
        # the two sections are mirror images; the meshes are too (elements split each gap equally),
        # so the shares swap to round-off of the static solve
        np.testing.assert_allclose(left, right[::-1], rtol=1e-9)
        assert left[0] > left[1] > 0.0
    middle = _static_forces(cfg, 425.0)
    assert middle[0] == pytest.approx(middle[1], rel=1e-9)


def test_a_wire_raised_far_above_changes_nothing(tmp_path):
    """Section B raised 2 m everywhere (supports, droppers, anchors): the head never reaches it; the
    run equals section A's alone (the blocks of the line's matrices are independent). To the bit
    until the fast solver's sweeps stopped at the line's front (below 1e-18 of the peak, a peak
    over both sections' rows): now within 1e-9 relative, the batch tests' bound for what is
    round-off."""
    line = _line()
    b = line["sections"][1]["catenary"]
    for span in b["spans"]:
        span["support_height_m"] = 2.0
        span.pop("dropper_heights_m", None)
    b["last_anchor_height_m"] = 2.0
    run = {"start_position_m": 50.0, "end_position_m": 500.0}
    both = _config(tmp_path, line, **run)
    data = yaml.safe_load(RUN.read_text())
    data["catenary"] = copy.deepcopy(_line()["sections"][0]["catenary"])
    data["run"].update(run)
    (tmp_path / "alone.yaml").write_text(yaml.safe_dump(data))
    alone = load_config(tmp_path / "alone.yaml")
    ra, rb = simulate_fast(build_system(alone, V)), simulate_fast(build_system(both, V))
    assert rb.wire_force_N[:, 0, 1].max() == 0.0
    scale = np.max(np.abs(ra.contact_force_N))
    assert np.max(np.abs(rb.contact_force_N - ra.contact_force_N)) <= 1e-9 * scale
    np.testing.assert_allclose(rb.head_displacement_m, ra.head_displacement_m, rtol=0, atol=1e-12)
    np.testing.assert_allclose(rb.support_height_m[:, :len(ra.support_x_m)], ra.support_height_m, rtol=0, atol=1e-12)


@pytest.fixture(scope="module")
def transfer():
    """The fast and reference runs through the transfer (405 - 450 m) on the shipped line."""
    # 0.5 m elements (half the unknowns: the reference solver's cost) -- the agreement of two
    # solvers of the same equations does not depend on the mesh
    cfg = load_config(RUN).updated({"run.start_position_m": 405.0, "run.end_position_m": 450.0,
                                    "run.window_spans": None, "run.window_m": [410.0, 450.0],
                                    "run.element_length_m": 0.5})
    s = build_system(cfg, V)
    return s, simulate_fast(s), simulate_reference(s)


def test_reference_and_fast_agree_through_the_overlap(transfer):
    _, fast, ref = transfer
    f = ref.wire_force_N[:, 0, :]
    # the contact opens on either wire here and closes again
    for w in (0, 1):
        on = f[:, w] > 0.0
        assert np.any(on[:-1] & ~on[1:]) and np.any(~on[:-1] & on[1:]), f"wire {w} does not open and close"
    assert np.any((f > 0).all(axis=1))                       # and both touch at once
    scale = np.abs(ref.contact_force_N).max()
    # two implementations of the same equations: agreement to round-off amplified by the active
    # sets (1e-6 of the force is the tolerance the other solver-agreement tests use)
    assert np.abs(fast.wire_force_N - ref.wire_force_N).max() <= 1e-6 * scale
    assert np.abs(fast.contact_force_N - ref.contact_force_N).max() <= 1e-6 * scale
    np.testing.assert_allclose(fast.head_displacement_m, ref.head_displacement_m, rtol=0, atol=1e-9)
    np.testing.assert_allclose(np.nan_to_num(fast.wire_height_m), np.nan_to_num(ref.wire_height_m), rtol=0,
                               atol=1e-9)
    assert fast.wire_names == ("A", "B")


def test_total_force_is_the_sum_of_the_wires(transfer):
    _, fast, _ = transfer
    np.testing.assert_array_equal(fast.contact_force_N[:, 0], fast.wire_force_N[:, 0, :].sum(axis=1))


def test_lanes_equal_their_single_runs_through_the_overlap():
    base = load_config(RUN).updated({"run.start_position_m": 395.0, "run.end_position_m": 460.0,
                                     "run.window_spans": None, "run.window_m": [400.0, 460.0]})
    variants = [base.updated({"pantograph.masses_kg[0]": m, "pantograph.static_force_N": f0})
                for m, f0 in ((7.2, 145.0), (5.0, 120.0), (9.0, 170.0))]
    systems = [build_system(c, V) for c in variants]
    batch = simulate_batch(systems)
    for s, r in zip(systems, batch, strict=True):
        one = simulate_fast(s)
        np.testing.assert_allclose(r.wire_force_N, one.wire_force_N, rtol=0, atol=1e-9)
        np.testing.assert_allclose(r.head_displacement_m, one.head_displacement_m, rtol=0, atol=1e-12)
    # the lanes did differ in which wire they touched when
    assert not np.array_equal(batch[0].wire_force_N > 0, batch[1].wire_force_N > 0)


def test_raised_anchors_and_dropper_heights_are_designed_exactly():
    cfg = load_config(RUN)
    s = build_system(cfg, V)
    cat = s.cat
    # the contact wire of both sections hangs at its design height at every dropper (its out-of-
    # running parts included) in the static state of the catenary alone
    err = np.abs(cat.u_static[cat.dropper_c] - cat.target_contact_m[cat.mesh.dropper_nodes]).max()
    assert err < 1e-9
    assert cat.dropper_force_N.min() > 0.0
    h = cat.target_contact_m[cat.mesh.dropper_nodes]
    x = cat.mesh.x_m[cat.mesh.dropper_nodes]
    a = cat.mesh.dropper_nodes < cat.contact_wires[0].node1
    assert h[a & (np.abs(x - 445.0) < 1e-6)] == pytest.approx([0.08])       # A's dropper heights given
    assert h[~a & (np.abs(x - 405.0) < 1e-6)] == pytest.approx([0.08])      # and B's
    assert [w.h1_m for w in cat.contact_wires] == [0.8, 0.0]
    assert [w.h0_m for w in cat.contact_wires] == [0.0, 0.8]


def test_window_in_metres_is_the_window_in_spans(transfer):
    s, fast, _ = transfer
    from pantocli.post.statistics import lowpass, statistics, window_m

    spans = load_config(RUN)                                               # window_spans [8, 10]
    assert window_m(spans) == (350.0, 500.0)
    assert window_m(spans.updated({"run.window_spans": None, "run.window_m": [350.0, 500.0]})) == (350.0, 500.0)
    cfg = s.config
    filtered = lowpass(fast.contact_force_N, cfg.run.time_step_s, cfg.run.filter_cutoff_Hz, cfg.run.filter_order)
    metres = cfg.updated({"run.window_m": [420.0, 440.0]})
    inner = statistics(metres, fast, filtered, 0)
    assert inner == statistics(cfg, fast, filtered, 0, window=(420.0, 440.0))   # a response's own window
    assert inner != statistics(cfg, fast, filtered, 0)


def test_a_response_takes_its_own_window(tmp_path):
    """studies/overlap.yaml: a response over the overlap's middle span reads the columns the run
    wrote for that window, equal to the statistics of that stretch of the same run."""
    from pantocli.post.statistics import statistics
    from pantocli.simulation import simulate
    from pantocli.study.load import load_study
    from pantocli.study.responses import values, windows_of
    from pantocli.study.runner import RunSpec, execute

    study = load_study(CONFIGS.parent / "studies" / "overlap.yaml")
    responses = study.config.responses
    assert windows_of(responses) == ((400.0, 450.0),)
    # a short run over the overlap keeps the test quick: from 395 m, the window 400 - 450 m
    base = study.base.updated({"run.start_position_m": 395.0, "run.end_position_m": 460.0,
                               "run.window_spans": None, "run.window_m": [395.0, 460.0]})
    spec = RunSpec(run_id="r", base=base.model_dump(mode="json"), overrides={}, speeds_km_h=(305.0,),
                   windows_m=windows_of(responses))
    row = execute(spec)
    assert row["status"] == "ok", row
    sp = simulate(base).speeds[0]
    own = statistics(base, sp.result, sp.filtered_N, 0, window=(400.0, 450.0))
    transfer = next(r for r in responses if r.name == "sigma_transfer")
    assert values(row, transfer) == {"sigma_transfer": pytest.approx(own.std_contact_force_N, rel=1e-12)}
    whole = next(r for r in responses if r.name == "sigma")
    assert values(row, whole)["sigma"] != values(row, transfer)["sigma_transfer"]
    assert "en50119_pass@305kmh@400-450m" in row


def _stitched_line() -> dict:
    """The test line with both sections stitched (a short stitch wire at every support)."""
    line = _line()
    for sec in line["sections"]:
        sec["catenary"]["stitch_wire"] = {"length_m": 8.0, "tension_N": 2500.0, "line_density_kg_m": 0.3,
                                          "dropper_positions_m": [-2.0, 2.0]}
    return line


def test_a_stitched_overlap_through_the_moving_window(tmp_path):
    """The moving window on a stitched line of two tension sections (the renumbered-band form,
    the sections' unknowns ordered node by node, section after section): 150 m behind and 200 m
    ahead gives the whole line's contact forces within 0.1 % (3.5e-11 relative measured); a window
    of 50 m and 60 m does cut the line (2 % off measured), so the window is in effect."""
    line = _stitched_line()
    cfg = _config(tmp_path, line, start_position_m=300.0, end_position_m=560.0, window_spans=None,
                  window_m=[415.0, 540.0], element_length_m=0.5)
    whole = simulate_fast(build_system(cfg, V)).wire_force_N

    def windowed(behind, ahead):
        res = simulate_fast(build_system(cfg.updated({"run.moving_window": {"behind_m": behind, "ahead_m": ahead}}), V))
        assert res.solver == "fast (renumbered band)"
        return np.abs(res.wire_force_N - whole).max() / np.abs(whole).max()

    assert windowed(150.0, 200.0) <= 1e-3
    assert windowed(50.0, 60.0) > 1e-3


def test_a_stitched_overlap_runs_in_the_renumbered_band_form(tmp_path):
    """Both sections stitched (a short stitch wire at every support): the line's matrices are not
    banded, the fast solver takes its renumbered-band form (the sections' unknowns ordered node by
    node, section after section), and it agrees with the reference solver through the transfer."""
    line = _stitched_line()
    cfg = _config(tmp_path, line, start_position_m=410.0, end_position_m=440.0, window_spans=None,
                  window_m=[415.0, 440.0], element_length_m=0.5)
    s = build_system(cfg, V)
    assert not s.cat.banded and s.cat.n_stitch > 0
    fast, ref = simulate_fast(s), simulate_reference(s)
    assert fast.solver == "fast (renumbered band)"
    assert np.any((ref.wire_force_N[:, 0, :] > 0).all(axis=1))          # both wires touched
    scale = np.abs(ref.contact_force_N).max()
    assert np.abs(fast.wire_force_N - ref.wire_force_N).max() <= 1e-6 * scale


def test_a_gap_rows_unused_slots_read_nothing():
    """The renumbered-band loop's gap rows have five slots; the unused ones (weight zero, index 0)
    point at row 0, which a moving window leaves behind with whatever the loop's work vectors
    hold there. They are skipped, so a NaN there does not reach the contact (it did: the
    stitched-overlap window test failed once in a while when the allocator handed back used
    memory)."""
    from pantocli.solve.sparse import _g_dot

    gi = np.array([[[5, 0, 6, 7, 0]]], dtype=np.int64)
    gv = np.array([[[1.0, 0.0, -0.5, 0.25, 0.0]]])
    x = np.arange(10.0)
    x[0] = np.nan
    assert _g_dot(gi, gv, 0, 0, x) == 5.0 - 3.0 + 1.75
