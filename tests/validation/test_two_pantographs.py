"""Two pantographs 200 m apart on the EN 50318 line (multiple traction).

The trailing pantograph runs on the anchors' level (rigid) until it enters the line at t0 = 200 m / v;
before then the two runs are the same computation. After t0, the fastest waves it sends forward
travel at c = max(sqrt(T/rho)) of the two wires and first reach the leading pantograph at
t* = c t0 / (c - v). Until t* the leading contact force must match the single-pantograph run.

Tolerance 1e-3 N until t*: bending makes the wires dispersive (components far above the 20 Hz band
travel faster than c) and the implicit integrator couples the whole mesh within a step, so tiny
precursors arrive before t*; measured at 6e-5 N, i.e. 5e-7 of the static force. After t* the
difference must grow past 1 N, so the test sees the coupling when it is there.
"""

from __future__ import annotations

import numpy as np
import pytest

from pantocli.config.loader import load_config
from pantocli.simulation import simulate
from tests.conftest import CONFIGS


@pytest.fixture(scope="module")
def runs():
    single = load_config(CONFIGS / "en50318.yaml", {"run.speeds_km_h": [250.0]})
    double = single.updated({"train.pantograph_offsets_m": [0.0, 200.0]})
    return single, simulate(single).speeds[0], simulate(double).speeds[0]


def test_each_pantograph_reported(runs):
    _, _, two = runs
    assert len(two.pantographs) == 2
    assert two.pantographs[1].offset_m == 200.0
    st = [p.statistics for p in two.pantographs]
    assert all(110 < s.mean_contact_force_N < 125 for s in st)
    # the trailing one runs in the leading one's wake: its statistics differ
    assert abs(st[1].std_contact_force_N - st[0].std_contact_force_N) > 1.0


def test_leading_matches_single_until_waves_arrive(runs):
    cfg, one, two = runs
    v = 250.0 / 3.6
    c = max(cfg.catenary.contact_wire.wave_speed_m_s, cfg.catenary.messenger_wire.wave_speed_m_s)
    t0 = 200.0 / v
    t_star = c * t0 / (c - v)
    t = one.result.t_s
    assert t_star < t[-1] - 1.0, "the case must leave time after t* to see the coupling"
    diff = np.abs(one.result.contact_force_N[:, 0] - two.result.contact_force_N[:, 0])
    assert np.max(diff[t <= t0]) == 0.0
    assert np.max(diff[t <= t_star]) < 1e-3
    assert np.max(diff[t > t_star + 1.0]) > 1.0
