"""Real lines: spans as built, point masses, worn wire, irregularities, dropper-length errors,
static elasticity. Known answers with their tolerances and reasons."""

from __future__ import annotations

import math

import numpy as np
import pytest
import yaml

from pantocli.config.loader import load_config
from pantocli.config.schema import SimulationConfig
from pantocli.model.catenary import DOF_PER_NODE, WC, build_catenary
from pantocli.model.elasticity import elasticity
from pantocli.model.receptance import receptance
from pantocli.model.system import build_system
from pantocli.simulation import simulate
from pantocli.solve.fast import simulate_batch
from tests.conftest import CONFIGS, DATA


def _tiny(**catenary) -> SimulationConfig:
    cfg = load_config(DATA / "tiny.yaml")
    data = cfg.model_dump(mode="json")
    data["catenary"].update(catenary)
    return SimulationConfig.model_validate(data)


def _as_span_list(cfg: SimulationConfig, **span_fields) -> SimulationConfig:
    data = cfg.model_dump(mode="json")
    cat = data["catenary"]
    cat["spans"] = [{"length_m": cat["span_length_m"], **span_fields} for _ in range(cat["n_spans"])]
    cat["n_spans"] = None
    cat["span_length_m"] = None
    return SimulationConfig.model_validate(data)


def test_span_list_of_equal_spans_is_the_uniform_line():
    """The same line written span by span: node positions are summed instead of multiplied, so
    the results agree to round-off (bound 1e-9 relative), not to the bit."""
    cfg = _tiny()
    listed = _as_span_list(cfg)
    assert listed.catenary.support_positions_m == cfg.catenary.support_positions_m
    a, b = simulate(cfg), simulate(listed)
    for sa, sb in zip(a.speeds, b.speeds, strict=True):
        da, db = sa.pantographs[0].statistics.as_dict(), sb.pantographs[0].statistics.as_dict()
        for k in da:
            assert db[k] == pytest.approx(da[k], rel=1e-9, abs=1e-9), k


def test_zero_irregularity_gives_todays_results_to_the_last_bit():
    cfg = _tiny()
    zero = _tiny(irregularity={
        "profile": {"source": "zeros", "position_m": [0.0, cfg.catenary.length_m], "deviation_mm": [0.0, 0.0]},
        "random": {"rms_mm": 0.0, "wavelength_min_m": 1.0, "wavelength_max_m": 10.0, "seed": 1},
        "droppers": {"sd_mm": 0.0, "seed": 3}})
    a, b = simulate(cfg), simulate(zero)
    for sa, sb in zip(a.speeds, b.speeds, strict=True):
        assert np.array_equal(sa.result.contact_force_N, sb.result.contact_force_N)
        assert np.array_equal(sa.result.support_height_m, sb.result.support_height_m)


def test_static_design_holds_support_heights_and_held_deviations():
    """A line of unequal spans with a lowered support (a bridge) and a measured profile: in the
    static state the contact wire sits at design height plus the held deviation at every dropper
    and held support, to round-off (the design is exact: 1e-9 m)."""
    cfg = _tiny()
    data = cfg.model_dump(mode="json")
    cat = data["catenary"]
    drops = cat["dropper_positions_m"]
    cat["spans"] = [{"length_m": 60.0}, {"length_m": 66.0, "support_height_m": -0.25,
                                          "dropper_positions_m": [d * 66.0 / 60.0 for d in drops]},
                    {"length_m": 54.0, "support_height_m": -0.25, "encumbrance_m": 1.4,
                     "dropper_positions_m": [d * 54.0 / 60.0 for d in drops]}]
    cat["n_spans"] = cat["span_length_m"] = None
    x = np.linspace(0.0, 180.0, 361)
    cat["irregularity"] = {"profile": {"source": "test", "position_m": x.tolist(),    # a long wave: held
                                       "deviation_mm": (8.0 * np.sin(2 * np.pi * x / 37.0)).tolist()}}
    c = SimulationConfig.model_validate(data)
    model = build_catenary(c.catenary, c.run)
    held = np.concatenate([model.mesh.dropper_nodes, model.mesh.support_nodes[1:-1]])
    w = model.u_static[model.gmap[DOF_PER_NODE * held + WC]]
    assert np.max(np.abs(w - model.target_contact_m[held])) < 1e-9
    dev = model.deviation
    assert dev.hold_wavelength_m < 37.0 / 1.5        # 37 m is a wave the droppers hold
    expect = 8e-3 * np.sin(2 * np.pi * model.mesh.x_m[held] / 37.0)
    # held as given, but for the resampling of the profile (0.5 m points on a 0.1 m grid) and, within
    # one lambda_c of the anchors, the cut-off wave (37 m does not fit 180 m a whole number of times)
    err = np.abs(model.target_contact_m[held] - _design(c, model.mesh.x_m[held]) - expect)
    inner = (model.mesh.x_m[held] > dev.hold_wavelength_m) & (model.mesh.x_m[held] < 180.0 - dev.hold_wavelength_m)
    # (inside: 1e-4 m, 1.2 % of the 8 mm amplitude, the leakage of the spectral split measured 0.07 mm)
    assert np.max(err[inner]) < 1e-4 and np.max(err) < 5e-4
    assert np.max(np.abs(dev.gap_m(model.mesh.x_m[held]))) < 5e-4     # held: not in the gap
    # the uplift at supports follows the real support positions
    assert np.allclose(model.mesh.x_m[model.mesh.support_nodes], [0.0, 60.0, 126.0, 180.0])


