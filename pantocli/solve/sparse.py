"""The renumbered-band solver: the fast solver's method for a catenary whose matrices are not
banded in the node-by-node numbering (a stitched catenary: a stitch wire's unknowns sit after the
nodes'), one lane at a time.

The constant effective matrix ``A = a0 M + w1 (a1 C + K)`` (every dropper taut, no contact) is
factorised once: its unknowns renumbered node by node with each stitch wire's unknowns beside the
node they sit at, the matrix is banded again (half-bandwidth 11 at most), and factorised by banded
Cholesky (LAPACK); slack droppers and contact enter each step as the low-rank corrections
of :mod:`pantocli.solve.kernels` (the same small active-set system, solved exactly with the
dropper columns ``Z_d = A^-1 D^T`` computed once and one contact column ``z_p = A^-1 g_p`` per
pantograph and step). It agrees with the reference solver (``tests/validation/test_real_lines.py``)
and costs, per step, one banded solve of the right-hand side and one per contact's column. The
time loop is compiled (:func:`_loop`: the sweeps at a fixed width of :data:`W`, the products
``M p + w1 C q`` over one ELL pattern, the contacts' geometry for every step computed up front):
on the Re330 line (15,355 unknowns) about 0.96 ms a step, 4.4x its simple twin's in the batched
compiled loop (``benchmarks/bench_stitched.py``); the same loop in Python took 2.1 ms (10.5x).
"""

from __future__ import annotations

import time

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
from numba import njit

from pantocli.errors import ConvergenceError
from pantocli.model.contact import contact_geometry
from pantocli.model.system import System
from pantocli.solve.common import (
    MAX_ACTIVE_SET_ITERATIONS,
    Integrator,
    SimulationResult,
    contact_matrix,
    dropper_vectors,
    ell_pattern,
    ell_values,
    nonlinear_force,
    per_wire,
    static_state,
    time_grid,
    wire_heights,
)
from pantocli.solve.kernels import _solve_small


def node_order(system: System) -> np.ndarray:
    """A renumbering of the system's unknowns that makes its matrices banded again: node by node,
    a stitch wire's unknowns right after the node they sit at, the pantographs last."""
    cat = system.cat
    node = np.empty(system.n)
    node[:] = cat.mesh.n_nodes + 1.0                          # the pantographs: after every node
    node[:cat.n] = cat.unknown_node_key()
    return np.argsort(node, kind="stable")


