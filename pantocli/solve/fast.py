"""The fast solver (default): the same equations as :mod:`pantocli.solve.reference`, solved with
one factorisation.

The catenary's effective matrix ``A = a0 M + (1 - alpha)(a1 C + K)`` (every dropper taut, no contact)
is constant and banded (half-bandwidth 5): it is factorised once (``cholesky_banded``). Each
pantograph block is a small dense matrix, inverted once. Per step, the active set (slack droppers,
heads in contact) enters as a low-rank correction solved exactly with the Woodbury identity:

    u = u0 + (1 - alpha) kd sum_S s_j z_j - (1 - alpha) kc sum_P delta_p z_p

with ``u0 = A^-1 b``, ``z_j = A^-1 d_j`` (precomputed for every dropper) and ``z_p = A^-1 g_p``
(one band solve per pantograph and step, g moves with the head). The unknown dropper extensions s
and penetrations delta solve a system of size |S| + |P|.

The time loop is compiled with numba (``cache=True``: compiled once per machine).
"""

from __future__ import annotations

import time

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
from numba import njit
from numpy.typing import NDArray

from pantocli.errors import ConvergenceError
from pantocli.model.system import System
from pantocli.solve.common import (
    MAX_ACTIVE_SET_ITERATIONS,
    Integrator,
    SimulationResult,
    static_state,
    time_grid,
)


def _diagonals(A: sp.spmatrix, bw: int) -> NDArray[np.float64]:
    """Lower diagonals of a symmetric banded matrix: ``T[k, j] = A[j + k, j]``, shape (bw + 1, n)."""
    A = sp.csr_matrix(A)
    T = np.zeros((bw + 1, A.shape[0]))
    for k in range(bw + 1):
        T[k, : A.shape[0] - k] = A.diagonal(-k)
    return T


def _bandwidth(A: sp.spmatrix) -> int:
    c = sp.coo_matrix(A)
    return int(np.max(np.abs(c.row - c.col))) if c.nnz else 0


_FM = {"contract"}  # allow fused multiply-add only; no reassociation


@njit(cache=True, fastmath=_FM, inline="never")
def _forward(U, y, start):
    """L z = y in place from row ``start`` (rows before it are zero)."""
    n = y.shape[0]
    y1 = 0.0
    y2 = 0.0
    y3 = 0.0
    y4 = 0.0
    y5 = 0.0
    for i in range(start, n):
        t = y[i] - U[i, 5] * y5 - U[i, 4] * y4 - U[i, 3] * y3 - U[i, 2] * y2
        t = t - U[i, 1] * y1
        y[i] = t
        y5 = y4
        y4 = y3
        y3 = y2
        y2 = y1
        y1 = t


@njit(cache=True, fastmath=_FM, inline="never")
def _scale(y, d):
    for i in range(y.shape[0]):
        y[i] *= d[i]


@njit(cache=True, fastmath=_FM, inline="never")
def _backward(U, y):
    """L^T x = y in place; U has 5 zero rows past the end, the carried values start at zero."""
    n = y.shape[0]
    y1 = 0.0
    y2 = 0.0
    y3 = 0.0
    y4 = 0.0
    y5 = 0.0
    for i in range(n - 1, -1, -1):
        t = y[i] - U[i + 5, 5] * y5 - U[i + 4, 4] * y4 - U[i + 3, 3] * y3 - U[i + 2, 2] * y2
        t = t - U[i + 1, 1] * y1
        y[i] = t
        y5 = y4
        y4 = y3
        y3 = y2
        y2 = y1
        y1 = t


@njit(cache=True, fastmath=_FM)
def _solve(U, dinv, y, start):
    """Solve A x = y in place, A = L D L^T, y zero before ``start``.

    L is unit lower triangular with half-bandwidth 5, stored by rows: ``U[i, k] = L[i, i - k]``
    (k = 1..5), shape (n + 5, 6) with zero rows past the end; ``dinv = 1 / diag(D)``. Each sweep
    is a chain of dependent rows; the last five values ride in registers (no store-to-load round
    trip) and the nearest one is applied last, so a single fused multiply-add sits on the chain.
    The sweeps are separate, never-inlined functions: fused into one, LLVM compiled them to code
    1.8x slower (measured: 70 us against 40 us for 10 403 unknowns).
    """
    for i in range(start):
        y[i] = 0.0
    _forward(U, y, start)
    _scale(y, dinv)
    _backward(U, y)


