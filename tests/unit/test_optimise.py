"""optimise-de: the known minimum of a test function and of a fitted surface whose optimum lies on
the bounds; the same seed gives the same result, serial or parallel."""

from __future__ import annotations

import numpy as np
import pytest

from pantocli.study import designs, rsm
from pantocli.study.optimise import DESettings, SurfaceObjective, minimise
from pantocli.study.runner import Runner


def rosenbrock(x):
    return float(sum(100.0 * (x[1:] - x[:-1] ** 2) ** 2 + (1 - x[:-1]) ** 2))


def test_finds_rosenbrock_minimum():
    res = minimise(rosenbrock, [(-2, 2)] * 3, DESettings(popsize=20, maxiter=1000, tol=1e-12, seed=1))
    assert np.allclose(res.x, 1.0, atol=1e-3)
    assert res.fun < 1e-6
    assert res.history and res.history[-1][1] == pytest.approx(res.fun, abs=1e-9)
    assert all(b[1] >= a[1] - 1e-12 for a, b in zip(res.history[1:], res.history, strict=False))


def _surface():
    lo, hi = np.array([5.4, 11106.0]), np.array([6.6, 13574.0])
    coded, _ = designs.central_composite(2)
    x = designs.to_physical(coded, lo, hi)
    z = designs.to_coded(x, lo, hi)
    y = 38.6 + 1.2 * z[:, 0] - 0.34 * z[:, 1] + 0.1 * z[:, 0] ** 2 + 0.05 * z[:, 1] ** 2
    return rsm.fit("sigma", ["M1", "K1"], x, y, lo.tolist(), hi.tolist())


def test_surface_optimum_on_the_bounds():
    """Monotone within the box: the minimum is at M1 low, K1 high (like the paper's Table 7)."""
    s = _surface()
    obj = SurfaceObjective({"sigma": s}, "sigma")
    res = minimise(obj, list(zip(s.low, s.high, strict=True)), DESettings(popsize=15, maxiter=300, seed=4))
    assert res.x[0] == pytest.approx(5.4, abs=1e-6)
    assert res.x[1] == pytest.approx(13574.0, abs=1e-3)
    # x within 1e-6 of the bound (no polishing) moves f by up to ~2e-6 (slope 1.2 per 0.6 kg)
    assert res.fun == pytest.approx(38.6 - 1.2 - 0.34 + 0.1 + 0.05, abs=1e-5)


def test_constraint_moves_the_optimum():
    s = _surface()
    obj = SurfaceObjective({"sigma": s}, "sigma", minimise=False, constraints=(("sigma", None, 39.5),), penalty=1e3)
    res = minimise(obj, list(zip(s.low, s.high, strict=True)), DESettings(popsize=15, maxiter=300, seed=4))
    assert s.predict(res.x) == pytest.approx(39.5, abs=1e-3)


def test_same_seed_same_result_serial_or_parallel():
    s = _surface()
    obj = SurfaceObjective({"sigma": s}, "sigma")
    bounds = list(zip(s.low, s.high, strict=True))
    settings = DESettings(popsize=8, maxiter=15, tol=0, seed=99)
    serial = minimise(obj, bounds, settings, workers=1)
    parallel = minimise(obj, bounds, settings, workers=Runner(jobs=2, quiet=True).map)
    again = minimise(obj, bounds, settings, workers=1)
    assert np.array_equal(serial.x, parallel.x) and serial.fun == parallel.fun
    assert np.array_equal(serial.x, again.x)
    assert serial.nfev == parallel.nfev
    other = minimise(obj, bounds, DESettings(popsize=8, maxiter=15, tol=0, seed=100), workers=1)
    assert not np.array_equal(serial.history[0][2], other.history[0][2])


def test_the_strategies_preflight_allows_are_scipys():
    """preflight.DE_STRATEGIES lists what scipy's differential_evolution takes: each runs, and a
    name outside the list is refused by scipy too."""
    from scipy.optimize import differential_evolution

    from pantocli.study.preflight import DE_STRATEGIES

    for strategy in DE_STRATEGIES:
        differential_evolution(rosenbrock, [(-1, 1)] * 2, strategy=strategy, maxiter=1, popsize=5, polish=False)
    with pytest.raises(ValueError):
        differential_evolution(rosenbrock, [(-1, 1)] * 2, strategy="rand9bin", maxiter=1, polish=False)
