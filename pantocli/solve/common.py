"""What both solvers share: integrator constants, the time grid, the static start, the result.

Equation of motion: ``M a + C v + K u + f_nl(u, t) = f``, with K holding every dropper taut and
``f_nl`` the two non-smooth parts: a slack dropper removes its force ``kd e d`` (e < 0), a head in
contact adds ``kc delta g`` (delta > 0). The penetration ``delta = g^T u - r(x)`` is less the
running surface's offset r at the head (the built line's short-wave irregularity; 0 on a line as
designed, :meth:`pantocli.model.catenary.CatenaryModel.gap_m`).

HHT-alpha (alpha = 0 is Newmark's average acceleration, beta = 1/4, gamma = 1/2)::

    M a1 + (1 - alpha) [C v1 + K u1 + f_nl(u1) - f] + alpha [C v0 + K u0 + f_nl(u0) - f] = 0
    beta = (1 + alpha)^2 / 4,  gamma = 1/2 + alpha

With the Newmark update this is, per step, ``A u1 + (1 - alpha) f_nl(u1) = b`` with the constant
``A = a0 M + (1 - alpha)(a1 C + K)``; ``f_nl`` is piecewise linear, so the step is solved exactly
by iterating on the active set (which droppers are slack, which heads touch) until it repeats.
"""

from __future__ import annotations

import math
import weakref
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from numpy.typing import NDArray

from pantocli.errors import ConvergenceError
from pantocli.model.system import ABSENT_M, System

MAX_ACTIVE_SET_ITERATIONS = 50


@dataclass(frozen=True)
class Integrator:
    """Newmark / HHT constants for a time step dt [s]."""

    dt: float
    alpha: float
    beta: float
    gamma: float

    @classmethod
    def from_run(cls, integrator: str, hht_alpha: float, dt: float) -> Integrator:
        alpha = hht_alpha if integrator == "hht" else 0.0
        return cls(dt=dt, alpha=alpha, beta=(1 + alpha) ** 2 / 4, gamma=0.5 + alpha)

    @property
    def a0(self) -> float:
        return 1.0 / (self.beta * self.dt**2)

    @property
    def a1(self) -> float:
        return self.gamma / (self.beta * self.dt)

    @property
    def a2(self) -> float:
        return 1.0 / (self.beta * self.dt)

    @property
    def a3(self) -> float:
        return 1.0 / (2 * self.beta) - 1.0

    @property
    def c4(self) -> float:
        """Coefficient of v0 in the damping part of the right-hand side."""
        return self.gamma / self.beta - 1.0

    @property
    def c5(self) -> float:
        """Coefficient of a0 in the damping part of the right-hand side."""
        return self.dt * (self.gamma / (2 * self.beta) - 1.0)

    @property
    def w1(self) -> float:
        """Weight of the new state in the equilibrium, 1 - alpha."""
        return 1.0 - self.alpha


@dataclass(frozen=True)
class SimulationResult:
    """Recorded channels of one run, one row per time step (row 0: the static start)."""

    speed_m_s: float
    t_s: NDArray[np.float64]                 # (n_t,)
    position_m: NDArray[np.float64]          # (n_t, n_pantographs)
    contact_force_N: NDArray[np.float64]     # (n_t, n_pantographs) unfiltered
    head_displacement_m: NDArray[np.float64] # (n_t, n_pantographs) head height above design [m]
    support_height_m: NDArray[np.float64]    # (n_t, n_supports) contact wire at each support [m]
    support_x_m: NDArray[np.float64]         # (n_supports,)
    active_set_iterations: int               # total over all steps
    solver: str
    loop_time_s: float = 0.0                 # wall time of the time loop alone [s]
    stage_time_s: tuple[float, ...] = ()     # the loop's time by stage (fast solver: kernels.STAGES) [s]
    # a line of several tension sections: each wire's share and its height under each head
    wire_names: tuple[str, ...] = ()         # (n_wires,) the sections' names; () for a catenary of one section
    wire_force_N: NDArray[np.float64] | None = None     # (n_t, n_pantographs, n_wires) unfiltered
    wire_height_m: NDArray[np.float64] | None = None    # (n_t, n_pantographs, n_wires) NaN where the wire is absent
    support_wire: tuple[str, ...] = ()       # (n_supports,) the section each support channel belongs to