@njit(cache=True, fastmath=_FM, inline="never")
def _band_matvec2(TM, TC, p, q, w1, out):
    """out = M @ p + w1 * C @ q for symmetric M, C of half-bandwidth 5 stored by diagonals,
    ``T[k, j] = A[j + k, j]``: each diagonal is one contiguous, vectorisable pass."""
    n = p.shape[0]
    for i in range(n):
        out[i] = TM[0, i] * p[i] + w1 * TC[0, i] * q[i]
    for k in range(1, 6):
        for j in range(n - k):
            out[j + k] += TM[k, j] * p[j] + w1 * TC[k, j] * q[j]
        for j in range(n - k):
            out[j] += TM[k, j] * p[j + k] + w1 * TC[k, j] * q[j + k]


@njit(cache=True)
def _contact_geometry(xn, elem_dofs, x):
    """Indices (-1: none) and values of the wire part of g at x: -N on the element's 4 unknowns."""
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
    n = np.array([1 - 3 * xi**2 + 2 * xi**3, h * (xi - 2 * xi**2 + xi**3),
                  3 * xi**2 - 2 * xi**3, h * (-(xi**2) + xi**3)])
    for k in range(4):
        d = elem_dofs[e, k]
        if d >= 0:
            idx[k] = d
            val[k] = -n[k]
    return idx, val


