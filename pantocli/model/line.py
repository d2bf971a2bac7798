"""The line as built: where its supports and droppers are, its design heights, the wire's local
properties, and how far the built line departs from its design.

A uniform catenary (``n_spans`` x ``span_length_m``) and a line given span by span go through the
same functions; the uniform form keeps the arithmetic it always had (support k at exactly
k * span_length_m, one span's mesh repeated), so its results do not change by a bit.

Departures from the design (``catenary.irregularity``) enter the model in two places
(``shared/design/real-lines.md``):

- **the static design**: the long-wave part of the deviation, d_long (wavelengths above
  lambda_c = 2 x the longest interval between held points, with a cosine taper from 1.5 lambda_c
  down to lambda_c), is added to the design height at every point the catenary holds the contact
  wire (droppers, and supports whose steady arms hold the wire at design height), so the dropper
  lengths (and steady-arm preloads) are the ones that give that profile; between the held points
  the wire hangs as it will, which for a tensioned wire adds the straight-line interpolation of
  the held deviations to its sag. Shorter waves cannot be held by droppers (they would be aliased
  into a kinked wire, or into droppers in compression on a stiff line).
- **the contact gap**: the rest, r(x) = d(x) - (the straight-line interpolation of d_long through
  the held points), is a geometric offset of the wire's running surface where the head meets it
  (waviness, wear, kinks shorter than two dropper intervals). It changes no matrix, so lines that
  differ only in it share one factorisation.

Dropper-length errors change each dropper's unstretched length (and so the static state); they
too change no matrix.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from pantocli.config.schema import CatenaryConfig


@dataclass(frozen=True)
class Mesh:
    """Node positions shared by both wires, and where the droppers and supports sit."""

    x_m: NDArray[np.float64]            # (n_nodes,) node positions [m]
    dropper_nodes: NDArray[np.int64]    # (n_droppers,)
    support_nodes: NDArray[np.int64]    # (n_spans + 1,) including the two anchors

    @property
    def n_nodes(self) -> int:
        return len(self.x_m)

    @property
    def h_m(self) -> NDArray[np.float64]:
        return np.diff(self.x_m)


def _split(a: float, b: float, element_length_m: float) -> NDArray[np.float64]:
    n = max(1, math.ceil((b - a) / element_length_m - 1e-9))
    return np.linspace(a, b, n + 1)[:-1]


def build_mesh(cat: CatenaryConfig, element_length_m: float) -> Mesh:
    """Split each gap between the line's key points (supports, droppers, point masses and their
    parts' ends, worn stretches' ends) into equal elements of at most the target length."""
    if cat.uniform_mesh:
        assert cat.span_length_m is not None and cat.n_spans is not None
        key = np.array([0.0, *cat.dropper_positions_m, cat.span_length_m])
        span_local = np.concatenate([_split(a, b, element_length_m) for a, b in itertools.pairwise(key)])
        n_per_span = len(span_local)
        x = np.concatenate([s * cat.span_length_m + span_local for s in range(cat.n_spans)] + [[cat.length_m]])
        key_idx = np.searchsorted(span_local, key[1:-1] - 1e-9)
        dropper_nodes = np.concatenate([s * n_per_span + key_idx for s in range(cat.n_spans)])
        support_nodes = np.arange(cat.n_spans + 1) * n_per_span
        return Mesh(x_m=x, dropper_nodes=dropper_nodes.astype(np.int64), support_nodes=support_nodes.astype(np.int64))
    key = np.array(cat.key_points_m())
    x = np.concatenate([_split(a, b, element_length_m) for a, b in itertools.pairwise(key)] + [[key[-1]]])
    return Mesh(x_m=x, dropper_nodes=_nodes_at(x, dropper_positions_m(cat)),
                support_nodes=_nodes_at(x, np.array(cat.support_positions_m)))


def _nodes_at(x: NDArray[np.float64], where: NDArray[np.float64]) -> NDArray[np.int64]:
    """The node nearest each position (every key point is a node, within the 1 mm merge)."""
    i = np.clip(np.searchsorted(x, where), 1, len(x) - 1)
    return np.where(np.abs(x[i - 1] - where) <= np.abs(x[i] - where), i - 1, i).astype(np.int64)


def dropper_positions_m(cat: CatenaryConfig) -> NDArray[np.float64]:
    """Every dropper's position along the line, in line order [m]."""
    return np.array([x0 + d for x0, row in zip(cat.support_positions_m, cat.span_table(), strict=False)
                     for d in row[1]])