class BandedFactor:
    """Cholesky factor of a symmetric positive definite sparse matrix, renumbered by ``perm`` to a
    narrow band; ``solve`` takes a vector or the columns of a matrix."""

    def __init__(self, A: sp.spmatrix, perm: np.ndarray):
        A = sp.csr_matrix(A)
        self.perm = perm
        P = A[self.perm][:, self.perm].tocoo()
        low = P.row >= P.col
        self.bandwidth = int(np.max(P.row[low] - P.col[low])) if P.nnz else 0
        ab = np.zeros((self.bandwidth + 1, A.shape[0]))
        ab[P.row[low] - P.col[low], P.col[low]] = P.data[low]      # lower form: ab[i - j, j] = A[i, j]
        self.cb = sla.cholesky_banded(ab, lower=True)

    def rows_and_columns(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The factor for :func:`_band_solve`: by rows and by columns (padded to :data:`W`), its
        inverse diagonal, the renumbering and its inverse."""
        bw, n = self.bandwidth, self.cb.shape[1]
        if bw > W:
            raise ValueError(f"renumbered band: half-bandwidth {bw} is over {W}")
        Lc = np.zeros((n, W + 1))                            # Lc[i, k] = L[i + k, i]
        Lc[:, :bw + 1] = self.cb.T
        Lr = np.zeros_like(Lc)                               # Lr[i, k] = L[i, i - k]
        for k in range(bw + 1):
            Lr[k:, k] = self.cb[k, :n - k]
        iperm = np.empty(n, dtype=np.int64)
        iperm[self.perm] = np.arange(n)
        return Lr, Lc, 1.0 / self.cb[0], self.perm.astype(np.int64), iperm

    def solve(self, b: np.ndarray) -> np.ndarray:
        out = np.empty_like(b)
        out[self.perm] = sla.cho_solve_banded((self.cb, True), b[self.perm], check_finite=False)
        return out


W = 11      # the renumbered band's half-bandwidth at most (node_order): the sweeps' fixed width


@njit(cache=True)
def _band_solve(Lr, Lc, dinv, perm, b, y, out, start):
    """``out = A^-1 b`` from the banded Cholesky factor ``L`` of A renumbered by ``perm``, by rows
    (``Lr[i, k] = L[i, i - k]``, for the forward sweep) and by columns (``Lc[i, k] = L[i + k, i]``,
    for the backward sweep), both padded with zeros to :data:`W` columns, ``dinv = 1 / diag(L)``;
    the renumbered b is zero before row ``start`` (the sweep starts there). ``y`` (n + 2 W) is
    work space whose first and last W entries stay zero, so that every row takes the same W
    terms. In each row the far terms are summed first and the nearest row's last: one multiply-add
    and one multiply on the chain of dependent rows."""
    n = Lr.shape[0]
    for i in range(W, W + start):
        y[i] = 0.0
    for i in range(start, n):
        j = W + i
        t = 0.0
        for k in range(W, 1, -1):
            t += Lr[i, k] * y[j - k]
        y[j] = ((b[perm[i]] - t) - Lr[i, 1] * y[j - 1]) * dinv[i]
    for i in range(n - 1, -1, -1):
        j = W + i
        t = 0.0
        for k in range(W, 1, -1):
            t += Lc[i, k] * y[j + k]
        y[j] = ((y[j] - t) - Lc[i, 1] * y[j + 1]) * dinv[i]
    for i in range(n):
        out[perm[i]] = y[W + i]


@njit(cache=True)
def _rhs(cols, Mv, Cv, p, q, w1, out):
    """``out = M p + w1 C q`` over the union pattern of M and C (ELL, zero on the padding)."""
    for i in range(out.shape[0]):
        m = 0.0
        d = 0.0
        for k in range(cols.shape[1]):
            c = cols[i, k]
            m += Mv[i, k] * p[c]
            d += Cv[i, k] * q[c]
        out[i] = m + w1 * d


@njit(cache=True)
def _geometry(xn, elem_dofs, wire_nodes, wire_elems, heads, n_wires, cpan, x):
    """Each contact's sparse g at every step, as :meth:`System.contact_vector`: 5 indices and
    values, the head first (a fixed or absent wire unknown has index 0 and value 0)."""
    n_t, nc = x.shape[0], cpan.shape[0]
    gi = np.zeros((n_t, nc, 5), dtype=np.int64)
    gv = np.zeros((n_t, nc, 5))
    for t in range(n_t):
        for c in range(nc):
            w = c % n_wires
            a, b = wire_nodes[w], wire_nodes[w + 1]
            idx, val = contact_geometry(xn[a:b], elem_dofs[wire_elems[w]:wire_elems[w + 1]], x[t, cpan[c]])
            gi[t, c, 0] = heads[cpan[c]]
            gv[t, c, 0] = 1.0
            for k in range(4):
                if idx[k] >= 0:
                    gi[t, c, k + 1] = idx[k]
                    gv[t, c, k + 1] = val[k]
    return gi, gv


@njit(cache=True)
def _g_dot(gi, gv, st, q, x):
    s = 0.0
    for k in range(5):
        s += gv[st, q, k] * x[gi[st, q, k]]
    return s


@njit(cache=True)
def _loop(c, Lr, Lc, dinv, perm, iperm, cols, Mv, Cv, K, f, dm, dc, e0, kd, kc, Zd, DZ, gi, gv, gap,
          u, v, a, r, slack, contact, heads, sup, max_iter, force, pen, head, sup_h):
    """The time loop of :func:`simulate_sparse`, compiled (the equations of
    :mod:`pantocli.solve.kernels`, one lane): each step's right-hand side, its solve and each
    contact's column by the banded factor, the small active-set system
    (:func:`pantocli.solve.kernels._solve_small`, iterated until the set repeats), the Newmark /
    HHT update and the recorded channels. ``K`` = (indptr, indices, data) of K in CSR (HHT's
    residual). Returns the step it failed at (-1: none), why (1: the active set did not settle;
    2: the run diverged) and the active-set passes."""
    a0, a1, a2, a3, c4, c5, dt, gamma, alpha = c
    Kp, Ki, Kx = K
    w1 = 1.0 - alpha
    n, nd = u.shape[0], dm.shape[0]
    n_t, nc = gi.shape[0], gi.shape[1]
    pv, qv, b, u0, un = np.empty(n), np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    y = np.zeros(n + 2 * W)
    Zc = np.empty((nc, n))
    g1 = np.zeros(n)
    GZ = np.empty((nc, nd))
    GG = np.empty((nc, nc))
    du0 = np.empty(nd)
    gu0 = np.empty(nc)
    e = np.empty(nd)
    delta = np.empty(nc)
    As = np.empty((nd + nc, nd + nc))
    rhs = np.empty(nd + nc)
    S = np.empty(nd, dtype=np.int64)
    P = np.empty(nc, dtype=np.int64)
    iterations = 0
    for st in range(1, n_t):
        for i in range(n):
            pv[i] = a0 * u[i] + a2 * v[i] + a3 * a[i]
            qv[i] = a1 * u[i] + c4 * v[i] + c5 * a[i]
        _rhs(cols, Mv, Cv, pv, qv, w1, b)
        for i in range(n):
            b[i] = b[i] + w1 * f[i] - alpha * r[i]
        _band_solve(Lr, Lc, dinv, perm, b, y, u0, 0)          # u0 = A^-1 b
        for q in range(nc):                                   # z_q = A^-1 g_q
            first = n
            for k in range(5):
                g1[gi[st, q, k]] += gv[st, q, k]
                if gv[st, q, k] != 0.0:
                    first = min(first, iperm[gi[st, q, k]])
            _band_solve(Lr, Lc, dinv, perm, g1, y, Zc[q], first)
            for k in range(5):
                g1[gi[st, q, k]] = 0.0
        for q in range(nc):
            for j in range(nd):
                s = 0.0
                for k in range(5):
                    s += gv[st, q, k] * Zd[gi[st, q, k], j]
                GZ[q, j] = s
            for p in range(nc):
                GG[q, p] = _g_dot(gi, gv, st, q, Zc[p])
            gu0[q] = _g_dot(gi, gv, st, q, u0) - gap[st, q]
        for j in range(nd):
            du0[j] = e0[j] + u0[dm[j]] - u0[dc[j]]
        settled = False
        for _ in range(max_iter):
            iterations += 1
            ns = 0
            for j in range(nd):
                if slack[j]:
                    S[ns] = j
                    ns += 1
            npc = 0
            for q in range(nc):
                if contact[q]:
                    P[npc] = q
                    npc += 1
            for i in range(ns):
                for j in range(ns):
                    As[i, j] = (1.0 if i == j else 0.0) - w1 * kd * DZ[S[i], S[j]]
                for j in range(npc):
                    As[i, ns + j] = w1 * kc * GZ[P[j], S[i]]
                rhs[i] = du0[S[i]]
            for i in range(npc):
                for j in range(ns):
                    As[ns + i, j] = -w1 * kd * GZ[P[i], S[j]]
                for j in range(npc):
                    As[ns + i, ns + j] = (1.0 if i == j else 0.0) + w1 * kc * GG[P[i], P[j]]
                rhs[ns + i] = gu0[P[i]]
            if ns + npc and not _solve_small(As, rhs, ns + npc):
                return st, 1, iterations
            for i in range(n):
                un[i] = u0[i]
            for jj in range(npc):
                cf = w1 * kc * rhs[ns + jj]
                for i in range(n):
                    un[i] -= cf * Zc[P[jj], i]
            for jj in range(ns):
                cf = w1 * kd * rhs[jj]
                for i in range(n):
                    un[i] += cf * Zd[i, S[jj]]
            same = True
            for j in range(nd):
                e[j] = e0[j] + un[dm[j]] - un[dc[j]]
                if (e[j] < 0.0) != slack[j]:
                    same = False
                slack[j] = e[j] < 0.0
            for q in range(nc):
                delta[q] = _g_dot(gi, gv, st, q, un) - gap[st, q]
                if (delta[q] > 0.0) != contact[q]:
                    same = False
                contact[q] = delta[q] > 0.0
            if same:
                settled = True
                break
        if not settled:
            return st, 1, iterations
        for i in range(n):
            if not np.isfinite(un[i]):
                return st, 2, iterations
        for i in range(n):
            an = a0 * (un[i] - u[i]) - a2 * v[i] - a3 * a[i]
            v[i] = v[i] + dt * ((1.0 - gamma) * a[i] + gamma * an)
            u[i] = un[i]
            a[i] = an
        if alpha != 0.0:          # r = C v + K u + f_nl - f
            _rhs(cols, Cv, Cv, v, v, 0.0, r)
            for i in range(n):
                s = 0.0
                for k in range(Kp[i], Kp[i + 1]):
                    s += Kx[k] * u[Ki[k]]
                r[i] += s - f[i]
            for j in range(nd):
                fd = -kd * min(e[j], 0.0)
                r[dm[j]] += fd
                r[dc[j]] -= fd
            for q in range(nc):
                fc = kc * max(delta[q], 0.0)
                for k in range(5):
                    r[gi[st, q, k]] += gv[st, q, k] * fc
        for q in range(nc):
            force[st, q] = kc * max(delta[q], 0.0)
            pen[st, q] = delta[q]
        for p in range(heads.shape[0]):
            head[st, p] = u[heads[p]]
        for k in range(sup.shape[0]):
            sup_h[st, k] = u[sup[k]] if sup[k] >= 0 else 0.0
    return -1, 0, iterations


def simulate_sparse(system: System) -> SimulationResult:
    """Integrate the system in time from its static start (see :mod:`pantocli.solve.common`)."""
    run = system.config.run
    it = Integrator.from_run(run.integrator, run.hht_alpha, run.time_step_s)
    M, C, K, f = system.block_matrices()
    A = (it.a0 * M + it.w1 * (it.a1 * C + K)).tocsr()
    lu = BandedFactor(A, node_order(system))
    D = dropper_vectors(system)
    kd, kc, e0 = system.cat.dropper_k_N_m, system.contact_stiffness_N_m, system.cat.dropper_e0_m
    Zd = lu.solve(np.ascontiguousarray(D.T.toarray()))          # (n, nd) A^-1 d_j
    DZ = np.asarray(D @ Zd)                                      # (nd, nd)

    t = time_grid(system)
    x = system.positions_m(t)
    n_t, n_p = x.shape
    heads = [system.head_index(p) for p in range(n_p)]
    ks = system.recorded_supports
    sup = system.cat.support_c[ks]
    nc = system.n_contacts
    cpan = system.contact_pantograph
    force = np.zeros((n_t, nc))
    pen = np.zeros((n_t, nc))
    head = np.zeros((n_t, n_p))
    sup_h = np.zeros((n_t, len(sup)))
    gap = system.contact_gap_m(x)

    u = static_state(system)
    v = np.zeros_like(u)
    a = np.zeros_like(u)
    G = contact_matrix(system, x[0])
    f_nl, e, delta = nonlinear_force(system, D, G, u, gap[0])
    r = C @ v + K @ u + f_nl - f
    slack, contact = e < 0, delta > 0

    def record(n: int, u, delta) -> None:
        force[n] = kc * np.maximum(delta, 0.0)
        pen[n] = delta
        head[n] = u[heads]
        sup_h[n] = np.where(sup >= 0, u[np.maximum(sup, 0)], 0.0)

    record(0, u, delta)
    cat = system.cat
    heads_a = np.array(heads, dtype=np.int64)
    gi, gv = _geometry(cat.mesh.x_m, system.elem_dofs, system.wire_nodes, system.wire_elems, heads_a,
                       system.n_wires, cpan.astype(np.int64), x)
    Mc, Cc, Kc = (sp.csr_matrix(m) for m in (M, C, K))
    cols = ell_pattern([Mc, Cc])
    t_loop = time.perf_counter()
    fail, why, iterations = _loop(
        (it.a0, it.a1, it.a2, it.a3, it.c4, it.c5, it.dt, it.gamma, it.alpha), *lu.rows_and_columns(),
        cols, ell_values(Mc, cols), ell_values(Cc, cols), (Kc.indptr, Kc.indices, Kc.data),
        np.ascontiguousarray(f, dtype=float), cat.dropper_m.astype(np.int64), cat.dropper_c.astype(np.int64),
        np.asarray(e0, dtype=float), float(kd), float(kc), np.ascontiguousarray(Zd), np.ascontiguousarray(DZ),
        gi, gv, np.ascontiguousarray(gap, dtype=float), u, v, a, r, slack, contact, heads_a,
        np.asarray(sup, dtype=np.int64), MAX_ACTIVE_SET_ITERATIONS, force, pen, head, sup_h)
    if fail >= 0:
        if why == 1:
            raise ConvergenceError(f"sparse solver: active set did not settle at t = {t[fail]:.4f} s")
        raise ConvergenceError(f"sparse solver: the run diverged at t = {t[fail]:.4f} s, x = {x[fail, 0]:.2f} m")
    loop_s = time.perf_counter() - t_loop
    return SimulationResult(
        speed_m_s=system.speed_m_s, t_s=t, position_m=x, head_displacement_m=head,
        support_height_m=sup_h, support_x_m=system.cat.mesh.x_m[system.cat.mesh.support_nodes][ks],
        active_set_iterations=iterations, solver="fast (renumbered band)", loop_time_s=loop_s,
        **per_wire(system, force, wire_heights(system, x, head, pen, gap)),
    )
