"""The fast solver (default): B design points on one mesh advance in lockstep through one compiled
loop; a single run is the batch of one.

``simulate_batch(systems)`` takes systems that share the mesh, the time step and integrator, the
train (pantograph offsets, number of masses) and the run's positions; they may differ in anything
else, the speed included: each lane then has its own head positions and number of steps on the
shared time grid, and the batch ends as the slowest lane leaves the line (a lane whose run has
ended is carried along, no longer solved). Points that differ only in the pantograph, its static or aerodynamic
force, or the contact stiffness share the catenary's factorisation (one banded LDL^T); points that
change catenary values (tensions, masses, dropper or support stiffness, damping) carry their own
factors per lane. The stages and their equations are in :mod:`pantocli.solve.kernels`; the
reference solver (:mod:`pantocli.solve.reference`) solves the same equations with plain SciPy.

A lane whose active set does not settle, or whose numbers stop being finite, fails alone: its
entry in the result list is a :class:`~pantocli.errors.ConvergenceError`, the other lanes finish.
"""

from __future__ import annotations

import hashlib
import time
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
from numpy.typing import NDArray

from pantocli.errors import ConvergenceError
from pantocli.model.catenary import DOF_PER_NODE
from pantocli.model.system import ABSENT_M, System
from pantocli.solve import edges
from pantocli.solve import kernels as kn
from pantocli.solve.common import (
    MAX_ACTIVE_SET_ITERATIONS,
    Integrator,
    SimulationResult,
    contact_matrix,
    dropper_vectors,
    ell_pattern,
    ell_values,
    held_for,
    nonlinear_force,
    per_wire,
    static_state,
    time_grid,
    window_steps,
    wire_heights,
)
from pantocli.solve.lanes import lane_layout
from pantocli.solve.simd import LaneWidth
from pantocli.solve.sparse import simulate_sparse

BW = kn.BAND
_ONE = LaneWidth(1)


@dataclass(frozen=True)
class Factor:
    """The catenary's effective matrix factorised, and what every step reuses."""

    U: NDArray[np.float64]       # (n + 5, 6): U[i, k] = L[i, i - k], zero rows past the end
    dinv: NDArray[np.float64]    # (n,) 1 / diag(D)
    Zd: NDArray[np.float64]      # (nd, W) A^-1 d_j on its support only: Zd[j, i - lo[j]] for rows
                                 # lo[j] <= i < hi[j] (zero past hi[j] - lo[j]); cut below
                                 # kernels.TAIL of each column's peak, which holds it to some 20 m
    lo: NDArray[np.int64]        # (nd,) first row of each column's support
    hi: NDArray[np.int64]        # (nd,) one past its last row
    DZ: NDArray[np.float64]      # (nd, nd) d_i^T z_j


def _bandwidth(A: sp.spmatrix) -> int:
    c = sp.coo_matrix(A)
    return int(np.max(np.abs(c.row - c.col))) if c.nnz else 0


def factorise(system: System, it: Integrator) -> Factor:
    """LDL^T of ``A = a0 M + w1 (a1 C + K)`` of the catenary (banded Cholesky), and the dropper
    columns ``z_j = A^-1 d_j``."""
    cat = system.cat
    if max(_bandwidth(cat.M), _bandwidth(cat.K), _bandwidth(cat.C)) > BW:
        raise AssertionError("catenary matrices must have half-bandwidth 5")
    n = cat.n
    A = (it.a0 * cat.M + it.w1 * (it.a1 * cat.C + cat.K)).tocsr()
    ab = np.zeros((BW + 1, n))
    for k in range(BW + 1):
        ab[k, : n - k] = A.diagonal(-k)
    Lab = sla.cholesky_banded(ab, lower=True)            # Lab[k, j] = L[j + k, j]
    diag = Lab[0].copy()
    U = np.zeros((n + BW, BW + 1))
    for k in range(1, BW + 1):
        U[k:n, k] = Lab[k, : n - k] / diag[: n - k]
    nd = len(cat.dropper_m)
    # the dropper columns a chunk of neighbouring droppers at a time, each chunk solved on its own
    # rows only and each column kept on its support: time, memory and the kept columns grow with
    # the line's length, not with its square (a dense (n, nd) block was 350 MB at 104 spans, and
    # solving every chunk over the whole line 3.1 s of its factorisation)
    lo = np.zeros(nd, dtype=np.int64)
    hi = np.zeros(nd, dtype=np.int64)
    DZ = np.zeros((nd, nd))
    parts: list[NDArray[np.float64]] = [np.zeros(0)] * nd
    dm, dc = np.asarray(cat.dropper_m), np.asarray(cat.dropper_c)
    order = np.argsort(np.minimum(dm, dc), kind="stable")
    for c0 in range(0, nd, _CHUNK):
        idx = order[c0:c0 + _CHUNK]
        a, b, Z = _local_columns(Lab, dm[idx], dc[idx])
        big = np.abs(Z) > kn.TAIL * np.max(np.abs(Z), axis=0, keepdims=True)
        Z = np.where(big, Z, 0.0)
        near = ((dm >= a) & (dm < b)) & ((dc >= a) & (dc < b))
        DZ[np.ix_(near, idx)] = Z[dm[near] - a, :] - Z[dc[near] - a, :]
        lo[idx] = a + np.argmax(big, axis=0)
        hi[idx] = b - np.argmax(big[::-1, :], axis=0)
        for k, j in enumerate(idx):
            parts[j] = Z[lo[j] - a:hi[j] - a, k].copy()
    Zd = np.zeros((nd, max([len(z) for z in parts], default=1)))
    for j, z in enumerate(parts):
        Zd[j, :len(z)] = z
    return Factor(U=U, dinv=1.0 / diag**2, Zd=Zd, lo=lo, hi=hi, DZ=DZ)


