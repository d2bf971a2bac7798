"""The pantograph model's receptance (head displacement / head force, 0-20 Hz) against its closed
form, the continued fraction of the mass chain."""

from __future__ import annotations

import numpy as np
import pytest

from pantocli.config.loader import load_piece
from pantocli.model.receptance import receptance
from tests.conftest import CONFIGS


def closed_form(masses, ks, cs, f_Hz):
    """H = 1 / D_1 with D_n = k_n + i w c_n - w^2 m_n and
    D_i = -w^2 m_i + kappa_i D_{i+1} / (kappa_i + D_{i+1}), kappa_i = k_i + i w c_i."""
    w = 2 * np.pi * np.asarray(f_Hz)
    d = ks[-1] + 1j * w * cs[-1] - w**2 * masses[-1]
    for i in range(len(masses) - 2, -1, -1):
        kap = ks[i] + 1j * w * cs[i]
        d = -(w**2) * masses[i] + kap * d / (kap + d)
    return 1.0 / d


@pytest.mark.parametrize("name", ["en50318-2002", "lee-park-3dof"])
def test_receptance_matches_closed_form(name):
    cfg = load_piece(CONFIGS / "pantograph" / f"{name}.yaml", "pantograph")
    f = np.linspace(0.05, 20.0, 400)
    h = receptance(cfg, f)
    ref = closed_form(cfg.masses_kg, cfg.stiffnesses_N_m, cfg.dampings_Ns_m, f)
    assert np.allclose(h, ref, rtol=1e-10, atol=0)


def test_lee_park_receptance_has_two_resonances_below_20_Hz():
    """With K3 = 0 the chain floats on C3: two finite resonances (the paper's Fig. 2 shows them)."""
    cfg = load_piece(CONFIGS / "pantograph" / "lee-park-3dof.yaml", "pantograph")
    f = np.linspace(0.5, 20.0, 4000)
    mag = np.abs(receptance(cfg, f))
    peaks = np.flatnonzero((mag[1:-1] > mag[:-2]) & (mag[1:-1] > mag[2:]))
    assert len(peaks) == 2
