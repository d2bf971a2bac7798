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
``M p + w1 C q`` over one ELL pattern, the contacts' geometry for every step computed up front,
each contact's column on its own rows): on the Re330 line (15,355 unknowns) 3.4 - 4.4x its simple
twin's time a step in the batched compiled loop (``benchmarks/bench_stitched.py``); the same loop
in Python took 10.5x.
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
    window_steps,
    wire_heights,
)
from pantocli.solve.kernels import TAIL, WINDOW_QUANTUM, _solve_small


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
        self.ab = ab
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

    def band_by_rows(self) -> np.ndarray:
        """The renumbered A's band by rows, ``Ab[i, k] = A[i, i - k]``, padded to :data:`W`."""
        n = self.ab.shape[1]
        Ab = np.zeros((n, W + 1))
        for k in range(self.bandwidth + 1):
            Ab[k:, k] = self.ab[k, :n - k]
        return Ab

    def solve(self, b: np.ndarray) -> np.ndarray:
        out = np.empty_like(b)
        out[self.perm] = sla.cho_solve_banded((self.cb, True), b[self.perm], check_finite=False)
        return out


W = 11      # the renumbered band's half-bandwidth at most (node_order): the sweeps' fixed width


@njit(cache=True)
def _local_solve(Lr, Lc, dinv, perm, b, y, out, first, last, lo, hi, ncat):
    """A contact's column ``A^-1 g`` (g nonzero on the renumbered catenary rows ``[first, last]``
    and the pantographs'), as :func:`_band_solve` but on its own rows: each sweep stops once W rows
    in a row past the load have fallen below :data:`~pantocli.solve.kernels.TAIL` of the column's
    peak (the columns decay by 40 orders of magnitude over some 20 m; the batched kernels'
    ``solve_local`` does the same), and the rows beyond are zero. Writes ``out`` on the catenary
    rows ``[zl, zh)`` and the pantographs' and returns (zl, zh)."""
    n = Lr.shape[0]
    first = max(first, lo)
    if first >= hi:                 # no wire under the head: the head's part alone
        first = hi
    zh = first
    peak = 0.0
    quiet = 0
    for i in range(first, hi):
        j = W + i
        t = 0.0
        for k in range(W, 1, -1):
            t += Lr[i, k] * y[j - k] if i - k >= first else 0.0
        yi = ((b[perm[i]] - t) - (Lr[i, 1] * y[j - 1] if i > first else 0.0)) * dinv[i]
        y[j] = yi
        zh = i + 1
        if i <= last:
            peak = max(peak, abs(yi))
        elif abs(yi) <= TAIL * peak:
            quiet += 1
            if quiet >= W:
                break
        else:
            quiet = 0
    for i in range(zh, min(zh + W, n)):
        y[W + i] = 0.0
    for i in range(ncat, n):
        j = W + i
        t = 0.0
        for k in range(W, 1, -1):
            t += Lr[i, k] * y[j - k] if i - k >= ncat else 0.0
        y[j] = ((b[perm[i]] - t) - (Lr[i, 1] * y[j - 1] if i > ncat else 0.0)) * dinv[i]
    for i in range(n - 1, ncat - 1, -1):
        j = W + i
        t = 0.0
        for k in range(W, 1, -1):
            t += Lc[i, k] * y[j + k]
        y[j] = ((y[j] - t) - Lc[i, 1] * y[j + 1]) * dinv[i]
        out[perm[i]] = y[j]
    zl = zh
    quiet = 0
    peak = 0.0
    for i in range(zh - 1, lo - 1, -1):
        j = W + i
        t = 0.0
        for k in range(W, 1, -1):
            t += Lc[i, k] * y[j + k] if i + k < zh else 0.0
        yi = (((y[j] if i >= first else 0.0) - t) - (Lc[i, 1] * y[j + 1] if i + 1 < zh else 0.0)) * dinv[i]
        y[j] = yi
        out[perm[i]] = yi
        zl = i
        if i < first:
            if abs(yi) <= TAIL * peak:
                quiet += 1
                if quiet >= W:
                    break
            else:
                quiet = 0
        else:
            peak = max(peak, abs(yi))           # the solution's own scale (not the forward sweep's)
    return zl, zh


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
    """A contact's gap row times ``x``. The row's unused slots (weight zero, index 0) are skipped,
    not multiplied: their index is row 0, which a moving window has left behind, so ``x`` there
    may hold anything (traced: the only entries of ``u0`` and ``un`` outside the rows solved that
    the loop reads)."""
    s = 0.0
    for k in range(5):
        w = gv[st, q, k]
        if w != 0.0:
            s += w * x[gi[st, q, k]]
    return s