def _design(cfg, x):
    from pantocli.model.line import target_profile

    return target_profile(cfg.catenary, x)


def test_point_mass_and_worn_wire_change_the_mass_exactly():
    """The contact wire's mass seen by a rigid vertical translation of its free nodes: a point mass
    adds its mass, a worn stretch removes (1 - f) mu L (consistent mass integrates exactly)."""
    cfg = _tiny(dropper_line_density_kg_m=0.0)     # dropper masses follow the wire's sag: leave them out
    base = build_catenary(cfg.catenary, cfg.run)

    def translation_mass(model):
        t = np.zeros(model.n)
        idx = model.gmap[DOF_PER_NODE * np.arange(model.mesh.n_nodes) + WC]
        t[idx[idx >= 0]] = 1.0
        return float(t @ (model.M @ t))

    pm = _tiny(dropper_line_density_kg_m=0.0, point_masses=[{"position_m": 71.3, "mass_kg": 7.5}])
    mpm = build_catenary(pm.catenary, pm.run)
    assert 71.3 in mpm.mesh.x_m
    worn = _tiny(dropper_line_density_kg_m=0.0, worn_sections=[{"from_m": 20.0, "to_m": 50.0, "remaining_area_fraction": 0.8}])
    mw = build_catenary(worn.catenary, worn.run)
    assert {20.0, 50.0} <= set(mw.mesh.x_m)
    mu = cfg.catenary.contact_wire.line_density_kg_m
    assert translation_mass(mpm) - translation_mass(base) == pytest.approx(7.5, rel=1e-9)
    assert translation_mass(base) - translation_mass(mw) == pytest.approx(0.2 * mu * 30.0, rel=1e-9)


def _string_error(h_m: float) -> float:
    cfg = load_config(CONFIGS / "en50318.yaml")
    data = cfg.model_dump(mode="json")
    cat = data["catenary"]
    cat["contact_wire"] = {"tension_N": 20000.0, "line_density_kg_m": 1.35, "bending_stiffness_Nm2": 0.0}
    cat["messenger_wire"] = {"tension_N": 16000.0, "line_density_kg_m": 1.07, "bending_stiffness_Nm2": 0.0}
    cat["dropper_stiffness_N_m"] = 1e9
    cat["messenger_support_stiffness_N_m"] = 1e10
    cat["steady_arm"] = {"mass_kg": 0.0, "stiffness_N_m": 1e9, "hold": "design_height"}
    data["run"].update({"element_length_m": h_m, "time_step_s": 5e-4})
    c = SimulationConfig.model_validate(data)
    model = build_catenary(c.catenary, c.run)
    sup = np.array(c.catenary.support_positions_m)
    k = 4                                        # the fifth span: away from the anchors
    x_d = sup[k] + np.array(c.catenary.dropper_positions_m)
    el = elasticity(model, sup, x_d, 50.0)
    assert not el.slack_droppers.any()
    L = sup[k + 1] - sup[k]
    xi = x_d - sup[k]
    expect = xi * (L - xi) / ((20000.0 + 16000.0) * L)
    return float(np.max(np.abs(el.uplift_m / 50.0 - expect) / expect))