def _local_columns(Lab: NDArray[np.float64], dm: NDArray[np.int64], dc: NDArray[np.int64]) \
        -> tuple[int, int, NDArray[np.float64]]:
    """Columns ``A^-1 (e_dm - e_dc)`` of some neighbouring droppers on rows ``[a, b)`` around them,
    from the whole line's Cholesky factor (``Lab``, banded lower): the forward solve is exact from
    the first row with a load (the rows before it are zero), and the rows past b are left out of the
    backward solve once the columns there are below :data:`~pantocli.solve.kernels.TAIL` x 1e-6 of
    their peaks (the columns decay by some 40 orders of magnitude over 20 m); the margin around
    the droppers doubles until they are (or the rows are the whole line)."""
    n = Lab.shape[1]
    r0, r1 = int(min(dm.min(), dc.min())), int(max(dm.max(), dc.max())) + 1
    cols = np.arange(len(dm))
    margin = _MARGIN_ROWS
    while True:
        a, b = max(0, r0 - margin), min(n, r1 + margin)
        rhs = np.zeros((b - a, len(dm)))
        rhs[dm - a, cols] = 1.0
        rhs[dc - a, cols] = -1.0
        Z = sla.cho_solve_banded((Lab[:, a:b], True), rhs)
        peak = np.max(np.abs(Z), axis=0)
        edge = np.zeros_like(peak)
        if a > 0:
            edge = np.maximum(edge, np.max(np.abs(Z[:BW + 1]), axis=0))
        if b < n:
            edge = np.maximum(edge, np.max(np.abs(Z[-(BW + 1):]), axis=0))
        if (a == 0 and b == n) or np.all(edge <= 1e-6 * kn.TAIL * peak):
            return a, b, Z
        margin *= 2


_MARGIN_ROWS = 1024     # rows either side of a chunk of droppers solved at first (64 m at 0.25 m elements)
_CHUNK = 64     # dropper columns solved at a time


def _common_window(fl: list[Factor]) -> tuple[NDArray[np.float64], NDArray[np.int64], NDArray[np.int64]]:
    """The lanes' dropper columns on one window per dropper (the union of their supports):
    (B, nd, W) values, and the window's rows [lo, hi)."""
    lo = np.min([f.lo for f in fl], axis=0)
    hi = np.max([f.hi for f in fl], axis=0)
    W = max(int(np.max(hi - lo)) if len(lo) else 1, 1)
    out = np.zeros((len(fl), len(lo), W))
    for b, f in enumerate(fl):
        for j in range(len(lo)):
            a = f.lo[j] - lo[j]
            out[b, j, a:a + f.hi[j] - f.lo[j]] = f.Zd[j, :f.hi[j] - f.lo[j]]
    return out, lo, hi


_KEYS: dict = {}    # catenary_key's hashes, by line (held_for) and integrator


def catenary_key(system: System, it: Integrator) -> str:
    """Hash of everything the catenary's factorisation depends on (values, not names): its
    matrices, the dropper stiffness and the integrator. The loads and dropper extensions are not in
    it: lines that differ only in their built geometry (dropper-length errors, irregularities)
    share one factorisation and carry their own loads per lane. (The built models themselves are
    kept by their inputs: :func:`pantocli.simulation.catenary_build_key`.)"""
    cat = system.cat
    keys = held_for(_KEYS, cat)     # every lane on a line asks: hashed once a line (some 1.4 ms)
    k = (it.a0, it.a1, it.w1)
    if k not in keys:
        h = hashlib.sha256()
        for a in (cat.M.data, cat.M.indices, cat.C.data, cat.K.data, cat.K.indices,
                  np.array([cat.dropper_k_N_m, it.a0, it.a1, it.w1])):
            h.update(np.ascontiguousarray(a).tobytes())
        keys[k] = h.hexdigest()
    return keys[k]


