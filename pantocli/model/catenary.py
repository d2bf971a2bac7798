"""Catenary finite element model: mesh, assembly, and the static pre-sag design.

Unknowns, node by node: ``[w_c, theta_c, w_m, theta_m]`` -- contact-wire height above the line's
working height (the straight, level line through the anchors unless an anchor is raised) [m]
and slope, messenger height above its straight line through the support points
(``encumbrance_m`` above the contact wire) [m] and slope. This ordering makes every catenary
matrix banded with half-bandwidth 5. The heights of both wires are fixed at the two anchors (x = 0
and x = length; the contact wire's at its anchors' design heights, the load carrying the
prescribed height of a raised one); those unknowns are removed, which keeps the band.

Pre-sag (the static design replacing the seed paper's 10 s free fall under gravity):
1. hold the contact wire at its target profile at every dropper and (for preloaded steady arms)
   at every support, solve it under its own weight and the lumped masses, read the reactions: the
   dropper forces and the steady-arm preloads;
2. load the messenger with its weight, its lumped masses and those dropper forces, solve it;
3. set each dropper's unstretched length from the two heights and its force.
The lumped dropper masses depend on the dropper lengths, so 1-3 repeat until the lengths settle.
The assembled catenary is then in static equilibrium at the target profile to round-off.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from numpy.typing import NDArray

from pantocli.config.schema import CatenaryConfig, LineConfig, RunSettings
from pantocli.errors import ModelError
from pantocli.model import beam
from pantocli.model.line import (
    Deviation,
    Mesh,
    build_mesh,
    contact_wire_properties,
    deviation,
    messenger_reference_m,
    point_mass_nodes,
    stitches,
    target_profile,
)

DOF_PER_NODE = 4
WC, TC, WM, TM = 0, 1, 2, 3


def _wire_dofs(mesh: Mesh, offset: int) -> NDArray[np.int64]:
    """The global unknowns (n_el, 4) of one wire's elements, node after node."""
    i = np.arange(len(mesh.h_m))
    return np.stack([DOF_PER_NODE * i + offset, DOF_PER_NODE * i + offset + 1,
                     DOF_PER_NODE * (i + 1) + offset, DOF_PER_NODE * (i + 1) + offset + 1], axis=1)


def _assemble_wire(mesh: Mesh, EI: float, T: float, mu: float, g: float, offset: int, n_dof: int):
    """COO triplets of one wire's stiffness and mass, and its weight vector, in global numbering."""
    return _assemble_elements(mesh.h_m, _wire_dofs(mesh, offset), EI, T, mu, g, n_dof)


def _assemble_elements(h, dofs, EI, T, mu, g, n_dof):
    """COO triplets of beam elements of lengths ``h`` on the global unknowns ``dofs`` (n_el, 4)."""
    rows = np.repeat(dofs, 4, axis=1).ravel()
    cols = np.tile(dofs, (1, 4)).ravel()
    ke = beam.stiffness(h, EI, T).ravel()
    me = beam.consistent_mass(h, mu).ravel()
    f = np.zeros(n_dof)
    np.add.at(f, dofs.ravel(), beam.gravity_load(h, mu, g).ravel())
    return rows, cols, ke, me, f


@dataclass(frozen=True)
class WireElements:
    """The wires' beam elements (contact, messenger and stitch wires), each with its own values:
    what a cut through the line takes out (a moving window's absorbing edges,
    :mod:`pantocli.solve.edges`). All arrays (n_el,) but ``dofs``."""

    dofs: NDArray[np.int64]                 # (n_el, 4) free index of [w_1, theta_1, w_2, theta_2] (-1: fixed)
    h_m: NDArray[np.float64]                # element lengths [m]
    EI_Nm2: NDArray[np.float64]             # bending stiffness [N m^2]
    tension_N: NDArray[np.float64]          # the wire's tension [N]
    line_density_kg_m: NDArray[np.float64]  # [kg/m]

    def impedance_Ns_m(self) -> NDArray[np.float64]:
        """Each element's wire's impedance to transverse waves, ``sqrt(T mu)`` [N s/m]: the dashpot
        that ends a cut string without reflecting them."""
        return np.sqrt(self.tension_N * self.line_density_kg_m)