def test_elasticity_of_two_strings_on_rigid_droppers_is_one_string():
    """Known answer: strings (EI = 0) tied by rigid droppers between rigid supports act as one
    string of tension T_cw + T_mw at the droppers, e(x) = x (L - x) / ((T_cw + T_mw) L).

    How close the beam model must come, and why: the wires are Hermite elements, C1 (one slope per
    node), but a string under a point force has a slope jump there. The elements either side of
    every dropper must bend to bridge it, and with EI = 0 only the tension resists that, so the
    model is too stiff by a share of order h / (dropper interval): a first-order error in the
    element length h (what is made 'rigid' adds 1e-5 at most: droppers and steady arms 1e9 N/m,
    messenger supports 1e10 N/m, against the strings' T / interval of about 5e3 N/m). So: below
    1 % at h = 0.25 m (0.59 % measured), and halving h halves it (ratio 2 +/- 5 %). A real wire
    has EI > 0, is C1 itself, and has no such kink."""
    coarse, fine = _string_error(0.25), _string_error(0.125)
    assert coarse < 0.01
    assert coarse / fine == pytest.approx(2.0, rel=0.05)


def test_elasticity_says_when_droppers_go_slack():
    cfg = load_config(CONFIGS / "en50318.yaml")
    model = build_catenary(cfg.catenary, cfg.run)
    sup = np.array(cfg.catenary.support_positions_m)
    x = np.array([sup[4] + 30.0])
    small, big = elasticity(model, sup, x, 10.0), elasticity(model, sup, x, 2000.0)
    assert small.slack_droppers[0] == 0 and big.slack_droppers[0] > 0
    assert big.elasticity_mm_N[0] > small.elasticity_mm_N[0]      # slack droppers carry nothing: softer


def _sine_profile(length_m: float, wavelength_m: float, amplitude_mm: float) -> dict:
    x = np.arange(0.0, length_m + 0.05, 0.05)
    return {"source": "sine", "position_m": x.tolist(),
            "deviation_mm": (amplitude_mm * np.sin(2 * np.pi * x / wavelength_m)).tolist()}


def test_sinusoidal_deviation_puts_a_peak_in_the_force_spectrum_at_v_over_lambda():
    """lambda = 11.3 m at 250 km/h: 6.15 Hz, between the span harmonics (k x 1.157 Hz) and away
    from the dropper-interval frequency. The difference to the regular line's force peaks there,
    within one bin of the spectrum (0.05 Hz over the 20 s of zero-padded record)."""
    cfg = load_config(CONFIGS / "en50318.yaml").updated({"run.speeds_km_h": [250.0]})
    lam = 11.3
    irr = cfg.updated({"catenary.irregularity": {"profile": _sine_profile(cfg.catenary.length_m, lam, 3.0)}})
    a, b = simulate(cfg), simulate(irr)
    t, x = a.speeds[0].result.t_s, a.speeds[0].result.position_m[:, 0]
    inside = (x > 240.0) & (x < 660.0)
    dF = b.speeds[0].result.contact_force_N[inside, 0] - a.speeds[0].result.contact_force_N[inside, 0]
    dt = t[1] - t[0]
    n = int(20.0 / dt)
    spec = np.abs(np.fft.rfft((dF - dF.mean()) * np.hanning(len(dF)), n))
    f = np.fft.rfftfreq(n, dt)
    band = (f > 0.5) & (f < 20.0)
    peak = f[band][np.argmax(spec[band])]
    assert abs(peak - (250.0 / 3.6) / lam) <= 0.05


