"""Contact geometry: where the head touches the wire, as the Hermite interpolation of its height.

One helper serves every solver: the reference solver and the static start (through
:meth:`pantocli.model.system.System.contact_vector`) and the compiled time loop
(:mod:`pantocli.solve.kernels`). Compiled with numba; callable from Python.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def contact_geometry(xn, elem_dofs, x):
    """Wire part of the contact vector at position x: the element's 4 unknowns (-1: fixed or none)
    and ``-N(xi)`` (Hermite shape functions: heights and slopes of its two nodes,
    :func:`pantocli.model.beam.shape_functions`).

    Parameters
    ----------
    xn : ndarray, shape (n_nodes,)  Node positions [m], increasing.
    elem_dofs : ndarray, shape (n_el, 4)  Free index of [w1, t1, w2, t2] of each element (-1 fixed).
    x : float  Position of the head [m]. Outside the line every index is -1 (the head runs on the
        anchors' level).

    Returns
    -------
    idx : ndarray, shape (4,) int64;  val : ndarray, shape (4,)
    """
    idx = -np.ones(4, dtype=np.int64)
    val = np.zeros(4)
    nn = xn.shape[0]
    if x < xn[0] or x > xn[nn - 1]:
        return idx, val
    e = np.searchsorted(xn, x, side="right") - 1
    if e > nn - 2:
        e = nn - 2
    h = xn[e + 1] - xn[e]
    xi = (x - xn[e]) / h
    shape = (1.0 - 3.0 * xi**2 + 2.0 * xi**3, h * (xi - 2.0 * xi**2 + xi**3),
             3.0 * xi**2 - 2.0 * xi**3, h * (-(xi**2) + xi**3))
    for k in range(4):
        d = elem_dofs[e, k]
        if d >= 0:
            idx[k] = d
            val[k] = -shape[k]
    return idx, val
