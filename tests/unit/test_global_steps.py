"""The global steps on functions with known answers, through the same step code the FE model uses
(an analytic ``evaluate`` in place of the simulator).

Tolerances and their reasons:
- Ishigami (a = 7, b = 0.1; Saltelli et al. 2008): first-order and total indices within their
  bootstrap interval *and* within 0.02 of the analytic values at N = 4096 (the estimators' error
  at that N is about 0.01).
- Morris: factors the function ignores get mu* below 1 % of the largest (they are exactly 0
  for a function that does not read them; the bound leaves room for round-off).
- NSGA-II on ZDT1 (5 variables; the front f2 = 1 - sqrt(f1) does not depend on the count):
  hypervolume within 2 % of the true front's, as the issue asks.
- Uncertainty of a linear function with normal tolerances: mean and standard deviation against
  the closed form, within 3 standard errors of the estimates at n = 4000 Latin hypercube samples.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

from pantocli.steps.context import StudyContext
from pantocli.study.evaluate import FunctionEvaluate
from pantocli.study.load import load_study
from pantocli.study.runner import Runner
from tests.conftest import DATA

# five numeric config paths of the tiny run file; a step sees only their ranges
PATHS = ["pantograph.masses_kg[0]", "pantograph.masses_kg[1]", "pantograph.stiffnesses_N_m[0]",
         "pantograph.dampings_Ns_m[0]", "pantograph.dampings_Ns_m[1]"]
RANGES = [(5.0, 9.0), (10.0, 20.0), (3000.0, 5000.0), (5.0, 15.0), (50.0, 130.0)]


def _context(tmp_path: Path, steps: list[dict], n_factors: int, responses: list[str]) -> StudyContext:
    (tmp_path / "tiny.yaml").write_text((DATA / "tiny.yaml").read_text())
    study = {
        "name": "known", "base_config": "tiny.yaml", "seed": 11,
        "factors": [{"name": f"x{i + 1}", "path": PATHS[i], "low": RANGES[i][0], "high": RANGES[i][1]}
                    for i in range(n_factors)],
        "responses": [{"name": r, "statistic": "std_contact_force_N", "speed_km_h": 250.0} for r in responses],
        "steps": steps,
    }
    p = tmp_path / "known.yaml"
    p.write_text(yaml.safe_dump(study))
    return StudyContext(study=load_study(p), out=tmp_path / "out", runner=Runner(jobs=1, quiet=True))


def _unit(X: np.ndarray, k: int) -> np.ndarray:
    lo = np.array([r[0] for r in RANGES[:k]])
    hi = np.array([r[1] for r in RANGES[:k]])
    return (X - lo) / (hi - lo)


def ishigami(X: np.ndarray) -> dict[str, np.ndarray]:
    z = -np.pi + 2 * np.pi * _unit(X, 3)
    a, b = 7.0, 0.1
    return {"y": np.sin(z[:, 0]) + a * np.sin(z[:, 1]) ** 2 + b * z[:, 2] ** 4 * np.sin(z[:, 0])}


def test_sobol_on_ishigami(tmp_path):
    from pantocli.steps import sobol

    ctx = _context(tmp_path, [{"type": "sobol", "name": "sobol", "n": 4096}], 3, ["y"])
    step = ctx.study.config.steps[0]
    ev = FunctionEvaluate(fn=ishigami, factors=["x1", "x2", "x3"], outputs=["y"])
    out = sobol.run(ctx, step, ev)
    a, b = 7.0, 0.1
    v = a**2 / 8 + b * np.pi**4 / 5 + b**2 * np.pi**8 / 18 + 0.5
    v1 = 0.5 * (1 + b * np.pi**4 / 5) ** 2
    v2 = a**2 / 8
    v13 = b**2 * np.pi**8 * (1 / 18 - 1 / 50)
    exact = {"S1": [v1 / v, v2 / v, 0.0], "ST": [(v1 + v13) / v, v2 / v, v13 / v]}
    t = out.table.set_index("factor")
    for kind in ("S1", "ST"):
        for i, name in enumerate(["x1", "x2", "x3"]):
            est, conf = t.loc[name, kind], t.loc[name, f"{kind}_conf"]
            assert abs(est - exact[kind][i]) <= conf and abs(est - exact[kind][i]) <= 0.02, (kind, name, est)
    assert ev.calls == 4096 * 5
    sobol.write(out, tmp_path / "out" / "sobol")
    assert (tmp_path / "out" / "sobol" / "sobol.csv").is_file()
    again = sobol.read(tmp_path / "out" / "sobol")
    assert np.allclose(again.table["ST"], out.table["ST"])


def test_sobol_second_order_on_ishigami(tmp_path):
    from pantocli.steps import sobol

    ctx = _context(tmp_path, [{"type": "sobol", "name": "sobol", "n": 2048, "second_order": True}], 3, ["y"])
    out = sobol.run(ctx, ctx.study.config.steps[0], FunctionEvaluate(fn=ishigami, factors=["x1", "x2", "x3"],
                                                                      outputs=["y"]))
    s2 = out.second.set_index(["factor_i", "factor_j"])["S2"]
    a, b = 7.0, 0.1
    v = a**2 / 8 + b * np.pi**4 / 5 + b**2 * np.pi**8 / 18 + 0.5
    assert s2[("x1", "x3")] == pytest.approx(b**2 * np.pi**8 * (1 / 18 - 1 / 50) / v, abs=0.05)
    assert abs(s2[("x1", "x2")]) < 0.05 and abs(s2[("x2", "x3")]) < 0.05


def test_morris_finds_the_inactive_factors(tmp_path):
    from pantocli.steps import morris

    def f(X):
        z = _unit(X, 5)
        return {"y": 3 * z[:, 0] + 2 * z[:, 1] ** 2 + z[:, 0] * z[:, 1]}   # x3, x4, x5 unused

    ctx = _context(tmp_path, [{"type": "morris", "name": "morris", "trajectories": 20, "levels": 4}], 5, ["y"])
    out = morris.run(ctx, ctx.study.config.steps[0], FunctionEvaluate(fn=f, factors=[f"x{i}" for i in range(1, 6)],
                                                                       outputs=["y"]))
    t = out.table.set_index("factor")
    top = t["mu_star"].max()
    for name in ("x3", "x4", "x5"):
        assert t.loc[name, "mu_star"] < 0.01 * top
    assert t.loc["x1", "rank"] == 1 and t.loc["x2", "rank"] == 2
    # x1 is linear plus an interaction, x2 quadratic: both have sigma > 0
    assert t.loc["x2", "sigma"] > 0.1 and t.loc["x1", "sigma"] > 0.1
    assert t.loc["x1", "mu_lo"] <= t.loc["x1", "mu"] <= t.loc["x1", "mu_hi"]
    # the elementary effects computed here give SALib's mu and sigma
    from pantocli.study.morris import elementary_effects

    ee = elementary_effects(out.X, f(out.X)["y"], np.array([r[0] for r in RANGES]),
                                   np.array([r[1] for r in RANGES]))
    assert np.allclose(ee.mean(axis=0), t.loc[[f"x{i}" for i in range(1, 6)], "mu"].to_numpy())


def zdt1(X: np.ndarray) -> dict[str, np.ndarray]:
    z = _unit(X, 5)
    f1 = z[:, 0]
    g = 1 + 9 * z[:, 1:].sum(axis=1) / (z.shape[1] - 1)
    return {"f1": f1, "f2": g * (1 - np.sqrt(f1 / g))}


def test_nsga2_on_zdt1(tmp_path):
    from pymoo.indicators.hv import HV

    from pantocli.steps import nsga2

    steps = [{"type": "nsga2", "name": "front", "objectives": [{"response": "f1"}, {"response": "f2"}],
              "population": 60, "generations": 120, "reference_point": [1.1, 1.1]}]
    ctx = _context(tmp_path, steps, 5, ["f1", "f2"])
    ev = FunctionEvaluate(fn=zdt1, factors=[f"x{i}" for i in range(1, 6)], outputs=["f1", "f2"])
    out = nsga2.run(ctx, ctx.study.config.steps[0], ev)
    f1 = np.linspace(0, 1, 2001)
    true_hv = HV(ref_point=np.array([1.1, 1.1]))(np.column_stack([f1, 1 - np.sqrt(f1)]))
    hv = out.hypervolume["hypervolume"].iloc[-1]
    assert hv == pytest.approx(true_hv, rel=0.02)
    assert len(out.evaluations) + len(out.info["marked"]) == ev.calls and len(out.pareto) > 10
    # it converged: from a fraction of the front's hypervolume to it (NSGA-II's crowding may lose a
    # little between generations, so not monotone)
    assert out.hypervolume["hypervolume"].iloc[0] < 0.5 * hv
    assert out.info["marked"][0]["design"] == "original"


def test_nsga2_needs_two_objectives_and_known_responses(tmp_path):
    from pantocli.errors import ConfigError

    with pytest.raises(ConfigError, match="NSGA-II needs two or more"):
        _context(tmp_path, [{"type": "nsga2", "objectives": [{"response": "f1"}]}], 2, ["f1"])
    with pytest.raises(ConfigError, match="unknown response 'g'"):
        _context(tmp_path, [{"type": "nsga2", "objectives": [{"response": "f1"}, {"response": "f2"}],
                             "constraints": [{"response": "g", "max": 1.0}]}], 2, ["f1", "f2"])


def test_uncertainty_of_a_linear_function(tmp_path):
    from pantocli.steps import uncertainty

    # each tolerance carries a comparable share of the spread (about 0.42, 0.38 and 0.23 of sd), so
    # a normal tolerance drawn wrongly (or dropped) moves the sd far outside the bound
    a = np.array([2.0, -0.5, 0.001])

    def f(X):
        return {"y": X @ a}

    steps = [{"type": "uncertainty", "name": "unc", "samples": 4000, "design": {"original": True},
              "tolerances": [{"factor": "x1", "normal": {"sd_percent": 3.0}},
                             {"factor": "x2", "normal": {"sd_percent": 5.0}},
                             {"factor": "x3", "uniform": {"percent": 10.0}}]}]
    ctx = _context(tmp_path, steps, 3, ["y"])
    out = uncertainty.run(ctx, ctx.study.config.steps[0], FunctionEvaluate(fn=f, factors=["x1", "x2", "x3"],
                                                                            outputs=["y"]))
    x0 = np.array([ctx.study.levels[n][1] for n in ("x1", "x2", "x3")])
    sds = np.array([0.03 * x0[0], 0.05 * x0[1], 0.10 * x0[2] / np.sqrt(3)])
    mean, std = float(a @ x0), float(np.sqrt(np.sum((a * sds) ** 2)))
    row = out.table.set_index("response").loc["y"]
    n = 4000
    assert abs(row["mean"] - mean) <= 3 * std / np.sqrt(n)
    assert abs(row["std"] - std) <= 3 * std / np.sqrt(2 * (n - 1))
    assert row["p5"] < row["p50"] < row["p95"]
    # seeded: the same samples again
    from pantocli.study.uncertainty import draw

    again = draw(dict(zip(["x1", "x2", "x3"], x0, strict=True)), ctx.study.config.steps[0].tolerances,
                             4000, "latin-hypercube", ctx.study.config.seed)
    assert np.allclose(again["x1"], out.samples["x1"])


def test_sobol_n_must_be_a_power_of_two(tmp_path):
    from pantocli.errors import ConfigError

    with pytest.raises(ConfigError, match="not a power of two"):
        _context(tmp_path, [{"type": "sobol", "n": 100}], 3, ["y"])


def test_tolerance_on_an_unknown_factor_is_refused(tmp_path):
    from pantocli.errors import ConfigError

    with pytest.raises(ConfigError, match=r"tolerances\[0\].factor: unknown factor 'x9'"):
        _context(tmp_path, [{"type": "uncertainty", "tolerances": [{"factor": "x9", "normal": {"sd_percent": 3}}]}],
                 2, ["y"])
