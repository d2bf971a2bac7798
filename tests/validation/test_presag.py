"""Static sag under gravity: the designed pre-sag profile is met within 1 mm.

The profile is prescribed at the droppers and (preloaded steady arms) at the supports; between
them the wire sags under its own weight by mu g l^2 / (8 T) (~3 mm over 6.5 m), which is physics,
not design error, so the check is at the points the design holds.
"""

from __future__ import annotations

import numpy as np
import pytest

from pantocli.config.loader import load_config
from pantocli.errors import ModelError
from pantocli.model.catenary import build_catenary
from pantocli.model.system import build_system
from pantocli.solve.common import static_state
from tests.conftest import CONFIGS, DATA


@pytest.mark.parametrize("run_file,presag_m", [("en50318.yaml", 0.0), ("en50318.yaml", 0.05),
                                               ("s50-1-305.yaml", 0.0), ("s50-1-305.yaml", 0.03)])
def test_presag_profile_met(run_file, presag_m):
    cfg = load_config(CONFIGS / run_file, {"catenary.presag_m": presag_m})
    cat = build_catenary(cfg.catenary, cfg.run)
    wc = cat.contact_height_index()
    held = np.concatenate([cat.mesh.dropper_nodes, cat.mesh.support_nodes[1:-1]])
    err = cat.u_static[wc[held]] - cat.target_contact_m[held]
    assert np.max(np.abs(err)) < 1e-3
    # mid-span really is `presag_m` below the supports
    mid = np.argmin(np.abs(cat.mesh.x_m - 1.5 * cfg.catenary.span_length_m))
    assert abs(cat.target_contact_m[mid] + presag_m) < 1e-12
    assert np.all(cat.dropper_force_N > 0)


def test_full_static_state_in_equilibrium_with_pantograph():
    """The coupled static start (pantograph pressing at its start) keeps the design away from it and
    carries exactly the static force."""
    cfg = load_config(CONFIGS / "s50-1-305.yaml")
    system = build_system(cfg, 305.0)
    u = static_state(system)
    idx, val = system.contact_vector(0, cfg.run.start_position_m)
    force = cfg.run.contact_stiffness_N_m * float(val @ u[idx])
    assert force == pytest.approx(cfg.pantograph.static_force_N, rel=1e-9)
    wc = system.cat.contact_height_index()
    far = np.flatnonzero(np.abs(system.cat.mesh.x_m - 400.0) < 1e-9)[0]
    assert abs(u[wc[far]] - system.cat.u_static[wc[far]]) < 1e-6


@pytest.mark.parametrize("x0_m,force_N", [(0.0, 120.0), (30.0, 1000.0), (60.0, 3000.0)])
def test_static_start_is_the_equilibrium_of_the_whole_system(x0_m, force_N):
    """The static start solves the catenary's block once for every pantograph on it (a Schur
    complement on the pantographs' unknowns, the catenary's solves cached by line and active set):
    its state is the equilibrium of the whole system, ``K u + f_nl(u) = f`` with the droppers slack
    and the contacts open where it says (the residual at round-off: 1e-9 of the loads), also where
    a large force slackens droppers (5 and 19 of them here: more than one active set); the same to
    the bit whether a line's solves are cached from another pantograph's start or not."""
    from pantocli.solve import common

    cfg = load_config(DATA / "tiny.yaml", {"run.start_position_m": x0_m})
    cat = build_catenary(cfg.catenary, cfg.run)
    system = build_system(cfg.updated({"pantograph.static_force_N": force_N}), 250.0, cat)
    u = static_state(system)
    _, _, K, f = system.block_matrices()
    D = common.dropper_vectors(system)
    G = common.contact_matrix(system, system.positions_m(0.0))
    f_nl, e, delta = common.nonlinear_force(system, D, G, u, system.contact_gap_m(system.positions_m(0.0)))
    residual = K @ u + f_nl - f
    assert np.abs(residual).max() < 1e-9 * np.abs(f).max()
    slack = int(np.sum(e < 0))
    assert slack == {120.0: 0, 1000.0: 5, 3000.0: 19}[force_N]
    assert np.all(delta > 0)     # the head in contact
    other = build_system(cfg.updated({"pantograph.static_force_N": 0.5 * force_N}), 250.0, cat)
    u_other = static_state(other)                  # its solves now cached beside the first's
    common._STATIC.clear()
    assert np.array_equal(static_state(other), u_other)
    assert np.array_equal(static_state(system), u)


def test_unpreloaded_steady_arm_sags_at_supports():
    """Without the preload the wire sags at each support like a taut string over the 10 m between
    the droppers either side, loaded by its weight and the arm's mass and held up by the arm spring:
    w = (mu g l^2 / (8 T) + m g l / (4 T)) / (1 + k l / (4 T)). The estimate neglects bending
    stiffness, which stiffens the wire by a few per cent over 10 m (sqrt(EI/T) = 0.1 m): 5 %."""
    cfg = load_config(CONFIGS / "en50318.yaml", {"catenary.steady_arm.hold": "spring_only"})
    cat = build_catenary(cfg.catenary, cfg.run)
    c = cfg.catenary
    T, mu, g, gap = c.contact_wire.tension_N, c.contact_wire.line_density_kg_m, cfg.run.gravity_m_s2, 10.0
    m, k = c.steady_arm.mass_kg, c.steady_arm.stiffness_N_m
    expected = (mu * g * gap**2 / (8 * T) + m * g * gap / (4 * T)) / (1 + k * gap / (4 * T))
    sag = -cat.u_static[cat.support_c[1:-1]]
    assert np.allclose(sag, expected, rtol=0.05), (sag[0], expected)


def test_excessive_presag_is_reported():
    cfg = load_config(CONFIGS / "en50318.yaml", {"catenary.presag_m": 0.9})
    with pytest.raises(ModelError, match=r"compression|sags below"):
        build_catenary(cfg.catenary, cfg.run)
