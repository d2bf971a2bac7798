"""Tensioned Euler-Bernoulli (Hermite) beam elements, vectorised over all elements.

Local unknowns of an element of length h: ``[w_1, theta_1, w_2, theta_2]`` (heights [m], slopes [-]).
References: the formulas in ``shared/design/solver-notes.md``; any FE text on tensioned beams.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray


def _per_element(value: float | NDArray[np.float64], extra_axes: int) -> float | NDArray[np.float64]:
    """A property given per element (shape (n_el,)) broadcast against (n_el, ...); a scalar as is."""
    a = np.asarray(value, dtype=float)
    return value if a.ndim == 0 else a.reshape(a.shape + (1,) * extra_axes)


def stiffness(h_m: NDArray[np.float64], EI_Nm2: float | NDArray[np.float64],
              tension_N: float | NDArray[np.float64]) -> NDArray[np.float64]:
    """Element stiffness, bending plus geometric (tension) part.

    Parameters
    ----------
    h_m : ndarray, shape (n_el,)  Element lengths [m].
    EI_Nm2 : Bending stiffness [N m^2], one value or one per element.
    tension_N : Axial tension [N], one value or one per element.

    Returns
    -------
    ndarray, shape (n_el, 4, 4)  [N/m, N, N m]
    """
    h = np.asarray(h_m, dtype=float)[:, None, None]
    one = np.ones_like(h)
    bend = np.concatenate([
        np.concatenate([12 * one, 6 * h, -12 * one, 6 * h], axis=2),
        np.concatenate([6 * h, 4 * h**2, -6 * h, 2 * h**2], axis=2),
        np.concatenate([-12 * one, -6 * h, 12 * one, -6 * h], axis=2),
        np.concatenate([6 * h, 2 * h**2, -6 * h, 4 * h**2], axis=2),
    ], axis=1) * (_per_element(EI_Nm2, 2) / h**3)
    geo = np.concatenate([
        np.concatenate([36 * one, 3 * h, -36 * one, 3 * h], axis=2),
        np.concatenate([3 * h, 4 * h**2, -3 * h, -(h**2)], axis=2),
        np.concatenate([-36 * one, -3 * h, 36 * one, -3 * h], axis=2),
        np.concatenate([3 * h, -(h**2), -3 * h, 4 * h**2], axis=2),
    ], axis=1) * (_per_element(tension_N, 2) / (30 * h))
    return bend + geo


def consistent_mass(h_m: NDArray[np.float64], line_density_kg_m: float | NDArray[np.float64]) -> NDArray[np.float64]:
    """Consistent element mass matrix, shape (n_el, 4, 4) [kg, kg m, kg m^2]; the line density one
    value or one per element."""
    h = np.asarray(h_m, dtype=float)[:, None, None]
    one = np.ones_like(h)
    m = np.concatenate([
        np.concatenate([156 * one, 22 * h, 54 * one, -13 * h], axis=2),
        np.concatenate([22 * h, 4 * h**2, 13 * h, -3 * h**2], axis=2),
        np.concatenate([54 * one, 13 * h, 156 * one, -22 * h], axis=2),
        np.concatenate([-13 * h, -3 * h**2, -22 * h, 4 * h**2], axis=2),
    ], axis=1)
    return m * (_per_element(line_density_kg_m, 2) * h / 420.0)


def gravity_load(h_m: NDArray[np.float64], line_density_kg_m: float | NDArray[np.float64],
                 g_m_s2: float) -> NDArray[np.float64]:
    """Consistent element load of the wire's weight (downward negative), shape (n_el, 4) [N, N m]."""
    h = np.asarray(h_m, dtype=float)
    w = -line_density_kg_m * g_m_s2 * h
    return np.stack([w / 2, w * h / 12, w / 2, -w * h / 12], axis=1)


def shape_functions(xi: float, h_m: float) -> NDArray[np.float64]:
    """Hermite shape functions at local coordinate xi in [0, 1], shape (4,)."""
    return np.array([
        1 - 3 * xi**2 + 2 * xi**3,
        h_m * (xi - 2 * xi**2 + xi**3),
        3 * xi**2 - 2 * xi**3,
        h_m * (-(xi**2) + xi**3),
    ])
