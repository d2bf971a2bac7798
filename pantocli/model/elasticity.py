"""Static elasticity of the catenary: the contact wire's uplift per unit of a static upward force
moved along the line (EN 50119 judges a design by it).

At each position x a force F pushes the contact wire up there (the Hermite interpolation of the
wire's height, the same vector the pantograph's contact uses). The catenary's static state is
solved with the force and without it, droppers tension-only (a dropper whose extension would turn
negative goes slack: the active set is iterated until it repeats, as in the solvers' static start);
the elasticity is e(x) = (uplift at x) / F [m/N]. With every dropper taut the problem is linear
and all positions are solved with one factorisation; a position where a dropper goes slack is
solved again with its own active set, and reported.

Known answer (``tests/validation/test_elasticity.py``): two tensioned strings tied by rigid
droppers between rigid supports are one string of tension T_cw + T_mw at the droppers,
e(x) = x (L - x) / ((T_cw + T_mw) L).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from numpy.typing import NDArray

from pantocli.errors import ConvergenceError
from pantocli.model.catenary import DOF_PER_NODE, TC, WC, CatenaryModel
from pantocli.model.contact import contact_geometry

MAX_ACTIVE_SET_ITERATIONS = 50


@dataclass(frozen=True)
class SpanElasticity:
    """Elasticity figures of one span."""

    span: int                     # 1-based
    start_m: float
    end_m: float
    max_mm_N: float
    max_at_m: float
    min_mm_N: float
    min_at_m: float
    mean_mm_N: float

    @property
    def uniformity(self) -> float:
        """(e_max - e_min) / (e_max + e_min) [-]."""
        return (self.max_mm_N - self.min_mm_N) / (self.max_mm_N + self.min_mm_N)


@dataclass(frozen=True)
class Elasticity:
    """The elasticity along the line."""

    force_N: float
    position_m: NDArray[np.float64]       # (n,)
    uplift_m: NDArray[np.float64]         # (n,) rise of the contact wire at x under the force [m]
    slack_droppers: NDArray[np.int64]     # (n,) droppers slack under the force at x
    spans: list[SpanElasticity]

    @property
    def elasticity_mm_N(self) -> NDArray[np.float64]:
        return self.uplift_m * 1e3 / self.force_N


def _load_columns(cat: CatenaryModel, x_m: NDArray[np.float64]) -> sp.csc_matrix:
    """One column per position: the upward unit force at x on the contact wire, as nodal loads."""
    nodes = np.arange(cat.mesh.n_nodes - 1)
    g = DOF_PER_NODE * np.stack([nodes, nodes, nodes + 1, nodes + 1], axis=1) + np.array([WC, TC, WC, TC])
    elem = cat.gmap[g]
    rows, cols, vals = [], [], []
    for j, x in enumerate(x_m):
        idx, val = contact_geometry(cat.mesh.x_m, elem, float(x))
        keep = idx >= 0
        rows.append(idx[keep])
        cols.append(np.full(int(keep.sum()), j))
        vals.append(-val[keep])          # contact_geometry gives -N(x)
    return sp.csc_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                         shape=(cat.n, len(x_m)))


def _static(cat: CatenaryModel, D: sp.csr_matrix, f: NDArray[np.float64]) -> tuple[NDArray[np.float64], int]:
    """Static state under load f with tension-only droppers; returns it and the slack count."""
    kd, e0 = cat.dropper_k_N_m, cat.dropper_e0_m
    slack = np.zeros(D.shape[0], dtype=bool)
    for _ in range(MAX_ACTIVE_SET_ITERATIONS):
        Ds = D[np.flatnonzero(slack)]
        u = spla.spsolve((cat.K - kd * (Ds.T @ Ds)).tocsc(), f + Ds.T @ (kd * e0[slack]))
        new = e0 + D @ u < 0
        if np.array_equal(new, slack):
            return u, int(slack.sum())
        slack = new
    raise ConvergenceError("elasticity: the droppers' active set did not settle")


def elasticity(cat: CatenaryModel, support_x_m: NDArray[np.float64], x_m: NDArray[np.float64],
               force_N: float) -> Elasticity:
    """The elasticity at positions ``x_m`` [m] under a static upward force ``force_N`` [N].

    ``support_x_m`` (the supports' positions) splits the figures by span."""
    nd = len(cat.dropper_m)
    D = sp.csr_matrix((np.concatenate([np.ones(nd), -np.ones(nd)]),
                       (np.tile(np.arange(nd), 2), np.concatenate([cat.dropper_m, cat.dropper_c]))),
                      shape=(nd, cat.n))
    u0, slack0 = _static(cat, D, cat.f)
    N = _load_columns(cat, x_m)
    uplift = np.zeros(len(x_m))
    slack_count = np.zeros(len(x_m), dtype=np.int64)
    lu = spla.splu(cat.K.tocsc()) if not slack0 else None
    for c in range(0, len(x_m), 256):   # blocks of positions: memory stays (n, 256)
        Nc = N[:, c:c + 256]
        if lu is not None:   # every dropper taut: linear, one factorisation for all positions
            du = lu.solve(force_N * Nc.toarray())
            redo = np.flatnonzero(np.any(cat.dropper_e0_m[:, None] + D @ (u0[:, None] + du) < 0, axis=0))
        else:                # some droppers slack already without the force: each position on its own
            du = np.zeros((cat.n, Nc.shape[1]))
            redo = np.arange(Nc.shape[1])
        for j in redo:       # droppers slack under the force: solved with their own active set
            u, ns = _static(cat, D, cat.f + force_N * Nc[:, j].toarray().ravel())
            du[:, j] = u - u0
            slack_count[c + j] = ns - slack0
        uplift[c:c + Nc.shape[1]] = np.asarray(Nc.multiply(du).sum(axis=0)).ravel()
    e = uplift * 1e3 / force_N
    spans = []
    for k, (a, b) in enumerate(itertools.pairwise(support_x_m), start=1):
        inside = (x_m >= a - 1e-9) & (x_m <= b + 1e-9)     # the supports belong to both their spans
        if not np.any((x_m > a + 1e-9) & (x_m < b - 1e-9)):
            continue
        xs, es = x_m[inside], e[inside]
        spans.append(SpanElasticity(span=k, start_m=float(a), end_m=float(b), max_mm_N=float(es.max()),
                                    max_at_m=float(xs[np.argmax(es)]), min_mm_N=float(es.min()),
                                    min_at_m=float(xs[np.argmin(es)]), mean_mm_N=float(es.mean())))
    return Elasticity(force_N=force_N, position_m=np.asarray(x_m, dtype=float), uplift_m=uplift,
                      slack_droppers=slack_count, spans=spans)
