"""HHT-alpha against its theory, and in the simulator.

- The integrator constants with the solvers' equation form (see pantocli.solve.common) on a single
  undamped oscillator: the spectral radius per step tends to (1 - alpha) / (1 + alpha) as
  omega dt -> infinity (Hilber, Hughes & Taylor 1977); 2 % at omega dt = 100, where it has not
  quite reached the limit. alpha = 0 conserves the amplitude exactly (average acceleration).
- In the simulator, alpha = 0 gives Newmark's result bit for bit, and alpha = 0.05 changes sigma by
  well under 1 % at dt = 1 ms: the algorithmic damping at omega dt = 0.13 (20 Hz) is about
  1e-5 per step. (The solver notes quote ~1.6 % lower sigma at alpha = 0.05; this model does not
  show that at dt = 1 ms -- measured +0.07 %.)
"""

from __future__ import annotations

import numpy as np
import pytest

from pantocli.config.loader import load_config
from pantocli.simulation import simulate
from pantocli.solve.common import Integrator
from tests.conftest import CONFIGS


def _spectral_radius(alpha: float, omega_dt: float) -> float:
    it = Integrator.from_run("hht", alpha, omega_dt)   # omega = 1, dt = omega_dt
    u, v, a, r = 1.0, 0.0, -1.0, 1.0
    A = it.a0 + it.w1
    amp = []
    for _ in range(200):
        b = it.a0 * u + it.a2 * v + it.a3 * a - it.alpha * r
        u1 = b / A
        a1 = it.a0 * (u1 - u) - it.a2 * v - it.a3 * a
        v = v + it.dt * ((1 - it.gamma) * a + it.gamma * a1)
        u, a = u1, a1
        r = u
        amp.append(np.hypot(u, v))
    return (amp[-1] / amp[100]) ** (1 / 99)


@pytest.mark.parametrize("alpha", [0.0, 0.05, 0.3])
def test_spectral_radius_limit(alpha):
    assert _spectral_radius(alpha, 100.0) == pytest.approx((1 - alpha) / (1 + alpha), rel=0.02)
    if alpha == 0.0:
        assert _spectral_radius(0.0, 0.5) == pytest.approx(1.0, abs=1e-12)
    else:
        assert _spectral_radius(alpha, 2.0) < 1.0


def test_hht_in_the_simulator():
    base = load_config(CONFIGS / "en50318.yaml", {"run.speeds_km_h": [300.0]})
    newmark = simulate(base).speeds[0]
    hht0 = simulate(base.updated({"run.integrator": "hht", "run.hht_alpha": 0.0})).speeds[0]
    assert np.array_equal(newmark.result.contact_force_N, hht0.result.contact_force_N)
    hht = simulate(base.updated({"run.integrator": "hht", "run.hht_alpha": 0.05})).speeds[0]
    s0 = newmark.pantographs[0].statistics.std_contact_force_N
    s1 = hht.pantographs[0].statistics.std_contact_force_N
    assert s1 != s0 and abs(s1 - s0) < 0.01 * s0