def _elements(parts, gmap: NDArray[np.int64]) -> WireElements:
    """The wires' elements, from (h, global dofs, EI, T, mu) per wire, on the free unknowns."""
    h = np.concatenate([np.asarray(p[0], dtype=float) for p in parts])

    def each(v, hh):
        return np.broadcast_to(np.asarray(v, dtype=float), hh.shape)

    return WireElements(
        dofs=np.concatenate([gmap[np.asarray(p[1])] for p in parts]).astype(np.int64), h_m=h,
        EI_Nm2=np.concatenate([each(p[2], np.asarray(p[0])) for p in parts]),
        tension_N=np.concatenate([each(p[3], np.asarray(p[0])) for p in parts]),
        line_density_kg_m=np.concatenate([each(p[4], np.asarray(p[0])) for p in parts]))


@dataclass(frozen=True)
class ContactWire:
    """One tension section's contact wire in a model: its nodes in the model's mesh and its extent."""

    name: str            # the section's name ("" for a catenary of one section)
    node0: int           # its nodes are node0 .. node1 - 1 of the model's mesh
    node1: int
    x0_m: float          # its anchors along the line [m]
    x1_m: float
    h0_m: float = 0.0    # the contact wire's height at its anchors [m] (fixed unknowns: raised at an overlap)
    h1_m: float = 0.0