def test_stiff_line_force_variation_tends_to_the_receptance_closed_form():
    """A line made very stiff (short spans, droppers every metre, tension 1 MN, rigid droppers and
    supports) with a short-wave deviation r = a sin(2 pi x / lambda) in the contact gap: the force
    varies at w = 2 pi v / lambda with |dF| = a / |H(w) + 1 / kc|. The formula leaves out the line's
    own compliance at the head: its static elasticity here is 1.1e-6 m/N on average (contact and
    messenger wire as one string over the 12 m spans), against |H + 1 / kc| = 8.9e-5 m/N with the
    soft contact spring chosen for this test (kc = 10 kN/m; at 50 kN/m the head's mass cancels
    most of 1 / kc at 18.5 Hz and the line's compliance would be 11 % of the sum): 1.2 %, with the
    line's inertia adding to it; bound 3 %."""
    cfg = load_config(DATA / "tiny.yaml")
    data = cfg.model_dump(mode="json")
    cat = data["catenary"]
    cat.update({"span_length_m": 12.0, "n_spans": 12, "dropper_positions_m": [float(d) for d in range(1, 12)],
                "dropper_stiffness_N_m": 1e9, "messenger_support_stiffness_N_m": 1e10, "presag_m": 0.0,
                "steady_arm": {"mass_kg": 0.0, "stiffness_N_m": 1e9, "hold": "design_height"}})
    cat["contact_wire"] = {"tension_N": 1e6, "line_density_kg_m": 1.35, "bending_stiffness_Nm2": 150.0}
    cat["messenger_wire"] = {"tension_N": 1e6, "line_density_kg_m": 1.07, "bending_stiffness_Nm2": 100.0}
    data["run"].update({"element_length_m": 0.25, "time_step_s": 5e-4, "window_spans": [4, 10],
                        "contact_stiffness_N_m": 10000.0, "speeds_km_h": [100.0]})
    lam, a_mm = 1.5, 1.0                     # shorter than two dropper intervals: in the contact gap
    base = SimulationConfig.model_validate(data)
    wavy = base.updated({"catenary.irregularity": {"profile": _sine_profile(base.catenary.length_m, lam, a_mm)}})
    r0, r1 = simulate(base).speeds[0].result, simulate(wavy).speeds[0].result
    x = r0.position_m[:, 0]
    inside = (x > 48.0) & (x < 120.0)
    dF = r1.contact_force_N[inside, 0] - r0.contact_force_N[inside, 0]
    v = 100.0 / 3.6
    w = 2 * np.pi * v / lam
    t = r0.t_s[inside]
    X = np.column_stack([np.sin(w * t), np.cos(w * t), np.ones_like(t)])
    coef = np.linalg.lstsq(X, dF, rcond=None)[0]
    amp = math.hypot(coef[0], coef[1])
    H = receptance(base.pantograph, np.array([w / (2 * np.pi)]))[0]
    expect = a_mm * 1e-3 / abs(H + 1.0 / base.run.contact_stiffness_N_m)
    assert amp == pytest.approx(expect, rel=0.03)


def test_lines_differing_in_geometry_share_one_factorisation():
    """Dropper-length errors and irregularities change no matrix: eight such lines in a batch use
    one factorisation, and each lane equals its single run (the tests' 1e-9)."""
    cfg = _tiny()
    lines = [cfg.updated({"catenary.irregularity": {
        "droppers": {"sd_mm": 5.0, "seed": s},
        "random": {"rms_mm": 2.0, "wavelength_min_m": 1.0, "wavelength_max_m": 8.0, "seed": 100 + s}}})
        for s in range(8)]
    v = cfg.run.speeds_km_h[0]
    systems = [build_system(c, v) for c in lines]
    factors: dict = {}
    batch = simulate_batch(systems, factors)
    assert len(factors) == 1
    for c, r in zip(lines, batch, strict=True):
        single = simulate_batch([build_system(c, v)])[0]
        assert np.max(np.abs(r.contact_force_N - single.contact_force_N)) <= 1e-9 * np.max(np.abs(single.contact_force_N))
    # and they are different lines
    assert not np.array_equal(batch[0].contact_force_N, batch[1].contact_force_N)


def test_reference_and_fast_solvers_agree_on_an_irregular_line():
    cfg = _tiny(irregularity={"droppers": {"errors_mm": [3.0, -4.0, 2.0] + [0.0] * 24},
                              "random": {"rms_mm": 3.0, "wavelength_min_m": 2.0, "wavelength_max_m": 12.0,
                                         "seed": 5}})
    if len(cfg.catenary.dropper_positions_m) * cfg.catenary.n_spans != 27:
        pytest.skip("the tiny line's dropper count changed")
    fast, ref = simulate(cfg, solver="fast"), simulate(cfg, solver="reference")
    Ff, Fr = fast.speeds[0].result.contact_force_N, ref.speeds[0].result.contact_force_N
    assert np.max(np.abs(Ff - Fr)) <= 1e-6 * np.max(np.abs(Fr))


