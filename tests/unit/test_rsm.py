"""fit-rsm recovers a known quadratic exactly from its CCD; ANOVA and R^2 agree with an independent
computation (plain numpy lstsq, residuals by hand, scipy's F distribution)."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from scipy import stats

from pantocli.study import designs, rsm

LOW = np.array([5.4, 10.8, 9.0, 11106.0, 58.41])
HIGH = np.array([6.6, 13.2, 11.0, 13574.0, 71.39])
NAMES = ["M1", "M2", "M3", "K1", "C3"]


def _known(x):
    z = designs.to_coded(x, LOW, HIGH)
    y = 38.6 + 1.21 * z[:, 0] + 0.79 * z[:, 1] + 0.66 * z[:, 2] - 0.34 * z[:, 3] - 0.34 * z[:, 4]
    y += 0.034 * z[:, 0] ** 2 - 0.015 * z[:, 1] ** 2 + 0.0099 * z[:, 4] ** 2
    y += -0.0113 * z[:, 0] * z[:, 1] + 0.0143 * z[:, 3] * z[:, 4] - 0.0363 * z[:, 0] * z[:, 3]
    return y


def test_recovers_known_quadratic_exactly():
    coded, _ = designs.central_composite(5)
    x = designs.to_physical(coded, LOW, HIGH)
    s = rsm.fit("sigma", NAMES, x, _known(x), LOW.tolist(), HIGH.tolist())
    terms = s.terms
    expect = dict.fromkeys(terms, 0.0)
    expect.update({"1": 38.6, "M1": 1.21, "M2": 0.79, "M3": 0.66, "K1": -0.34, "C3": -0.34, "M1^2": 0.034,
                   "M2^2": -0.015, "C3^2": 0.0099, "M1*M2": -0.0113, "K1*C3": 0.0143, "M1*K1": -0.0363})
    assert np.allclose(s.coef_coded, [expect[t] for t in terms], atol=1e-10)
    assert s.stats["r2"] == pytest.approx(1.0, abs=1e-12)
    # the physical coefficients are the same polynomial
    rng = np.random.default_rng(3)
    xt = LOW + rng.random((20, 5)) * (HIGH - LOW)
    X = rsm.model_matrix(xt)
    assert np.allclose(X @ np.asarray(s.coef_physical), _known(xt), rtol=1e-9)
    assert np.allclose(s.predict(xt), _known(xt), rtol=1e-12)
    # and it round-trips through its dict (rsm.json)
    again = rsm.ResponseSurface.from_dict(s.to_dict())
    assert np.allclose(again.predict(xt), s.predict(xt))


def test_anova_matches_independent_computation():
    coded, _ = designs.central_composite(3, center_points=3)
    lo, hi = np.zeros(3), np.ones(3)
    x = designs.to_physical(coded, lo, hi)
    rng = np.random.default_rng(11)
    y = 2 + x @ [1.0, -2.0, 0.5] + 0.7 * x[:, 0] * x[:, 1] + rng.normal(0, 0.05, len(x))
    s = rsm.fit("y", ["a", "b", "c"], x, y, lo.tolist(), hi.tolist())

    # independent: physical-unit model matrix, lstsq, sums of squares by definition
    cols = [np.ones(len(x))] + [x[:, i] for i in range(3)] + [x[:, i] ** 2 for i in range(3)]
    cols += [x[:, i] * x[:, j] for i, j in itertools.combinations(range(3), 2)]
    X = np.column_stack(cols)
    b, *_ = np.linalg.lstsq(X, y, rcond=None)
    e = y - X @ b
    n, p = X.shape
    sse, sst = e @ e, np.sum((y - y.mean()) ** 2)
    ssr = sst - sse
    f0 = (ssr / (p - 1)) / (sse / (n - p))
    H = X @ np.linalg.pinv(X)
    press = np.sum((e / (1 - np.diag(H))) ** 2)
    a = {row["source"]: row for row in s.stats["anova"]}
    assert a["regression"]["SS"] == pytest.approx(ssr, rel=1e-9)
    assert a["residual"]["SS"] == pytest.approx(sse, rel=1e-9)
    assert a["total"]["SS"] == pytest.approx(sst, rel=1e-12)
    assert (a["regression"]["DOF"], a["residual"]["DOF"], a["total"]["DOF"]) == (p - 1, n - p, n - 1)
    assert a["regression"]["F0"] == pytest.approx(f0, rel=1e-9)
    assert a["regression"]["F(0.01)"] == pytest.approx(stats.f.ppf(0.99, p - 1, n - p))
    assert a["regression"]["p"] == pytest.approx(stats.f.sf(f0, p - 1, n - p), rel=1e-6)
    # the coefficients' two-sided p-values (rsm computes the t tail by scipy.special, as stats.t does)
    t = np.asarray(s.stats["t"])
    assert np.allclose(s.stats["p"], 2 * stats.t.sf(np.abs(t), n - p), rtol=1e-12, atol=0.0)
    assert s.stats["r2"] == pytest.approx(1 - sse / sst)
    assert s.stats["r2_adj"] == pytest.approx(1 - (sse / (n - p)) / (sst / (n - 1)))
    assert s.stats["r2_pred"] == pytest.approx(1 - press / sst, rel=1e-9)
    assert np.allclose(s.coef_physical, b, rtol=1e-7, atol=1e-9)


def test_standard_errors_are_the_spread_of_the_coefficients():
    """The reported standard error of each coded coefficient is what it claims: over 3,000 fits of
    one CCD with fresh N(0, 0.5^2) noise, the spread of each fitted coefficient and the root mean
    square of its reported standard error both equal the exact 0.5 sqrt(diag((X^T X)^-1)). Bound
    6 %: the sampling error of a standard deviation over 3,000 draws is 1.3 % (its 4.5 sigma), and
    the root mean square of s.e. is within a fraction of that (mse has n - p degrees of freedom)."""
    lo, hi = LOW[:3], HIGH[:3]
    coded, _ = designs.central_composite(3)
    x = designs.to_physical(coded, lo, hi)
    truth = 38.6 + 1.2 * coded[:, 0] - 0.4 * coded[:, 1] ** 2 + 0.2 * coded[:, 0] * coded[:, 2]
    rng = np.random.default_rng(17)
    sigma = 0.5
    betas, ses = [], []
    for _ in range(3000):
        s = rsm.fit("y", NAMES[:3], x, truth + sigma * rng.standard_normal(len(truth)), lo.tolist(), hi.tolist())
        betas.append(s.coef_coded)
        ses.append(s.stats["std_error"])
    X = rsm.model_matrix(coded)
    exact = sigma * np.sqrt(np.diag(np.linalg.inv(X.T @ X)))
    assert np.allclose(np.std(betas, axis=0, ddof=1), exact, rtol=0.06)
    assert np.allclose(np.sqrt(np.mean(np.square(ses), axis=0)), exact, rtol=0.06)


def test_too_few_runs_is_a_clear_error():
    coded = designs.plackett_burman(5, 12)
    x = designs.to_physical(coded, LOW, HIGH)
    with pytest.raises(rsm.TooFewRunsError, match="21 terms; 12 runs are too few"):
        rsm.fit("sigma", NAMES, x, np.ones(12), LOW.tolist(), HIGH.tolist())


def test_main_effects_pseudo_inverse():
    coded = designs.plackett_burman(6, 12)
    y = 36 + coded @ np.array([2.0, 1.0, 0.5, -0.3, 0.1, -0.4])
    beta, fitted = rsm.main_effects(coded, y)
    assert np.allclose(beta, [36, 2.0, 1.0, 0.5, -0.3, 0.1, -0.4])
    assert np.allclose(fitted, y)


def test_papers_table_5_gives_the_papers_ranking():
    """Known answer from the published table: the pseudo-inverse main effects of Table 5's sigma
    column rank M1 > M2 > M3 > C3 > K1 > K2 (Lee & Park, Fig. 7), and Fm barely moves."""
    from pantocli.study.designs import plackett_burman

    coded = plackett_burman(6, 12)
    fm = np.array([144.6891, 144.7655, 144.7172, 144.6598, 144.7199, 144.6686, 144.6600, 144.7360, 144.8168,
                   144.7532, 144.6794, 144.6665])
    sigma = np.array([39.3023, 38.7913, 38.9846, 37.5979, 37.3036, 35.2233, 39.1620, 39.9970, 41.9883, 38.9813,
                      39.6771, 36.4953])
    beta, _ = rsm.main_effects(coded, sigma)
    names = np.array(["M1", "M2", "M3", "K1", "K2", "C3"])
    assert list(names[np.argsort(-np.abs(beta[1:]))]) == ["M1", "M2", "M3", "C3", "K1", "K2"]
    beta_fm, _ = rsm.main_effects(coded, fm)
    assert np.max(np.abs(beta_fm[1:])) < 0.05 * np.max(np.abs(beta[1:]))