PATCH_TOL = 4e-15       # a refactorised row equal to the whole line's within this (relative) ends a patch
PATCH_MAX = 4096        # rows refactorised at most


@njit(cache=True)
def _patch(Ab, Lr, Lc, dinv, Lr0, Lc0, dinv0, at, lo, hi):
    """Put back the whole line's factor in the rows patched last (``at``: first row and count),
    then refactorise the rows after ``lo`` for the block ``A[lo:hi, lo:hi]`` (renumbered; ``Ab[i,
    k] = A[i, i - k]``) until five rows in a row equal the whole line's to :data:`PATCH_TOL`: the
    Cholesky recursion forgets the block's edge within some 30 rows (as
    :func:`pantocli.solve.kernels.patch_factor` for the banded lines). Nothing for lo = 0: the
    leading block's factor is the whole line's."""
    a, m = at[0], at[1]
    for i in range(a, a + m):
        for k in range(W + 1):
            Lr[i, k] = Lr0[i, k]
        dinv[i] = dinv0[i]
    for i in range(max(a - W, 0), a + m):
        for k in range(W + 1):
            Lc[i, k] = Lc0[i, k]
    at[0] = lo
    at[1] = 0
    if lo == 0:
        return
    i = lo
    same = 0
    while i < hi and i - lo < PATCH_MAX and (same < 5 or i - lo < W):
        scale = 0.0
        for k in range(W, 0, -1):
            j = i - k
            if j < lo:
                Lr[i, k] = 0.0
                continue
            v = Ab[i, k]
            for mm in range(k + 1, W + 1):
                if i - mm < lo:
                    break
                v -= Lr[i, mm] * Lr[j, mm - k]
            Lr[i, k] = v * dinv[j]
            scale = max(scale, abs(Lr0[i, k]))
        d = Ab[i, 0]
        for k in range(1, W + 1):
            d -= Lr[i, k] * Lr[i, k]
        Lr[i, 0] = np.sqrt(d)
        dinv[i] = 1.0 / Lr[i, 0]
        for k in range(W + 1):
            if i - k >= 0:
                Lc[i - k, k] = Lr[i, k]
        ok = abs(Lr[i, 0] * dinv0[i] - 1.0) <= PATCH_TOL
        for k in range(1, W + 1):
            ok = ok and abs(Lr[i, k] - Lr0[i, k]) <= PATCH_TOL * scale
        same = same + 1 if ok else 0
        i += 1
    at[1] = i - lo


@njit(cache=True)
def _band_solve(Lr, Lc, dinv, perm, b, y, out, start, lo, hi, ncat):
    """``out = A^-1 b`` on the rows ``[lo, hi)`` and the pantographs' ``[ncat, n)`` (renumbered;
    the rest of ``out`` is left as it is), from the banded Cholesky factor ``L`` of the block (A
    renumbered by ``perm``), by rows (``Lr[i, k] = L[i, i - k]``, for the forward sweep) and by
    columns (``Lc[i, k] = L[i + k, i]``, for the backward sweep), both padded with zeros to
    :data:`W` columns, ``dinv = 1 / diag(L)``; the renumbered b is zero before row ``start``
    (the sweep starts there). ``y`` (n + 2 W) is work space; the W rows after ``hi`` are zeroed
    (the block ends there), and the block's first rows have no terms before lo (their factor is
    the block's: :func:`_patch`), so every row takes the same W terms. In each row the far terms
    are summed first and the nearest row's last: one multiply-add and one multiply on the chain of
    dependent rows. The pantographs' rows are a block of their own (A is block-diagonal)."""
    n = Lr.shape[0]
    start = max(start, lo)
    for i in range(lo, min(start, hi)):
        y[W + i] = 0.0
    for i in range(hi, min(hi + W, ncat)):
        y[W + i] = 0.0
    for seg in range(2):
        a, e = (start, hi) if seg == 0 else (ncat, n)
        for i in range(a, e):
            j = W + i
            t = 0.0
            for k in range(W, 1, -1):
                t += Lr[i, k] * y[j - k]
            y[j] = ((b[perm[i]] - t) - Lr[i, 1] * y[j - 1]) * dinv[i]
    for seg in range(2):
        a, e = (ncat, n) if seg == 0 else (lo, hi)
        for i in range(e - 1, a - 1, -1):
            j = W + i
            t = 0.0
            for k in range(W, 1, -1):
                t += Lc[i, k] * y[j + k]
            y[j] = ((y[j] - t) - Lc[i, 1] * y[j + 1]) * dinv[i]
        for i in range(a, e):
            out[perm[i]] = y[W + i]