def test_random_irregularity_has_its_rms_and_band():
    cfg = _tiny(irregularity={"random": {"rms_mm": 2.0, "wavelength_min_m": 1.0, "wavelength_max_m": 10.0,
                                         "seed": 11}})
    model = build_catenary(cfg.catenary, cfg.run)
    x = np.linspace(0.0, cfg.catenary.length_m, 20001)
    d = model.deviation.deviation_m(x)
    assert np.sqrt(np.mean(d**2)) == pytest.approx(2e-3, rel=0.1)    # finite line: the rms of a draw, within 10 %
    same = build_catenary(cfg.catenary, cfg.run).deviation.deviation_m(x)
    assert np.array_equal(d, same)                                     # the seed repeats the line
    other = cfg.updated({"catenary.irregularity.random.seed": 12})
    assert not np.array_equal(d, build_catenary(other.catenary, other.run).deviation.deviation_m(x))


def test_profile_csv_is_read_relative_to_the_run_file(tmp_path):
    (tmp_path / "height.csv").write_text("position_m,deviation_mm\n0,0\n100,2\n200,0\n")
    run = yaml.safe_load((DATA / "tiny.yaml").read_text())
    run["catenary"]["irregularity"] = {"profile_csv": "height.csv"}
    (tmp_path / "run.yaml").write_text(yaml.safe_dump(run))
    cfg = load_config(tmp_path / "run.yaml")
    prof = cfg.catenary.irregularity.profile
    assert prof.position_m == [0.0, 100.0, 200.0] and prof.deviation_mm == [0.0, 2.0, 0.0]
    assert prof.source.endswith("height.csv")


def test_tolerance_study_draws_a_line_per_sample(tmp_path):
    """The uncertainty step's line tolerances: every sample its own line (its seed in the row, the
    results different), the same study seed the same lines, and a failed sample counted as
    failing EN 50119 in the probability (an upper bound)."""
    from pantocli.steps import uncertainty
    from pantocli.steps.context import StudyContext
    from pantocli.study.load import load_study
    from pantocli.study.runner import Runner
    from pantocli.study.uncertainty import en50119_risk

    (tmp_path / "tiny.yaml").write_text((DATA / "tiny.yaml").read_text())
    study = {"name": "tol", "base_config": "tiny.yaml", "seed": 5,
             "factors": [{"name": "M1", "path": "pantograph.masses_kg[0]", "percent": 10}],
             "responses": [{"name": "sigma", "statistic": "std_contact_force_N", "speed_km_h": 250.0}],
             "steps": [{"type": "uncertainty", "name": "lines", "samples": 4, "method": "monte-carlo",
                        "line": {"dropper_length_sd_mm": 5.0,
                                 "waviness": {"rms_mm": 1.5, "wavelength_min_m": 1.0, "wavelength_max_m": 10.0}}}]}
    p = tmp_path / "tol.yaml"
    p.write_text(yaml.safe_dump(study))

    def run(out):
        ctx = StudyContext(study=load_study(p), out=tmp_path / out, runner=Runner(jobs=1, quiet=True))
        return uncertainty.run(ctx, ctx.study.config.steps[0])

    a, b = run("a"), run("b")
    seeds = a.samples["line_seed"].tolist()
    assert len(set(seeds)) == 4 and seeds == b.samples["line_seed"].tolist()
    assert a.samples["sigma"].nunique() == 4
    assert np.array_equal(a.samples["sigma"].to_numpy(), b.samples["sigma"].to_numpy())
    import pandas as pd

    runs = pd.read_csv(tmp_path / "a" / "lines" / "runs.csv")
    assert runs["line_seed"].tolist() == seeds
    assert (runs["catenary.irregularity.droppers.seed"] == runs["line_seed"]).all()
    # a failed run counts as failing each check
    rows = [dict(r) for r in runs.to_dict("records")]
    rows[0]["status"] = "failed"
    risk = en50119_risk(rows, (250.0,))
    ok_fail = [en50119_risk(rows[1:], (250.0,))[i]["failures"] for i in range(2)]
    assert [r["failures"] for r in risk] == [k + 1 for k in ok_fail]
    assert all(r["of_which_failed_runs"] == 1 and r["runs"] == 4 for r in risk)