def _lanes(arrays: list[NDArray[np.float64]], G: int, L: int) -> NDArray[np.float64]:
    """Stack per-lane arrays of shape S into (G, *S, L), padding with the first lane."""
    B = G * L
    a = list(arrays) + [arrays[0]] * (B - len(arrays))
    st = np.stack(a, axis=-1)                           # (*S, B)
    st = st.reshape((*st.shape[:-1], G, L))
    return np.ascontiguousarray(np.moveaxis(st, -2, 0))  # (G, *S, L)


def _sorted_rows(rows: NDArray[np.int64]) -> bool:
    """Whether the droppers' first rows are sorted (every line built here numbers them along
    the line, section after section): each step then finds the droppers in its rows by
    bisection (:func:`pantocli.solve.kernels.active_sets`), otherwise it looks at all of them."""
    return bool(np.all(np.diff(rows) >= 0))


def _same(lanes: list[System], name: str) -> bool:
    """Whether every lane's catenary has the same matrix or vector ``name`` (M, C or f)."""
    a0 = getattr(lanes[0].cat, name)
    if sp.issparse(a0):
        return all((getattr(s.cat, name) != a0).nnz == 0 for s in lanes[1:])
    return all(np.array_equal(getattr(s.cat, name), a0) for s in lanes[1:])


# the mass form's C, c_M M + c_A A + R, against the assembled C: to this much of C's largest entry
# (the form's own round-off is some 1e-16 of c_A A's, 300 times C's on the seed line)
MASS_FORM_TOL = 1e-10


def mass_form(lanes: list[System], it: Integrator, G: int, L: int) \
        -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.int64], NDArray[np.int64], NDArray[np.float64]] | None:
    """The right-hand side in mass form (:mod:`pantocli.solve.kernels`, "The right-hand side in
    mass form"): every lane's ``w1 c_M`` and ``w1 c_A`` (B,), and the entries of ``w1 R`` on the
    droppers' rows (rows, columns sorted by row; values (nr, B)). Checked, catenary by catenary,
    against the assembled matrices: None where C is not that combination (then the old form)."""
    B = G * L
    w1, a0, a1 = it.w1, it.a0, it.a1
    cMw, cAw, rho = np.zeros(B), np.zeros(B), np.zeros(B)
    dm, dc = lanes[0].cat.dropper_m.astype(np.int64), lanes[0].cat.dropper_c.astype(np.int64)
    # each dropper's entries of Kd / kd (rows, columns): [1, -1; -1, 1] on its messenger and contact unknowns
    rows = np.stack([dm, dm, dc, dc], axis=1).ravel()
    cols = np.stack([dm, dc, dm, dc], axis=1).ravel()
    unit = np.tile([1.0, -1.0, -1.0, 1.0], len(dm))
    checked: set[int] = set()
    for b in range(B):
        s = lanes[min(b, len(lanes) - 1)]
        al, be = s.config.run.rayleigh_mass_1_s, s.config.run.rayleigh_stiffness_s
        gam, kap = a0 + w1 * a1 * al, w1 * (1.0 + a1 * be)
        c_M, c_A = al - be * gam / kap, be / kap
        cMw[b], cAw[b], rho[b] = w1 * c_M, w1 * c_A, w1 * w1 * be * s.cat.dropper_k_N_m / kap
        key = id(s.cat)
        if key in checked:
            continue
        checked.add(key)
        cat = s.cat
        A = it.a0 * cat.M + it.w1 * (it.a1 * cat.C + cat.K)
        Kd = cat.dropper_k_N_m * sp.coo_matrix((unit, (rows, cols)), shape=(cat.n, cat.n))
        rest = cat.C - c_M * cat.M - c_A * A + (w1 * be / kap) * Kd
        scale = abs(cat.C).max()
        if abs(rest).max() > MASS_FORM_TOL * scale:
            return None
    order = np.argsort(rows, kind="stable")      # w1 R = -(w1^2 beta_R / kappa) Kd
    return (cMw, cAw, rows[order], cols[order], np.ascontiguousarray(-unit[order, None] * rho[None, :]))


# M's columns on a row of a line built node by node, as offsets from the row: even rows, odd rows
# (kernels, "Rows of a line built node by node")
REGULAR_COLUMNS = (np.array([-4, -3, 0, 4, 5]), np.array([-5, -4, 0, 3, 4]))


