"""EN 50318:2002 reference case: every quantity inside its accepted range at 250 and 300 km/h.

The model inputs are the reference parameter set (../shared/reference/en50318-reference-model.md),
not fitted to these outputs. A second check compares with the independent model's figures quoted
there (h = 0.5 m, dt = 1 ms, converged to 0.2 N / 0.2 mm): same inputs and modelling choices, so a
difference of more than a few per cent means a defect. The note names two filters that pass, a
4th-order Butterworth applied forward and backward and a 6th-order zero-phase one; its table is
the 4th-order forward-backward one (with our default, order 6 forward-backward, sigma at 300 km/h is
35.3 N against 34.4 N and the actual min 37.7 N against 40.7 N; with order 4 every figure agrees
within 0.5 %). So the comparison re-filters the same run with order 4. Bounds: 1 % on every
quantity, 2 % on the actual min (the quantity most sensitive to dt, per the solver notes), covering
the note's 0.2 N / 0.2 mm convergence and our finer default mesh (h = 0.25 m).
"""

from __future__ import annotations

import pytest

from pantocli.config.loader import load_config
from pantocli.post import en50318
from pantocli.post.statistics import lowpass, statistics
from pantocli.simulation import simulate
from tests.conftest import CONFIGS

INDEPENDENT = {
    250.0: {"mean_contact_force_N": 117.9, "std_contact_force_N": 28.2, "max_contact_force_N": 194.1,
            "min_contact_force_N": 55.2, "max_support_uplift_mm": 52.3},
    300.0: {"mean_contact_force_N": 116.7, "std_contact_force_N": 34.4, "max_contact_force_N": 200.3,
            "min_contact_force_N": 40.7, "max_support_uplift_mm": 60.5},
}
REL_TOL = {"mean_contact_force_N": 0.01, "std_contact_force_N": 0.01, "max_contact_force_N": 0.01,
           "min_contact_force_N": 0.02, "max_support_uplift_mm": 0.01}


@pytest.fixture(scope="module")
def outcome():
    return simulate(load_config(CONFIGS / "en50318.yaml"))


@pytest.mark.parametrize("speed", en50318.SPEEDS_KM_H)
def test_every_quantity_inside_its_range(outcome, speed):
    sp = next(s for s in outcome.speeds if s.speed_km_h == speed)
    rows = en50318.compare(sp.pantographs[0].statistics, speed)
    failed = [r for r in rows if not r[4]]
    assert not failed, failed
    assert len(rows) == 8


@pytest.mark.parametrize("speed", en50318.SPEEDS_KM_H)
def test_close_to_independent_model(outcome, speed):
    sp = next(s for s in outcome.speeds if s.speed_km_h == speed)
    cfg = outcome.config
    filtered = lowpass(sp.result.contact_force_N, cfg.run.time_step_s, cfg.run.filter_cutoff_Hz, 4)
    st = statistics(cfg, sp.result, filtered, 0).as_dict()
    for name, ref in INDEPENDENT[speed].items():
        assert st[name] == pytest.approx(ref, rel=REL_TOL[name]), name
