"""Designs: Plackett-Burman orthogonal and balanced; CCD run counts and alpha for 2-6 factors."""

from __future__ import annotations

import math

import numpy as np
import pytest

from pantocli.study import designs


@pytest.mark.parametrize("n_runs", designs.plackett_burman_sizes(64))
def test_plackett_burman_orthogonal_and_balanced(n_runs):
    d = designs.plackett_burman(n_runs - 1, n_runs)
    assert d.shape == (n_runs, n_runs - 1)
    assert set(np.unique(d)) == {-1.0, 1.0}
    assert np.allclose(d.T @ d, n_runs * np.eye(n_runs - 1))     # orthogonal
    assert np.allclose(d.sum(axis=0), 0)                          # balanced


def test_plackett_burman_12_is_the_papers_table_5():
    """Lee & Park Table 5, columns M1 M2 M3 K1 K2 C3."""
    table5 = np.array([
        [1, 1, -1, 1, 1, 1], [-1, 1, 1, -1, 1, 1], [1, -1, 1, 1, -1, 1], [-1, 1, -1, 1, 1, -1],
        [-1, -1, 1, -1, 1, 1], [-1, -1, -1, 1, -1, 1], [1, -1, -1, -1, 1, -1], [1, 1, -1, -1, -1, 1],
        [1, 1, 1, -1, -1, -1], [-1, 1, 1, 1, -1, -1], [1, -1, 1, 1, 1, -1], [-1, -1, -1, -1, -1, -1],
    ])
    assert np.array_equal(designs.plackett_burman(6, 12), table5)


def test_plackett_burman_default_size_and_errors():
    assert designs.plackett_burman(6).shape == (8, 6)
    assert designs.plackett_burman(11).shape == (12, 11)
    with pytest.raises(ValueError, match="at most 11 factors"):
        designs.plackett_burman(12, 12)
    with pytest.raises(ValueError, match="no Plackett-Burman design with 28"):
        designs.plackett_burman(6, 28)


@pytest.mark.parametrize("k", [2, 3, 4, 5, 6])
def test_ccd_counts_and_alpha(k):
    d, info = designs.central_composite(k, "rotatable", "circumscribed", 1)
    assert len(d) == 2**k + 2 * k + 1
    assert info.alpha == pytest.approx((2**k) ** 0.25)
    assert np.allclose(np.abs(d[2**k:2**k + 2 * k]).max(axis=1), info.alpha)
    # the factorial part is the full 2^k
    assert len({tuple(r) for r in d[:2**k]}) == 2**k
    # orthogonal alpha makes the quadratic columns uncorrelated (centred squares orthogonal)
    d, info = designs.central_composite(k, "orthogonal", "circumscribed", 1)
    sq = d**2 - (d**2).mean(axis=0)
    off = sq.T @ sq - np.diag(np.diag(sq.T @ sq))
    assert np.allclose(off, 0, atol=1e-9)
    # inscribed: star points on the bounds, cube inside
    d, info = designs.central_composite(k, "rotatable", "inscribed", 1)
    assert np.abs(d).max() == pytest.approx(1.0)
    assert np.abs(d[0]).max() == pytest.approx(1 / info.alpha)
    d, info = designs.central_composite(k, "rotatable", "faced", 2)
    assert info.alpha == 1.0 and len(d) == 2**k + 2 * k + 2


def test_five_factor_one_centre_ccd_has_43_runs():
    d, info = designs.central_composite(5, "rotatable", "circumscribed", 1)
    assert d.shape == (43, 5)
    assert info.alpha == pytest.approx(2.378414, rel=1e-6)


def test_alpha_rules():
    assert designs.ccd_alpha(2, "rotatable", 1) == pytest.approx(math.sqrt(2))
    assert designs.ccd_alpha(3, 1.5, 1) == 1.5
    assert designs.ccd_alpha(3, "face-centred", 1) == 1.0
    with pytest.raises(ValueError, match="unknown alpha"):
        designs.ccd_alpha(3, "steep", 1)


def test_coded_physical_round_trip():
    lo, hi = np.array([5.4, 11000.0]), np.array([6.6, 13500.0])
    x = designs.to_physical(np.array([[-1, 1], [0, 0.5]]), lo, hi)
    assert np.allclose(x[0], [5.4, 13500.0])
    assert np.allclose(designs.to_coded(x, lo, hi), [[-1, 1], [0, 0.5]])