def regular_rows(U: NDArray[np.float64], cols: NDArray[np.int64], win: kn.Window, windowed: bool, mform: bool) \
        -> NDArray[np.int64]:
    """``Catenary.par`` (kernels, "Rows of a line built node by node"), from the arrays themselves:
    whether every even row's fifth factor entry is zero (the factor, shared or every lane's; with a
    moving window also the band of A its rows are refactorised from, and its cuts' changes), and
    the runs of rows whose ELL columns are the regular pattern (with the mass form, K = 5)."""
    n = cols.shape[0]
    fifth = U[0:n:2, 5] if U.ndim == 2 else U[:, 0:n:2, 4, :]
    z5 = bool(np.all(fifth == 0.0))
    if z5 and windowed:
        Ab = win.Ab
        z5 = bool(np.all((Ab[0:n:2, 5] if Ab.ndim == 2 else Ab[:, 0:n:2, 5, :]) == 0.0))
        if z5 and win.absorb:
            z5 = not np.any((win.band == 5) & (win.row % 2 == 0) & np.any(win.dA != 0.0, axis=1))
    runs: list[int] = []
    if mform and cols.shape[1] == 5:
        r = np.arange(n)
        want = r[:, None] + np.where((r % 2 == 0)[:, None], REGULAR_COLUMNS[0], REGULAR_COLUMNS[1])
        ok = np.all(cols == want, axis=1).astype(np.int8)
        edges_ = np.flatnonzero(np.diff(np.concatenate([[0], ok, [0]])))
        runs = [int(v) for v in edges_]          # starts and ends in turn
    return np.array([int(z5), len(runs) // 2, *runs], dtype=np.int64)


def _check_compatible(systems: list[System]) -> None:
    s0 = systems[0]
    r0 = s0.config.run
    for i, s in enumerate(systems[1:], start=1):
        r = s.config.run
        same = (r.time_step_s == r0.time_step_s
                and r.integrator == r0.integrator and (r.integrator != "hht" or r.hht_alpha == r0.hht_alpha)
                and r.start_position_m == r0.start_position_m and r.end_position_m == r0.end_position_m
                and np.array_equal(s.offsets_m, s0.offsets_m) and s.n_p == s0.n_p
                and s.cat.n == s0.cat.n and np.array_equal(s.cat.mesh.x_m, s0.cat.mesh.x_m)
                and np.array_equal(s.elem_dofs, s0.elem_dofs) and np.array_equal(s.wire_nodes, s0.wire_nodes)
                and np.array_equal(s.cat.dropper_m, s0.cat.dropper_m)
                and s.config.catenary.length_m == s0.config.catenary.length_m
                and np.array_equal(s.recorded_supports, s0.recorded_supports)
                and r.moving_window == r0.moving_window
                and (r.moving_window is None or s.speed_m_s == s0.speed_m_s))
        if not same:
            raise ValueError(f"simulate_batch: lane {i} is not on lane 0's mesh, time step, integrator, train, "
                             "run positions, recorded supports and moving window (and, with a window, speed); "
                             "run it in another batch")


def _static_force(lanes: list[System], u_lanes: list[NDArray[np.float64]], n: int) \
        -> tuple[NDArray[np.int64], NDArray[np.float64]]:
    """The static start's nonlinear force on the catenary, ``f_nl(u_s)`` (the heads' contact at
    their start positions, any dropper slack at the start): the load of the deviation form. Its
    rows (k,) over all lanes, sorted, and each lane's values (k, B)."""
    forces: dict[int, NDArray[np.float64]] = {}
    for s, u in zip(lanes, u_lanes, strict=True):
        if id(u) not in forces:
            x0 = s.positions_m(0.0)
            f_nl, _, _ = nonlinear_force(s, dropper_vectors(s), contact_matrix(s, x0), u, s.contact_gap_m(x0))
            forces[id(u)] = f_nl[:n]
    per_lane = [forces[id(u)] for u in u_lanes]
    rows = np.flatnonzero(np.any(np.stack(per_lane) != 0.0, axis=0)).astype(np.int64)
    return rows, np.ascontiguousarray(np.stack([f[rows] for f in per_lane], axis=-1))


def row_positions_m(system: System) -> NDArray[np.float64]:
    """The position along the line of each catenary unknown's node (n,) [m]: nondecreasing on a
    banded catenary (the unknowns run node by node)."""
    cat = system.cat
    g = np.flatnonzero(cat.gmap >= 0)
    x = np.zeros(cat.n)
    x[cat.gmap[g]] = cat.mesh.x_m[g // DOF_PER_NODE]
    return x


def _window(lanes: list[System], cat: kn.Catenary, x: NDArray[np.float64], ends: NDArray[np.int64],
            U: NDArray[np.float64], dinv: NDArray[np.float64], it: Integrator, G: int, L: int) \
        -> tuple[kn.Window, kn.Catenary]:
    """The rows each step solves: the whole line, or ``run.moving_window``'s rows from
    ``behind_m`` behind the last head to ``ahead_m`` ahead of the first (the lanes of a windowed
    batch run at one speed: one window is each lane's own; the window's
    start moving in steps of :data:`~pantocli.solve.kernels.WINDOW_QUANTUM` rows); with the band
    of A and the whole line's factor for the patches at its start. With absorbing edges
    (:mod:`pantocli.solve.edges`) the cuts at the window's ends, and the catenary with M's and C's
    values its own (the cuts change them in place; per lane where the lanes' cuts differ)."""
    n_t = x.shape[0]
    s0 = lanes[0]
    n = s0.cat.n
    mw = s0.config.run.moving_window
    none = np.zeros(1, dtype=np.int64)
    if mw is None:
        return kn.Window(lo=np.zeros(n_t, dtype=np.int64), hi=np.full(n_t, n, dtype=np.int64), Ab=U, Kb=U, Uf=U,
                         dinvf=dinv, at=np.zeros(2, dtype=np.int64), cpl=np.zeros((G, BW, L)), absorb=False,
                         klo=none, khi=none, ptr=none, first=none, row=none, ell=none, col=none, band=none,
                         dM=np.zeros((1, 1)), dC=np.zeros((1, 1)), dA=np.zeros((1, 1)), cols0=cat.cols,
                         Mv0=cat.Mv, Cv0=cat.Cv,
                         Ab0=U, cur=np.zeros(2, dtype=np.int64)), cat
    alive = np.arange(n_t)[:, None] < ends[None, :]                     # (n_t, B)
    xa = np.where(alive[:, None, :], x, np.inf).min(axis=(1, 2))        # the last head of every lane
    xb = np.where(alive[:, None, :], x, -np.inf).max(axis=(1, 2))       # the first
    lo, hi = window_steps(row_positions_m(s0), xa - mw.behind_m, xb + mw.ahead_m, kn.WINDOW_QUANTUM)
    absorb = mw.edges == "absorbing"
    if absorb:
        lo, hi = edges.snap(lo, hi, edges.node_rows(s0), kn.WINDOW_QUANTUM)

    def band(A: sp.spmatrix) -> NDArray[np.float64]:
        ab = np.zeros((n, BW + 1))
        for k in range(BW + 1):
            ab[k:, k] = A.diagonal(-k)
        return ab

    def bands(s: System) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        return band(it.a0 * s.cat.M + it.w1 * (it.a1 * s.cat.C + s.cat.K)), band(s.cat.K)

    if U.ndim == 2:
        Ab, Kb = bands(s0)
    else:
        per = [bands(s) for s in lanes]
        Ab, Kb = _lanes([a for a, _ in per], G, L), _lanes([k for _, k in per], G, L)
    cut_args: dict[str, object] = dict(absorb=False, klo=none, khi=none, ptr=none, first=none, row=none, ell=none,
                                      col=none, band=none, dM=np.zeros((1, 1)), dC=np.zeros((1, 1)),
                                      dA=np.zeros((1, 1)), cols0=cat.cols, Mv0=cat.Mv, Cv0=cat.Cv, Ab0=Ab)
    if absorb:
        rear = np.unique(lo[lo > 0])
        front = np.unique(hi[hi < n])
        cu = edges.cuts(lanes, it, cat.cols, rear, front)
        klo = np.where(lo > 0, np.searchsorted(rear, lo), -1).astype(np.int64)
        khi = np.where(hi < n, len(rear) + np.searchsorted(front, hi), -1).astype(np.int64)

        def own(values: NDArray[np.float64], deltas: NDArray[np.float64]) -> NDArray[np.float64]:
            """The values to change in place: per lane where the lanes' cuts differ."""
            if values.ndim == 2 and not np.all(deltas == deltas[:, :1]):
                return _lanes([values] * len(lanes), G, L)
            return values.copy()

        Mv, Cv = own(cat.Mv, cu.dM), own(cat.Cv, cu.dC)
        cat = cat._replace(cols=cat.cols.copy(), Mv=Mv, Cv=Cv)
        Kb = np.zeros((n, BW + 1))          # the rows outside load nothing: cut off
        cut_args = dict(absorb=True, klo=klo, khi=khi, ptr=cu.ptr, first=cu.first, row=cu.row, ell=cu.ell,
                        col=cu.col, band=cu.band, dM=cu.dM, dC=cu.dC, dA=cu.dA, cols0=cat.cols.copy(),
                        Mv0=Mv.copy(), Cv0=Cv.copy(), Ab0=Ab.copy())
    return kn.Window(lo=np.ascontiguousarray(lo), hi=np.ascontiguousarray(hi), Ab=Ab, Kb=Kb, Uf=U, dinvf=dinv,
                     at=np.zeros(2, dtype=np.int64), cpl=np.zeros((G, BW, L)), cur=-np.ones(2, dtype=np.int64),
                     **cut_args), cat


def simulate_batch(systems: list[System], factors: dict[str, Factor] | None = None) \
        -> list[SimulationResult | ConvergenceError]:
    """Integrate every system from its static start; one result (or error) per system, in order.

    ``factors`` (optional) caches factorisations by :func:`catenary_key` across calls: a worker
    that runs many batches on the same catenary factorises it once.
    """
    if not systems:
        return []
    if not all(s.cat.banded for s in systems):      # a stitched catenary: the sparse-LU form, lane by lane
        out_s: list[SimulationResult | ConvergenceError] = []
        for s in systems:
            try:
                out_s.append(simulate_sparse(s))
            except ConvergenceError as exc:
                out_s.append(exc)
        return out_s
    _check_compatible(systems)
    run = systems[0].config.run
    it = Integrator.from_run(run.integrator, run.hht_alpha, run.time_step_s)
    hht = it.alpha != 0.0
    n_lanes = len(systems)
    G, L = lane_layout(n_lanes)
    B = G * L
    # static start of every lane; a lane without one fails alone (its place is kept by lane 0's
    # system, or by the first lane that has a static start)
    u_static: list[NDArray[np.float64] | None] = []
    start_errors: dict[int, str] = {}
    for b, s in enumerate(systems):
        try:
            u_static.append(static_state(s))
        except ConvergenceError as exc:
            u_static.append(None)
            start_errors[b] = str(exc)
    good = [b for b, u in enumerate(u_static) if u is not None]
    if not good:
        return [ConvergenceError(start_errors[b]) for b in range(n_lanes)]
    stand_in = good[0]
    lanes = [s if u_static[b] is not None else systems[stand_in] for b, s in enumerate(systems)]
    lanes += [systems[stand_in]] * (B - n_lanes)
    u_lanes = [u if u is not None else u_static[stand_in] for u in u_static]
    u_lanes += [u_static[stand_in]] * (B - n_lanes)
    s0 = lanes[0]
    cat0 = s0.cat
    n, nd = cat0.n, len(cat0.dropper_m)
    n_pan, n_p = s0.n_pantographs, s0.n_p
    nct = s0.n_contacts
    cpan = s0.contact_pantograph

    # catenary: factorise each distinct one once
    factors = {} if factors is None else factors
    keys = [catenary_key(s, it) for s in lanes]
    for k, s in zip(keys, lanes, strict=True):
        if k not in factors:
            factors[k] = factorise(s, it)
    shared = len(set(keys)) == 1
    uniq = {k: s for k, s in zip(keys, lanes, strict=True)}
    cols = ell_pattern([m for s in uniq.values() for m in (s.cat.M, s.cat.C)])
    if shared:
        f0 = factors[keys[0]]
        U, dinv, Zd, dlo, dhi = f0.U, f0.dinv, f0.Zd, f0.lo, f0.hi
        Mv, Cv = ell_values(cat0.M, cols), ell_values(cat0.C, cols)
        DZ = f0.DZ
    else:
        fl = [factors[k] for k in keys]
        U = _lanes([f.U[:, 1:] for f in fl], G, L)     # (G, n + 5, 5, L): no unit diagonal (kernels.at_u)
        dinv = _lanes([f.dinv for f in fl], G, L)
        zw, dlo, dhi = _common_window(fl)
        Zd = np.ascontiguousarray(np.moveaxis(_lanes(list(zw), G, L), 0, 1))   # (nd, G, W, L)
        # what the lanes' catenaries have in common is read once for all of them (a variant of
        # the tension keeps the mass matrix; one of the dropper stiffness keeps M and C)
        Mv = ell_values(cat0.M, cols) if _same(lanes, "M") else _lanes([ell_values(s.cat.M, cols) for s in lanes], G, L)
        Cv = ell_values(cat0.C, cols) if _same(lanes, "C") else _lanes([ell_values(s.cat.C, cols) for s in lanes], G, L)
        DZ = np.ascontiguousarray(np.stack([f.DZ for f in fl], axis=-1))
    ks = systems[0].recorded_supports      # the same for every lane (_check_compatible)
    # the state is the deviation from each lane's static start (kernels: "The state in deviation
    # form"): its nonlinear force is the load, its dropper extensions the droppers' start
    frow, fval = _static_force(lanes, u_lanes, n)
    dm, dc = cat0.dropper_m.astype(np.int64), cat0.dropper_c.astype(np.int64)
    # a per-lane factor is patched at a moving window's start: the lanes get their own copy
    U_work, dinv_work = (U.copy(), dinv.copy()) if run.moving_window is not None else (U, dinv)
    # the right-hand side in mass form on the whole line (a window's cuts keep the old form)
    mf = mass_form(lanes, it, G, L) if run.moving_window is None else None
    mform = mf is not None
    if mf is None:
        mf = (np.zeros(B), np.zeros(B), np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64), np.zeros((0, B)))
    cat = kn.Catenary(
        mform=mform, cMw=mf[0], cAw=mf[1], rrow=mf[2], rcol=mf[3], rval=mf[4], par=np.zeros(2, dtype=np.int64),
        U=U_work, dinv=dinv_work, cols=cols, Mv=Mv, Cv=Cv, frow=frow, fval=fval, Zd=Zd, dlo=dlo, dhi=dhi, DZ=DZ,
        e0=np.ascontiguousarray(np.stack([s.cat.dropper_e0_m + u[dm] - u[dc] for s, u in zip(lanes, u_lanes, strict=True)],
                                         axis=-1)),
        kd=np.array([s.cat.dropper_k_N_m for s in lanes], dtype=float),
        dm=dm, dc=dc, sup=cat0.support_c[ks].astype(np.int64),
        us=_lanes([u[:n] for u in u_lanes], G, L),
    )

    # pantographs, per lane
    Ap = [it.a0 * s.pan.M + it.w1 * (it.a1 * s.pan.C + s.pan.K) for s in lanes]
    pan = kn.Pantographs(
        Mp=np.ascontiguousarray(np.stack([s.pan.M for s in lanes], axis=-1)),
        Cp=np.ascontiguousarray(np.stack([s.pan.C for s in lanes], axis=-1)),
        Ainv=np.ascontiguousarray(np.stack([np.linalg.inv(a) for a in Ap], axis=-1)),
        fp=np.ascontiguousarray(np.stack([s.pan.f for s in lanes], axis=-1)),
        kc=np.array([s.contact_stiffness_N_m for s in lanes], dtype=float),
    )

    # every lane its own speed: its own positions and number of steps on the shared time grid (a
    # faster lane leaves the line earlier); the batch runs until the slowest lane is done
    grids = [time_grid(s) for s in lanes]
    ends = np.array([len(g) for g in grids], dtype=np.int64)
    n_t = int(ends.max())
    t = grids[int(np.argmax(ends))]
    x = np.ascontiguousarray(np.stack([s.positions_m(t) for s in lanes], axis=-1))        # (n_t, n_pan, B)
    gap = np.full((n_t, nct, B), ABSENT_M)                                                # (n_t, n_c, B)
    for b, s in enumerate(lanes):
        gap[:ends[b], :, b] = s.contact_gap_m(x[:ends[b], :, b])
    one_position = all(s.speed_m_s == s0.speed_m_s for s in lanes)
    geo = kn.Geometry(xn=cat0.mesh.x_m, elem_dofs=s0.elem_dofs.astype(np.int64), wn=s0.wire_nodes.astype(np.int64),
                      we=s0.wire_elems.astype(np.int64), cp=cpan.astype(np.int64),
                      cw=s0.contact_wire.astype(np.int64), x=x, r=gap)

    # the initial state: the static start (the catenary's deviation from it zero), v = a = 0, r = 0
    upan = np.stack([u[n:].reshape(n_pan, n_p) for u in u_lanes], axis=-1)     # (n_pan, n_p, B)
    big = (G, n, L) if hht else (1, 1, 1)
    small = (n_pan, n_p, B) if hht else (1, 1, 1)
    st = kn.State(
        y=np.zeros((G, n, L)), p=np.zeros((G, n, L)), q=np.zeros((G, n, L)), s=np.zeros(big), acc=np.zeros(big),
        res=np.zeros(big), pp=np.ascontiguousarray(it.a0 * upan), pq=np.ascontiguousarray(it.a1 * upan),
        ps=np.zeros(small), pacc=np.zeros(small), pres=np.zeros(small), u0p=np.zeros((n_pan, n_p, B)),
    )
    slack = np.zeros((nd, B), dtype=bool)
    contact = np.zeros((nct, B), dtype=bool)
    force = np.zeros((n_t, nct, B))
    pen = np.zeros((n_t, nct, B))
    head = np.zeros((n_t, n_pan, B))
    sup = cat.sup
    sup_h = np.zeros((n_t, len(sup), B))
    for b, (s, u) in enumerate(zip(lanes, u_lanes, strict=True)):
        slack[:, b] = s.cat.dropper_e0_m + u[s.cat.dropper_m] - u[s.cat.dropper_c] < 0.0
        for ci in range(nct):
            idx, val = s.contact_vector(ci, float(x[0, cpan[ci], b]))
            delta = float(val @ u[idx]) - gap[0, ci, b]
            contact[ci, b] = delta > 0.0
            force[0, ci, b] = s.contact_stiffness_N_m * max(delta, 0.0)
            pen[0, ci, b] = delta
        for p in range(n_pan):
            head[0, p, b] = u[s.head_index(p)]
        sup_h[0, :, b] = np.where(sup >= 0, u[np.maximum(sup, 0)], 0.0)
    zc = np.zeros((nct, n)) if shared and one_position else np.zeros((nct, G, n, L))
    cor = kn.Work(zc=zc, zlo=np.zeros(nct, dtype=np.int64), zhi=np.zeros(nct, dtype=np.int64),
                  gidx=np.zeros((nct, 4, B), dtype=np.int64), gval=np.zeros((nct, 4, B)), slack=slack,
                  contact=contact, cs=np.zeros((nd, B)), csl=np.zeros((nd, B)), sl=np.zeros(nd, dtype=np.int64),
                  cpc=np.zeros((nct, B)), hpc=np.zeros((n_pan, B)),
                  zlb=np.zeros((nct, B), dtype=np.int64), zhb=np.zeros((nct, B), dtype=np.int64),
                  dwin=np.array([int(_sorted_rows(cat.dlo)), 0, nd], dtype=np.int64))
    fail = -np.ones(B, dtype=np.int64)
    fail[list(start_errors)] = 0
    rec = kn.Records(force=force, pen=pen, head=head, sup=sup_h, iters=np.zeros(B, dtype=np.int64), fail=fail,
                     end=ends)
    c = (it.a0, it.a1, it.a2, it.a3, it.c4, it.c5, it.dt, it.gamma, it.alpha)

    win, cat = _window(lanes, cat, x, ends, U, dinv, it, G, L)
    cat = cat._replace(par=regular_rows(cat.U, cat.cols, win, run.moving_window is not None, mform))
    prof = np.zeros(len(kn.STAGES), dtype=np.int64)
    t_loop = time.perf_counter()
    kn.time_loop(LaneWidth(L), _ONE, hht, c, cat, pan, geo, st, cor, rec, MAX_ACTIVE_SET_ITERATIONS, prof, win)
    t_loop = time.perf_counter() - t_loop
    # the supports' channels back from deviations to heights (row 0 is the static start itself)
    for b, u in enumerate(u_lanes):
        sup_h[1:, :, b] += np.where(sup >= 0, u[np.maximum(sup, 0)], 0.0)
    # the loop's time split by stage (cycle counts; a share of the loop's wall time, per lane)
    stages = tuple(float(v) for v in t_loop / n_lanes * prof / max(int(prof.sum()), 1))

    out: list[SimulationResult | ConvergenceError] = []
    support_x = cat0.mesh.x_m[cat0.mesh.support_nodes][ks]
    for b, s in enumerate(systems):
        if b in start_errors:
            out.append(ConvergenceError(start_errors[b]))
            continue
        if rec.fail[b] >= 0:
            k = int(rec.fail[b])
            out.append(ConvergenceError(f"fast solver: the active set did not settle (or the run diverged) at "
                                        f"t = {t[k]:.4f} s, x = {x[k, 0, b]:.2f} m"))
            continue
        m = int(ends[b])
        hb = np.ascontiguousarray(head[:m, :, b])
        xb = np.ascontiguousarray(x[:m, :, b])
        out.append(SimulationResult(
            speed_m_s=s.speed_m_s, t_s=t[:m].copy(), position_m=xb, head_displacement_m=hb,
            support_height_m=np.ascontiguousarray(sup_h[:m, :, b]), support_x_m=support_x,
            active_set_iterations=int(rec.iters[b]), solver="fast", loop_time_s=t_loop / n_lanes,
            stage_time_s=stages,
            **per_wire(s, force[:m, :, b], wire_heights(s, xb, hb, pen[:m, :, b], gap[:m, :, b])),
        ))
    return out


def simulate_fast(system: System) -> SimulationResult:
    """One run: the batch of one."""
    res = simulate_batch([system])[0]
    if isinstance(res, ConvergenceError):
        raise res
    return res
