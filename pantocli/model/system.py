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

from pantocli.config.schema import SimulationConfig
from pantocli.model.catenary import DOF_PER_NODE, TC, WC, CatenaryModel, build_catenary
from pantocli.model.contact import contact_geometry
from pantocli.model.pantograph import PantographMatrices, pantograph_matrices


@dataclass(frozen=True)
class System:
    """Everything the solvers need for one simulation at one speed."""

    config: SimulationConfig
    speed_m_s: float
    cat: CatenaryModel
    pan: PantographMatrices
    n_pantographs: int
    offsets_m: NDArray[np.float64]     # (n_pantographs,) distance behind the leading one [m]
    contact_stiffness_N_m: float
    elem_dofs: NDArray[np.int64]       # (n_el, 4) free index of [w1, t1, w2, t2] of the contact wire (-1 fixed)

    @property
    def n_cat(self) -> int:
        return self.cat.n

    @property
    def n_p(self) -> int:
        return self.pan.M.shape[0]

    @property
    def n(self) -> int:
        return self.n_cat + self.n_pantographs * self.n_p

    def head_index(self, p: int) -> int:
        return self.n_cat + p * self.n_p

    def positions_m(self, t_s: NDArray[np.float64] | float) -> NDArray[np.float64]:
        """Position of every pantograph at time t, shape (..., n_pantographs) [m]."""
        x0 = self.config.run.start_position_m - self.offsets_m
        return x0 + self.speed_m_s * np.asarray(t_s)[..., None]

    def contact_vector(self, p: int, x_m: float) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
        """Sparse g for pantograph p at x: 5 indices and values, head first (a fixed or absent wire
        unknown has index 0 and value 0)."""
        widx, wval = contact_geometry(self.cat.mesh.x_m, self.elem_dofs, float(x_m))
        mask = widx >= 0
        idx = np.concatenate([[self.head_index(p)], np.where(mask, widx, 0)]).astype(np.int64)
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
    cat = cat if cat is not None else build_catenary(config.catenary, config.run)
    speed_m_s = speed_km_h / 3.6
    nodes = np.arange(cat.mesh.n_nodes - 1)
    g = DOF_PER_NODE * np.stack([nodes, nodes, nodes + 1, nodes + 1], axis=1) + np.array([WC, TC, WC, TC])
    return System(
        config=config, speed_m_s=speed_m_s, cat=cat,
        pan=pantograph_matrices(config.pantograph, speed_m_s),
        n_pantographs=len(config.train.pantograph_offsets_m),
        offsets_m=np.asarray(config.train.pantograph_offsets_m, dtype=float),
        contact_stiffness_N_m=config.run.contact_stiffness_N_m,
        elem_dofs=cat.gmap[g],
    )
