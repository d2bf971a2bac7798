"""The seed case (s50-1 line, Lee-Park pantograph, 305 km/h).

- Fm within 1 % of the static uplift, 145 N: with K3 = 0 the long-run mean contact force equals the
  static force (no aerodynamic force here), a consistency check (standards.md).
- Halving the element length and the time step changes Fm and sigma by less than 1 % (the solver
  notes: mean and sigma within 0.3 % of converged for h <= 0.5 m, dt <= 1 ms).
- Moving the start one span earlier changes the window's sigma by less than 1 %: the window is
  free of the start-up transient (configs/s50-1-305.yaml says why the line has 13 spans).
"""

from __future__ import annotations

import pytest

from pantocli.config.loader import load_config
from pantocli.simulation import simulate
from tests.conftest import CONFIGS


def _stats(**over):
    cfg = load_config(CONFIGS / "s50-1-305.yaml", over)
    return simulate(cfg).speeds[0].pantographs[0].statistics


@pytest.fixture(scope="module")
def base():
    return _stats()


def test_mean_equals_static_uplift(base):
    assert base.mean_contact_force_N == pytest.approx(145.0, rel=0.01)
    assert base.loss_of_contact_percent == 0.0


def test_mesh_and_step_converged(base):
    fine = _stats(**{"run.element_length_m": 0.125, "run.time_step_s": 0.0005})
    assert fine.mean_contact_force_N == pytest.approx(base.mean_contact_force_N, rel=0.01)
    assert fine.std_contact_force_N == pytest.approx(base.std_contact_force_N, rel=0.01)


def test_window_free_of_start_transient(base):
    cfg = load_config(CONFIGS / "s50-1-305.yaml")
    earlier = _stats(**{"run.start_position_m": cfg.run.start_position_m - cfg.catenary.span_length_m})
    assert earlier.std_contact_force_N == pytest.approx(base.std_contact_force_N, rel=0.01)