def per_wire(system: System, force_c: NDArray[np.float64], height_c: NDArray[np.float64]) -> dict:
    """The result's wire channels from per-contact ones (n_t, n_contacts): the total force on each
    head, and with several wires each wire's share and height (NaN where absent)."""
    n_t = force_c.shape[0]
    nw, npan = system.n_wires, system.n_pantographs
    f3 = force_c.reshape(n_t, npan, nw)
    out: dict = {"contact_force_N": f3.sum(axis=2) if nw > 1 else f3[:, :, 0].copy()}
    if nw > 1:
        wires = system.cat.contact_wires
        sn = system.cat.mesh.support_nodes[system.recorded_supports]
        out.update(wire_names=tuple(w.name for w in wires), wire_force_N=f3,
                   wire_height_m=height_c.reshape(n_t, npan, nw),
                   support_wire=tuple(next(w.name for w in wires if w.node0 <= k < w.node1) for k in sn))
    return out


def wire_heights(system: System, x_m: NDArray[np.float64], head_m: NDArray[np.float64],
                 delta_m: NDArray[np.float64], gap_m: NDArray[np.float64]) -> NDArray[np.float64]:
    """Each contact's wire height under its head (head less penetration less the running
    surface's offset); NaN where the wire does not reach the head. Arrays (..., n_contacts) but
    head (..., n_pantographs); ``gap_m`` is :meth:`~pantocli.model.system.System.contact_gap_m`."""
    h = head_m[..., system.contact_pantograph] - delta_m - (gap_m - system.anchor_share_m(x_m))
    return np.where(gap_m >= ABSENT_M, np.nan, h)


def time_grid(system: System) -> NDArray[np.float64]:
    """Times at which the state is computed: the leading pantograph runs from the start to the end
    (or to ``system.stop_m`` where that comes first)."""
    run = system.config.run
    end = system.config.catenary.length_m if run.end_position_m is None else run.end_position_m
    if system.stop_m is not None:
        end = min(end, system.stop_m)
    n_steps = math.floor((end - run.start_position_m) / (system.speed_m_s * run.time_step_s) + 1e-9)
    return np.arange(n_steps + 1) * run.time_step_s


def dropper_vectors(system: System) -> sp.csr_matrix:
    """D with one row d_j per dropper (+1 messenger height, -1 contact height), shape (n_d, n)."""
    cat = system.cat
    nd = len(cat.dropper_m)
    rows = np.concatenate([np.arange(nd), np.arange(nd)])
    cols = np.concatenate([cat.dropper_m, cat.dropper_c])
    vals = np.concatenate([np.ones(nd), -np.ones(nd)])
    return sp.csr_matrix((vals, (rows, cols)), shape=(nd, system.n))


def contact_matrix(system: System, x_m: NDArray[np.float64]) -> sp.csr_matrix:
    """G with one row g_c per contact, the pantographs at positions x_m, shape (n_contacts, n)."""
    rows, cols, vals = [], [], []
    for c, p in enumerate(system.contact_pantograph):
        idx, val = system.contact_vector(c, float(x_m[p]))
        rows.append(np.full(5, c))
        cols.append(idx)
        vals.append(val)
    return sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                         shape=(system.n_contacts, system.n))


def nonlinear_force(system: System, D: sp.csr_matrix, G: sp.csr_matrix, u: NDArray[np.float64],
                    r: NDArray[np.float64]):
    """f_nl(u), and the dropper extensions and contact penetrations it came from (``r``: the
    running surface's offset under each head [m])."""
    kd, kc = system.cat.dropper_k_N_m, system.contact_stiffness_N_m
    e = system.cat.dropper_e0_m + D @ u
    delta = G @ u - r
    f_nl = D.T @ (-kd * np.minimum(e, 0.0)) + G.T @ (kc * np.maximum(delta, 0.0))
    return f_nl, e, delta


