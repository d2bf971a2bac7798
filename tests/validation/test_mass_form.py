"""The right-hand side in mass form gives the runs of the form with M and C.

With Rayleigh damping the damping matrix is a combination of M, the step matrix A and a rest on the
droppers' rows (:mod:`pantocli.solve.kernels`, "The right-hand side in mass form"); the fast solver
then reads M's values only, and adds ``w1 c_A q`` where the solution is read. Both forms are the same
equations, summed in another order: the runs agree to round-off. The bound, 1e-10 of the largest
contact force, is the batch tests' 1e-9 made ten times tighter: over the tiny case's runs the two
forms differ by some 1e-13 (seen), and a missing rest term (the droppers' ``R``) moves them by
1e-4 or more.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import scipy.sparse as sp

from pantocli.config.loader import load_config
from pantocli.model.system import build_system
from pantocli.solve import fast
from pantocli.solve.common import Integrator
from pantocli.solve.lanes import lane_layout
from pantocli.solve.reference import simulate_reference
from tests.conftest import CONFIGS, systems_of

REL = 1e-10

# loss of contact and slack droppers (the droppers' rest term at work), and the lanes' own damping
HARD = {"run.speeds_km_h": [400.0], "pantograph.static_force_N": 200.0}
VARIANTS = [{}, {"catenary.contact_wire.tension_N": 22_000.0},
            {"catenary.messenger_wire.tension_N": 14_000.0, "catenary.dropper_stiffness_N_m": 50_000.0},
            {"run.rayleigh_mass_1_s": 0.02, "run.rayleigh_stiffness_s": 2e-4}]


def _systems(tiny_path, over: dict, variants: list[dict]):
    return systems_of(tiny_path, {**HARD, **over}, variants)


@pytest.mark.parametrize("over", [{}, {"run.integrator": "hht", "run.hht_alpha": 0.1}], ids=["newmark", "hht"])
def test_the_mass_form_gives_the_runs_of_the_old_form(tiny_path, monkeypatch, over):
    systems = _systems(tiny_path, over, VARIANTS)
    G, L = lane_layout(len(systems))
    assert fast.mass_form(systems, Integrator.from_run(systems[0].config.run.integrator,
                                                       systems[0].config.run.hht_alpha,
                                                       systems[0].config.run.time_step_s), G, L) is not None
    new = fast.simulate_batch(systems)
    single = [fast.simulate_batch([s])[0] for s in systems]
    monkeypatch.setattr(fast, "mass_form", lambda *a: None)
    old = fast.simulate_batch(systems)
    for a, b, c in zip(new, old, single, strict=True):
        scale = np.abs(b.contact_force_N).max()
        assert np.abs(a.contact_force_N - b.contact_force_N).max() <= REL * scale
        assert np.abs(c.contact_force_N - b.contact_force_N).max() <= REL * scale
        assert np.abs(a.support_height_m - b.support_height_m).max() <= 1e-12
        assert np.abs(a.head_displacement_m - b.head_displacement_m).max() <= 1e-12
    assert np.mean(new[0].contact_force_N == 0.0) > 0.005          # contact was lost: the sets changed
    assert np.abs(new[1].contact_force_N - new[0].contact_force_N).max() > 1.0


def test_a_damping_that_is_not_rayleighs_keeps_the_old_form(tiny_path):
    """The mass form is checked against the assembled C: a damper C does not have (here on one
    dropper's contact-wire unknown) makes the check fail, and the run goes the old way."""
    s, = _systems(tiny_path, {}, [{}])
    it = Integrator.from_run("newmark", 0.0, s.config.run.time_step_s)
    assert fast.mass_form([s], it, 1, 1) is not None
    C = s.cat.C.tolil()
    C[int(s.cat.dropper_c[3]), int(s.cat.dropper_c[3])] += 50.0
    damped = dataclasses.replace(s, cat=dataclasses.replace(s.cat, C=sp.csr_matrix(C)))
    assert fast.mass_form([damped], it, 1, 1) is None
    r, = fast.simulate_batch([damped])
    ref = simulate_reference(damped)        # plain SciPy on the assembled matrices (the batch tests' 1e-6)
    assert np.abs(r.contact_force_N - ref.contact_force_N).max() <= 1e-6 * np.abs(ref.contact_force_N).max()


def test_the_seed_line_runs_in_mass_form():
    cfg = load_config(CONFIGS / "s50-1-305.yaml")
    s = build_system(cfg, 305.0)
    assert fast.mass_form([s], Integrator.from_run("newmark", 0.0, 1e-3), 1, 1) is not None
