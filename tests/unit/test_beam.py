"""Element and assembly: symmetry, and the taut-string natural frequencies f_n = n c / (2 L)."""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp

from pantocli.config.loader import load_config
from pantocli.model import beam
from pantocli.model.catenary import build_catenary
from tests.conftest import CONFIGS


def test_element_matrices_symmetric():
    h = np.array([0.25, 0.5, 1.3])
    k = beam.stiffness(h, 195.0, 20_000.0)
    m = beam.consistent_mass(h, 1.35)
    assert np.allclose(k, np.transpose(k, (0, 2, 1)), rtol=0, atol=1e-9)
    assert np.allclose(m, np.transpose(m, (0, 2, 1)), rtol=0, atol=1e-15)
    # rigid translation carries no stiffness and the full element mass
    t = np.array([1.0, 0.0, 1.0, 0.0])
    assert np.allclose(k @ t, 0.0, atol=1e-9)
    assert np.allclose(t @ m @ t, 1.35 * h, rtol=1e-12)
    # the load is the element weight
    assert np.allclose(beam.gravity_load(h, 1.35, 9.81)[:, [0, 2]].sum(axis=1), -1.35 * 9.81 * h)


def test_shape_functions_interpolate():
    n0, n1 = beam.shape_functions(0.0, 2.0), beam.shape_functions(1.0, 2.0)
    assert np.allclose(n0, [1, 0, 0, 0]) and np.allclose(n1, [0, 0, 1, 0])
    assert np.isclose(beam.shape_functions(0.3, 2.0)[[0, 2]].sum(), 1.0)


def test_assembled_catenary_symmetric_banded_positive():
    cfg = load_config(CONFIGS / "en50318.yaml")
    cat = build_catenary(cfg.catenary, cfg.run)
    for mat in (cat.K, cat.M, cat.K0, cat.C):
        assert abs(mat - mat.T).max() < 1e-9 * abs(mat).max()
        c = sp.coo_matrix(mat)
        assert np.max(np.abs(c.row - c.col)) <= 5
    # positive definite: the banded Cholesky succeeds
    ab = np.zeros((6, cat.n))
    for k in range(6):
        ab[k, : cat.n - k] = cat.K.diagonal(-k)
    sla.cholesky_banded(ab, lower=True)


def test_taut_string_frequencies():
    """Tension term alone (EI = 0), fixed ends, fine mesh: f_n = n c / (2 L) within 0.5 % (n = 1..5).

    0.5 % is the issue's bound; cubic elements on this mesh are far more accurate than that.
    """
    L, T, mu, n_el = 60.0, 20_000.0, 1.35, 240
    h = np.full(n_el, L / n_el)
    ke = beam.stiffness(h, 0.0, T)
    me = beam.consistent_mass(h, mu)
    i = np.arange(n_el)
    dofs = np.stack([2 * i, 2 * i + 1, 2 * i + 2, 2 * i + 3], axis=1)
    rows, cols = np.repeat(dofs, 4, axis=1).ravel(), np.tile(dofs, (1, 4)).ravel()
    n = 2 * (n_el + 1)
    K = sp.coo_matrix((ke.ravel(), (rows, cols)), shape=(n, n)).toarray()
    M = sp.coo_matrix((me.ravel(), (rows, cols)), shape=(n, n)).toarray()
    free = np.setdiff1d(np.arange(n), [0, n - 2])          # heights fixed at both ends
    w2 = sla.eigh(K[np.ix_(free, free)], M[np.ix_(free, free)], eigvals_only=True, subset_by_index=[0, 4])
    f = np.sqrt(w2) / (2 * np.pi)
    c = np.sqrt(T / mu)
    exact = np.arange(1, 6) * c / (2 * L)
    assert np.all(np.abs(f / exact - 1) < 5e-3), f / exact