def held_for(store: dict[int, tuple[weakref.ref, dict]], obj: object, keep: int = 8) -> dict:
    """What ``store`` keeps for ``obj`` (a dict, new when obj is new to it): by ``id(obj)``, for as
    long as obj lives (a weak reference tells a new object with a reused id), for at most ``keep``
    objects (the oldest forgotten first). For what is computed from an immutable model (a built
    catenary) and asked again by every lane of a batch."""
    ref, held = store.get(id(obj), (None, None))
    if ref is None or ref() is not obj:
        while len(store) >= keep:
            store.pop(next(iter(store)))
        held = {}
        store[id(obj)] = (weakref.ref(obj), held)
    assert held is not None
    return held


# the catenary's side of the static start, by catenary: its solves by active set and contact
# geometry (held_for); a worker's batches of one line share it
_STATIC: dict[int, tuple[weakref.ref, dict[bytes, tuple[NDArray[np.float64], ...]]]] = {}
_STATIC_KEEP = 8        # catenaries kept, and active sets of each


def _catenary_solves(system: System, D: sp.csr_matrix, Gc: sp.csr_matrix, r0: NDArray[np.float64],
                     slack: NDArray[np.bool_], contact: NDArray[np.bool_]) -> tuple[NDArray[np.float64], ...]:
    """The catenary's block of the static start's matrix for an active set, ``A_cc = K - kd Ds^T Ds
    + kc Gc^T Gc`` (slack droppers out, the wire's share of the contacts in), solved for its
    right-hand side and the contacts' columns: ``X0 = A_cc^-1 (f + Ds^T kd e0 + kc Gc^T r0)``,
    ``Xg = A_cc^-1 Gc^T``, and their traces on the contacts ``Gc X0``, ``Gc Xg``. Cached by
    catenary (for as long as it lives), active set, contact geometry and contact stiffness: every
    lane of a batch on one line (pantograph variants, speeds) starts from the same."""
    cat = system.cat
    kd, kc = cat.dropper_k_N_m, system.contact_stiffness_N_m
    key = b"".join([np.packbits(slack).tobytes(), b"|", np.packbits(contact).tobytes(), b"|",
                    np.ascontiguousarray(Gc.indices).tobytes(), np.ascontiguousarray(Gc.data).tobytes(),
                    np.ascontiguousarray(Gc.indptr).tobytes(), b"|", np.asarray(r0, float).tobytes(), b"|",
                    np.float64(kc).tobytes()])
    solves = held_for(_STATIC, cat, _STATIC_KEEP)
    if key not in solves:
        while len(solves) >= _STATIC_KEEP:
            solves.pop(next(iter(solves)))
        Ds, Gca = D[np.flatnonzero(slack)], Gc[np.flatnonzero(contact)]
        A = (cat.K - kd * (Ds.T @ Ds) + kc * (Gca.T @ Gca)).tocsc()
        rhs = np.column_stack([cat.f + Ds.T @ (kd * cat.dropper_e0_m[slack]) + Gca.T @ (kc * r0[contact]),
                               Gca.T.toarray()])
        X = spla.splu(A).solve(rhs)
        GX = Gca @ X
        solves[key] = (X[:, 0], X[:, 1:], GX[:, 0], GX[:, 1:])
    return solves[key]


def static_state(system: System) -> NDArray[np.float64]:
    """Static equilibrium with every pantograph at its start position, in contact.

    Solves ``K u + f_nl(u) = f`` exactly by iterating on the active set. The catenary's block is
    solved once for all the pantographs (:func:`_catenary_solves`: they touch it through the
    contacts only), the pantographs' unknowns from the Schur complement on that block (a few
    unknowns), the catenary's from them.
    """
    cat, pan = system.cat, system.pan
    nc = system.n_cat
    D = dropper_vectors(system)[:, :nc]
    x0 = system.positions_m(0.0)
    G = contact_matrix(system, x0)
    Gc, Gp = G[:, :nc], G[:, nc:].toarray()
    r0 = system.contact_gap_m(x0)
    kc = system.contact_stiffness_N_m
    Kp = np.kron(np.eye(system.n_pantographs), pan.K)     # the pantographs' blocks
    fp = np.tile(pan.f, system.n_pantographs)
    e0 = cat.dropper_e0_m
    slack = np.zeros(D.shape[0], dtype=bool)
    contact = np.ones(G.shape[0], dtype=bool)
    for _ in range(MAX_ACTIVE_SET_ITERATIONS):
        X0, Xg, GX0, GXg = _catenary_solves(system, D, Gc, r0, slack, contact)
        P = Gp[contact]                 # the active contacts' heads
        # [A_cc  kc Gc^T P; kc P^T Gc  Kp + kc P^T P] [uc; up] = [rhs_c; fp + kc P^T r0]
        S = Kp + kc * (P.T @ P) - kc * kc * (P.T @ GXg @ P)
        up = np.linalg.solve(S, fp + kc * (P.T @ r0[contact]) - kc * (P.T @ GX0))
        uc = X0 - kc * (Xg @ (P @ up))
        u = np.concatenate([uc, up])
        new_slack = e0 + D @ uc < 0
        new_contact = G @ u - r0 > 0
        if np.array_equal(new_slack, slack) and np.array_equal(new_contact, contact):
            return u
        slack, contact = new_slack, new_contact
    raise ConvergenceError("static start: the contact / dropper active set did not settle")


