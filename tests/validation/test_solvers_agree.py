"""The fast solver gives the reference solver's contact force to 1e-6 relative.

Cases chosen to exercise every branch: plain contact; loss of contact with slack droppers (400 km/h
on a short line, more uplift); HHT-alpha with two pantographs (coupled through the wire).
Both solve the same equations exactly per step, so they differ only by round-off (~1e-12 seen).
"""

from __future__ import annotations

import numpy as np
import pytest

from pantocli.config.loader import load_config
from pantocli.model.system import build_system
from pantocli.solve.fast import simulate_fast
from pantocli.solve.reference import simulate_reference

CASES = {
    "contact": {},
    "loss_and_slack": {"run.speeds_km_h": [400.0], "pantograph.static_force_N": 200.0},
    "hht_two_pantographs": {"run.speeds_km_h": [400.0], "run.integrator": "hht",
                            "train.pantograph_offsets_m": [0.0, 60.0]},
}


@pytest.mark.parametrize("case", list(CASES))
def test_fast_matches_reference(tiny_path, case):
    cfg = load_config(tiny_path, CASES[case])
    system = build_system(cfg, cfg.run.speeds_km_h[0])
    ref = simulate_reference(system)
    fast = simulate_fast(system)
    scale = np.max(np.abs(ref.contact_force_N))
    assert np.max(np.abs(fast.contact_force_N - ref.contact_force_N)) <= 1e-6 * scale
    assert np.allclose(fast.head_displacement_m, ref.head_displacement_m, rtol=0, atol=1e-9)
    assert np.allclose(fast.support_height_m, ref.support_height_m, rtol=0, atol=1e-9)
    assert fast.active_set_iterations == ref.active_set_iterations
    if case != "contact":
        # the active set really changed during the run: contact was lost
        assert np.mean(ref.contact_force_N == 0.0) > 0.005
        assert ref.active_set_iterations > len(ref.t_s)
