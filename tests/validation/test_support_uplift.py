"""Which supports a run records (``run.support_uplift``): the steady arms in the evaluation window
by default, every steady arm on request; the window's channels and every statistic are the same
either way, in both solvers and in a batch."""

from __future__ import annotations

import numpy as np
import pytest

import pantocli
from pantocli.config.loader import load_config
from pantocli.model.system import build_system
from pantocli.simulation import batch_key
from pantocli.solve.fast import simulate_batch, simulate_fast
from pantocli.solve.reference import simulate_reference

# five spans of 20 m, the window over spans 2-3 (20 - 60 m): steady arms at 20, 40, 60 m in it, and 80 m outside
LINE = {"catenary.n_spans": 5, "run.window_spans": [2, 3], "run.speeds_km_h": [300.0]}


def _columns(run) -> list[str]:
    return list(run.support_uplift().columns[1:])


@pytest.mark.parametrize("solver", ["fast", "reference"])
def test_the_window_supports_by_default_and_every_support_on_request(tiny_path, solver):
    cfg = load_config(tiny_path, LINE)
    sup = cfg.catenary.support_positions_m
    window = pantocli.simulate(cfg, solver=solver)
    every = pantocli.simulate(cfg, overrides={"run.support_uplift": "all"}, solver=solver)
    span = cfg.catenary.span_length_m
    assert _columns(window) == [f"uplift_mm_at_{x:g}m" for x in (span, 2 * span, 3 * span)]
    assert _columns(every) == [f"uplift_mm_at_{x:g}m" for x in sup[1:-1]]     # the anchors are never a channel
    w, a = window.support_uplift(), every.support_uplift()
    for c in _columns(window):
        assert np.array_equal(w[c].to_numpy(), a[c].to_numpy())
    assert window.statistics.equals(every.statistics)
    assert window.statistics["max_support_uplift_mm"].iloc[0] > 0


def test_the_solvers_record_the_same_supports(tiny_path):
    system = build_system(load_config(tiny_path, LINE), 300.0)
    fast, ref = simulate_fast(system), simulate_reference(system)
    assert np.array_equal(fast.support_x_m, ref.support_x_m) and len(fast.support_x_m) == 3
    assert np.allclose(fast.support_height_m, ref.support_height_m, rtol=0, atol=1e-9)


def test_lanes_recording_other_supports_are_other_batches(tiny_path):
    a = load_config(tiny_path, LINE)
    b = load_config(tiny_path, {**LINE, "run.support_uplift": "all"})
    assert batch_key(a) != batch_key(b)
    with pytest.raises(ValueError, match="recorded supports"):
        simulate_batch([build_system(a, 300.0), build_system(b, 300.0)])
