"""A moving window's absorbing edges: the line cut at the window's ends, each cut wire ended in a
dashpot matched to its impedance.

A window whose far field is held at its static state (``edges: fixed``) ends every wire in a
clamp: the waves the pantograph sends along the line come back from the window's ends, and on a
long line, where the window travels for tens of seconds, they build up inside it (the seed line
of 80 spans, the default window: sigma 21 % above the whole line's). ``edges: absorbing`` cuts the
line instead: the wires' elements that cross a window edge are taken out of the window's
equations (their mass, damping and stiffness in the rows on the window's side; the rows outside
then load nothing), and the node each cut wire ends at gets a dashpot ``c = sqrt(T mu)`` on its
height. For a tensioned string that is the exact non-reflecting end (the force of the string
beyond, ``T du/dx``, is ``sqrt(T mu) du/dt`` for a wave leaving); a catenary's wires are strings
to a few per mille (the bending stiffness), coupled by droppers and held at supports, so the end
absorbs much, not all, of what reaches it. Measured against the whole line: the rear end's
reflection mostly goes (200 m behind: 0.8 N rms off the whole line's contact force against 5.8 N
with a fixed end); the front end's error stays what it was, whatever the end's quantum (what the
line ahead would send back, lost with either end). Neither kind of end makes a window exact past its horizon
(:func:`pantocli.simulation.window_horizon_m`; README, "Long lines").

Cuts lie between nodes: the window's rows are snapped to whole nodes (its start down, its end up;
the end also moves in whole :data:`~pantocli.solve.kernels.WINDOW_QUANTUM` rows, as the start
does, so that each move refactorises a few rows only). The state is the deviation from the static
start (:mod:`pantocli.solve.kernels`), so a cut keeps the static tension: only the deviation's
forces of the cut elements are left out.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from pantocli.model import beam
from pantocli.model.catenary import DOF_PER_NODE
from pantocli.model.system import System
from pantocli.solve import kernels as kn
from pantocli.solve.common import Integrator


def node_rows(system: System) -> NDArray[np.int64]:
    """The node each catenary unknown belongs to (n,): nondecreasing on a banded catenary (the
    unknowns run node by node, every node's together)."""
    return (system.cat.free // DOF_PER_NODE).astype(np.int64)


def snap(lo: NDArray[np.int64], hi: NDArray[np.int64], node: NDArray[np.int64], quantum: int) \
        -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """A window's rows at every step on whole nodes: the start down to its node's first row, the
    end up to whole ``quantum`` rows and then to its node's last row (never moving back)."""
    n = node.shape[0]
    first = np.searchsorted(node, node, side="left")        # each row's node's first row
    last = np.searchsorted(node, node, side="right")        # one past its last
    lo = np.where(lo > 0, first[np.minimum(lo, n - 1)], 0)
    hi = np.minimum(-(-hi // quantum) * quantum, n)
    hi = np.where(hi < n, last[np.maximum(hi - 1, 0)], n)
    return np.maximum.accumulate(lo).astype(np.int64), np.maximum.accumulate(hi).astype(np.int64)


_NONE = np.zeros(3)


@dataclass(frozen=True)
class Cuts:
    """What each cut changes, entry by entry: row, its ELL position and band position (-1: above
    the diagonal, not in the band by rows), and the deltas of M, C and A there, per lane. An entry
    the whole line does not have (a node's height-slope coupling, where its two elements' parts
    cancel) takes an ELL slot of its row that the cut frees (a column beyond the cut, or padding):
    ``col`` is its column there (-1: the slot keeps its own)."""

    ptr: NDArray[np.int64]      # (n_cut + 1,) cut k's entries are ptr[k] .. ptr[k + 1] - 1
    first: NDArray[np.int64]    # (n_cut,) the first row a cut changes
    row: NDArray[np.int64]      # (n_e,)
    ell: NDArray[np.int64]      # (n_e,) position in the row's ELL pattern
    col: NDArray[np.int64]      # (n_e,) the column a freed slot takes (-1: none)
    band: NDArray[np.int64]     # (n_e,) row - column where the entry is in the band by rows, else -1
    dM: NDArray[np.float64]     # (n_e, B)
    dC: NDArray[np.float64]     # (n_e, B)
    dA: NDArray[np.float64]     # (n_e, B)


class _Elements:
    """A catenary's wire elements ready for cutting: each element's lowest and highest free
    unknown, the elements in order of their lowest, and every element's matrices."""

    def __init__(self, system: System, it: Integrator) -> None:
        e = system.cat.elements
        run = system.config.run
        d = e.dofs
        self.dofs = d
        self.small = np.where(d >= 0, d, np.iinfo(np.int64).max).min(axis=1)
        self.big = np.where(d >= 0, d, -1).max(axis=1)
        self.order = np.argsort(self.small, kind="stable")
        self.sorted_small = self.small[self.order]
        self.reach = int(np.max(self.big - self.small, initial=0))
        self.M = beam.consistent_mass(e.h_m, e.line_density_kg_m)
        self.K = beam.stiffness(e.h_m, e.EI_Nm2, e.tension_N)
        self.C = run.rayleigh_mass_1_s * self.M + run.rayleigh_stiffness_s * self.K
        self.A = it.a0 * self.M + it.w1 * (it.a1 * self.C + self.K)
        self.z = e.impedance_Ns_m()
        self.dash = it.w1 * it.a1

    def across(self, c: int) -> NDArray[np.int64]:
        """The elements with unknowns on both sides of a cut before row c."""
        i0 = np.searchsorted(self.sorted_small, c - self.reach, side="left")
        i1 = np.searchsorted(self.sorted_small, c, side="left")
        el = self.order[i0:i1]
        return el[self.big[el] >= c]


def _entries(els: _Elements, c: int, keep_after: bool) -> dict[tuple[int, int], NDArray[np.float64]]:
    """The changes a cut before row ``c`` makes to the rows kept (``keep_after``: rows c on, the
    window's start; else the rows before c, its end): (row, column) -> [dM, dC, dA]."""
    out: dict[tuple[int, int], NDArray[np.float64]] = {}
    for el in els.across(c):
        dofs = els.dofs[el]
        kept = [a for a in range(4) if dofs[a] >= 0 and (dofs[a] >= c) == keep_after]
        for a in kept:
            for b in kept:
                v = out.setdefault((int(dofs[a]), int(dofs[b])), np.zeros(3))
                v[0] -= els.M[el, a, b]
                v[1] -= els.C[el, a, b]
                v[2] -= els.A[el, a, b]
        for a in (0, 2):        # the cut wire's end: its height kept, a dashpot on it
            if a in kept:
                v = out.setdefault((int(dofs[a]), int(dofs[a])), np.zeros(3))
                v[1] += els.z[el]
                v[2] += els.dash * els.z[el]
    return out


def cuts(lanes: list[System], it: Integrator, cols: NDArray[np.int64], rear: NDArray[np.int64],
         front: NDArray[np.int64]) -> Cuts:
    """The cuts at the rows ``rear`` (the window's starts: the rows from there on kept) and
    ``front`` (its ends: the rows before kept), in that order, for every lane (lanes of one
    catenary computed once)."""
    per: dict[int, list[dict[tuple[int, int], NDArray[np.float64]]]] = {}
    ids = []
    for s in lanes:
        key = id(s.cat)
        ids.append(key)
        if key not in per:
            els = _Elements(s, it)
            per[key] = [_entries(els, int(c), True) for c in rear] + [_entries(els, int(c), False) for c in front]
    tables = [per[k] for k in dict.fromkeys(ids)]
    lane_table = [list(dict.fromkeys(ids)).index(k) for k in ids]
    n_cut = len(rear) + len(front)
    cuts_at = np.concatenate([rear, front]).astype(np.int64)
    ptr = np.zeros(n_cut + 1, dtype=np.int64)
    first = np.zeros(n_cut, dtype=np.int64)
    rows, ells, moved, bands, vals = [], [], [], [], []
    for k in range(n_cut):
        c, after = int(cuts_at[k]), k < len(rear)
        keys = sorted(set().union(*(t[k].keys() for t in tables)))
        taken: set[tuple[int, int]] = set()
        for r, col in keys:
            hit = np.flatnonzero(cols[r] == col)
            if len(hit):
                slot, new = int(hit[0]), -1
            else:
                # beyond the cut (its value multiplies the far field's zero state) or padding
                free = [j for j in range(cols.shape[1]) if (r, j) not in taken
                        and (((cols[r, j] < c) if after else (cols[r, j] >= c)) or (j > 0 and cols[r, j] == r
                                                                                  and cols[r, j - 1] >= r))]
                if not free:
                    raise AssertionError(f"a cut's entry ({r}, {col}) has no ELL slot to take")
                slot, new = free[0], col
            taken.add((r, slot))
            rows.append(r)
            ells.append(slot)
            moved.append(new)
            bands.append(r - col if 0 <= r - col <= kn.BAND else -1)
            vals.append(np.stack([t[k].get((r, col), _NONE) for t in tables], axis=-1))   # (3, catenaries)
        ptr[k + 1] = len(rows)
        first[k] = min((r for r, _ in keys), default=0)
    v = np.stack(vals)[:, :, lane_table] if vals else np.zeros((0, 3, len(lanes)))
    return Cuts(ptr=ptr, first=first, row=np.array(rows, dtype=np.int64), ell=np.array(ells, dtype=np.int64),
                col=np.array(moved, dtype=np.int64), band=np.array(bands, dtype=np.int64),
                dM=np.ascontiguousarray(v[:, 0]), dC=np.ascontiguousarray(v[:, 1]), dA=np.ascontiguousarray(v[:, 2]))