def support_heights_m(cat: CatenaryConfig) -> NDArray[np.float64]:
    """Design height of the contact wire at every support, anchors included [m]."""
    return np.array([row[4] for row in cat.span_table()] + [cat.last_anchor_height_m])


def target_profile(cat: CatenaryConfig, x_m: NDArray[np.float64]) -> NDArray[np.float64]:
    """Designed contact-wire height [m]: in each span a parabola with the span's pre-sag at
    mid-span, on the straight line between its supports' design heights; in a span given its
    dropper heights, the straight lines through the supports' and droppers' heights."""
    if cat.spans is None:
        assert cat.span_length_m is not None
        xi = np.mod(x_m, cat.span_length_m) / cat.span_length_m
        return -cat.presag_m * 4 * xi * (1 - xi)
    sup = np.array(cat.support_positions_m)
    k = np.clip(np.searchsorted(sup, x_m, side="right") - 1, 0, len(sup) - 2)
    length = np.diff(sup)[k]
    xi = (np.asarray(x_m) - sup[k]) / length
    h = support_heights_m(cat)
    presag = np.array([row[3] for row in cat.span_table()])[k]
    out = h[k] + (h[k + 1] - h[k]) * xi - presag * 4 * xi * (1 - xi)
    for j, span in enumerate(cat.spans):
        if span.dropper_heights_m is None:
            continue
        inside = k == j
        pos = span.dropper_positions_m or cat.dropper_positions_m
        out[inside] = np.interp(np.asarray(x_m)[inside] - sup[j], [0.0, *pos, span.length_m],
                                [h[j], *span.dropper_heights_m, h[j + 1]])
    return out


def messenger_reference_m(cat: CatenaryConfig, x_m: NDArray[np.float64]) -> NDArray[np.float64]:
    """Height of the messenger's straight line between its support points above the anchors'
    level [m] (the contact wire's support height plus the system height there): a dropper's length
    is this plus the messenger's displacement less the contact wire's height."""
    if cat.spans is None:
        return np.full(np.shape(x_m), cat.encumbrance_m)
    enc = [row[2] for row in cat.span_table()]
    top = support_heights_m(cat) + np.array([*enc, enc[-1]])
    return np.interp(x_m, np.array(cat.support_positions_m), top)


