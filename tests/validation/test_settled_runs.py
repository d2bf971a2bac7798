"""A study's run stops once its statistics are settled, and gives what the whole run gives.

The time loop is causal (a step depends only on the steps before it), so a run stopped early has the
whole run's contact force up to its stop; only the zero-phase filter sees the record's end, and its
transient from there decays as its slowest pole. :func:`pantocli.simulation.settled_end_m` stops
the run where that transient, at the statistics' windows, is below 1e-12 of where it starts
(measured on the seed case at 305 and 410 km/h: 5e-15 - 7e-15 relative, round-off). The bound here,
1e-11 relative, is that criterion with a decade's margin for the transient's own size (a filter's
end effect is of the order of the force's deviation from its mean, some 30 % of Fm).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from pantocli.config.loader import load_config
from pantocli.config.schema import WINDOW_TOL_M
from pantocli.model.catenary import build_catenary
from pantocli.model.system import build_system
from pantocli.post.filters import butter_sos, reach_samples
from pantocli.simulation import SETTLED_TOL, evaluate, settled_end_m
from pantocli.solve.fast import simulate_batch
from pantocli.study.columns import stat_column
from pantocli.study.runner import RunSpec, execute_many
from tests.conftest import CONFIGS

REL = 1e-11


def _stats(cfg, v, res) -> dict[str, float]:
    return evaluate(cfg, v, res, 0.0, 0.0).pantographs[0].statistics.as_dict()


def _close(a: dict[str, float], b: dict[str, float], rel: float) -> None:
    for k in a:
        assert abs(a[k] - b[k]) <= rel * max(abs(a[k]), 1.0), (k, a[k], b[k])


def test_the_filters_reach_is_where_its_slowest_mode_has_decayed():
    sos = butter_sos(6, 20.0, 1000.0)
    radius = max(np.abs(np.roots(np.r_[1.0, s[4:6]])).max() for s in sos)
    n = reach_samples(sos, 1e-12)
    assert radius ** n <= 1e-12 < radius ** (n - 1)
    # a lower cutoff decays more slowly: it reaches further
    assert reach_samples(butter_sos(6, 5.0, 1000.0), 1e-12) > 3 * n


def test_the_settled_end_follows_the_last_window_the_last_pantograph_and_the_speed():
    cfg = load_config(CONFIGS / "s50-1-305.yaml")
    sos = butter_sos(6, 20.0, 1000.0)
    reach = (reach_samples(sos, SETTLED_TOL) + 1) * 1e-3
    _a, b = cfg.window_m()
    assert settled_end_m(cfg, 305.0) == pytest.approx(b + WINDOW_TOL_M + reach * 305 / 3.6, rel=1e-12)
    assert settled_end_m(cfg, 410.0) == pytest.approx(b + WINDOW_TOL_M + reach * 410 / 3.6, rel=1e-12)
    assert settled_end_m(cfg, 305.0) < cfg.catenary.length_m
    # a response's own window further on, a second pantograph 20 m behind
    assert settled_end_m(cfg, 305.0, [(500.0, 540.0)]) == pytest.approx(settled_end_m(cfg, 305.0) + 40.0)
    two = cfg.updated({"train.pantograph_offsets_m": [0.0, 20.0]})
    assert settled_end_m(two, 305.0) == pytest.approx(settled_end_m(cfg, 305.0) + 20.0)
    # never beyond the run's own end
    assert settled_end_m(cfg, 305.0, [(600.0, 640.0)]) == cfg.catenary.length_m
    short = cfg.updated({"run.end_position_m": 560.0})
    assert settled_end_m(short, 305.0) == 560.0


@pytest.mark.parametrize("speed", [305.0, 410.0])
def test_a_run_stopped_where_it_is_settled_gives_the_whole_runs_statistics(speed):
    cfg = load_config(CONFIGS / "s50-1-305.yaml")
    cat = build_catenary(cfg.catenary, cfg.run)
    whole = build_system(cfg, speed, cat)
    stopped = dataclasses.replace(whole, stop_m=settled_end_m(cfg, speed))
    rw, = simulate_batch([whole])
    rs, = simulate_batch([stopped])
    assert len(rs.t_s) < 0.92 * len(rw.t_s)      # it does stop early (the seed line: 150 m after the window)
    k = len(rs.t_s)
    # the force up to the stop is the whole run's (causal): to the bit in a run of one lane
    np.testing.assert_array_equal(rs.contact_force_N, rw.contact_force_N[:k])
    _close(_stats(cfg, speed, rw), _stats(cfg, speed, rs), REL)


def test_lanes_that_stop_at_their_own_ends_equal_their_single_runs():
    """The lanes of one batch stop where each is settled (a faster lane later in distance, earlier in
    time): each equals its single run with the same stop (the batch tests' 1e-9)."""
    cfg = load_config(CONFIGS / "s50-1-305.yaml")
    cat = build_catenary(cfg.catenary, cfg.run)
    lanes = [dataclasses.replace(build_system(cfg, v, cat), stop_m=settled_end_m(cfg, v)) for v in (305.0, 380.0)]
    together = simulate_batch(lanes)
    for s, r in zip(lanes, together, strict=True):
        alone, = simulate_batch([s])
        assert len(r.t_s) == len(alone.t_s)
        scale = np.abs(alone.contact_force_N).max()
        assert np.abs(r.contact_force_N - alone.contact_force_N).max() <= 1e-9 * scale


def test_a_studys_runs_stop_where_settled_with_the_whole_runs_statistics():
    cfg = load_config(CONFIGS / "s50-1-305.yaml")
    spec = RunSpec(run_id="r1", base=cfg.model_dump(mode="json"), overrides={"pantograph.masses_kg[0]": 6.5},
                   speeds_km_h=(305.0,))
    row, = execute_many([spec])
    assert row["status"] == "ok"
    full = spec.config
    res, = simulate_batch([build_system(full, 305.0)])
    whole = _stats(full, 305.0, res)
    for name, value in whole.items():
        got = row[stat_column(name, 305.0)]
        assert abs(got - value) <= REL * max(abs(value), 1.0), (name, got, value)
