"""A pulse on a tensioned wire travels at sqrt(T / rho) within 1 %.

The wire is the EN 50318 contact wire (bending stiffness included): for a pulse 2 m wide the
bending term changes the phase speed by ~0.2 %, well inside the 1 % of the check. Elements and the
Newmark constants are the package's; the pulse starts at rest and splits into two halves, each
moving at c; the right-going peak is tracked by a parabola through its three highest samples.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from pantocli.model import beam
from pantocli.solve.common import Integrator


def test_pulse_travels_at_wave_speed():
    L, T, mu, EI, h, dt = 200.0, 20_000.0, 1.35, 195.0, 0.1, 2e-4
    n_el = int(L / h)
    x = np.linspace(0, L, n_el + 1)
    hs = np.full(n_el, h)
    i = np.arange(n_el)
    dofs = np.stack([2 * i, 2 * i + 1, 2 * i + 2, 2 * i + 3], axis=1)
    rows, cols = np.repeat(dofs, 4, axis=1).ravel(), np.tile(dofs, (1, 4)).ravel()
    n = 2 * (n_el + 1)
    K = sp.coo_matrix((beam.stiffness(hs, EI, T).ravel(), (rows, cols)), shape=(n, n)).tocsr()
    M = sp.coo_matrix((beam.consistent_mass(hs, mu).ravel(), (rows, cols)), shape=(n, n)).tocsr()
    free = np.setdiff1d(np.arange(n), [0, n - 2])
    K, M = K[free][:, free], M[free][:, free]
    it = Integrator.from_run("newmark", 0.0, dt)
    lu = spla.splu((it.a0 * M + K).tocsc())

    s = 2.0
    w = np.exp(-0.5 * ((x - 60.0) / s) ** 2) * 0.01
    dw = -(x - 60.0) / s**2 * w
    u_full = np.empty(n)
    u_full[0::2], u_full[1::2] = w, dw
    u = u_full[free]
    v = np.zeros_like(u)
    a = spla.spsolve(M.tocsc(), -K @ u)
    times, peaks = [], []
    for step in range(1, 3001):
        b = M @ (it.a0 * u + it.a2 * v + it.a3 * a)
        u_new = lu.solve(b)
        a_new = it.a0 * (u_new - u) - it.a2 * v - it.a3 * a
        v = v + dt * ((1 - it.gamma) * a + it.gamma * a_new)
        u, a = u_new, a_new
        if step % 250 == 0 and step >= 1000:
            heights = np.zeros(n)
            heights[free] = u
            wn = heights[0::2]
            right = x > 60.0
            k = np.argmax(np.where(right, wn, -np.inf))
            y0, y1, y2 = wn[k - 1], wn[k], wn[k + 1]
            peaks.append(x[k] + 0.5 * h * (y0 - y2) / (y0 - 2 * y1 + y2))
            times.append(step * dt)
    speed = np.polyfit(times, peaks, 1)[0]
    c = np.sqrt(T / mu)
    assert abs(speed / c - 1) < 0.01, (speed, c)