@njit(cache=True)
def _loop(c, Lr, Lc, dinv, perm, iperm, Ab, win_lo, win_hi, ncat, cols, Mv, Cv, A, K, f, dm, dc, dlo, dhi, e0, kd,
          kc, Zd, DZ, gi, gv, gap, u, v, a, r, slack, contact, heads, sup, max_iter, force, pen, head, sup_h):
    """The time loop of :func:`simulate_sparse`, compiled (the equations of
    :mod:`pantocli.solve.kernels`, one lane): each step's right-hand side, its solve and each
    contact's column by the banded factor, the small active-set system
    (:func:`pantocli.solve.kernels._solve_small`, iterated until the set repeats), the Newmark /
    HHT update and the recorded channels.

    Each step solves the renumbered rows ``[win_lo[t], win_hi[t])`` and the pantographs' (the
    whole line, or a moving window): the rows outside stay where they are (behind: frozen as the
    window left them, their velocity and acceleration zero; ahead: at the static start), and the
    window's equations are the whole line's with them known, ``A_ww u_w = b_w - A_wo u_o``
    (``A`` in CSR, for the rows at the window's edges). The window's factor is the whole line's
    with the rows after its start refactorised (:func:`_patch`) when it moves; the droppers taking
    part are those whose column (renumbered rows ``[dlo, dhi)``) lies inside, the others held taut.
    ``K`` = (indptr, indices, data) of K in CSR (HHT's residual). Returns the step it failed at
    (-1: none), why (1: the active set did not settle; 2: the run diverged) and the active-set
    passes."""
    a0, a1, a2, a3, c4, c5, dt, gamma, alpha = c
    Ap, Ai, Ax = A
    Kp, Ki, Kx = K
    w1 = 1.0 - alpha
    n, nd = u.shape[0], dm.shape[0]
    n_t, nc = gi.shape[0], gi.shape[1]
    # zeros, not np.empty, for the rows outside those solved (never read: _g_dot skips the gap
    # rows' unused slots, which pointed at row 0 behind the window and read a NaN once in a while)
    pv, qv, b, u0, un = np.empty(n), np.empty(n), np.zeros(n), np.zeros(n), np.zeros(n)
    y = np.zeros(n + 2 * W)
    Zc = np.zeros((nc, n))
    zlo, zhi = np.zeros(nc, dtype=np.int64), np.zeros(nc, dtype=np.int64)     # each column's rows (renumbered)
    g1 = np.zeros(n)
    GZ = np.empty((nc, nd))
    GG = np.empty((nc, nc))
    du0 = np.empty(nd)
    gu0 = np.empty(nc)
    e = np.ones(nd)
    delta = np.empty(nc)
    As = np.empty((nd + nc, nd + nc))
    rhs = np.empty(nd + nc)
    S = np.empty(nd, dtype=np.int64)
    P = np.empty(nc, dtype=np.int64)
    Wd = np.empty(nd, dtype=np.int64)      # the droppers inside the rows solved
    Lr0, Lc0, dinv0 = Lr.copy(), Lc.copy(), dinv.copy()
    at = np.zeros(2, dtype=np.int64)
    rows = np.arange(n)                    # the rows solved (original numbering, ascending)
    nr = n
    cfc = np.empty(nc)
    cfd = np.empty(nd)
    lo, hi = 0, ncat            # the rows solved so far (the window's edges only move forward)
    fresh = True                # rows[] to be built at the first step
    iterations = 0
    for st in range(1, n_t):
        lo_new, hi_new = win_lo[st], win_hi[st]
        if lo_new != lo:
            for ii in range(lo, lo_new):            # rows falling behind: frozen where they are
                i = perm[ii]
                v[i] = 0.0
                a[i] = 0.0
            _patch(Ab, Lr, Lc, dinv, Lr0, Lc0, dinv0, at, lo_new, hi_new)
        if lo_new != lo or fresh:       # the rows solved, ascending (memory order), anew when the start moves
            fresh = False
            lo, hi = lo_new, hi_new
            nr = 0
            for seg in range(2):
                sa, se = (lo, hi) if seg == 0 else (ncat, n)
                for ii in range(sa, se):
                    rows[nr] = perm[ii]
                    nr += 1
            rows[:nr] = np.sort(rows[:nr])
        elif hi_new != hi:      # the front moved on (most steps): its new rows appended
            for ii in range(hi, hi_new):
                rows[nr] = perm[ii]
                nr += 1
            hi = hi_new
        for ir in range(nr):
            i = rows[ir]
            pv[i] = a0 * u[i] + a2 * v[i] + a3 * a[i]
            qv[i] = a1 * u[i] + c4 * v[i] + c5 * a[i]
        # rows next to the window's edges: their neighbours outside as p = a0 u, q = a1 u (at rest)
        for ii in range(max(lo - W, 0), lo):
            i = perm[ii]
            pv[i] = a0 * u[i]
            qv[i] = a1 * u[i]
        for ii in range(hi, min(hi + W, ncat)):
            i = perm[ii]
            pv[i] = a0 * u[i]
            qv[i] = a1 * u[i]
        for ir in range(nr):
            i = rows[ir]
            m = 0.0
            d = 0.0
            for k in range(cols.shape[1]):
                cc = cols[i, k]
                m += Mv[i, k] * pv[cc]
                d += Cv[i, k] * qv[cc]
            b[i] = (m + w1 * d) + w1 * f[i] - alpha * r[i]
        # the rows outside, known: - A_wo u_o on the window's edge rows
        for seg in range(2):
            sa, se = (lo, min(lo + W, hi)) if seg == 0 else (max(hi - W, lo), hi)
            if seg == 1 and sa < lo + W:
                sa = lo + W
            for ii in range(sa, se):
                i = perm[ii]
                s = 0.0
                for k in range(Ap[i], Ap[i + 1]):
                    jr = iperm[Ai[k]]
                    if jr < lo or (hi <= jr < ncat):
                        s += Ax[k] * u[Ai[k]]
                b[i] -= s
        _band_solve(Lr, Lc, dinv, perm, b, y, u0, 0, lo, hi, ncat)          # u0 = A^-1 b
        for q in range(nc):                             # z_q = A^-1 g_q, on its own rows
            for ii in range(zlo[q], zhi[q]):            # last step's rows back to zero
                Zc[q, perm[ii]] = 0.0
            first, last = n, -1
            for k in range(5):
                g1[gi[st, q, k]] += gv[st, q, k]
                ik = iperm[gi[st, q, k]]
                if gv[st, q, k] != 0.0 and ik < ncat:
                    first = min(first, ik)
                    last = max(last, ik)
            zlo[q], zhi[q] = _local_solve(Lr, Lc, dinv, perm, g1, y, Zc[q], first, last, lo, hi, ncat)
            for k in range(5):
                g1[gi[st, q, k]] = 0.0
        nw = 0
        for j in range(nd):
            if lo <= dlo[j] and dhi[j] <= hi:
                Wd[nw] = j
                nw += 1
            else:
                slack[j] = False
        for q in range(nc):
            for jw in range(nw):
                j = Wd[jw]
                s = 0.0
                for k in range(5):
                    ii = iperm[gi[st, q, k]] - dlo[j]
                    if 0 <= ii < dhi[j] - dlo[j]:
                        s += gv[st, q, k] * Zd[j, ii]
                GZ[q, j] = s
            for p in range(nc):
                GG[q, p] = _g_dot(gi, gv, st, q, Zc[p])
            gu0[q] = _g_dot(gi, gv, st, q, u0) - gap[st, q]
        for jw in range(nw):
            j = Wd[jw]
            du0[j] = e0[j] + u0[dm[j]] - u0[dc[j]]
        settled = False
        for _ in range(max_iter):
            iterations += 1
            ns = 0
            for jw in range(nw):
                if slack[Wd[jw]]:
                    S[ns] = Wd[jw]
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
            for jj in range(npc):
                cfc[jj] = w1 * kc * rhs[ns + jj]
            for jj in range(ns):
                cfd[jj] = w1 * kd * rhs[jj]
            for ir in range(nr):
                i = rows[ir]
                un[i] = u0[i]
            for jj in range(npc):
                q = P[jj]
                for ii in range(zlo[q], zhi[q]):
                    un[perm[ii]] -= cfc[jj] * Zc[q, perm[ii]]
                for ii in range(ncat, n):
                    un[perm[ii]] -= cfc[jj] * Zc[q, perm[ii]]
            for jj in range(ns):
                j = S[jj]
                for ii in range(dlo[j], dhi[j]):
                    un[perm[ii]] += cfd[jj] * Zd[j, ii - dlo[j]]
            same = True
            for jw in range(nw):
                j = Wd[jw]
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
        for ir in range(nr):
            i = rows[ir]
            if not np.isfinite(un[i]):
                return st, 2, iterations
        for ir in range(nr):
            i = rows[ir]
            an = a0 * (un[i] - u[i]) - a2 * v[i] - a3 * a[i]
            v[i] = v[i] + dt * ((1.0 - gamma) * a[i] + gamma * an)
            u[i] = un[i]
            a[i] = an
        if alpha != 0.0:          # r = C v + K u + f_nl - f on the rows solved
            for ir in range(nr):
                i = rows[ir]
                s = 0.0
                for k in range(cols.shape[1]):
                    s += Cv[i, k] * v[cols[i, k]]
                for k in range(Kp[i], Kp[i + 1]):
                    s += Kx[k] * u[Ki[k]]
                r[i] = s - f[i]
            for jw in range(nw):
                j = Wd[jw]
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