@njit(cache=True, fastmath=_FM)
def _time_loop(U, dinv, TM, TC, f_cat, Mp, Cp, Ainv_p, f_p, Zd, DZ, dm, dc, e0, kd, kc,
               xn, elem_dofs, x_all, support_c, a0, a1, a2, a3, c4, c5, dt, gamma, alpha,
               u, v, a, r, force, head, sup_h, max_iter):
    n_t = x_all.shape[0]
    n_pan = x_all.shape[1]
    n_cat = f_cat.shape[0]
    n_p = Mp.shape[0]
    nd = e0.shape[0]
    w1 = 1.0 - alpha
    p_vec = np.empty(u.shape[0])
    q_vec = np.empty(u.shape[0])
    b = np.empty(n_cat)
    bp = np.empty(n_p)
    u0 = np.empty(u.shape[0])
    zc = np.zeros((n_pan, n_cat))
    gidx = np.empty((n_pan, 4), dtype=np.int64)
    gval = np.empty((n_pan, 4))
    slack = np.zeros(nd, dtype=np.bool_)
    contact = np.zeros(n_pan, dtype=np.bool_)
    e_all = np.empty(nd)
    delta = np.empty(n_pan)
    du0 = np.empty(nd)
    gu0 = np.empty(n_pan)
    DZp = np.empty((nd, n_pan))      # d_i^T z_p
    GZd = np.empty((n_pan, nd))      # g_q^T z_j
    GZp = np.empty((n_pan, n_pan))   # g_q^T z_p
    iterations = 0

    # initial active set from the static state
    for j in range(nd):
        slack[j] = e0[j] + u[dm[j]] - u[dc[j]] < 0.0
    for p in range(n_pan):
        idx, val = _contact_geometry(xn, elem_dofs, x_all[0, p])
        d = u[n_cat + p * n_p]
        for k in range(4):
            if idx[k] >= 0:
                d += val[k] * u[idx[k]]
        contact[p] = d > 0.0

    for n in range(1, n_t):
        # right-hand side and u0 = A^-1 b; contact columns z_p = A^-1 g_p (g moves with the head)
        for i in range(u.shape[0]):
            p_vec[i] = a0 * u[i] + a2 * v[i] + a3 * a[i]
            q_vec[i] = a1 * u[i] + c4 * v[i] + c5 * a[i]
        _band_matvec2(TM, TC, p_vec[:n_cat], q_vec[:n_cat], w1, b)
        for i in range(n_cat):
            u0[i] = b[i] + w1 * f_cat[i] - alpha * r[i]
        _solve(U, dinv, u0[:n_cat], 0)
        for p in range(n_pan):
            idx, val = _contact_geometry(xn, elem_dofs, x_all[n, p])
            start = n_cat
            for k in range(4):
                gidx[p, k] = idx[k]
                gval[p, k] = val[k]
                if idx[k] >= 0:
                    start = min(start, idx[k])
            zp = zc[p]
            if start < n_cat:
                for i in range(start, n_cat):
                    zp[i] = 0.0
                for k in range(4):
                    if idx[k] >= 0:
                        zp[idx[k]] += val[k]
                _solve(U, dinv, zp, start)
            else:
                zp[:] = 0.0
        for p in range(n_pan):
            o = n_cat + p * n_p
            for i in range(n_p):
                s = w1 * f_p[i] - alpha * r[o + i]
                for j in range(n_p):
                    s += Mp[i, j] * p_vec[o + j] + w1 * Cp[i, j] * q_vec[o + j]
                bp[i] = s
            for i in range(n_p):
                s = 0.0
                for j in range(n_p):
                    s += Ainv_p[i, j] * bp[j]
                u0[o + i] = s

        for p in range(n_pan):
            ho = n_cat + p * n_p
            g = u0[ho]
            for k in range(4):
                if gidx[p, k] >= 0:
                    g += gval[p, k] * u0[gidx[p, k]]
            gu0[p] = g
            for q in range(n_pan):
                s = Ainv_p[0, 0] if q == p else 0.0
                for k in range(4):
                    if gidx[q, k] >= 0:
                        s += gval[q, k] * zc[p, gidx[q, k]]
                GZp[q, p] = s
            for j in range(nd):
                DZp[j, p] = zc[p, dm[j]] - zc[p, dc[j]]
                s = 0.0
                for k in range(4):
                    if gidx[p, k] >= 0:
                        s += gval[p, k] * Zd[j, gidx[p, k]]
                GZd[p, j] = s
        for j in range(nd):
            du0[j] = e0[j] + u0[dm[j]] - u0[dc[j]]

        # active set iteration
        converged = False
        sol = np.zeros(1)
        S = np.zeros(1, dtype=np.int64)
        P = np.zeros(1, dtype=np.int64)
        for _it in range(max_iter):
            iterations += 1
            S = np.flatnonzero(slack)
            P = np.flatnonzero(contact)
            ns, npc = S.shape[0], P.shape[0]
            m = ns + npc
            sol = np.zeros(m)
            if m > 0:
                A_small = np.zeros((m, m))
                rhs = np.zeros(m)
                for ii in range(ns):
                    i = S[ii]
                    rhs[ii] = du0[i]
                    A_small[ii, ii] += 1.0
                    for jj in range(ns):
                        A_small[ii, jj] -= w1 * kd * DZ[i, S[jj]]
                    for pp in range(npc):
                        A_small[ii, ns + pp] += w1 * kc * DZp[i, P[pp]]
                for qq in range(npc):
                    q = P[qq]
                    rhs[ns + qq] = gu0[q]
                    A_small[ns + qq, ns + qq] += 1.0
                    for jj in range(ns):
                        A_small[ns + qq, jj] -= w1 * kd * GZd[q, S[jj]]
                    for pp in range(npc):
                        A_small[ns + qq, ns + pp] += w1 * kc * GZp[q, P[pp]]
                sol = np.linalg.solve(A_small, rhs)
            for i in range(nd):
                s = du0[i]
                for jj in range(ns):
                    s += w1 * kd * sol[jj] * DZ[i, S[jj]]
                for pp in range(npc):
                    s -= w1 * kc * sol[ns + pp] * DZp[i, P[pp]]
                e_all[i] = s
            for q in range(n_pan):
                s = gu0[q]
                for jj in range(ns):
                    s += w1 * kd * sol[jj] * GZd[q, S[jj]]
                for pp in range(npc):
                    s -= w1 * kc * sol[ns + pp] * GZp[q, P[pp]]
                delta[q] = s
            same = True
            for i in range(nd):
                if (e_all[i] < 0.0) != slack[i]:
                    same = False
                slack[i] = e_all[i] < 0.0
            for q in range(n_pan):
                if (delta[q] > 0.0) != contact[q]:
                    same = False
                contact[q] = delta[q] > 0.0
            if same:
                converged = True
                break
        if not converged:
            return n, iterations

        # u1 = u0 + corrections; Newmark update
        ns = S.shape[0]
        for jj in range(ns):
            c = w1 * kd * sol[jj]
            zrow = Zd[S[jj]]
            for i in range(n_cat):
                u0[i] += c * zrow[i]
        for pp in range(P.shape[0]):
            p = P[pp]
            c = w1 * kc * sol[ns + pp]
            for i in range(n_cat):
                u0[i] -= c * zc[p, i]
            o = n_cat + p * n_p
            for i in range(n_p):
                u0[o + i] -= c * Ainv_p[i, 0]
        for i in range(u.shape[0]):
            a_new = a0 * (u0[i] - u[i]) - a2 * v[i] - a3 * a[i]
            v[i] = v[i] + dt * ((1.0 - gamma) * a[i] + gamma * a_new)
            a[i] = a_new
            u[i] = u0[i]
        if alpha != 0.0:
            # equilibrium M a1 + (1 - alpha) r1 + alpha r0 = 0 gives r1 without K u1
            _band_matvec2(TM, TM, a[:n_cat], a[:n_cat], 0.0, b)
            for i in range(n_cat):
                r[i] = -(b[i] + alpha * r[i]) / w1
            for p in range(n_pan):
                o = n_cat + p * n_p
                for i in range(n_p):
                    s = 0.0
                    for j in range(n_p):
                        s += Mp[i, j] * a[o + j]
                    r[o + i] = -(s + alpha * r[o + i]) / w1
        for p in range(n_pan):
            force[n, p] = kc * delta[p] if delta[p] > 0.0 else 0.0
            head[n, p] = u[n_cat + p * n_p]
        for s_ in range(support_c.shape[0]):
            sup_h[n, s_] = u[support_c[s_]] if support_c[s_] >= 0 else 0.0
    return n_t, iterations


