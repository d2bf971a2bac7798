"""Catenary and pantographs together: the unknowns, the contact geometry, the constant parts.

Unknown vector: ``[catenary (n_cat), pantograph 1 (n_p), pantograph 2 (n_p), ...]``. The catenary
block is banded; each pantograph block is a small dense matrix; they couple only through the
penalty contact, which is handled per step as a low-rank term.

Contact of pantograph p at position x: penetration ``delta = g^T u`` with ``g = e_head - N(x)``
(N: the Hermite interpolation of the contact-wire height, on the 4 unknowns of the element under
the head; :func:`pantocli.model.contact.contact_geometry`). Outside the line the head runs on the
anchors' level (a rigid surface at design height, ``g = e_head``), so a pantograph that has not yet
entered the line sits still in its static state.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from numpy.typing import NDArray

from pantocli.config.schema import WINDOW_TOL_M, SimulationConfig
from pantocli.model.catenary import DOF_PER_NODE, TC, WC, CatenaryModel, build_model
from pantocli.model.contact import contact_geometry
from pantocli.model.pantograph import PantographMatrices, pantograph_matrices

# The running-surface offset given to a contact whose wire does not reach the head: the head
# would have to rise a kilometre to touch it, so the contact never closes (exactly: no solver
# ever sees a positive penetration there).
ABSENT_M = 1.0e3


@dataclass(frozen=True)
class System:
    """Everything the solvers need for one simulation at one speed.

    Contacts: one per (pantograph, contact wire) pair, ``c = p * n_wires + w`` (one wire: the
    pantograph's index); each opens and closes on its own. A wire that does not reach the head
    (past its anchors) takes no part: its contact's running surface is set :data:`ABSENT_M` up.
    Before the line's first wire and after its last the head runs on the anchors' level as for a
    single wire.
    """

    config: SimulationConfig
    speed_m_s: float
    cat: CatenaryModel
    pan: PantographMatrices
    n_pantographs: int
    offsets_m: NDArray[np.float64]     # (n_pantographs,) distance behind the leading one [m]
    contact_stiffness_N_m: float
    elem_dofs: NDArray[np.int64]       # (n_el, 4) free index of [w1, t1, w2, t2] of the contact wires' elements,
                                       # wire after wire (-1 fixed)
    wire_nodes: NDArray[np.int64]      # (n_wires + 1,) wire w's nodes are wire_nodes[w] .. wire_nodes[w + 1] - 1
    wire_elems: NDArray[np.int64]      # (n_wires + 1,) and its elements wire_elems[w] .. wire_elems[w + 1] - 1
    # where the leading pantograph stops when that is before the run's own end (a study's run
    # whose statistics are settled there: :func:`pantocli.simulation.settled_end_m`) [m]
    stop_m: float | None = None

    @property
    def n_cat(self) -> int:
        return self.cat.n

    @property
    def n_p(self) -> int:
        return self.pan.M.shape[0]

    @property
    def n(self) -> int:
        return self.n_cat + self.n_pantographs * self.n_p

    @property
    def n_wires(self) -> int:
        return len(self.wire_nodes) - 1

    @property
    def n_contacts(self) -> int:
        return self.n_pantographs * self.n_wires

    @property
    def recorded_supports(self) -> NDArray[np.int64]:
        """The supports whose contact-wire height a run records (indices into the mesh's supports):
        the steady arms in the evaluation window (``run.support_uplift: window``, what the
        statistics read) or every steady arm (``all``); an anchor's height is fixed and never
        recorded."""
        x = self.cat.mesh.x_m[self.cat.mesh.support_nodes]
        keep = self.cat.support_c >= 0
        if self.config.run.support_uplift == "window":
            a, b = self.config.window_m()
            keep &= (x >= a - WINDOW_TOL_M) & (x <= b + WINDOW_TOL_M)
        return np.flatnonzero(keep)

    @property
    def contact_pantograph(self) -> NDArray[np.int64]:
        """(n_contacts,) the pantograph of each contact."""
        return np.repeat(np.arange(self.n_pantographs), self.n_wires)

    @property
    def contact_wire(self) -> NDArray[np.int64]:
        """(n_contacts,) the wire of each contact."""
        return np.tile(np.arange(self.n_wires), self.n_pantographs)

    def head_index(self, p: int) -> int:
        return self.n_cat + p * self.n_p

    def positions_m(self, t_s: NDArray[np.float64] | float) -> NDArray[np.float64]:
        """Position of every pantograph at time t, shape (..., n_pantographs) [m]."""
        x0 = self.config.run.start_position_m - self.offsets_m
        return x0 + self.speed_m_s * np.asarray(t_s)[..., None]

    def contact_gap_m(self, x_m: NDArray[np.float64]) -> NDArray[np.float64]:
        """What every contact's penetration is less, for pantograph positions ``x_m`` (..., n_pan):
        shape (..., n_contacts) [m]. The running surface's offset (:meth:`surface_offset_m`) and
        the share of a raised anchor's fixed height (:meth:`anchor_share_m`)."""
        return self.surface_offset_m(x_m) + self.anchor_share_m(x_m)

    def surface_offset_m(self, x_m: NDArray[np.float64]) -> NDArray[np.float64]:
        """The running surface's offset under every contact (the built line's short-wave
        irregularity), :data:`ABSENT_M` where the contact's wire does not reach the head."""
        x = np.asarray(x_m, dtype=float)
        if self.n_wires == 1:
            return self.cat.gap_m(x)
        xc = x[..., self.contact_pantograph]
        out = np.zeros(xc.shape)
        for c, w in enumerate(self.contact_wire):
            wire = self.cat.contact_wires[w]
            xw = xc[..., c]
            off = (xw < wire.x0_m) | (xw > wire.x1_m)
            if w == 0:
                off &= xw >= wire.x0_m     # before the line: the first wire's anchors' level
            if w == self.n_wires - 1:
                off &= xw <= wire.x1_m     # after it: the last wire's
            out[..., c] = np.where(off, ABSENT_M, 0.0)
        return out

    def anchor_share_m(self, x_m: NDArray[np.float64]) -> NDArray[np.float64]:
        """A raised anchor's height is a fixed unknown, left out of g: its share of the wire's
        height in the anchor's element (the Hermite shape function of that node times the
        height), per contact (..., n_contacts) [m]; zero elsewhere."""
        x = np.asarray(x_m, dtype=float)
        xc = x[..., self.contact_pantograph]
        out = np.zeros(xc.shape)
        xn = self.cat.mesh.x_m
        for c, w in enumerate(self.contact_wire):
            wire = self.cat.contact_wires[w]
            xw = xc[..., c]
            for node, nb, h, far in ((wire.node0, wire.node0 + 1, wire.h0_m, False),
                                     (wire.node1 - 1, wire.node1 - 2, wire.h1_m, True)):
                if not h:
                    continue
                a, b = sorted((xn[node], xn[nb]))
                xi = np.clip((xw - a) / (b - a), 0.0, 1.0)
                shape = 3 * xi**2 - 2 * xi**3 if far else 1 - 3 * xi**2 + 2 * xi**3
                out[..., c] += np.where((xw >= a) & (xw <= b), h * shape, 0.0)
        return out

    def contact_vector(self, c: int, x_m: float) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
        """Sparse g of contact c with its pantograph at x: 5 indices and values, head first (a fixed
        or absent wire unknown has index 0 and value 0)."""
        w = c % self.n_wires
        a, b = self.wire_nodes[w], self.wire_nodes[w + 1]
        widx, wval = contact_geometry(self.cat.mesh.x_m[a:b], self.elem_dofs[self.wire_elems[w]:self.wire_elems[w + 1]],
                                      float(x_m))
        mask = widx >= 0
        idx = np.concatenate([[self.head_index(c // self.n_wires)], np.where(mask, widx, 0)]).astype(np.int64)
        val = np.concatenate([[1.0], np.where(mask, wval, 0.0)])
        return idx, val

    def block_matrices(self) -> tuple[sp.csr_matrix, sp.csr_matrix, sp.csr_matrix, NDArray[np.float64]]:
        """Full M, C, K (every dropper taut, no contact) and constant load f."""
        blocks_m = [self.cat.M] + [sp.csr_matrix(self.pan.M)] * self.n_pantographs
        blocks_c = [self.cat.C] + [sp.csr_matrix(self.pan.C)] * self.n_pantographs
        blocks_k = [self.cat.K] + [sp.csr_matrix(self.pan.K)] * self.n_pantographs
        f = np.concatenate([self.cat.f] + [self.pan.f] * self.n_pantographs)
        return (sp.block_diag(blocks_m, format="csr"), sp.block_diag(blocks_c, format="csr"),
                sp.block_diag(blocks_k, format="csr"), f)


def build_system(config: SimulationConfig, speed_km_h: float, cat: CatenaryModel | None = None) -> System:
    """Assemble the system at one speed (the catenary may be reused across speeds)."""
    cat = cat if cat is not None else build_model(config.catenary, config.run)
    speed_m_s = speed_km_h / 3.6
    wires = cat.contact_wires
    nodes = np.concatenate([np.arange(w.node0, w.node1 - 1) for w in wires])
    g = DOF_PER_NODE * np.stack([nodes, nodes, nodes + 1, nodes + 1], axis=1) + np.array([WC, TC, WC, TC])
    wire_nodes = np.array([w.node0 for w in wires] + [wires[-1].node1], dtype=np.int64)
    return System(
        config=config, speed_m_s=speed_m_s, cat=cat,
        pan=pantograph_matrices(config.pantograph, speed_m_s),
        n_pantographs=len(config.train.pantograph_offsets_m),
        offsets_m=np.asarray(config.train.pantograph_offsets_m, dtype=float),
        contact_stiffness_N_m=config.run.contact_stiffness_N_m,
        elem_dofs=cat.gmap[g], wire_nodes=wire_nodes, wire_elems=wire_nodes - np.arange(len(wire_nodes)),
    )