STITCH = {"length_m": 14.0, "tension_N": 2800.0, "line_density_kg_m": 0.31, "dropper_positions_m": [-4.0, 4.0]}


def test_stitched_line_static_design_is_exact():
    cfg = _tiny(stitch_wire=STITCH)
    m = build_catenary(cfg.catenary, cfg.run)
    assert m.n_stitch > 0 and not m.banded
    assert len(m.dropper_m) == 27 + 2 * 2                       # two stitched supports, two stitch droppers each
    nodes = np.array([np.flatnonzero(m.gmap == i)[0] // DOF_PER_NODE for i in m.dropper_c])
    assert np.max(np.abs(m.u_static[m.dropper_c] - m.target_contact_m[nodes])) < 1e-9
    assert np.all(m.dropper_force_N > 0)


def _stitch_sag_error(h_m: float) -> float:
    """The stitch wire's static deflection below the chord between its clamps, at its droppers,
    against a string's: F_k at x_k and its weight, delta(x) = sum_k F_k G(x, x_k) + mu g x' (a - x') / (2 T)."""
    st = {**STITCH, "bending_stiffness_Nm2": 0.0}
    cfg = _tiny(stitch_wire=st, dropper_line_density_kg_m=0.0, messenger_clamp_mass_kg=0.0)
    cfg = cfg.updated({"run.element_length_m": h_m})
    m = build_catenary(cfg.catenary, cfg.run)
    sup = cfg.catenary.support_positions_m[1]
    xa, xb = sup - 7.0, sup + 7.0
    a = xb - xa
    ua, ub = (m.u_static[m.gmap[DOF_PER_NODE * int(np.argmin(np.abs(m.mesh.x_m - x))) + 2]] for x in (xa, xb))
    xs = sup + np.array(st["dropper_positions_m"])
    F = m.dropper_force_N[27:29]                                 # the first stitch wire's droppers
    us = m.u_static[m.dropper_m[27:29]]
    chord = ua + (ub - ua) * (xs - xa) / a
    T, g = st["tension_N"], cfg.run.gravity_m_s2

    def G(x, xi):
        x, xi = x - xa, xi - xa
        return np.where(x <= xi, x * (a - xi), xi * (a - x)) / (T * a)

    expect = np.array([sum(F[k] * G(x, xs[k]) for k in range(2)) for x in xs]) \
        + st["line_density_kg_m"] * g * (xs - xa) * (xb - xs) / (2 * T)
    return float(np.max(np.abs((chord - us) - expect) / expect))


def test_stitch_wire_hangs_as_a_string():
    """Known answer: the stitch wire (EI = 0) between its clamps sags below their chord as a string
    of its tension under its weight and the stitch droppers' forces. As for the elasticity test,
    the C1 Hermite element cannot follow the string's kinks at the droppers: an error first order in
    h (below 2 % at h = 1 m, halving with h)."""
    coarse, fine = _stitch_sag_error(1.0), _stitch_sag_error(0.5)
    assert coarse < 0.02
    assert fine < coarse and coarse / fine == pytest.approx(2.0, rel=0.15)


def test_renumbered_band_solver_agrees_with_reference_and_fast():
    """The stitched line through the renumbered-band solver against the reference solver (1e-6
    relative: the same equations, round-off apart), and the method itself on a banded line against
    the compiled fast solver (1e-9)."""
    from pantocli.solve.sparse import simulate_sparse

    cfg = _tiny(stitch_wire=STITCH)
    fast, ref = simulate(cfg, solver="fast"), simulate(cfg, solver="reference")
    Ff, Fr = fast.speeds[0].result.contact_force_N, ref.speeds[0].result.contact_force_N
    assert fast.speeds[0].result.solver == "fast (renumbered band)"
    assert np.max(np.abs(Ff - Fr)) <= 1e-6 * np.max(np.abs(Fr))
    plain = _tiny()
    system = build_system(plain, plain.run.speeds_km_h[0])
    a = simulate_batch([system])[0].contact_force_N
    b = simulate_sparse(system).contact_force_N
    assert np.max(np.abs(a - b)) <= 1e-9 * np.max(np.abs(a))


def test_stitch_wire_evens_out_the_elasticity():
    """Its purpose: the droppers next to the support hang from the stitch wire instead of the
    messenger near its support point, so the contact wire is carried elastically there; the
    elasticity near the support rises towards mid-span's and the uniformity
    u = (max - min)/(max + min) of the span falls. The EN 50318 line, its first and last droppers
    (5 m from the supports) hung from a 14 m stitch wire instead, at 1 m steps."""
    cfg = load_config(CONFIGS / "en50318.yaml")
    drops = cfg.catenary.dropper_positions_m
    stitched = cfg.updated({"catenary.dropper_positions_m": drops[1:-1],
                            "catenary.stitch_wire": {**STITCH, "dropper_positions_m": [-5.0, 5.0]}})
    sup = np.array(cfg.catenary.support_positions_m)
    x = np.arange(sup[4], sup[5] + 1e-9, 1.0)
    plain = elasticity(build_catenary(cfg.catenary, cfg.run), sup, x, 50.0)
    st = elasticity(build_catenary(stitched.catenary, stitched.run), sup, x, 50.0)
    near = np.abs(x - sup[4]) < 5.0
    assert np.mean(st.elasticity_mm_N[near]) > np.mean(plain.elasticity_mm_N[near])
    assert st.spans[0].uniformity < plain.spans[0].uniformity


def test_the_readmes_real_line_example_builds(tmp_path):
    """The README's YAML example of a real line (span list, stitch wire, point mass, worn stretch,
    profile, random waviness, dropper errors) is a valid model that builds, and runs."""
    text = (CONFIGS.parent / "README.md").read_text()
    start = text.index("```yaml\ncatenary:\n  base: en50318-2002\n  n_spans: null")
    block = text[start + len("```yaml\n"):text.index("```", start + 10)]
    (tmp_path / "run.yaml").write_text("name: example\n" + block + "pantograph: en50318-2002\n"
                                       "run: {speeds_km_h: [250.0], window_spans: [2, 2], element_length_m: 1.0, "
                                       "time_step_s: 0.002}\n")
    x = np.arange(0.0, 180.01, 0.5)
    (tmp_path / "height.csv").write_text("position_m,deviation_mm\n" + "".join(f"{a},{2 * np.sin(a / 7):.4f}\n" for a in x))
    cfg = load_config(tmp_path / "run.yaml")
    cat = cfg.catenary
    assert cat.n_spans == 3 and cat.stitch_wire is not None and cat.point_masses and cat.worn_sections
    out = simulate(cfg)
    assert out.speeds[0].result.solver == "fast (renumbered band)"
    assert np.isfinite(out.speeds[0].pantographs[0].statistics.std_contact_force_N)


def test_a_longer_dropper_lets_the_wire_hang_lower():
    """Dropper-length errors are installed minus design length: a dropper 10 mm longer lets the
    contact wire down at it (by part of the 10 mm, 4.3 mm here: the messenger above it rises, as
    the wire either side of it takes its share of the load), a shorter one lifts it as much; the
    other droppers' points stay where they were to a fraction of that."""
    cfg = _tiny()
    nd = 27
    k = 13                                                    # the middle span's fifth dropper
    errs = [0.0] * nd
    errs[k] = 10.0
    longer = _tiny(irregularity={"droppers": {"errors_mm": errs}})
    errs[k] = -10.0
    shorter = _tiny(irregularity={"droppers": {"errors_mm": errs}})
    base = build_catenary(cfg.catenary, cfg.run)
    lo, hi = build_catenary(longer.catenary, longer.run), build_catenary(shorter.catenary, shorter.run)
    dc = base.dropper_c[k]
    drop_lo = base.u_static[dc] - lo.u_static[dc]
    drop_hi = hi.u_static[dc] - base.u_static[dc]
    assert 0.003 < drop_lo < 0.010 and 0.003 < drop_hi < 0.010
    others = np.delete(np.arange(nd), [k - 1, k, k + 1])
    assert np.max(np.abs(lo.u_static[base.dropper_c[others]] - base.u_static[base.dropper_c[others]])) < 0.5 * drop_lo