DROPPER_CHUNK = 16      # dropper columns solved at a time (a chunk holds some 5 dense n x 16 copies)


def _dropper_columns(lu: BandedFactor, D: sp.csr_matrix, ncat: int) \
        -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The dropper columns ``z_j = A^-1 d_j`` on their own rows only: each solved over the line
    (:data:`DROPPER_CHUNK` at a time) and kept on the renumbered rows ``[dlo[j], dhi[j])`` where
    it is above TAIL of its peak (some 20 m either side of the dropper), ``Z[j, i - dlo[j]]``;
    and ``DZ = D Z`` from the whole columns. Memory grows with the line's length, not its square
    (a dense unknowns x droppers block is 1 GB on 104 spans of the Re330)."""
    nd = D.shape[0]
    DT = sp.csc_matrix(D.T)
    DZ = np.empty((nd, nd))
    parts, dlo, dhi = [], np.empty(nd, dtype=np.int64), np.empty(nd, dtype=np.int64)
    for c0 in range(0, nd, DROPPER_CHUNK):
        c1 = min(c0 + DROPPER_CHUNK, nd)
        Z = lu.solve(np.ascontiguousarray(DT[:, c0:c1].toarray()))              # (n, chunk)
        DZ[:, c0:c1] = D @ Z
        Zr = Z[lu.perm[:ncat]]                       # renumbered catenary rows (the pantographs' are 0)
        big = np.abs(Zr) > TAIL * np.abs(Zr).max(axis=0)
        for k in range(c1 - c0):
            rows = np.flatnonzero(big[:, k])
            dlo[c0 + k], dhi[c0 + k] = rows[0], rows[-1] + 1
            parts.append(Zr[rows[0]:rows[-1] + 1, k].copy())        # not a view: the chunk is let go
    width = max(len(p) for p in parts) if parts else 1
    Zs = np.zeros((nd, width))
    for j, p in enumerate(parts):
        Zs[j, :len(p)] = p
    return Zs, dlo, dhi, DZ


def simulate_sparse(system: System) -> SimulationResult:
    """Integrate the system in time from its static start (see :mod:`pantocli.solve.common`)."""
    run = system.config.run
    it = Integrator.from_run(run.integrator, run.hht_alpha, run.time_step_s)
    M, C, K, f = system.block_matrices()
    A = (it.a0 * M + it.w1 * (it.a1 * C + K)).tocsr()
    lu = BandedFactor(A, node_order(system))
    D = dropper_vectors(system)
    kd, kc, e0 = system.cat.dropper_k_N_m, system.contact_stiffness_N_m, system.cat.dropper_e0_m
    Zd, dlo, dhi, DZ = _dropper_columns(lu, D, system.cat.n)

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
    Lr, Lc, dinv, perm, iperm = lu.rows_and_columns()
    ncat = cat.n
    # the rows each step solves (renumbered): the whole line, or run.moving_window's
    mw = run.moving_window
    if mw is None:
        win_lo, win_hi = np.zeros(n_t, dtype=np.int64), np.full(n_t, ncat, dtype=np.int64)
    else:
        key = cat.unknown_node_key()
        rx = cat.mesh.x_m[np.floor(key[perm[:ncat]]).astype(np.int64)]
        win_lo, win_hi = window_steps(rx, x.min(axis=1) - mw.behind_m, x.max(axis=1) + mw.ahead_m, WINDOW_QUANTUM)
    t_loop = time.perf_counter()
    fail, why, iterations = _loop(
        (it.a0, it.a1, it.a2, it.a3, it.c4, it.c5, it.dt, it.gamma, it.alpha), Lr, Lc, dinv, perm, iperm,
        lu.band_by_rows(), win_lo, win_hi, ncat,
        cols, ell_values(Mc, cols), ell_values(Cc, cols), (A.indptr, A.indices, A.data), (Kc.indptr, Kc.indices, Kc.data),
        np.ascontiguousarray(f, dtype=float), cat.dropper_m.astype(np.int64), cat.dropper_c.astype(np.int64),
        dlo, dhi, np.asarray(e0, dtype=float), float(kd), float(kc), np.ascontiguousarray(Zd), np.ascontiguousarray(DZ),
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