def contact_wire_properties(cat: CatenaryConfig, x_m: NDArray[np.float64]) \
        -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Bending stiffness [N m^2] and line density [kg/m] of every contact-wire element (worn
    stretches and stiff parts of point masses applied at the element's midpoint)."""
    cw = cat.contact_wire
    mid = 0.5 * (x_m[1:] + x_m[:-1])
    EI = np.full(len(mid), cw.EI_Nm2)
    mu = np.full(len(mid), cw.line_density_kg_m)
    for ws in cat.worn_sections:
        inside = (mid > ws.from_m) & (mid < ws.to_m)
        EI[inside] *= ws.remaining_area_fraction**2
        mu[inside] *= ws.remaining_area_fraction
    for pm in cat.point_masses:
        if pm.bending_stiffness_Nm2 is not None:
            inside = np.abs(mid - pm.position_m) < pm.length_m / 2
            EI[inside] = pm.bending_stiffness_Nm2
    return EI, mu


def point_mass_nodes(cat: CatenaryConfig, mesh: Mesh) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
    """Node and mass [kg] of every point mass on the contact wire."""
    if not cat.point_masses:
        return np.zeros(0, dtype=np.int64), np.zeros(0)
    where = np.array([pm.position_m for pm in cat.point_masses])
    return _nodes_at(mesh.x_m, where), np.array([pm.mass_kg for pm in cat.point_masses])


@dataclass(frozen=True)
class Stitch:
    """One stitch wire on the mesh: its clamp nodes on the messenger, its nodes, its droppers."""

    support: int                        # the stitched support (0: the first anchor)
    first_node: int                     # clamp before the support
    last_node: int                      # clamp after it
    dropper_nodes: NDArray[np.int64]    # nodes of its stitch droppers


def stitches(cat: CatenaryConfig, mesh: Mesh) -> list[Stitch]:
    """The stitch wires of a stitched catenary on its mesh (empty without one)."""
    st = cat.stitch_wire
    if st is None:
        return []
    sup = np.array(cat.support_positions_m)
    out = []
    for k in cat.stitched_supports():
        ends = _nodes_at(mesh.x_m, np.array([sup[k] - st.length_m / 2, sup[k] + st.length_m / 2]))
        out.append(Stitch(support=k, first_node=int(ends[0]), last_node=int(ends[1]),
                          dropper_nodes=_nodes_at(mesh.x_m, sup[k] + np.array(st.dropper_positions_m))))
    return out


# ------------------------------------------------------------------------------------------------
# departures from the design


def _hold_weight(k_1_m: NDArray[np.float64], lam_c_m: float) -> NDArray[np.float64]:
    """Share of a wave of wavenumber k [1/m] that the held points carry: 1 for wavelengths above
    1.5 lambda_c, 0 below lambda_c, a cosine taper between."""
    lo, hi = 1.0 / (1.5 * lam_c_m), 1.0 / lam_c_m
    t = np.clip((np.asarray(k_1_m) - lo) / (hi - lo), 0.0, 1.0)
    return 0.5 * (1.0 + np.cos(np.pi * t))


def _long_profile(x_m: NDArray[np.float64], d_m: NDArray[np.float64], length_m: float, lam_c_m: float) \
        -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The long-wave part of a profile over the line: resampled on a grid of lambda_c / 40 (at
    most 0.1 m); the straight line through its two end values (a wave longer than the line: held
    whole) taken off, and the rest extended as an odd function about both ends, so that the
    periodic extension has no jump in value or slope (the leakage of a jump would reach every
    wavenumber); weighted in wavenumber."""
    dx = min(0.1, lam_c_m / 40.0)
    n = max(2, math.ceil(length_m / dx) + 1)
    grid = np.linspace(0.0, length_m, n)
    d = np.interp(grid, x_m, d_m)
    trend = d[0] + (d[-1] - d[0]) * grid / length_m
    r = d - trend
    ext = np.concatenate([r, -r[-2:0:-1]])
    k = np.fft.rfftfreq(len(ext), grid[1] - grid[0])
    long = np.fft.irfft(np.fft.rfft(ext) * _hold_weight(k, lam_c_m), len(ext))[:n]
    return grid, long + trend


def _random_lines(cat: CatenaryConfig):
    r = cat.irregularity.random if cat.irregularity is not None else None
    if r is None or r.rms_mm == 0.0:
        return None
    # spectral representation: equal amplitudes on a wavenumber grid 1 / (line length) apart over
    # the band (at least 16 lines), random phases; scaled to the rms
    k_lo, k_hi = 1.0 / r.wavelength_max_m, 1.0 / r.wavelength_min_m
    n = max(16, math.ceil((k_hi - k_lo) * cat.length_m))
    k = np.linspace(k_lo, k_hi, n)
    phase = np.random.default_rng(r.seed).uniform(0.0, 2 * np.pi, n)
    amp = np.full(n, r.rms_mm * 1e-3 * math.sqrt(2.0 / n))
    return k, amp, phase


def _wave_sum(k: NDArray[np.float64], amp: NDArray[np.float64], phase: NDArray[np.float64],
              x: NDArray[np.float64]) -> NDArray[np.float64]:
    """sum_i amp_i cos(2 pi k_i x + phase_i) for wavenumbers on a uniform grid k_i = k_0 + i dk.

    Written e^{2 pi i k_0 x} S(x) with S periodic in 1 / dk, S is synthesised on a grid of
    min(0.01 m, lambda_min / 50) by one inverse FFT and interpolated linearly (a relative error
    below (pi / 50)^2 / 2 = 2e-3 of the shortest wave's amplitude; a direct sum over every
    position costs 40x more on the seed case). A grid that would pass 2^22 points falls back to
    the direct sum."""
    flat = np.asarray(x, dtype=float).ravel()
    n = len(k)
    dk = float(k[1] - k[0]) if n > 1 else 0.0
    dx = min(0.01, 1.0 / (50.0 * float(k[-1])))
    size = 1 << max(4, math.ceil(math.log2(max(n, 1.0 / (dk * dx))))) if dk > 0 else 0
    if dk <= 0 or size > 1 << 22:
        acc = np.zeros(flat.shape)
        for c in range(0, n, 64):   # blocks of wavenumbers: memory stays (n_x, 64)
            acc += np.cos(2 * np.pi * np.outer(flat, k[c:c + 64]) + phase[c:c + 64]) @ amp[c:c + 64]
        return acc.reshape(np.shape(x))
    period = 1.0 / dk
    coef = np.zeros(size, dtype=complex)
    coef[:n] = amp * np.exp(1j * phase)
    S = np.fft.ifft(coef) * size                       # S(j period / size), j = 0 .. size - 1
    grid = np.arange(size + 1) * (period / size)
    S = np.append(S, S[0])                             # periodic: the last interval wraps
    xm = np.mod(flat, period)
    Si = np.interp(xm, grid, S.real) + 1j * np.interp(xm, grid, S.imag)
    return np.real(np.exp(2j * np.pi * k[0] * flat) * Si).reshape(np.shape(x))


@dataclass(frozen=True)
class Deviation:
    """The built line's height deviation from its design, split into what the held points carry
    (``held_m`` at ``held_x_m``: into the static design) and the rest (:meth:`gap_m`: the contact
    gap); and the dropper-length errors [m]."""

    length_m: float
    profile_x_m: NDArray[np.float64] | None
    profile_m: NDArray[np.float64] | None
    random: tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]] | None
    held_x_m: NDArray[np.float64]
    held_m: NDArray[np.float64]
    dropper_errors_m: NDArray[np.float64]
    hold_wavelength_m: float            # lambda_c: shorter waves are not held by the droppers

    @property
    def has_gap(self) -> bool:
        return self.profile_m is not None or self.random is not None

    def deviation_m(self, x_m: NDArray[np.float64], long_only: bool = False) -> NDArray[np.float64]:
        """The height deviation d(x) of the contact wire [m] (0 outside the line); with
        ``long_only`` its long-wave part d_long, the share the held points carry."""
        x = np.asarray(x_m, dtype=float)
        d = np.zeros(x.shape)
        if self.profile_m is not None:
            if long_only:
                grid, long = _long_profile(self.profile_x_m, self.profile_m, self.length_m, self.hold_wavelength_m)
                d += np.interp(x, grid, long)
            else:
                d += np.interp(x, self.profile_x_m, self.profile_m)
        if self.random is not None:
            k, amp, phase = self.random
            if long_only:
                amp = amp * _hold_weight(k, self.hold_wavelength_m)
            d += _wave_sum(k, amp, phase, x)
        return np.where((x >= 0.0) & (x <= self.length_m), d, 0.0)

    def gap_m(self, x_m: NDArray[np.float64]) -> NDArray[np.float64]:
        """Offset of the wire's running surface in the contact gap [m] (+ up: the head must rise
        by it to touch): the deviation less what the held points carry."""
        x = np.asarray(x_m, dtype=float)
        held = np.interp(x, self.held_x_m, self.held_m)
        return np.where((x >= 0.0) & (x <= self.length_m), self.deviation_m(x) - held, 0.0)


def deviation(cat: CatenaryConfig, mesh: Mesh, held_nodes: NDArray[np.int64], nd: int) -> Deviation | None:
    """The line's :class:`Deviation` (None for a line built to its design). ``held_nodes`` are the
    nodes where the static design holds the contact wire (droppers, held supports); ``nd`` the
    number of droppers (stitch droppers included, after the others)."""
    ir = cat.irregularity
    if ir is None:
        return None
    if ir.droppers is None:
        errors = np.zeros(nd)
    elif ir.droppers.errors_mm is not None:
        errors = np.asarray(ir.droppers.errors_mm) * 1e-3
    else:
        errors = np.random.default_rng(ir.droppers.seed).normal(0.0, ir.droppers.sd_mm * 1e-3, nd)
    px = pm = None
    if ir.profile is not None:
        px = np.asarray(ir.profile.position_m, dtype=float)
        pm = np.asarray(ir.profile.deviation_mm, dtype=float) * 1e-3
    ends = mesh.support_nodes[[0, -1]]
    nodes = np.unique(np.concatenate([held_nodes, ends]))
    xh = mesh.x_m[nodes]
    lam_c = 2.0 * float(np.max(np.diff(xh)))
    dev = Deviation(length_m=cat.length_m, profile_x_m=px, profile_m=pm, random=_random_lines(cat),
                    held_x_m=xh, held_m=np.zeros(len(xh)), dropper_errors_m=errors, hold_wavelength_m=lam_c)
    if not dev.has_gap:
        return dev
    held = np.where(np.isin(nodes, ends), 0.0, dev.deviation_m(xh, long_only=True))   # the anchors hold the wire at 0
    return dataclasses.replace(dev, held_m=held)