def simulate_fast(system: System) -> SimulationResult:
    """Integrate the system in time from its static start; same result as the reference solver."""
    run = system.config.run
    it = Integrator.from_run(run.integrator, run.hht_alpha, run.time_step_s)
    cat, pan = system.cat, system.pan
    bw = 5  # node-by-node ordering of [w_c, theta_c, w_m, theta_m]; the kernels are written for it
    if max(_bandwidth(cat.M), _bandwidth(cat.K), _bandwidth(cat.C)) > bw:
        raise AssertionError("catenary matrices must have half-bandwidth 5")
    A_cat = (it.a0 * cat.M + it.w1 * (it.a1 * cat.C + cat.K)).tocsr()
    ab = np.zeros((bw + 1, cat.n))
    for k in range(bw + 1):
        ab[k, : cat.n - k] = A_cat.diagonal(-k)
    Lab = sla.cholesky_banded(ab, lower=True)            # Lab[k, j] = L[j + k, j]
    diag = Lab[0].copy()
    U = np.zeros((cat.n + bw, bw + 1))                   # unit lower factor by rows, zero-padded
    for k in range(1, bw + 1):
        U[k: cat.n, k] = Lab[k, : cat.n - k] / diag[: cat.n - k]
    dinv = 1.0 / diag**2
    TM = _diagonals(cat.M, bw)
    TC = _diagonals(cat.C, bw)
    A_p = it.a0 * pan.M + it.w1 * (it.a1 * pan.C + pan.K)
    Ainv_p = np.linalg.inv(A_p)

    nd = len(cat.dropper_m)
    Drhs = np.zeros((cat.n, nd))
    Drhs[cat.dropper_m, np.arange(nd)] = 1.0
    Drhs[cat.dropper_c, np.arange(nd)] = -1.0
    Zd = np.ascontiguousarray(sla.cho_solve_banded((Lab, True), Drhs).T)   # (nd, n_cat)
    DZ = Zd[:, cat.dropper_m].T - Zd[:, cat.dropper_c].T                  # DZ[i, j] = d_i^T z_j

    t = time_grid(system)
    x = system.positions_m(t)
    n_t, n_pan = x.shape
    u = static_state(system)
    v = np.zeros_like(u)
    a = np.zeros_like(u)
    r = np.zeros_like(u)      # static equilibrium: the residual is zero
    force = np.zeros((n_t, n_pan))
    head = np.zeros((n_t, n_pan))
    sup = cat.support_c
    sup_h = np.zeros((n_t, len(sup)))
    kc = system.contact_stiffness_N_m
    for p in range(n_pan):
        idx, val = system.contact_vector(p, float(x[0, p]))
        delta = float(val @ u[idx])
        force[0, p] = kc * max(delta, 0.0)
        head[0, p] = u[system.head_index(p)]
    sup_h[0] = np.where(sup >= 0, u[np.maximum(sup, 0)], 0.0)

    t_loop = time.perf_counter()
    done, iterations = _time_loop(
        U, dinv, TM, TC, cat.f, pan.M, pan.C, Ainv_p, pan.f, Zd, DZ,
        cat.dropper_m, cat.dropper_c, cat.dropper_e0_m, cat.dropper_k_N_m, kc,
        cat.mesh.x_m, system.elem_dofs, x, sup.astype(np.int64),
        it.a0, it.a1, it.a2, it.a3, it.c4, it.c5, it.dt, it.gamma, it.alpha,
        u, v, a, r, force, head, sup_h, MAX_ACTIVE_SET_ITERATIONS,
    )
    t_loop = time.perf_counter() - t_loop
    if done < n_t:
        raise ConvergenceError(f"fast solver: active set did not settle at t = {t[done]:.4f} s")
    return SimulationResult(
        speed_m_s=system.speed_m_s, t_s=t, position_m=x, contact_force_N=force, head_displacement_m=head,
        support_height_m=sup_h, support_x_m=cat.mesh.x_m[cat.mesh.support_nodes],
        active_set_iterations=int(iterations), solver="fast", loop_time_s=t_loop,
    )
