"""The renumbered-band solver: the fast solver's method for a catenary whose matrices are not
banded in the node-by-node numbering (a stitched catenary: a stitch wire's unknowns sit after the
nodes'), in plain SciPy.

The constant effective matrix ``A = a0 M + w1 (a1 C + K)`` (every dropper taut, no contact) is
factorised once: its unknowns renumbered node by node with each stitch wire's unknowns beside the
node they sit at, the matrix is banded again (half-bandwidth 11 at most), and factorised by banded
Cholesky (LAPACK); slack droppers and contact enter each step as the low-rank corrections
of :mod:`pantocli.solve.kernels` (the same small active-set system, solved exactly with the
dropper columns ``Z_d = A^-1 D^T`` computed once and one contact column ``z_p = A^-1 g_p`` per
pantograph and step). It agrees with the reference solver (``tests/validation/test_real_lines.py``)
and costs, per step, one banded solve of the right-hand side and one per pantograph's contact
column, in Python rather than compiled: measured on the Re330 line (15,355 unknowns) about 4 ms a
step, against about 0.15 ms for a banded line of that size in the compiled solver and 5 - 10 ms in
the reference solver.
"""

from __future__ import annotations

import time

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp

from pantocli.errors import ConvergenceError
from pantocli.model.system import System
from pantocli.solve.common import (
    MAX_ACTIVE_SET_ITERATIONS,
    Integrator,
    SimulationResult,
    contact_matrix,
    dropper_vectors,
    nonlinear_force,
    per_wire,
    static_state,
    time_grid,
    wire_heights,
)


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

    def solve(self, b: np.ndarray) -> np.ndarray:
        out = np.empty_like(b)
        out[self.perm] = sla.cho_solve_banded((self.cb, True), b[self.perm], check_finite=False)
        return out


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
    w1 = it.w1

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
    iterations = 0

    def record(n: int, u, delta) -> None:
        force[n] = kc * np.maximum(delta, 0.0)
        pen[n] = delta
        head[n] = u[heads]
        sup_h[n] = np.where(sup >= 0, u[np.maximum(sup, 0)], 0.0)

    record(0, u, delta)
    t_loop = time.perf_counter()
    Gd = np.zeros((len(u), nc))
    for n in range(1, n_t):
        b = (M @ (it.a0 * u + it.a2 * v + it.a3 * a) + w1 * (C @ (it.a1 * u + it.c4 * v + it.c5 * a))
             + w1 * f - it.alpha * r)
        geo = [system.contact_vector(c, float(x[n, cpan[c]])) for c in range(nc)]   # 5 indices and values each
        Gd[:] = 0.0
        for p, (idx, val) in enumerate(geo):
            np.add.at(Gd[:, p], idx, val)
        sol = lu.solve(np.column_stack([b, Gd]))                 # u0 = A^-1 b and z_p = A^-1 g_p
        u0, Zc = sol[:, 0], sol[:, 1:]
        GZ = np.stack([val @ Zd[idx] for idx, val in geo])       # (n_p, nd)
        GG = np.array([[val @ Zc[idx, q] for q in range(nc)] for idx, val in geo])
        du0 = e0 + D @ u0
        gu0 = np.array([val @ u0[idx] for idx, val in geo]) - gap[n]
        for _ in range(MAX_ACTIVE_SET_ITERATIONS):
            iterations += 1
            S, P = np.flatnonzero(slack), np.flatnonzero(contact)
            ns, npc = len(S), len(P)
            Asm = np.zeros((ns + npc, ns + npc))
            Asm[:ns, :ns] = np.eye(ns) - w1 * kd * DZ[np.ix_(S, S)]
            Asm[:ns, ns:] = w1 * kc * GZ[np.ix_(P, S)].T
            Asm[ns:, :ns] = -w1 * kd * GZ[np.ix_(P, S)]
            Asm[ns:, ns:] = np.eye(npc) + w1 * kc * GG[np.ix_(P, P)]
            rhs = np.concatenate([du0[S], gu0[P]])
            coef = np.linalg.solve(Asm, rhs) if len(rhs) else rhs
            u_new = u0 - Zc[:, P] @ (w1 * kc * coef[ns:])
            if ns:
                u_new = u_new + Zd[:, S] @ (w1 * kd * coef[:ns])
            e = e0 + D @ u_new
            delta = np.array([val @ u_new[idx] for idx, val in geo]) - gap[n]
            new_slack, new_contact = e < 0, delta > 0
            if np.array_equal(new_slack, slack) and np.array_equal(new_contact, contact):
                break
            slack, contact = new_slack, new_contact
        else:
            raise ConvergenceError(f"sparse solver: active set did not settle at t = {t[n]:.4f} s")
        if not np.all(np.isfinite(u_new)):
            raise ConvergenceError(f"sparse solver: the run diverged at t = {t[n]:.4f} s, x = {x[n, 0]:.2f} m")
        a_new = it.a0 * (u_new - u) - it.a2 * v - it.a3 * a
        v = v + it.dt * ((1 - it.gamma) * a + it.gamma * a_new)
        u, a = u_new, a_new
        if it.alpha:
            f_nl = D.T @ (-kd * np.minimum(e, 0.0)) + Gd @ (kc * np.maximum(delta, 0.0))
            r = C @ v + K @ u + f_nl - f
        record(n, u, delta)

    loop_s = time.perf_counter() - t_loop
    return SimulationResult(
        speed_m_s=system.speed_m_s, t_s=t, position_m=x, head_displacement_m=head,
        support_height_m=sup_h, support_x_m=system.cat.mesh.x_m[system.cat.mesh.support_nodes][ks],
        active_set_iterations=iterations, solver="fast (renumbered band)", loop_time_s=loop_s,
        **per_wire(system, force, wire_heights(system, x, head, pen, gap)),
    )