def ell_pattern(mats: list[sp.csr_matrix]) -> NDArray[np.int64]:
    """ELL column pattern (n, K) of the union of the matrices' nonzeros; short rows are padded
    with their own index (and a zero value, see :func:`ell_values`)."""
    P = abs(mats[0])
    for m in mats[1:]:
        P = P + abs(m)
    P = sp.csr_matrix(P)
    P.sort_indices()
    counts = np.diff(P.indptr)
    n, K = P.shape[0], int(counts.max())
    cols = np.repeat(np.arange(n, dtype=np.int64)[:, None], K, axis=1)
    for r in range(K):
        rows = np.flatnonzero(counts > r)
        cols[rows, r] = P.indices[P.indptr[rows] + r]
    return cols


def ell_values(A: sp.csr_matrix, cols: NDArray[np.int64]) -> NDArray[np.float64]:
    """A's values on an ELL pattern of :func:`ell_pattern` (zero on the padding)."""
    n, K = cols.shape
    rows = np.repeat(np.arange(n), K)
    vals = np.asarray(sp.csr_matrix(A)[rows, cols.ravel()]).reshape(cols.shape)
    # a row's real columns increase strictly; the padding repeats the row index after them
    real = np.ones(cols.shape, dtype=bool)
    real[:, 1:] = cols[:, 1:] > cols[:, :-1]
    real = np.cumprod(real, axis=1).astype(bool)
    return np.ascontiguousarray(np.where(real, vals, 0.0))


def window_rows(rx: NDArray[np.float64], rear_m: NDArray[np.float64], front_m: NDArray[np.float64]) \
        -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """The rows ``[lo, hi)`` of a window from ``rear_m`` to ``front_m`` along the line (arrays: one
    window per step), given each row's position ``rx``: every row before lo lies behind the rear
    edge and every row from hi on ahead of the front edge, so that the rows outside are the far
    field (lo: the first row not behind, by the running maximum of the positions; hi: one past the
    last row not ahead, by the running minimum from the end). The rows run along the line in one
    order, or section after section on a line of tension sections: there the window also takes in
    whatever rows of the sections' ends lie between, in the numbering (more of the line solved,
    never less)."""
    first_not_behind = np.maximum.accumulate(rx)
    last_not_ahead = np.minimum.accumulate(rx[::-1])[::-1]
    return (np.searchsorted(first_not_behind, rear_m, side="left").astype(np.int64),
            np.searchsorted(last_not_ahead, front_m, side="right").astype(np.int64))


def window_steps(rx: NDArray[np.float64], rear_m: NDArray[np.float64], front_m: NDArray[np.float64],
                 quantum: int) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """A moving window's rows ``[lo, hi)`` at every step (:func:`window_rows`), never moving back,
    the start in steps of ``quantum`` rows (each move refactorises the rows after it)."""
    n = rx.shape[0]
    lo, hi = window_rows(rx, rear_m, front_m)
    lo = np.maximum.accumulate(np.clip(lo // quantum * quantum, 0, n)).astype(np.int64)
    hi = np.maximum.accumulate(np.clip(hi, 0, n)).astype(np.int64)
    return np.minimum(lo, np.maximum(hi - quantum, 0)), hi