@dataclass(frozen=True)
class CatenaryModel:
    """Assembled catenary on the free unknowns, in static equilibrium at its design.

    All matrices are CSR on the free unknowns, shape (n, n); loads shape (n,).
    """

    mesh: Mesh
    free: NDArray[np.int64]            # global index of each free unknown
    gmap: NDArray[np.int64]            # global -> free index, -1 where fixed
    M: sp.csr_matrix                   # mass [kg]
    K: sp.csr_matrix                   # stiffness with every dropper taut [N/m]
    K0: sp.csr_matrix                  # wires and supports only (Rayleigh damping) [N/m]
    C: sp.csr_matrix                   # Rayleigh damping [N s/m]
    f: NDArray[np.float64]             # constant load with every dropper taut [N]
    dropper_m: NDArray[np.int64]       # free index of the messenger height at each dropper
    dropper_c: NDArray[np.int64]       # free index of the contact height at each dropper
    dropper_e0_m: NDArray[np.float64]  # extension at zero displacement [m]
    dropper_k_N_m: float
    dropper_force_N: NDArray[np.float64]  # static design force of each dropper [N]
    support_c: NDArray[np.int64]       # free index of the contact height at each support (-1: anchor)
    u_static: NDArray[np.float64]      # static state of the catenary alone (n,)
    target_contact_m: NDArray[np.float64]  # designed contact-wire height at every node [m]
    deviation: Deviation | None = None     # the built line's departures from its design (None: as designed)
    n_stitch: int = 0                      # unknowns of stitch wires (after the nodes': the matrices are not banded)
    stitch_node: NDArray[np.int64] | None = None   # (n_stitch,) the node each stitch-wire unknown sits at
    wires: tuple[ContactWire, ...] = ()    # the contact wires, one per tension section (() : one, the mesh's)
    anchor_heights_m: tuple[float, float] = (0.0, 0.0)   # a catenary's contact-wire height at its two anchors
    node_key: NDArray[np.float64] | None = None    # (n,) of a line of sections: each unknown's place in node order
    elements: WireElements | None = None           # the wires' beam elements (what a cut through the line takes out)

    @property
    def contact_wires(self) -> tuple[ContactWire, ...]:
        """Every contact wire the pantograph can touch (a catenary alone: its one wire)."""
        if self.wires:
            return self.wires
        x = self.mesh.x_m
        return (ContactWire("", 0, self.mesh.n_nodes, float(x[0]), float(x[-1]), *self.anchor_heights_m),)

    def unknown_node_key(self) -> NDArray[np.float64]:
        """Each free unknown's place when numbered node by node (a stitch wire's unknowns just after
        the node they sit at): the renumbering that makes a stitched catenary banded."""
        if self.node_key is not None:
            return self.node_key
        glob = self.free
        n_node_dof = DOF_PER_NODE * self.mesh.n_nodes
        key = (glob // DOF_PER_NODE).astype(float)
        is_node = glob < n_node_dof
        if self.stitch_node is not None and self.n_stitch:
            key[~is_node] = self.stitch_node[glob[~is_node] - n_node_dof] + 0.5
        return key

    @property
    def banded(self) -> bool:
        """True when every matrix has half-bandwidth 5 (no stitch wire): the fast solver's form."""
        return self.n_stitch == 0

    def gap_m(self, x_m: NDArray[np.float64]) -> NDArray[np.float64]:
        """Offset of the wire's running surface in the contact gap at x [m] (0 for a line as designed)."""
        if self.deviation is None or not self.deviation.has_gap:
            return np.zeros(np.shape(x_m))
        return self.deviation.gap_m(x_m)

    @property
    def n(self) -> int:
        return len(self.free)

    def contact_height_index(self) -> NDArray[np.int64]:
        """Free index of the contact-wire height at every node (-1 at the anchors)."""
        return self.gmap[DOF_PER_NODE * np.arange(self.mesh.n_nodes) + WC]


def build_catenary(cat: CatenaryConfig, run: RunSettings) -> CatenaryModel:
    """Assemble the catenary and design its droppers for the target pre-sag profile."""
    g = run.gravity_m_s2
    mesh = build_mesh(cat, run.element_length_m)
    nn = mesh.n_nodes
    cw, mw = cat.contact_wire, cat.messenger_wire
    # stitch wires: their unknowns after the nodes' (a clamp's height is the messenger's there;
    # each node of the wire has its own slope, its inner nodes their own heights)
    st_list = stitches(cat, mesh)
    st_dofs, st_h, st_rows, st_node = [], [], 0, []
    n_node_dof = DOF_PER_NODE * nn
    stitch_height: dict[int, int] = {}
    for s_ in st_list:
        nodes = np.arange(s_.first_node, s_.last_node + 1)
        m = len(nodes)
        heights = np.concatenate([[DOF_PER_NODE * s_.first_node + WM],
                                  n_node_dof + st_rows + np.arange(m - 2),
                                  [DOF_PER_NODE * s_.last_node + WM]])
        slopes = n_node_dof + st_rows + (m - 2) + np.arange(m)
        st_node += [*nodes[1:-1], *nodes]
        st_rows += 2 * m - 2
        for nd_, hd in zip(nodes, heights, strict=True):
            stitch_height[int(nd_)] = int(hd)
        st_dofs.append(np.stack([heights[:-1], slopes[:-1], heights[1:], slopes[1:]], axis=1))
        st_h.append(np.diff(mesh.x_m[nodes]))
    n_dof = n_node_dof + st_rows

    if cat.point_masses or cat.worn_sections:
        EI_c, mu_c = contact_wire_properties(cat, mesh.x_m)
    else:
        EI_c, mu_c = cw.EI_Nm2, cw.line_density_kg_m
    rc, cc, kc, mc, fc = _assemble_wire(mesh, EI_c, cw.tension_N, mu_c, g, WC, n_dof)
    rm, cm, km, mm, fm = _assemble_wire(mesh, mw.EI_Nm2, mw.tension_N, mw.line_density_kg_m, g, WM, n_dof)
    inner = mesh.support_nodes[1:-1]
    st_drop = np.concatenate([s_.dropper_nodes for s_ in st_list]).astype(np.int64) if st_list else \
        np.zeros(0, dtype=np.int64)
    drop_nodes = np.concatenate([mesh.dropper_nodes, st_drop])      # the stitch droppers after the others
    ndrop = len(drop_nodes)
    dc_g = DOF_PER_NODE * drop_nodes + WC
    dm_g = np.concatenate([DOF_PER_NODE * mesh.dropper_nodes + WM,
                           np.array([stitch_height[int(k)] for k in st_drop], dtype=np.int64)])
    sc_g = DOF_PER_NODE * inner + WC
    sm_g = DOF_PER_NODE * inner + WM

    if st_list:
        sw = cat.stitch_wire
        rs, cs_, ks, ms, fs = _assemble_elements(np.concatenate(st_h), np.concatenate(st_dofs), sw.EI_Nm2,
                                                 sw.tension_N, sw.line_density_kg_m, g, n_dof)
        rm, cm, km, mm = (np.concatenate([rm, rs]), np.concatenate([cm, cs_]), np.concatenate([km, ks]),
                          np.concatenate([mm, ms]))
        fm = fm + fs            # the stitch wires hang from the messenger: solved with it
    K_cw = sp.coo_matrix((kc, (rc, cc)), shape=(n_dof, n_dof)).tocsr()
    K_mw = sp.coo_matrix((km, (rm, cm)), shape=(n_dof, n_dof)).tocsr()
    sa = cat.steady_arm
    K_sa = sp.coo_matrix((np.full(len(inner), sa.stiffness_N_m), (sc_g, sc_g)), shape=(n_dof, n_dof))
    K_ms = sp.coo_matrix((np.full(len(inner), cat.messenger_support_stiffness_N_m), (sm_g, sm_g)),
                         shape=(n_dof, n_dof))
    anchors = np.concatenate([DOF_PER_NODE * mesh.support_nodes[[0, -1]] + WC,
                              DOF_PER_NODE * mesh.support_nodes[[0, -1]] + WM])
    target = target_profile(cat, mesh.x_m)
    hold_supports = sa.hold == "design_height"
    dev = deviation(cat, mesh, np.concatenate([drop_nodes] + ([inner] if hold_supports else [])), ndrop)
    held_target = target.copy()
    if dev is not None:   # what the held points carry of the built line's deviation: into the design
        held_nodes = np.searchsorted(mesh.x_m, dev.held_x_m)
        held_target[held_nodes] += dev.held_m
    # the upper end of each dropper at zero displacement: the messenger's straight line between its
    # supports, or for a stitch dropper the stitch wire's chord between its clamps on that line
    msg_ref = messenger_reference_m(cat, mesh.x_m[mesh.dropper_nodes])
    if st_list:
        chord = []
        for s_ in st_list:
            xa, xb = mesh.x_m[s_.first_node], mesh.x_m[s_.last_node]
            ya, yb = messenger_reference_m(cat, np.array([xa, xb]))
            chord.append(ya + (yb - ya) * (mesh.x_m[s_.dropper_nodes] - xa) / (xb - xa))
        msg_ref = np.concatenate([msg_ref, *chord])
    # the steady-arm spring's force at zero displacement: it is unstretched at the wire's design
    # height at the support (the held one with hold: design_height), so k h there
    sa_rest = sa.stiffness_N_m * (held_target if hold_supports else target)[inner]
    pm_nodes, pm_kg = point_mass_nodes(cat, mesh)

    contact_dofs = np.concatenate([DOF_PER_NODE * np.arange(nn) + WC, DOF_PER_NODE * np.arange(nn) + TC])
    mess_dofs = np.concatenate([DOF_PER_NODE * np.arange(nn) + WM, DOF_PER_NODE * np.arange(nn) + TM,
                                np.arange(n_node_dof, n_dof)])   # the stitch wires with the messenger

    held = np.concatenate([dc_g, DOF_PER_NODE * mesh.support_nodes[[0, -1]] + WC] + ([sc_g] if hold_supports else []))
    free_c = np.setdiff1d(contact_dofs, held)
    free_m = np.setdiff1d(mess_dofs, anchors)
    Kc1 = (K_cw + (0 if hold_supports else K_sa)).tocsr()
    Km = (K_mw + K_ms).tocsr()

    def design(heights, m_drop):
        """Steps 1-3 for contact-wire heights ``heights`` at the held points and dropper masses
        ``m_drop``: the contact wire, the messenger, the dropper lengths."""
        point_c = np.zeros(n_dof)
        np.add.at(point_c, dc_g, cat.contact_clamp_mass_kg + m_drop / 2)
        point_c[sc_g] += sa.mass_kg
        np.add.at(point_c, DOF_PER_NODE * pm_nodes + WC, pm_kg)
        point_m = np.zeros(n_dof)
        np.add.at(point_m, dm_g, cat.messenger_clamp_mass_kg + m_drop / 2)
        # 1. contact wire held at droppers (and supports), under gravity
        load_c = fc - g * point_c
        if not hold_supports:
            load_c[sc_g] += sa_rest             # the spring is unstretched at design height
        u = np.zeros(n_dof)
        u[held] = heights[held // DOF_PER_NODE]
        Kff = Kc1[free_c][:, free_c].tocsc()
        u[free_c] = spla.spsolve(Kff, load_c[free_c] - Kc1[free_c][:, held] @ u[held])
        reaction = Kc1 @ u - load_c
        f_drop = reaction[dc_g]           # upward force the dropper must supply [N]
        preload = reaction[sc_g] if hold_supports else np.zeros(len(inner))
        # 2. messenger under gravity and the dropper forces
        load_m = fm - g * point_m
        np.add.at(load_m, dm_g, -f_drop)
        um = np.zeros(n_dof)
        um[free_m] = spla.spsolve(Km[free_m][:, free_m].tocsc(), load_m[free_m])
        # 3. dropper lengths
        return u, um, f_drop, preload, point_c, point_m, msg_ref + um[dm_g] - u[dc_g]

    # 1-3: design the droppers; iterate on the dropper masses (they depend on the lengths)
    length = msg_ref.copy()
    for _ in range(50):
        m_drop = cat.dropper_line_density_kg_m * length
        u, um, f_drop, preload, point_c, point_m, new_length = design(target, m_drop)
        done = np.max(np.abs(new_length - length)) < 1e-12
        length = new_length
        if done:
            break
    if dev is not None:
        # the built line: the held deviations set the dropper lengths; the droppers' lumped masses
        # stay the design's (millimetres of length are far below a gram of dropper), so the built
        # line has the design's matrices and shares its factorisation
        u, um, f_drop, preload, point_c, point_m, length = design(held_target, m_drop)

    bad = np.flatnonzero(f_drop <= 0)
    if len(bad):
        x_bad = mesh.x_m[drop_nodes[bad]]
        raise ModelError(f"the pre-sag design puts {len(bad)} dropper(s) in compression (first at x = "
                         f"{x_bad[0]:.2f} m, force {f_drop[bad[0]]:.1f} N) with presag_m = {cat.presag_m:g} m; "
                         f"reduce presag_m or move the droppers", field="catenary.presag_m")
    if np.any(length <= 0):
        raise ModelError(f"the messenger sags below the contact wire with encumbrance_m = {cat.encumbrance_m:g} m; "
                         "increase encumbrance_m (or the messenger tension)", field="catenary.encumbrance_m")

    kd = cat.dropper_stiffness_N_m
    # extension e = e0 + (w_m - w_c); in the static state e = F / kd
    e0 = f_drop / kd - (um[dm_g] - u[dc_g])
    if dev is not None:   # a dropper installed longer than designed is stretched less
        e0 = e0 - dev.dropper_errors_m

    rows = np.concatenate([rc, rm])
    cols = np.concatenate([cc, cm])
    K_wires = sp.coo_matrix((np.concatenate([kc, km]), (rows, cols)), shape=(n_dof, n_dof))
    M_all = sp.coo_matrix((np.concatenate([mc, mm]), (rows, cols)), shape=(n_dof, n_dof)).tocsr()
    M_all = M_all + sp.diags(point_c + point_m)
    K0_all = (K_wires + K_sa + K_ms).tocsr()
    d_rows = np.concatenate([dm_g, dm_g, dc_g, dc_g])
    d_cols = np.concatenate([dm_g, dc_g, dm_g, dc_g])
    d_vals = kd * np.concatenate([np.ones(ndrop), -np.ones(ndrop), -np.ones(ndrop), np.ones(ndrop)])
    K_all = (K0_all + sp.coo_matrix((d_vals, (d_rows, d_cols)), shape=(n_dof, n_dof))).tocsr()
    f_all = fc + fm - g * (point_c + point_m)
    f_all[sc_g] += preload + sa_rest
    # taut droppers: internal force kd (e0 + d^T u) d, its constant part moves to the load
    np.add.at(f_all, dm_g, -kd * e0)
    np.add.at(f_all, dc_g, kd * e0)

    free = np.setdiff1d(np.arange(n_dof), anchors)
    gmap = -np.ones(n_dof, dtype=np.int64)
    gmap[free] = np.arange(len(free))
    sub = np.ix_(free, free)
    M = M_all[sub[0].ravel()][:, free].tocsr()
    K = K_all[free][:, free].tocsr()
    K0 = K0_all[free][:, free].tocsr()
    C = (run.rayleigh_mass_1_s * M + run.rayleigh_stiffness_s * K0).tocsr()
    f = f_all[free]
    end_c = DOF_PER_NODE * mesh.support_nodes[[0, -1]] + WC
    h_end = held_target[mesh.support_nodes[[0, -1]]]
    if np.any(h_end != 0.0):   # raised anchors (a section ending at an overlap): prescribed heights
        f = f - K_all[free][:, end_c] @ h_end
    u_static = spla.spsolve(K.tocsc(), f)
    support_c = gmap[DOF_PER_NODE * mesh.support_nodes + WC]
    wire_parts = [(mesh.h_m, _wire_dofs(mesh, WC), EI_c, cw.tension_N, mu_c),
                  (mesh.h_m, _wire_dofs(mesh, WM), mw.EI_Nm2, mw.tension_N, mw.line_density_kg_m)]
    if st_list:
        sw = cat.stitch_wire
        wire_parts.append((np.concatenate(st_h), np.concatenate(st_dofs), sw.EI_Nm2, sw.tension_N,
                           sw.line_density_kg_m))
    return CatenaryModel(
        mesh=mesh, free=free, gmap=gmap, M=M, K=K, K0=K0, C=C, f=f,
        dropper_m=gmap[dm_g], dropper_c=gmap[dc_g], dropper_e0_m=e0, dropper_k_N_m=kd,
        dropper_force_N=f_drop, support_c=support_c, u_static=u_static, target_contact_m=held_target,
        deviation=dev, n_stitch=st_rows, stitch_node=np.array(st_node, dtype=np.int64),
        anchor_heights_m=(float(h_end[0]), float(h_end[1])), elements=_elements(wire_parts, gmap),
    )


def build_line(line: LineConfig, run: RunSettings) -> CatenaryModel:
    """A line of tension sections: each section's catenary built on its own (its static design
    exact, out-of-running parts included) and placed along the line. The sections share no
    unknown (their wires meet only through the pantograph), so the matrices are block-diagonal:
    each block banded, and the whole banded with the same half-bandwidth."""
    parts = [build_catenary(s.catenary, run) for s in line.sections]
    kd = {p.dropper_k_N_m for p in parts}
    if len(kd) > 1:
        raise ModelError("the sections' droppers must have one stiffness (the solvers take one dropper stiffness "
                         f"per line); given {sorted(kd)} N/m", field="catenary.sections")
    off = np.cumsum([0] + [p.n for p in parts])                 # free-unknown offset of each section
    noff = np.cumsum([0] + [p.mesh.n_nodes for p in parts])     # node offset
    soff = np.cumsum([0] + [p.n_stitch for p in parts])         # stitch-wire unknown offset
    n_nodes = int(noff[-1])

    def glob(i, g):
        """Section i's global unknown g in the line's numbering: every node's unknowns first, node
        by node over the concatenated mesh (so 4 * node + k still names them), then the stitch
        wires' unknowns, section after section."""
        nn = DOF_PER_NODE * parts[i].mesh.n_nodes
        return np.where(g < nn, DOF_PER_NODE * noff[i] + g, DOF_PER_NODE * n_nodes + soff[i] + g - nn)

    def shift(a, o):
        return np.where(a >= 0, a + o, -1)

    mesh = Mesh(x_m=np.concatenate([p.mesh.x_m + s.start_m for p, s in zip(parts, line.sections, strict=True)]),
                dropper_nodes=np.concatenate([p.mesh.dropper_nodes + noff[i] for i, p in enumerate(parts)]),
                support_nodes=np.concatenate([p.mesh.support_nodes + noff[i] for i, p in enumerate(parts)]))
    keys = np.concatenate([p.unknown_node_key() + noff[i] for i, p in enumerate(parts)])
    wires = tuple(ContactWire(s.name, int(noff[i]), int(noff[i + 1]), s.start_m, s.end_m, *parts[i].anchor_heights_m)
                  for i, s in enumerate(line.sections))
    n_stitch = sum(p.n_stitch for p in parts)
    free = np.concatenate([glob(i, p.free) for i, p in enumerate(parts)])
    gmap = -np.ones(DOF_PER_NODE * n_nodes + int(soff[-1]), dtype=np.int64)
    gmap[free] = np.arange(len(free))
    return CatenaryModel(
        mesh=mesh, free=free, gmap=gmap,
        M=sp.block_diag([p.M for p in parts], format="csr"), K=sp.block_diag([p.K for p in parts], format="csr"),
        K0=sp.block_diag([p.K0 for p in parts], format="csr"), C=sp.block_diag([p.C for p in parts], format="csr"),
        f=np.concatenate([p.f for p in parts]),
        dropper_m=np.concatenate([p.dropper_m + off[i] for i, p in enumerate(parts)]),
        dropper_c=np.concatenate([p.dropper_c + off[i] for i, p in enumerate(parts)]),
        dropper_e0_m=np.concatenate([p.dropper_e0_m for p in parts]), dropper_k_N_m=parts[0].dropper_k_N_m,
        dropper_force_N=np.concatenate([p.dropper_force_N for p in parts]),
        support_c=np.concatenate([shift(p.support_c, off[i]) for i, p in enumerate(parts)]),
        u_static=np.concatenate([p.u_static for p in parts]),
        target_contact_m=np.concatenate([p.target_contact_m for p in parts]),
        deviation=None, n_stitch=n_stitch,
        stitch_node=(np.concatenate([p.stitch_node + noff[i] for i, p in enumerate(parts) if p.stitch_node is not None])
                     if n_stitch else None),
        wires=wires, node_key=keys,
        elements=WireElements(
            dofs=np.concatenate([shift(p.elements.dofs, off[i]) for i, p in enumerate(parts)]),
            **{f: np.concatenate([getattr(p.elements, f) for p in parts])
               for f in ("h_m", "EI_Nm2", "tension_N", "line_density_kg_m")}),
    )


def build_model(cat: CatenaryConfig | LineConfig, run: RunSettings) -> CatenaryModel:
    """The catenary of a run: one tension section, or a line of them."""
    return build_line(cat, run) if isinstance(cat, LineConfig) else build_catenary(cat, run)
