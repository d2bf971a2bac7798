r"""Compiled stages of the fast solver: B design points advance in lockstep, lane by lane.

Equations (see :mod:`pantocli.solve.common`)
--------------------------------------------
Per step, with the constant ``A = a0 M + (1 - alpha)(a1 C + K)`` (every dropper taut, no contact),
the new state ``u1`` solves ``A u1 + w1 f_nl(u1) = b`` (``w1 = 1 - alpha``) with

    f_nl(u) = - kd sum_{j in S} e_j d_j  +  kc sum_{p in P} delta_p g_p
    e_j = e0_j + d_j^T u    (dropper extension; S: slack droppers, e_j < 0)
    delta_p = g_p^T u - r_p (penetration of head p, less the running surface's offset r_p under
                             it; P: heads in contact, delta_p > 0)

``d_j`` picks messenger minus contact height at dropper j; ``g_p = e_head(p) - N(x_p)`` picks the
head height minus the Hermite interpolation of the wire height under it. With ``u0 = A^-1 b``,
``z_j = A^-1 d_j`` (precomputed) and ``z_p = A^-1 g_p`` (one solve per step: g moves)::

    u1 = u0 + w1 kd sum_S e_j z_j - w1 kc sum_P delta_p z_p

Taking ``d_i^T`` and ``g_q^T`` of this gives the small active-set system, size |S| + |P|::

    [ I - w1 kd DZ_SS      w1 kc GZ_PS^T   ] [ e_S     ]   [ e0_S + d_S^T u0 ]
    [ -w1 kd GZ_PS         I + w1 kc GG_PP ] [ delta_P ] = [ g_P^T u0 - r_P   ]

    DZ_ij = d_i^T z_j,   GZ_qj = g_q^T z_j = d_j^T z_q (A is symmetric),   GG_qp = g_q^T z_p

The signs: a slack dropper *removes* its taut force (-kd e d, and e < 0), contact *adds* a
force pushing head and wire apart. The set is iterated until it repeats (1.03 passes a step on
average); each lane iterates on its own, so a lane that needs more passes changes nothing in
another. ``GZ`` and ``GG`` need the wire part of g only at 4 unknowns; the head part contributes
``(A_p^-1)_00`` on the diagonal of GG.

Time integration in (p, q) form
-------------------------------
The right-hand side needs only ``p = a0 u + a2 v + a3 a`` and ``q = a1 u + c4 v + c5 a``::

    b = M p + w1 C q + w1 f - alpha r

so these are the state. From the new displacement u1::

    a1_ = a0 u1 - p                       (Newmark's acceleration update)
    v1  = a1 u1 - q                       (average acceleration: beta = 1/4, gamma = 1/2)
    v1  = s + dt gamma a1_,  s <- v1 + dt (1 - gamma) a1_     (HHT: s = v + dt (1 - gamma) a)
    p  <- a0 u1 + a2 v1 + a3 a1_,  q <- a1 u1 + c4 v1 + c5 a1_
    r  <- -(M a1_ + alpha r) / w1         (HHT only: from the weighted equilibrium)

The right-hand side in mass form
--------------------------------
With Rayleigh damping ``C = alpha_R M + beta_R K0`` (``K0``: K without the droppers' ``Kd``) and
``A = gamma M + kappa K0 + w1 Kd`` (``gamma = a0 + w1 a1 alpha_R``, ``kappa = w1 (1 + a1 beta_R)``),
C is a combination of M and A and a rest on the droppers' rows::

    C = c_M M + c_A A + R,   c_M = alpha_R - beta_R gamma / kappa,   c_A = beta_R / kappa,
    R = -(w1 beta_R / kappa) Kd

so ``b = M P + w1 R q + ...`` with ``P = p + w1 c_M q``, and ``u0 = A^-1 b + w1 c_A q``: the
pass reads M's values only (one multiply-add per entry, not two; C's per-lane values, which a
catenary variant streamed, are gone). The sweeps leave ``A^-1 b`` in y; ``w1 c_A q`` is added
where the solution is read: the active sets' few rows and the state update, which reads q there
anyway (added in the backward sweep instead, the extra stream of q made the sweep 1.2 - 1.5x
slower). The state carries P in place of p (p = P - w1 c_M q where the update needs it). Used on
the whole line (``Catenary.mform``, checked against the assembled C when the batch is set up: the
old form where it does not hold, :func:`pantocli.solve.fast.mass_form`); a moving window's cuts
change C otherwise than M and A (its dashpots), and keep the old form.

The state in deviation form
---------------------------
The catenary's unknowns are carried as their deviation ``d = u - u_s`` from the static start
``u_s`` (``K u_s + f_nl(u_s) = f``), its velocity and acceleration as they are. Then
``b = M p + w1 C q + w1 f_nl(u_s) - alpha r`` with p, q of d: the constant load is replaced by the
static start's own nonlinear force (the heads' contact at their start positions, a few rows:
``frow``, ``fval``), the droppers' extensions start from their static values (``e0``) and a head's
penetration reads the wire at ``u_s + d`` (``us``). The line ahead of the waves stays at zero
(to round-off: an implicit step spreads a decaying tail ahead, which each forward sweep drops
below ``FRONT_TOL`` of its scale, the line's front), which is what lets a step skip the rows not
yet in motion and a moving window hold the far field at its static state.

Rows solved
-----------
Each step solves rows ``[lo, hi)`` (``Window``): the whole line, or with ``run.moving_window`` the
rows from ``behind_m`` behind the last head to ``ahead_m`` ahead of the first
(:func:`pantocli.solve.common.window_rows`: on a line of tension sections, numbered section after
section, they take in whatever rows of the sections' ends lie between), with ``d = 0``
outside (the far field at its static state: an approximation, stated and tested against the
whole line). ``A``'s leading block ``[0, hi)`` has the leading rows of the whole line's factor
(exact); the block ``[lo, hi)`` differs from it in the rows just after ``lo``, which are
refactorised when ``lo`` moves (:func:`patch_factor`: the recursion meets the whole line's rows to
round-off within some 30 rows, and from there on they are used as they are). Rows ahead of ``hi``
have not moved (d = 0); rows that fall behind ``lo`` are frozen where they are, at rest, and
load the window through their stiffness coupling (:func:`freeze_rows`, in a pass of its own when
the window moves: inside the fused pass its five-row loop cost the single run 14 %). The droppers in
the active sets are those whose column lies inside the rows solved (a dropper across the edge
is held taut). ``lo`` moves in steps of :data:`WINDOW_QUANTUM` rows. That is the window with
``edges: fixed``; with ``edges: absorbing`` (the default, :mod:`pantocli.solve.edges`) the line is
cut at both ends instead: the wires' elements across an end are taken out of M's, C's and A's
values in the rows kept (changed in place, :func:`move_edges`), each cut wire ends in a dashpot
``sqrt(T mu)``, the rows outside load nothing (``Kb`` zero), and the end ``hi`` moves in whole
quanta too, its last rows refactorised (:func:`refactor_rows`).

Stages of a step
----------------
1. :func:`backward` -- ``u0 = L^-T D^-1 y`` (y: the forward-swept right-hand side).
2. :func:`contact_columns` -- ``z_p = A^-1 g_p`` for every contact at its new position (a
   contact per pantograph and contact wire: on a line of tension sections a head meets the
   wires of both sections through an overlap, each contact opening and closing on its own; the
   contacts of one head share its head unknown, so ``GG`` has ``(A_p^-1)_00`` wherever two
   contacts share a head).
3. :func:`active_sets` -- per lane: the small system above, the correction coefficients
   ``w1 kd e_j`` and ``w1 kc delta_p``, the recorded channels.
4. :func:`correct_rows` -- the corrections ``sum_s csl[s] z_s - sum_p cpc[p] z_p``, each column
   over its own rows; then :func:`update_rhs_forward` -- one pass over the rows: update the state
   at row i + 5, form the next right-hand side at row i (it needs rows i - 5 .. i + 5) and sweep
   it forward (``y = L^-1 b``) in place. Fusing the three keeps the pass to one read and one
   write of each lane array. The pass costs about the same per row for one lane as for eight
   (measured: 20 - 25 ns a row either way on the seed line, before the changes that named
   this): it is bound by the instructions a row takes, not by memory, which is why the
   corrections' per-row checks of every column (a fifth of the pass) moved out of it, and why
   the shared arrays are read through raw-pointer loads (:func:`pantocli.solve.simd.bload`).

Rows of a line built node by node
---------------------------------
With the unknowns numbered node by node, ``[w_c, t_c, w_m, t_m]`` (contact and messenger wire,
height and slope), an even row (a height) is coupled to nothing five rows back: ``A[i, i - 5]`` is
zero for even i, so the factor's ``L[i, i - 5]`` is too (Cholesky keeps A's envelope; a moving
window's refactorised rows and its cuts only change entries that are there). And M's rows have
five entries at fixed offsets, ``(-4, -3, 0, 4, 5)`` on an even row and ``(-5, -4, 0, 3, 4)`` on an
odd one (a height's and a slope's consistent mass with their own node's other unknown cancel on
elements of equal length). Both are checked on the arrays when a batch is set up
(:func:`pantocli.solve.fast.regular_rows`, ``Catenary.par``), never assumed: where they hold, the
fused pass and the backward sweep leave out the zero entry (a fifth of what a sweep reads at
those rows, the loads and the multiply-add) and the pass reads M's columns from the pattern, not
from the ELL indices. The results are the same to the bit: a dropped term was an exact zero,
and the one expression whose rounding would otherwise change with it is written as the fused
multiply-add the longer one compiled to (:func:`pantocli.solve.simd.fnmadd`).

Lanes: every lane array has shape (G, rows, L): G groups of L lanes (L = 1, 4 or 8, one
``Lanes(L)`` vector, :mod:`pantocli.solve.simd`); a row of a group is contiguous. Catenary data
is either shared by all lanes (arrays without the G and L axes: one factorisation, broadcast) or
per lane (with them: every lane its own factor); :func:`at` picks the right access when the
kernel is compiled, so one source serves both.
"""

from __future__ import annotations

from collections import namedtuple

import numpy as np
from numba import njit
from numba.extending import overload

from pantocli.model.contact import contact_geometry
from pantocli.solve.simd import absmax, absmin, bload, cycles, fnmadd, iat, load, maxabs, splat, store, zeros

_FM = {"contract"}      # fused multiply-add only; no reassociation

# grouped arrays the stages take (numba compiles one version per combination of shapes):
# catenary: U (n+5, 6) / (G, n+5, 5, L) unit factor by rows (per lane without column 0: :func:`at_u`);
#   dinv (n,) / (G, n, L); cols (n, K)
#   ELL pattern of M and C; Mv, Cv (n, K) / (G, n, K, L);
#   Zd (nd, W) / (nd, G, W, L) dropper columns A^-1 d_j on their supports, rows [dlo, dhi) only
#   (row i of column j at Zd[j, i - dlo[j]]); DZ (nd, nd) / (nd, nd, B); e0 (nd, B);
#   kd (B,); dm, dc (nd,) messenger / contact unknown of each dropper; sup (n_sup,) contact
#   unknown at each support (-1: anchor).
#   The state is the catenary's deviation from its static start (see "The state in deviation
#   form" above): f (k,) rows and (k, B) values of the static start's nonlinear force, the only
#   load; e0 the droppers' static extensions; us (G, n, L) the static start itself.
#   The mass form (``mform``, see "The right-hand side in mass form" above): cMw, cAw (B,) the lanes'
#   w1 c_M and w1 c_A; rrow, rcol (nr,) and rval (nr, B) the entries of w1 R, sorted by row.
#   par (2 + 2 m,): what the sweeps and the pass may take from a line built node by node (see "Rows
#   of a line built node by node" above): par[0] 1 where every even row's fifth factor entry is
#   zero (every lane's, every row's), par[1] = m runs [par[2 + 2 k], par[3 + 2 k]) of rows, sorted,
#   whose ELL columns are the regular pattern (mass form, K = 5).
Catenary = namedtuple("Catenary", "U dinv cols Mv Cv frow fval Zd dlo dhi DZ e0 kd dm dc sup us mform cMw cAw rrow rcol rval "
                                   "par")
# pantographs, per lane: Mp, Cp, Ainv (n_p, n_p, B); fp (n_p, B); kc (B,)
Pantographs = namedtuple("Pantographs", "Mp Cp Ainv fp kc")
# xn (n_nodes,) node positions; elem_dofs (n_el, 4), wire after wire; wn, we (n_wires + 1,) the
# node and element ranges of each contact wire; cp, cw (n_c,) each contact's pantograph and wire
# (n_c = n_pan * n_wires contacts); x (n_t, n_pan, B) head positions per step and lane (lanes
# may run at different speeds: their own positions, one time step); r (n_t, n_c, B) the
# running surface's offset under each contact, per lane (its line's irregularity; far up where
# the contact's wire does not reach the head)
Geometry = namedtuple("Geometry", "xn elem_dofs wn we cp cw x r")
# y (G, n, L) solve buffer; p, q (G, n, L) state; s, acc, res HHT state (or (1, 1, 1) unused);
# pp, pq, ps, pacc, pres (n_pan, n_p, B) the pantographs' state; u0p (n_pan, n_p, B)
State = namedtuple("State", "y p q s acc res pp pq ps pacc pres u0p")
# zc (n_c, n) / (n_c, G, n, L) contact columns, zero outside rows [zlo, zhi) (shared: every lane
# at the same positions on one factor; per lane otherwise); gidx, gval (n_c, 4, B) contact geometry;
# slack (nd, B), contact (n_c, B) active sets; cs (nd, B) dropper coefficients; csl (nd, B)
# and sl (nd,) the same for the droppers slack in some lane; cpc (n_c, B) contact coefficients;
# hpc (n_pan, B) their sum over each head's contacts; zlb, zhb (n_c, B) each lane's rows of a
# per-lane column on a shared factor (lanes at their own positions: their corrections are applied
# lane by lane over those rows, :func:`apply_lane_contacts`, and the fused pass skips them)
# dwin (3,): whether the droppers' first rows (Catenary.dlo) are sorted, and the range of droppers
# [a, b) whose first row lay in the rows solved last step (see :func:`active_sets`)
Work = namedtuple("Work", "zc zlo zhi gidx gval slack contact cs csl sl cpc hpc zlb zhb dwin")
# force, pen (n_t, n_c, B) contact force and penetration; head (n_t, n_pan, B); sup (n_t, n_sup, B);
# iters (B,) active-set passes; fail (B,) the step a lane failed at (-1: none); end (B,) the steps of
# each lane's run (a faster lane leaves the line earlier: from then on it is carried, not solved)
Records = namedtuple("Records", "force pen head sup iters fail end")
# the rows solved at each step, [lo[t], hi[t]) (the whole line, or a moving window: see "Rows
# solved" above); Ab, Kb (n, 6) / (G, n, 6, L) the bands of A and K by rows (Ab[i, k] = A[i, i - k]);
# Uf, dinvf the whole line's factor (cat.U and cat.dinv are patched at the window's start); at (2,)
# the rows now patched: first row and count; cpl (G, BAND, L) the frozen rows' stiffness coupling
# into the window's first five rows (:func:`freeze_rows`).
# Absorbing edges (:mod:`pantocli.solve.edges`; ``absorb`` False: none): klo, khi (n_t,) the cut at
# each step's start and end (-1: none); the cuts' entries ptr (n_cut + 1,), first (n_cut,), row, ell,
# col (a freed ELL slot's new column, -1: none), band (n_e,), deltas dM, dC, dA (n_e, B); cols0, Mv0,
# Cv0, Ab0 the pattern and values without a cut (cat.cols, cat.Mv, cat.Cv and Ab change in place);
# cur (2,) the cuts in place now (start, end)
Window = namedtuple("Window", "lo hi Ab Kb Uf dinvf at cpl absorb klo khi ptr first row ell col band dM dC dA "
                              "cols0 Mv0 Cv0 Ab0 cur")
BAND = 5                # half-bandwidth of the catenary matrices (node-by-node [w_c, t_c, w_m, t_m])


# ------------------------------------------------------------------------------------------------
# shared or per-lane access


def at(w, a, g, i, k):
    """Lanes of ``a`` at (row i, column k) for group g: a broadcast of ``a[i, k]`` when ``a`` is
    shared (2-D), the L values ``a[g, i, k, :]`` when it is per lane (4-D)."""
    raise NotImplementedError  # compiled only


@overload(at)
def _at(w, a, g, i, k):
    if a.ndim == 2:
        return lambda w, a, g, i, k: bload(w, a, i * a.shape[1] + k)
    if a.ndim == 4:
        def impl(w, a, g, i, k):
            return load(w, a, ((g * a.shape[1] + i) * a.shape[2] + k) * a.shape[3])
        return impl
    return None


def at_u(w, U, g, i, k):
    """Lanes of the unit factor at (row i, column k >= 1), ``L[i, i - k]``: a broadcast of
    ``U[i, k]`` when shared, (n + 5, 6); the L values ``U[g, i, k - 1, :]`` when per lane,
    (G, n + 5, 5, L): a per-lane factor leaves out column 0 (the unit diagonal, never read), a
    sixth of what the sweeps stream lane by lane. Either layout is read by its own width."""
    raise NotImplementedError  # compiled only


@overload(at_u)
def _at_u(w, U, g, i, k):
    if U.ndim == 2:
        return lambda w, U, g, i, k: bload(w, U, i * U.shape[1] + k + U.shape[1] - (BAND + 1))
    if U.ndim == 4:
        def impl(w, U, g, i, k):
            return load(w, U, ((g * U.shape[1] + i) * U.shape[2] + k + U.shape[2] - (BAND + 1)) * U.shape[3])
        return impl
    return None


def at1(w, a, g, i):
    """Lanes of a per-row array: ``a[i]`` broadcast (1-D, shared) or ``a[g, i, :]`` (3-D)."""
    raise NotImplementedError


@overload(at1)
def _at1(w, a, g, i):
    if a.ndim == 1:
        return lambda w, a, g, i: bload(w, a, i)
    if a.ndim == 3:
        return lambda w, a, g, i: load(w, a, (g * a.shape[1] + i) * a.shape[2])
    return None


# ------------------------------------------------------------------------------------------------
# band sweeps


@njit(cache=True, fastmath=_FM, inline="never")
def forward(w, U, y, g, start):
    """Forward sweep ``y <- L^-1 y`` of group g from row ``start`` (rows before it are zero).

    L is unit lower triangular with half-bandwidth 5 stored by rows, ``U[i, k] = L[i, i - k]``,
    shape (n + 5, 6) shared or (G, n + 5, 5, L) per lane (no column 0: :func:`at_u`); y has shape
    (G, n, L). The last five rows ride in registers and the nearest is applied last, so one
    multiply-add sits on the chain of dependent rows; the loop is unrolled by five so that the
    carried rows rotate by renaming.
    """
    n, L = y.shape[1], y.shape[2]
    o = g * n * L
    for i in range(start):
        store(y, o + i * L, zeros(w))
    c5 = zeros(w)
    c4 = zeros(w)
    c3 = zeros(w)
    c2 = zeros(w)
    c1 = zeros(w)
    i = start
    while i + 5 <= n:
        c5 = load(w, y, o + i * L) - at_u(w, U, g, i, 5) * c5 - at_u(w, U, g, i, 4) * c4 \
            - at_u(w, U, g, i, 3) * c3 - at_u(w, U, g, i, 2) * c2 - at_u(w, U, g, i, 1) * c1
        store(y, o + i * L, c5)
        i += 1
        c4 = load(w, y, o + i * L) - at_u(w, U, g, i, 5) * c4 - at_u(w, U, g, i, 4) * c3 \
            - at_u(w, U, g, i, 3) * c2 - at_u(w, U, g, i, 2) * c1 - at_u(w, U, g, i, 1) * c5
        store(y, o + i * L, c4)
        i += 1
        c3 = load(w, y, o + i * L) - at_u(w, U, g, i, 5) * c3 - at_u(w, U, g, i, 4) * c2 \
            - at_u(w, U, g, i, 3) * c1 - at_u(w, U, g, i, 2) * c5 - at_u(w, U, g, i, 1) * c4
        store(y, o + i * L, c3)
        i += 1
        c2 = load(w, y, o + i * L) - at_u(w, U, g, i, 5) * c2 - at_u(w, U, g, i, 4) * c1 \
            - at_u(w, U, g, i, 3) * c5 - at_u(w, U, g, i, 2) * c4 - at_u(w, U, g, i, 1) * c3
        store(y, o + i * L, c2)
        i += 1
        c1 = load(w, y, o + i * L) - at_u(w, U, g, i, 5) * c1 - at_u(w, U, g, i, 4) * c5 \
            - at_u(w, U, g, i, 3) * c4 - at_u(w, U, g, i, 2) * c3 - at_u(w, U, g, i, 1) * c2
        store(y, o + i * L, c1)
        i += 1
    # the last rows (fewer than five) in the plain rotating form
    a1 = y_row(w, y, o, i - 1, L, start)
    a2 = y_row(w, y, o, i - 2, L, start)
    a3 = y_row(w, y, o, i - 3, L, start)
    a4 = y_row(w, y, o, i - 4, L, start)
    a5 = y_row(w, y, o, i - 5, L, start)
    while i < n:
        t = load(w, y, o + i * L) - at_u(w, U, g, i, 5) * a5 - at_u(w, U, g, i, 4) * a4 \
            - at_u(w, U, g, i, 3) * a3 - at_u(w, U, g, i, 2) * a2 - at_u(w, U, g, i, 1) * a1
        store(y, o + i * L, t)
        a5, a4, a3, a2, a1 = a4, a3, a2, a1, t
        i += 1


@njit(cache=True, inline="always")
def y_row(w, y, o, i, L, start):
    """Row i of group storage, zero before ``start``."""
    if i < start:
        return zeros(w)
    return load(w, y, o + i * L)


@njit(cache=True, fastmath=_FM, inline="never")
def backward(w, U, dinv, y, g, lo, hi, z5):
    """Backward sweep with the diagonal scaling, ``y <- L^-T D^-1 y``, of group g in place, over
    the rows solved ``[lo, hi)`` (rows from hi on are zero).

    ``dinv = 1 / diag(D)``: shape (n,) shared or (G, n, L) per lane. The carried rows are the
    five below; the loop is unrolled by five as in :func:`forward`. With ``z5`` (every even row's
    fifth entry zero: "Rows of a line built node by node" above) a row whose row five above is
    even leaves that term out, unrolled by ten from an odd row so that every row's form is fixed.
    """
    n, L = y.shape[1], y.shape[2]
    o = g * n * L
    lo = max(lo, 0)     # rows are never negative: lets the compiler drop negative-index checks
    c5 = zeros(w)
    c4 = zeros(w)
    c3 = zeros(w)
    c2 = zeros(w)
    c1 = zeros(w)
    i = hi - 1
    if z5:
        # a row whose row five above is even leaves out L[i + 5, i] = 0, rounding as the whole row
        # did (fnmadd: the term next to it fused onto the scaled right-hand side)
        if i >= lo + 9 and (i & 1) == 0:
            t = at1(w, dinv, g, i) * load(w, y, o + i * L)
            store(y, o + i * L, t)     # the first row: nothing above it
            i -= 1
            c1 = t
        while i >= lo + 9:
            c5 = fnmadd(at_u(w, U, g, i + 4, 4), c4, at1(w, dinv, g, i) * load(w, y, o + i * L)) \
                - at_u(w, U, g, i + 3, 3) * c3 - at_u(w, U, g, i + 2, 2) * c2 - at_u(w, U, g, i + 1, 1) * c1
            store(y, o + i * L, c5)
            i -= 1
            c4 = at1(w, dinv, g, i) * load(w, y, o + i * L) - at_u(w, U, g, i + 5, 5) * c4 \
                - at_u(w, U, g, i + 4, 4) * c3 - at_u(w, U, g, i + 3, 3) * c2 - at_u(w, U, g, i + 2, 2) * c1 \
                - at_u(w, U, g, i + 1, 1) * c5
            store(y, o + i * L, c4)
            i -= 1
            c3 = fnmadd(at_u(w, U, g, i + 4, 4), c2, at1(w, dinv, g, i) * load(w, y, o + i * L)) \
                - at_u(w, U, g, i + 3, 3) * c1 - at_u(w, U, g, i + 2, 2) * c5 - at_u(w, U, g, i + 1, 1) * c4
            store(y, o + i * L, c3)
            i -= 1
            c2 = at1(w, dinv, g, i) * load(w, y, o + i * L) - at_u(w, U, g, i + 5, 5) * c2 \
                - at_u(w, U, g, i + 4, 4) * c1 - at_u(w, U, g, i + 3, 3) * c5 - at_u(w, U, g, i + 2, 2) * c4 \
                - at_u(w, U, g, i + 1, 1) * c3
            store(y, o + i * L, c2)
            i -= 1
            c1 = fnmadd(at_u(w, U, g, i + 4, 4), c5, at1(w, dinv, g, i) * load(w, y, o + i * L)) \
                - at_u(w, U, g, i + 3, 3) * c4 - at_u(w, U, g, i + 2, 2) * c3 - at_u(w, U, g, i + 1, 1) * c2
            store(y, o + i * L, c1)
            i -= 1
            c5 = at1(w, dinv, g, i) * load(w, y, o + i * L) - at_u(w, U, g, i + 5, 5) * c5 \
                - at_u(w, U, g, i + 4, 4) * c4 - at_u(w, U, g, i + 3, 3) * c3 - at_u(w, U, g, i + 2, 2) * c2 \
                - at_u(w, U, g, i + 1, 1) * c1
            store(y, o + i * L, c5)
            i -= 1
            c4 = fnmadd(at_u(w, U, g, i + 4, 4), c3, at1(w, dinv, g, i) * load(w, y, o + i * L)) \
                - at_u(w, U, g, i + 3, 3) * c2 - at_u(w, U, g, i + 2, 2) * c1 - at_u(w, U, g, i + 1, 1) * c5
            store(y, o + i * L, c4)
            i -= 1
            c3 = at1(w, dinv, g, i) * load(w, y, o + i * L) - at_u(w, U, g, i + 5, 5) * c3 \
                - at_u(w, U, g, i + 4, 4) * c2 - at_u(w, U, g, i + 3, 3) * c1 - at_u(w, U, g, i + 2, 2) * c5 \
                - at_u(w, U, g, i + 1, 1) * c4
            store(y, o + i * L, c3)
            i -= 1
            c2 = fnmadd(at_u(w, U, g, i + 4, 4), c1, at1(w, dinv, g, i) * load(w, y, o + i * L)) \
                - at_u(w, U, g, i + 3, 3) * c5 - at_u(w, U, g, i + 2, 2) * c4 - at_u(w, U, g, i + 1, 1) * c3
            store(y, o + i * L, c2)
            i -= 1
            c1 = at1(w, dinv, g, i) * load(w, y, o + i * L) - at_u(w, U, g, i + 5, 5) * c1 \
                - at_u(w, U, g, i + 4, 4) * c5 - at_u(w, U, g, i + 3, 3) * c4 - at_u(w, U, g, i + 2, 2) * c3 \
                - at_u(w, U, g, i + 1, 1) * c2
            store(y, o + i * L, c1)
            i -= 1
    else:
        while i >= lo + 4:
            c5 = at1(w, dinv, g, i) * load(w, y, o + i * L) - at_u(w, U, g, i + 5, 5) * c5 \
                - at_u(w, U, g, i + 4, 4) * c4 - at_u(w, U, g, i + 3, 3) * c3 - at_u(w, U, g, i + 2, 2) * c2 \
                - at_u(w, U, g, i + 1, 1) * c1
            store(y, o + i * L, c5)
            i -= 1
            c4 = at1(w, dinv, g, i) * load(w, y, o + i * L) - at_u(w, U, g, i + 5, 5) * c4 \
                - at_u(w, U, g, i + 4, 4) * c3 - at_u(w, U, g, i + 3, 3) * c2 - at_u(w, U, g, i + 2, 2) * c1 \
                - at_u(w, U, g, i + 1, 1) * c5
            store(y, o + i * L, c4)
            i -= 1
            c3 = at1(w, dinv, g, i) * load(w, y, o + i * L) - at_u(w, U, g, i + 5, 5) * c3 \
                - at_u(w, U, g, i + 4, 4) * c2 - at_u(w, U, g, i + 3, 3) * c1 - at_u(w, U, g, i + 2, 2) * c5 \
                - at_u(w, U, g, i + 1, 1) * c4
            store(y, o + i * L, c3)
            i -= 1
            c2 = at1(w, dinv, g, i) * load(w, y, o + i * L) - at_u(w, U, g, i + 5, 5) * c2 \
                - at_u(w, U, g, i + 4, 4) * c1 - at_u(w, U, g, i + 3, 3) * c5 - at_u(w, U, g, i + 2, 2) * c4 \
                - at_u(w, U, g, i + 1, 1) * c3
            store(y, o + i * L, c2)
            i -= 1
            c1 = at1(w, dinv, g, i) * load(w, y, o + i * L) - at_u(w, U, g, i + 5, 5) * c1 \
                - at_u(w, U, g, i + 4, 4) * c5 - at_u(w, U, g, i + 3, 3) * c4 - at_u(w, U, g, i + 2, 2) * c3 \
                - at_u(w, U, g, i + 1, 1) * c2
            store(y, o + i * L, c1)
            i -= 1
    a1 = y_row_back(w, y, o, i + 1, L, hi)
    a2 = y_row_back(w, y, o, i + 2, L, hi)
    a3 = y_row_back(w, y, o, i + 3, L, hi)
    a4 = y_row_back(w, y, o, i + 4, L, hi)
    a5 = y_row_back(w, y, o, i + 5, L, hi)
    while i >= lo:
        t = at1(w, dinv, g, i) * load(w, y, o + i * L) - at_u(w, U, g, i + 5, 5) * a5 \
            - at_u(w, U, g, i + 4, 4) * a4 - at_u(w, U, g, i + 3, 3) * a3 - at_u(w, U, g, i + 2, 2) * a2 \
            - at_u(w, U, g, i + 1, 1) * a1
        store(y, o + i * L, t)
        a5, a4, a3, a2, a1 = a4, a3, a2, a1, t
        i -= 1


@njit(cache=True, inline="always")
def y_row_back(w, y, o, i, L, n):
    if i >= n:
        return zeros(w)
    return load(w, y, o + i * L)


def at_z(w, z, s, g, i):
    """Lanes of column vector s (a dropper's or a head's ``A^-1 d``) at row i: ``z[s, i]``
    broadcast when shared (2-D), ``z[s, g, i, :]`` when per lane (4-D)."""
    raise NotImplementedError


@overload(at_z)
def _at_z(w, z, s, g, i):
    if z.ndim == 2:
        return lambda w, z, s, g, i: splat(w, z[s, i])
    if z.ndim == 4:
        return lambda w, z, s, g, i: load(w, z, ((s * z.shape[1] + g) * z.shape[2] + i) * z.shape[3])
    return None


def z_at(z, s, i, b, L):
    """``z[s, i]`` of lane b (shared 2-D, or per lane 4-D ``z[s, b // L, i, b % L]``)."""
    raise NotImplementedError


@overload(z_at)
def _z_at(z, s, i, b, L):
    if z.ndim == 2:
        return lambda z, s, i, b, L: z[s, i]
    if z.ndim == 4:
        return lambda z, s, i, b, L: z[s, b // L, i, b % L]
    return None


def lane_of(a, j, k, b):
    """``a[j, k]`` of lane b for small per-catenary tables: shared (2-D) or per lane (3-D)."""
    raise NotImplementedError


@overload(lane_of)
def _lane_of(a, j, k, b):
    if a.ndim == 2:
        return lambda a, j, k, b: a[j, k]
    if a.ndim == 3:
        return lambda a, j, k, b: a[j, k, b]
    return None


# ------------------------------------------------------------------------------------------------
# the fused pass: corrections, state update, right-hand side, forward sweep


@njit(cache=True, fastmath=_FM, inline="never")
def correct_rows(w, g, cat, cor, nsl, y, lo, hi):
    """Rows ``[lo, hi)`` of group g's uncorrected solution ``u0`` in ``y`` become ``u1``: the
    corrections of the slack droppers and of the contacts (stage 4), each over its own rows only
    (a column's support, a few hundred rows), before :func:`freeze_rows` and the fused pass read
    them. Every row gets its terms in the same order as before (the slack droppers in the order
    of ``cor.sl``, then the contacts), so the sums are the same to the bit; inside the fused pass
    these per-row checks of every column cost a fifth of the pass."""
    L = y.shape[2]
    B = y.shape[0] * L
    o = g * y.shape[1] * L
    lo = max(lo, 0)
    for k in range(nsl):
        s_ = cor.sl[k]
        c = load(w, cor.csl, k * B + g * L)
        d0 = cat.dlo[s_]
        for j in range(max(lo, d0), min(hi, cat.dhi[s_])):
            oj = o + j * L
            store(y, oj, load(w, y, oj) + c * at_z(w, cat.Zd, s_, g, j - d0))
    for k in range(cor.cpc.shape[0]):
        c = load(w, cor.cpc, k * B + g * L)
        for j in range(max(lo, cor.zlo[k]), min(hi, cor.zhi[k])):
            oj = o + j * L
            store(y, oj, load(w, y, oj) - c * at_z(w, cor.zc, k, g, j))


@njit(cache=True, fastmath=_FM, inline="never")
def freeze_rows(w, g, do_update, hht, cat, st, lo0, lo, hi, Kb, cpl):
    """The rows falling behind the moving window this step, ``[lo0, lo)``: frozen where they are.
    Their deviation stays in ``st.y`` (nothing writes rows before lo again), their velocity and
    acceleration are zero (p = q = 0), and the window's first five rows carry their stiffness
    coupling as a load, ``-w1 K[r, lo - 5:lo] d_frozen`` (``Kb``: K's band, as ``Window.Ab``),
    computed here into ``cpl[g]`` (constant until the window moves again). With p = q = 0 this is
    exactly the term the frozen rows add to the window's equations. Freezing (not zeroing) leaves
    no jump in the line at the window's edge, and an edge held still does no work on the waves
    that reach it (a clamp dragged along a vibrating wire does, and set the run unstable)."""
    y, p, q = st.y, st.p, st.q
    n, L = y.shape[1], y.shape[2]
    o = g * n * L
    lo0 = max(lo0, 0)
    if do_update:
        for j in range(lo0, min(lo, hi)):
            oj = o + j * L
            store(p, oj, zeros(w))
            store(q, oj, zeros(w))
            if hht:
                store(st.s, oj, zeros(w))
                store(st.acc, oj, zeros(w))
                store(st.res, oj, zeros(w))
    for i in range(BAND):
        r = lo + i
        t = zeros(w)
        for k in range(i + 1, min(BAND, r) + 1):
            t = t + at(w, Kb, g, r, k) * load(w, y, o + (r - k) * L)
        store(cpl, (g * BAND + i) * L, t)


@njit(cache=True, fastmath=_FM, inline="never")
def update_rhs_forward(w, g, do_update, hht, c, cat, st, lo, hi, cap, cpl, mform):
    """One pass over the rows of group g (see the module docstring, stage 4): the state update
    of the rows that moved this step, ``[lo, hi)`` (none after hi has left its static start),
    and the right-hand side of the next step from row lo, swept forward past hi until the swept
    values have fallen below :data:`FRONT_TOL` of their peak for five rows (or to ``cap``, the end
    of the line or of the moving window). Returns the next step's front: one past the last row
    swept above FRONT_TOL of the peak, and at least hi (rows with a state of their own).

    Reads the corrected solution ``u1`` from ``st.y`` (:func:`correct_rows`, called first);
    updates the state (p, q; and s, acc, res for HHT) five rows ahead of the right-hand side,
    which needs rows i - 5 .. i + 5; writes the forward-swept right-hand side of the next step
    back into ``st.y``. With ``do_update`` False (the first step) the state is taken as it is.
    Rows behind a moving window's start lo are :func:`freeze_rows`' (called first): their
    coupling into rows lo .. lo + 4 is ``cpl[g]``. With ``mform`` (a literal) the right-hand
    side is in mass form (module docstring): ``st.p`` holds P, only M's values are read, and the
    rest ``w1 R q`` is added on its rows.
    """
    a0, a1, a2, a3, c4, c5, dt, gamma, alpha = c
    w1 = 1.0 - alpha
    y, p, q = st.y, st.p, st.q
    n, L = y.shape[1], y.shape[2]
    B = y.shape[0] * L
    o = g * n * L
    lo = max(lo, 0)     # rows are never negative: lets the compiler drop negative-index checks
    cols, Mv, Cv, U = cat.cols, cat.Mv, cat.Cv, cat.U
    K = cols.shape[1]
    f1 = zeros(w)
    f2 = zeros(w)
    f3 = zeros(w)
    f4 = zeros(w)
    f5 = zeros(w)
    nf = cat.frow.shape[0]
    kf = 0          # the next row of the static start's force (sorted rows)
    while kf < nf and cat.frow[kf] < lo:
        kf += 1
    nr = cat.rrow.shape[0]
    kr = 0          # the next entry of the mass form's rest (sorted rows)
    while kr < nr and cat.rrow[kr] < lo:
        kr += 1
    cmw = load(w, cat.cMw, g * L)
    caw = load(w, cat.cAw, g * L)
    z5 = iat(cat.par, 0) != 0
    ng = iat(cat.par, 1)
    kg = 0          # the run of rows of the regular pattern now ahead or in use, [ra, rb) (sorted)
    while kg < ng and iat(cat.par, 3 + 2 * kg) <= lo:
        kg += 1
    ra = iat(cat.par, 2 + 2 * kg) if kg < ng else cap + BAND
    rb = iat(cat.par, 3 + 2 * kg) if kg < ng else cap + BAND
    pk = zeros(w)       # the running peak of the rows with a state (lane by lane)
    peak = 0.0
    quiet = 0
    last = hi - 1       # the last row swept above FRONT_TOL of the peak
    front = cap
    for j in range(lo, cap + BAND):
        if j < hi and do_update:
            oj = o + j * L
            q0 = load(w, q, oj)
            if mform:
                u1 = load(w, y, oj) + caw * q0      # corrected already (correct_rows); u1 = y + w1 c_A q
                acc = a0 * u1 - (load(w, p, oj) - cmw * q0)
            else:
                u1 = load(w, y, oj)          # corrected already (correct_rows)
                acc = a0 * u1 - load(w, p, oj)
            if hht:
                v1 = load(w, st.s, oj) + (dt * gamma) * acc
                store(st.s, oj, v1 + (dt * (1.0 - gamma)) * acc)
                store(st.acc, oj, acc)
            else:
                v1 = a1 * u1 - q0
            q1 = a1 * u1 + c4 * v1 + c5 * acc
            if mform:
                store(p, oj, (a0 * u1 + a2 * v1 + a3 * acc) + cmw * q1)
            else:
                store(p, oj, a0 * u1 + a2 * v1 + a3 * acc)
            store(q, oj, q1)
        r = j - BAND
        if r >= lo:
            orr = o + r * L
            # M p + w1 C q over the row's entries, in four partial sums: one running sum would be
            # a chain of 2 K dependent multiply-adds (measured 1.3x slower for the whole pass)
            m0 = zeros(w)
            m1 = zeros(w)
            d0 = zeros(w)
            d1 = zeros(w)
            k = 0
            rk = r * K
            # K == 5 (every line built node by node: five entries a row) written out: the single
            # run's pass 0.89x (the loop over k and its tail cost as much as the products there)
            if mform:
                if r >= rb:     # the next run (held in registers: the pass's stores could alias par)
                    kg += 1
                    ra = iat(cat.par, 2 + 2 * kg) if kg < ng else cap + BAND
                    rb = iat(cat.par, 3 + 2 * kg) if kg < ng else cap + BAND
                if K == 5 and r >= ra:
                    # a row of the line's regular pattern (see "Rows of a line built node by
                    # node" above): its columns are known, no index is read
                    sh = orr - (r & 1) * L
                    m0 = at(w, Mv, g, r, 0) * load(w, p, sh - 4 * L)
                    m1 = at(w, Mv, g, r, 1) * load(w, p, sh - 3 * L)
                    m0 = m0 + at(w, Mv, g, r, 2) * load(w, p, orr)
                    m1 = m1 + at(w, Mv, g, r, 3) * load(w, p, sh + 4 * L)
                    m0 = m0 + at(w, Mv, g, r, 4) * load(w, p, sh + 5 * L)
                elif K == 5:
                    m0 = at(w, Mv, g, r, 0) * load(w, p, o + iat(cols, rk) * L)
                    m1 = at(w, Mv, g, r, 1) * load(w, p, o + iat(cols, rk + 1) * L)
                    m0 = m0 + at(w, Mv, g, r, 2) * load(w, p, o + iat(cols, rk + 2) * L)
                    m1 = m1 + at(w, Mv, g, r, 3) * load(w, p, o + iat(cols, rk + 3) * L)
                    m0 = m0 + at(w, Mv, g, r, 4) * load(w, p, o + iat(cols, rk + 4) * L)
                else:
                    while k + 1 < K:
                        ca, cb = o + iat(cols, rk + k) * L, o + iat(cols, rk + k + 1) * L
                        m0 = m0 + at(w, Mv, g, r, k) * load(w, p, ca)
                        m1 = m1 + at(w, Mv, g, r, k + 1) * load(w, p, cb)
                        k += 2
                    if k < K:
                        m0 = m0 + at(w, Mv, g, r, k) * load(w, p, o + iat(cols, rk + k) * L)
                b = m0 + m1
                while kr < nr and iat(cat.rrow, kr) == r:
                    b = b + load(w, cat.rval, kr * B + g * L) * load(w, q, o + iat(cat.rcol, kr) * L)
                    kr += 1
            else:
                while k + 1 < K:
                    ca, cb = o + iat(cols, rk + k) * L, o + iat(cols, rk + k + 1) * L
                    m0 = m0 + at(w, Mv, g, r, k) * load(w, p, ca)
                    d0 = d0 + at(w, Cv, g, r, k) * load(w, q, ca)
                    m1 = m1 + at(w, Mv, g, r, k + 1) * load(w, p, cb)
                    d1 = d1 + at(w, Cv, g, r, k + 1) * load(w, q, cb)
                    k += 2
                if k < K:
                    ca = o + iat(cols, rk + k) * L
                    m0 = m0 + at(w, Mv, g, r, k) * load(w, p, ca)
                    d0 = d0 + at(w, Cv, g, r, k) * load(w, q, ca)
                b = (m0 + m1) + w1 * (d0 + d1)
            if r < lo + BAND:    # the frozen rows' stiffness coupling
                b = b - w1 * load(w, cpl, (g * BAND + r - lo) * L)
            while kf < nf and iat(cat.frow, kf) == r:
                b = b + w1 * load(w, cat.fval, kf * B + g * L)
                kf += 1
            if hht:
                ma = zeros(w)
                for k in range(K):
                    ma = ma + at(w, Mv, g, r, k) * load(w, st.acc, o + iat(cols, rk + k) * L)
                res = -(ma + alpha * load(w, st.res, orr)) * (1.0 / w1)
                store(st.res, orr, res)
                b = b - alpha * res
            # the rows two to five back are known early; only the nearest is on the chain
            if z5 and (r & 1) == 0:     # an even row's fifth entry is zero
                far = at_u(w, U, g, r, 4) * f4 + at_u(w, U, g, r, 3) * f3 + at_u(w, U, g, r, 2) * f2
            else:
                far = at_u(w, U, g, r, 5) * f5 + at_u(w, U, g, r, 4) * f4 + at_u(w, U, g, r, 3) * f3 \
                    + at_u(w, U, g, r, 2) * f2
            t = (b - far) - at_u(w, U, g, r, 1) * f1
            if r < hi:
                pk = maxabs(pk, t)      # off the chain of rows
            else:
                # the line ahead of the waves: what the implicit step spreads there decays row by
                # row; below FRONT_TOL of the peak (under round-off of the rows in motion) it is
                # zero, so the sweeps never run into subnormal numbers, and past hi + 5 (a zero
                # right-hand side) five zero rows end the pass: the rest is at its static start
                if r == hi or r == lo:
                    peak = absmin(pk)       # the smallest lane's peak (a lane's own scale at most)
                m = absmax(t)
                if m <= FRONT_TOL * peak:
                    t = zeros(w)
                    quiet += 1
                    if quiet >= BAND and r >= hi + BAND:
                        front = max(hi, last + 1)
                        store(y, orr, t)
                        break
                else:
                    last = r
                    quiet = 0
            store(y, orr, t)
            f5 = f4
            f4 = f3
            f3 = f2
            f2 = f1
            f1 = t
    return front


@njit(cache=True, fastmath=_FM)
def pantograph_update_rhs(do_update, hht, c, pan, st, cpc):
    """The pantographs' part of stage 4, per lane (a few unknowns): corrections
    ``-cpc[p] (A_p^-1)[:, 0]`` (``cpc[p]``: the sum over head p's contacts), the state update and
    ``u0_p = A_p^-1 b_p`` of the next step."""
    a0, a1, a2, a3, c4, c5, dt, gamma, alpha = c
    w1 = 1.0 - alpha
    npan, n_p, B = st.pp.shape
    bp = np.empty(n_p)
    for b in range(B):
        for pi in range(npan):
            if do_update:
                cc = cpc[pi, b]
                for i in range(n_p):
                    u1 = st.u0p[pi, i, b] - cc * pan.Ainv[i, 0, b]
                    acc = a0 * u1 - st.pp[pi, i, b]
                    if hht:
                        v1 = st.ps[pi, i, b] + dt * gamma * acc
                        st.ps[pi, i, b] = v1 + dt * (1.0 - gamma) * acc
                        st.pacc[pi, i, b] = acc
                    else:
                        v1 = a1 * u1 - st.pq[pi, i, b]
                    st.pp[pi, i, b] = a0 * u1 + a2 * v1 + a3 * acc
                    st.pq[pi, i, b] = a1 * u1 + c4 * v1 + c5 * acc
            for i in range(n_p):
                s = w1 * pan.fp[i, b]
                for j in range(n_p):
                    s += pan.Mp[i, j, b] * st.pp[pi, j, b] + w1 * pan.Cp[i, j, b] * st.pq[pi, j, b]
                if hht:
                    ma = 0.0
                    for j in range(n_p):
                        ma += pan.Mp[i, j, b] * st.pacc[pi, j, b]
                    res = -(ma + alpha * st.pres[pi, i, b]) / w1
                    st.pres[pi, i, b] = res
                    s -= alpha * res
                bp[i] = s
            for i in range(n_p):
                s = 0.0
                for j in range(n_p):
                    s += pan.Ainv[i, j, b] * bp[j]
                st.u0p[pi, i, b] = s


# ------------------------------------------------------------------------------------------------
# contact columns and the active sets


@njit(cache=True, fastmath=_FM)
def contact_columns(w, w_one, cat, geo, step, cor, end):
    """Stage 2: the contact geometry of every contact (head and wire) at this step and
    ``z_c = A^-1 g_c`` (the wire part). Shared columns (every lane at the same position on one
    factor): one single-lane solve. Per-lane columns (the lanes' own factors, or their own
    positions): one solve per lane group over the rows its lanes' columns need. None for a wire
    that does not reach the head, or a lane whose run has ended."""
    nct = geo.cp.shape[0]
    zc = cor.zc
    B = cor.gidx.shape[2]
    shared = zc.ndim == 2
    G = 1 if shared else zc.shape[1]
    L = B // G
    starts = np.empty(B, dtype=np.int64)    # rows of each lane's contact vector (-1: none)
    ends = np.empty(B, dtype=np.int64)
    for pi in range(nct):
        w_ = geo.cw[pi]
        xw = geo.xn[geo.wn[w_]:geo.wn[w_ + 1]]
        ed = geo.elem_dofs[geo.we[w_]:geo.we[w_ + 1]]
        zp = zc[pi]
        _clear(zp, cor.zlo[pi], cor.zhi[pi], cor.zlb[pi], cor.zhb[pi])
        starts[:] = -1
        ends[:] = -1
        for b in range(1 if shared else B):
            if step >= end[b]:
                for k in range(4):
                    cor.gidx[pi, k, b] = -1
                    cor.gval[pi, k, b] = 0.0
                continue
            idx, val = contact_geometry(xw, ed, geo.x[step, geo.cp[pi], b])
            for k in range(4):
                cor.gidx[pi, k, b] = idx[k]
                cor.gval[pi, k, b] = val[k]
                if idx[k] >= 0:
                    if starts[b] < 0 or idx[k] < starts[b]:
                        starts[b] = idx[k]
                    ends[b] = max(ends[b], idx[k])
            _fill_contact_column(zp, idx, val, b // L, b % L)
        if shared:
            for b in range(1, B):
                for k in range(4):
                    cor.gidx[pi, k, b] = cor.gidx[pi, k, 0]
                    cor.gval[pi, k, b] = cor.gval[pi, k, 0]
        cor.zlo[pi], cor.zhi[pi] = _contact_solve(w, w_one, cat.U, cat.dinv, zp, starts, ends, cor.zlb[pi],
                                                  cor.zhb[pi])


def _contact_solve(w, w_one, U, dinv, zp, starts, ends, zlb, zhb):
    """``zp <- A^-1 zp`` for a contact vector (nonzero in rows starts[b]..ends[b] of lane b; -1:
    none) on its support only; returns the rows [lo, hi) outside which the result is zero. One
    scalar solve when the column is shared (zp is 1-D); per-lane columns (zp is (G, n, L)) on a
    shared factor: one scalar solve per lane (lanes at different positions would otherwise sweep
    every row between them); on the lanes' own factors: one vector solve per lane group over
    the rows its lanes need."""
    raise NotImplementedError


@overload(_contact_solve)
def _contact_solve_impl(w, w_one, U, dinv, zp, starts, ends, zlb, zhb):
    if zp.ndim == 1:
        def impl(w, w_one, U, dinv, zp, starts, ends, zlb, zhb):
            if starts[0] < 0:
                return 0, 0
            return solve_local(w_one, U, dinv, zp.reshape((1, zp.shape[0], 1)), 0, 0, starts[0], ends[0])
        return impl
    if zp.ndim == 3 and U.ndim == 2:
        def impl(w, w_one, U, dinv, zp, starts, ends, zlb, zhb):
            G, L = zp.shape[0], zp.shape[2]
            for b in range(G * L):
                zlb[b], zhb[b] = 0, 0
                if starts[b] >= 0:
                    zlb[b], zhb[b] = solve_local(w_one, U, dinv, zp, b // L, b % L, starts[b], ends[b])
            return 0, 0      # the fused pass leaves these columns to apply_lane_contacts
        return impl
    if zp.ndim == 3:
        def impl(w, w_one, U, dinv, zp, starts, ends, zlb, zhb):
            G, L = zp.shape[0], zp.shape[2]
            lo, hi = zp.shape[1], 0
            for g in range(G):
                s0, e0 = -1, -1
                for b in range(g * L, (g + 1) * L):
                    if starts[b] >= 0:
                        s0 = starts[b] if s0 < 0 else min(s0, starts[b])
                        e0 = max(e0, ends[b])
                if s0 < 0:
                    continue
                a, c = solve_local(w, U, dinv, zp, g, 0, s0, e0)
                lo, hi = min(lo, a), max(hi, c)
            if hi == 0:
                return 0, 0
            return lo, hi
        return impl
    return None


# Below this fraction of its peak, a column of A^-1 is dropped: A = a0 M + ... is dominated by
# the mass term, so A^-1 g decays exponentially away from the head (some 40 orders of magnitude
# over 20 m at dt = 1 ms on the seed line) and the tail is far below round-off of the state it
# corrects. Without the cut the tail also runs through subnormal numbers, which cost some 100
# cycles an operation (measured: the contact solve took 70 us instead of 26).
TAIL = 1e-30

# Below this fraction of the scale (the smallest lane's peak) a row of the forward-swept right-hand side
# beyond the rows in motion is zero, and five such rows end the sweep (:func:`update_rhs_forward`):
# 1e-18 lies below round-off of the rows in motion. What an implicit step spreads ahead of the
# waves decays row by row; held exactly (the state is the deviation from the static start) it
# would be swept to the end of the line at every step.
FRONT_TOL = 1e-18


@njit(cache=True, fastmath=_FM, inline="never")
def solve_local(w, U, dinv, y, g, ln, start, end):
    """``y <- A^-1 y`` for a right-hand side that is zero outside rows start..end, swept only
    while the result is above ``TAIL`` times its peak (five quiet rows end a sweep: the chain
    carries five). Group g, from lane ``ln`` on (``w`` lanes: one lane of a per-lane column is
    swept alone on a shared factor). Returns [lo, hi): rows outside hold zeros (the right-hand
    side's)."""
    n, L = y.shape[1], y.shape[2]
    o = g * n * L + ln
    c5 = zeros(w)
    c4 = zeros(w)
    c3 = zeros(w)
    c2 = zeros(w)
    c1 = zeros(w)
    peak = 0.0
    quiet = 0
    i = start
    while i < n and quiet < 5:
        t = load(w, y, o + i * L) - at_u(w, U, g, i, 5) * c5 - at_u(w, U, g, i, 4) * c4 \
            - at_u(w, U, g, i, 3) * c3 - at_u(w, U, g, i, 2) * c2
        t = t - at_u(w, U, g, i, 1) * c1
        store(y, o + i * L, t)
        m = absmax(t)
        peak = max(peak, m)
        quiet = quiet + 1 if (i > end and m <= TAIL * peak) else 0
        c5, c4, c3, c2, c1 = c4, c3, c2, c1, t
        i += 1
    hi = i
    c5 = zeros(w)
    c4 = zeros(w)
    c3 = zeros(w)
    c2 = zeros(w)
    c1 = zeros(w)
    peak = 0.0
    quiet = 0
    i = hi - 1
    while i >= 0 and quiet < 5:
        t = at1(w, dinv, g, i) * load(w, y, o + i * L) - at_u(w, U, g, i + 5, 5) * c5 \
            - at_u(w, U, g, i + 4, 4) * c4 - at_u(w, U, g, i + 3, 3) * c3 - at_u(w, U, g, i + 2, 2) * c2
        t = t - at_u(w, U, g, i + 1, 1) * c1
        store(y, o + i * L, t)
        m = absmax(t)
        peak = max(peak, m)
        quiet = quiet + 1 if (i < start and m <= TAIL * peak) else 0
        c5, c4, c3, c2, c1 = c4, c3, c2, c1, t
        i -= 1
    return i + 1, hi


def _fill_contact_column(zp, idx, val, g, ln):
    """Add the wire part of one contact vector: to the shared column (1-D), or to lane ``ln`` of
    group ``g`` (3-D)."""
    raise NotImplementedError


@overload(_fill_contact_column)
def _fill_impl(zp, idx, val, g, ln):
    if zp.ndim == 1:
        def impl(zp, idx, val, g, ln):
            for k in range(4):
                if idx[k] >= 0:
                    zp[idx[k]] += val[k]
        return impl
    if zp.ndim == 3:
        def impl(zp, idx, val, g, ln):
            for k in range(4):
                if idx[k] >= 0:
                    zp[g, idx[k], ln] += val[k]
        return impl
    return None


def _clear(zp, lo, hi, zlb, zhb):
    """Zero a contact column's previous support: rows [lo, hi), and each lane's own rows."""
    raise NotImplementedError


@overload(_clear)
def _clear_impl(zp, lo, hi, zlb, zhb):
    if zp.ndim == 1:
        def impl(zp, lo, hi, zlb, zhb):
            zp[lo:hi] = 0.0
        return impl
    if zp.ndim == 3:
        def impl(zp, lo, hi, zlb, zhb):
            zp[:, lo:hi, :] = 0.0
            L = zp.shape[2]
            for b in range(zlb.shape[0]):
                zp[b // L, zlb[b]:zhb[b], b % L] = 0.0
        return impl
    return None


def apply_lane_contacts(y, zc, cpc, zlb, zhb):
    """Contact corrections ``u1 -= cpc z_c`` of the per-lane columns on a shared factor, lane by
    lane over each lane's own rows (before the fused pass, which skips these columns). Nothing
    for shared columns."""
    raise NotImplementedError


@overload(apply_lane_contacts)
def _apply_lane_contacts(y, zc, cpc, zlb, zhb):
    if zc.ndim != 4:
        return lambda y, zc, cpc, zlb, zhb: None

    def impl(y, zc, cpc, zlb, zhb):
        L = y.shape[2]
        for pi in range(zc.shape[0]):
            for b in range(zlb.shape[1]):
                c = cpc[pi, b]
                if c == 0.0:
                    continue
                g, ln = b // L, b % L
                for j in range(zlb[pi, b], zhb[pi, b]):
                    y[g, j, ln] -= c * zc[pi, g, j, ln]
    return impl


@njit(cache=True)
def _solve_small(A, rhs, m):
    """Gaussian elimination with partial pivoting on the leading m x m block, in place; the
    solution is left in ``rhs[:m]``. False when the system is singular."""
    for k in range(m):
        piv = k
        best = abs(A[k, k])
        for i in range(k + 1, m):
            if abs(A[i, k]) > best:
                best = abs(A[i, k])
                piv = i
        if best == 0.0 or not np.isfinite(best):
            return False
        if piv != k:
            for j in range(m):
                A[k, j], A[piv, j] = A[piv, j], A[k, j]
            rhs[k], rhs[piv] = rhs[piv], rhs[k]
        for i in range(k + 1, m):
            f = A[i, k] / A[k, k]
            if f != 0.0:
                for j in range(k, m):
                    A[i, j] -= f * A[k, j]
                rhs[i] -= f * rhs[k]
    for k in range(m - 1, -1, -1):
        s = rhs[k]
        for j in range(k + 1, m):
            s -= A[k, j] * rhs[j]
        rhs[k] = s / A[k, k]
    return True


@njit(cache=True, fastmath=_FM)
def active_sets(c, cat, pan, geo, st, cor, rec, step, max_iter, lo, hi):
    """Stage 3, per lane: the small active-set system, iterated until the set repeats; the
    correction coefficients of stage 4; the recorded channels (the catenary's as deviations
    from the static start). A lane whose set does not settle (or whose numbers are not finite)
    is marked failed at this step and left out from then on. The droppers taking part are those
    whose column lies inside the rows solved ``[lo, hi)``; the others are held taut."""
    alpha = c[8]
    w1 = 1.0 - alpha
    y = st.y
    L = y.shape[2]
    B = y.shape[0] * L
    nd = cat.dm.shape[0]
    npan = cor.gidx.shape[0]      # contacts (head, wire)
    nhead = cor.hpc.shape[0]
    cp = geo.cp
    m_max = nd + npan
    A = np.empty((m_max, m_max))
    rhs = np.empty(m_max)
    S = np.empty(nd, dtype=np.int64)
    P = np.empty(npan, dtype=np.int64)
    gu0 = np.empty(npan)
    du0 = np.empty(nd)
    GZ = np.empty((npan, nd))     # g_q^T z_j (= d_j^T z_q)
    GG = np.empty((npan, npan))   # g_q^T z_p
    e_all = np.empty(nd)
    W = np.empty(nd, dtype=np.int64)    # the droppers inside the rows solved: the only ones that may go slack
    delta = np.empty(npan)
    gidx, gval = cor.gidx, cor.gval
    for b in range(B):
        cor.cpc[:, b] = 0.0
        cor.hpc[:, b] = 0.0
    # the droppers whose first row lies in [lo, hi): on sorted first rows a range [a, b) found by
    # bisection, so that a step's cost does not grow with the line beyond the rows solved (a
    # moving window on a long line). Coefficients and slack flags are only ever set for the
    # droppers of the step's W, so clearing the union of last step's range and this one's leaves
    # every other dropper as the full sweep over all of them did (zero, taut); W in dropper order.
    if cor.dwin[0] != 0:
        a = np.searchsorted(cat.dlo, lo)
        bb = np.searchsorted(cat.dlo, hi)
    else:
        a, bb = 0, nd
    nw = 0
    for j in range(min(a, cor.dwin[1]), max(bb, cor.dwin[2])):
        cor.cs[j, :] = 0.0
        if a <= j < bb and lo <= cat.dlo[j] and cat.dhi[j] <= hi:
            W[nw] = j
            nw += 1
        else:
            cor.slack[j, :] = False
    cor.dwin[1] = a
    cor.dwin[2] = bb
    for b in range(B):
        if rec.fail[b] >= 0 or step >= rec.end[b]:
            continue
        g, ln = b // L, b % L
        kd = cat.kd[b]
        kc = pan.kc[b]
        # right-hand sides and the coupling terms of this lane
        for q in range(npan):
            s = st.u0p[cp[q], 0, b]
            for k in range(4):
                ii = gidx[q, k, b]
                if ii >= 0:
                    s += gval[q, k, b] * (y[g, ii, ln] + cat.cAw[b] * st.q[g, ii, ln] + cat.us[g, ii, ln])
            gu0[q] = s - geo.r[step, q, b]
            for jw in range(nw):
                j = W[jw]
                s = 0.0
                for k in range(4):
                    ii = gidx[q, k, b]
                    if ii >= 0 and cat.dlo[j] <= ii < cat.dhi[j]:     # the column's support only
                        s += gval[q, k, b] * z_at(cat.Zd, j, ii - cat.dlo[j], b, L)
                GZ[q, j] = s
            for pp in range(npan):
                s = pan.Ainv[0, 0, b] if cp[pp] == cp[q] else 0.0
                for k in range(4):
                    if gidx[q, k, b] >= 0:
                        s += gval[q, k, b] * z_at(cor.zc, pp, gidx[q, k, b], b, L)
                GG[q, pp] = s
        for jw in range(nw):
            j = W[jw]
            du0[j] = cat.e0[j, b] + (y[g, cat.dm[j], ln] + cat.cAw[b] * st.q[g, cat.dm[j], ln]) \
                - (y[g, cat.dc[j], ln] + cat.cAw[b] * st.q[g, cat.dc[j], ln])
        converged = False
        ns = 0
        npc = 0
        for _it in range(max_iter):
            rec.iters[b] += 1
            ns = 0
            for jw in range(nw):
                j = W[jw]
                if cor.slack[j, b]:
                    S[ns] = j
                    ns += 1
            npc = 0
            for q in range(npan):
                if cor.contact[q, b]:
                    P[npc] = q
                    npc += 1
            m = ns + npc
            for ii in range(ns):
                i = S[ii]
                rhs[ii] = du0[i]
                for jj in range(ns):
                    A[ii, jj] = (1.0 if ii == jj else 0.0) - w1 * kd * lane_of(cat.DZ, i, S[jj], b)
                for pp in range(npc):
                    A[ii, ns + pp] = w1 * kc * GZ[P[pp], i]
            for qq in range(npc):
                q = P[qq]
                rhs[ns + qq] = gu0[q]
                for jj in range(ns):
                    A[ns + qq, jj] = -w1 * kd * GZ[q, S[jj]]
                for pp in range(npc):
                    A[ns + qq, ns + pp] = (1.0 if qq == pp else 0.0) + w1 * kc * GG[q, P[pp]]
            if m > 0 and not _solve_small(A, rhs, m):
                break
            for iw in range(nw):
                i = W[iw]
                s = du0[i]
                for jj in range(ns):
                    s += w1 * kd * rhs[jj] * lane_of(cat.DZ, i, S[jj], b)
                for pp in range(npc):
                    s -= w1 * kc * rhs[ns + pp] * GZ[P[pp], i]
                e_all[i] = s
            for q in range(npan):
                s = gu0[q]
                for jj in range(ns):
                    s += w1 * kd * rhs[jj] * GZ[q, S[jj]]
                for pp in range(npc):
                    s -= w1 * kc * rhs[ns + pp] * GG[q, P[pp]]
                delta[q] = s
            same = True
            for iw in range(nw):
                i = W[iw]
                sl_ = e_all[i] < 0.0
                if sl_ != cor.slack[i, b]:
                    same = False
                cor.slack[i, b] = sl_
            for q in range(npan):
                if (delta[q] > 0.0) != cor.contact[q, b]:
                    same = False
                cor.contact[q, b] = delta[q] > 0.0
            if same:
                converged = True
                break
        finite = True
        for q in range(npan):
            finite = finite and np.isfinite(delta[q]) and np.isfinite(gu0[q])
        if not converged or not finite:
            rec.fail[b] = step
            for jw in range(nw):
                cor.slack[W[jw], b] = False
            continue
        # corrections of stage 4 (the solution of the last pass belongs to the set S, P)
        for jj in range(ns):
            cor.cs[S[jj], b] = w1 * kd * rhs[jj]
        for pp in range(npc):
            cor.cpc[P[pp], b] = w1 * kc * rhs[ns + pp]
        for q in range(npan):
            cor.hpc[cp[q], b] += cor.cpc[q, b]
        # recorded channels of the corrected state
        for q in range(npan):
            rec.force[step, q, b] = kc * delta[q] if delta[q] > 0.0 else 0.0
            rec.pen[step, q, b] = delta[q]
        for hd in range(nhead):
            rec.head[step, hd, b] = st.u0p[hd, 0, b] - cor.hpc[hd, b] * pan.Ainv[0, 0, b]
        for si in range(cat.sup.shape[0]):
            i = cat.sup[si]
            if i < 0:
                rec.sup[step, si, b] = 0.0
                continue
            s = y[g, i, ln] + cat.cAw[b] * st.q[g, i, ln]
            for jj in range(ns):
                sj = S[jj]
                if cat.dlo[sj] <= i < cat.dhi[sj]:
                    s += cor.cs[sj, b] * z_at(cat.Zd, sj, i - cat.dlo[sj], b, L)
            for q in range(npan):
                s -= cor.cpc[q, b] * z_at(cor.zc, q, i, b, L)
            rec.sup[step, si, b] = s
    # droppers slack in some lane: their columns enter stage 4 with per-lane coefficients
    m = 0
    for jw in range(nw):
        j = W[jw]
        anyslack = False
        for b in range(B):
            if cor.cs[j, b] != 0.0:
                anyslack = True
        if anyslack:
            cor.sl[m] = j
            for b in range(B):
                cor.csl[m, b] = cor.cs[j, b]
            m += 1
    return m


# ------------------------------------------------------------------------------------------------
# the time loop


# stages of the breakdown kept in ``prof`` (cycles, summed over the steps)
STAGES = ("backward sweep", "contact columns", "active sets", "update + rhs + forward sweep", "pantographs")


WINDOW_QUANTUM = 32     # rows (8 nodes, 2 m at the seed's 0.25 m elements) the window's start moves by
PATCH_TOL = 4e-15       # a refactorised row equal to the whole line's within this (relative) ends the patch
PATCH_MAX = 4096        # rows refactorised at most


@njit(cache=True, inline="always")
def _factor_row(Ab, U, dinv, lo, i, cu):
    """Row i of the LDL^T factor of ``A[lo:, lo:]`` from the rows before it (2-D views of one
    lane; U holds column k at ``k + cu``); returns the pivot d."""
    for k in range(BAND, 0, -1):
        j = i - k
        if j < lo:
            U[i, k + cu] = 0.0
            continue
        v = Ab[i, k]
        for m in range(k + 1, BAND + 1):
            if i - m < lo:
                break
            v -= U[i, m + cu] * U[j, m - k + cu] / dinv[i - m]
        U[i, k + cu] = v * dinv[j]
    d = Ab[i, 0]
    for m in range(1, BAND + 1):
        if i - m < lo:
            break
        d -= U[i, m + cu] * U[i, m + cu] / dinv[i - m]
    dinv[i] = 1.0 / d
    return d


@njit(cache=True)
def _patch_one(Ab, U, dinv, Uf, dinvf, lo):
    """Rows ``lo, lo + 1, ...`` of the LDL^T factor of ``A[lo:, lo:]`` (2-D views of one lane)
    written into U and dinv, until five rows in a row equal the whole line's (``Uf``, ``dinvf``)
    to :data:`PATCH_TOL`; returns the number of rows written. U and Uf hold column k at
    ``k + cu``: cu = 0 for the shared layout (6 columns), -1 for a lane's (5, :func:`at_u`)."""
    n = dinv.shape[0]
    cu = U.shape[1] - (BAND + 1)
    i = lo
    same = 0
    while i < n and i - lo < PATCH_MAX and same < 5:
        d = _factor_row(Ab, U, dinv, lo, i, cu)
        scale = 0.0
        for k in range(1, BAND + 1):
            if i - k >= lo:
                scale = max(scale, abs(Uf[i, k + cu]))
        ok = abs(d * dinvf[i] - 1.0) <= PATCH_TOL
        for k in range(1, BAND + 1):
            ok = ok and abs(U[i, k + cu] - Uf[i, k + cu]) <= PATCH_TOL * scale
        same = same + 1 if ok else 0
        i += 1
    return i - lo


@njit(cache=True)
def _rows_one(Ab, U, dinv, lo, a, b):
    """Rows ``[a, b)`` of the factor of ``A[lo:, lo:]`` from the rows before a (one lane's views)."""
    cu = U.shape[1] - (BAND + 1)
    for i in range(a, b):
        _factor_row(Ab, U, dinv, lo, i, cu)


def refactor_rows(U, dinv, win, lo, a, b):
    """Rows ``[a, b)`` of the factor of the window's block ``A[lo:, lo:]`` refactorised from
    ``win.Ab``, every lane of a per-lane factor on its own (a moving window's absorbing end)."""
    raise NotImplementedError


@overload(refactor_rows)
def _refactor_rows(U, dinv, win, lo, a, b):
    if U.ndim == 2:
        def impl(U, dinv, win, lo, a, b):
            _rows_one(win.Ab, U, dinv, lo, a, b)
        return impl

    def impl4(U, dinv, win, lo, a, b):
        for g in range(U.shape[0]):
            for ln in range(U.shape[3]):
                _rows_one(win.Ab[g, :, :, ln], U[g, :, :, ln], dinv[g, :, ln], lo, a, b)
    return impl4


def set_entry(a, a0, r, k, d, e, on, moved):
    """``a[r, k]`` (every lane's) back to ``a0``'s value, or where ``on`` the cut's: ``a0``'s plus
    the delta ``d[e]`` of its lane, or the delta alone in a slot the cut ``moved`` to a column of
    its own (shared arrays take lane 0's delta: their lanes' catenaries are one)."""
    raise NotImplementedError


@overload(set_entry)
def _set_entry(a, a0, r, k, d, e, on, moved):
    if a.ndim == 2:
        def impl(a, a0, r, k, d, e, on, moved):
            if not on:
                a[r, k] = a0[r, k]
            elif moved:
                a[r, k] = d[e, 0]
            else:
                a[r, k] = a0[r, k] + d[e, 0]
        return impl

    def impl4(a, a0, r, k, d, e, on, moved):
        L = a.shape[3]
        for g in range(a.shape[0]):
            for ln in range(L):
                if not on:
                    a[g, r, k, ln] = a0[g, r, k, ln]
                elif moved:
                    a[g, r, k, ln] = d[e, g * L + ln]
                else:
                    a[g, r, k, ln] = a0[g, r, k, ln] + d[e, g * L + ln]
    return impl4


@njit(cache=True)
def set_cut(cat, win, kc, on):
    """Put cut ``kc``'s changes into M's, C's and A's values (``on``) or take them out."""
    for e in range(win.ptr[kc], win.ptr[kc + 1]):
        r, k, kb, mc = win.row[e], win.ell[e], win.band[e], win.col[e]
        moved = mc >= 0
        if moved:
            cat.cols[r, k] = mc if on else win.cols0[r, k]
        set_entry(cat.Mv, win.Mv0, r, k, win.dM, e, on, moved)
        set_entry(cat.Cv, win.Cv0, r, k, win.dC, e, on, moved)
        if kb >= 0:
            set_entry(win.Ab, win.Ab0, r, kb, win.dA, e, on, False)


@njit(cache=True)
def move_edges(cat, win, step):
    """The window's absorbing edges where step ``step`` has them: the cuts changed, the factor
    patched at the start (:func:`patch_factor`, from the cut block's A) and refactorised at the end
    from the first row either cut changes."""
    kr, kf = win.klo[step], win.khi[step]
    cr, cf = win.cur[0], win.cur[1]
    a = -1
    again = False
    if kf != cf and cf >= 0:
        set_cut(cat, win, cf, False)
        a = win.first[cf]
    if kr != cr:
        if cr >= 0:
            set_cut(cat, win, cr, False)
        if kr >= 0:
            set_cut(cat, win, kr, True)
        reach = win.at[0] + win.at[1]           # the rows the last patch wrote (put back now)
        patch_factor(cat.U, cat.dinv, win, win.lo[step])
        win.cur[0] = kr
        reach = max(reach, win.at[0] + win.at[1])
        if kf >= 0 and reach > win.first[kf]:
            # the start's patch ran into the end's rows (a short window): refactorise from there
            a = win.first[kf] if a < 0 else min(a, win.first[kf])
            again = True
    if kf != cf or again:
        if kf >= 0 and kf != cf:
            set_cut(cat, win, kf, True)
            a = win.first[kf] if a < 0 else min(a, win.first[kf])
        if a >= 0:
            refactor_rows(cat.U, cat.dinv, win, win.lo[step], a, win.hi[step])
        win.cur[1] = kf


def patch_factor(U, dinv, win, lo):
    """Put back the whole line's factor in the rows patched last, then refactorise the rows after
    ``lo`` for the block ``A[lo:, lo:]`` (nothing for lo = 0: the leading block's factor is the
    whole line's), every lane of a per-lane factor on its own."""
    raise NotImplementedError


@overload(patch_factor)
def _patch_factor(U, dinv, win, lo):
    if U.ndim == 2:
        def impl(U, dinv, win, lo):
            a, m = win.at[0], win.at[1]
            U[a:a + m, :] = win.Uf[a:a + m, :]
            dinv[a:a + m] = win.dinvf[a:a + m]
            win.at[0] = lo
            win.at[1] = 0
            if lo > 0:
                win.at[1] = _patch_one(win.Ab, U, dinv, win.Uf, win.dinvf, lo)
        return impl

    def impl4(U, dinv, win, lo):
        a, m = win.at[0], win.at[1]
        U[:, a:a + m, :, :] = win.Uf[:, a:a + m, :, :]
        dinv[:, a:a + m, :] = win.dinvf[:, a:a + m, :]
        win.at[0] = lo
        win.at[1] = 0
        if lo > 0:
            for g in range(U.shape[0]):
                for ln in range(U.shape[3]):
                    m = _patch_one(win.Ab[g, :, :, ln], U[g, :, :, ln], dinv[g, :, ln], win.Uf[g, :, :, ln],
                                   win.dinvf[g, :, ln], lo)
                    win.at[1] = max(win.at[1], m)
    return impl4


@njit(cache=True, fastmath=_FM, nogil=True)
def time_loop(w, w_one, hht, c, cat, pan, geo, st, cor, rec, max_iter, prof, win):
    """Every step of every lane (stages 1-4 of the module docstring). Returns the number of steps
    done (all of them unless every lane failed). ``prof`` (len(STAGES),) int64 collects the
    cycles spent in each stage; ``win`` the rows solved at each step."""
    n_t = geo.x.shape[0]
    G = st.y.shape[0]
    B = G * st.y.shape[2]
    if n_t > 1 and win.absorb:
        move_edges(cat, win, 1)
    elif n_t > 1 and win.lo[1] > 0:
        patch_factor(cat.U, cat.dinv, win, win.lo[1])
    # the rows in motion end at the front: at the start, the rows of the start's own force
    lo1, cap1 = win.lo[min(1, n_t - 1)], win.hi[min(1, n_t - 1)]
    hi = lo1 + 1
    for k in range(cat.frow.shape[0]):
        hi = max(hi, cat.frow[k] + 1)
    hi = min(hi, cap1)
    front = hi
    for g in range(G):
        freeze_rows(w, g, False, hht, cat, st, lo1, lo1, hi, win.Kb, win.cpl)
        if cat.mform:
            f = update_rhs_forward(w, g, False, hht, c, cat, st, lo1, hi, cap1, win.cpl, True)
        else:
            f = update_rhs_forward(w, g, False, hht, c, cat, st, lo1, hi, cap1, win.cpl, False)
        front = max(front, f)
    pantograph_update_rhs(False, hht, c, pan, st, cor.hpc)
    for step in range(1, n_t):
        lo = win.lo[step]
        t0 = cycles()
        for g in range(G):
            backward(w, cat.U, cat.dinv, st.y, g, lo, front, iat(cat.par, 0) != 0)
        t1 = cycles()
        contact_columns(w, w_one, cat, geo, step, cor, rec.end)
        t2 = cycles()
        nsl = active_sets(c, cat, pan, geo, st, cor, rec, step, max_iter, lo, win.hi[step])
        t3 = cycles()
        prof[0] += t1 - t0
        prof[1] += t2 - t1
        prof[2] += t3 - t2
        alive = 0
        for b in range(B):
            if rec.fail[b] < 0 and step + 1 < rec.end[b]:
                alive += 1
        if alive == 0:
            return step + 1
        if step < n_t - 1:
            apply_lane_contacts(st.y, cor.zc, cor.cpc, cor.zlb, cor.zhb)
            # the rows this step moved: up to the front, and wherever a contact's or a slack
            # dropper's correction reaches
            hi = front
            for k in range(cor.zhi.shape[0]):
                hi = max(hi, cor.zhi[k])
                for b in range(B):
                    hi = max(hi, cor.zhb[k, b])
            for k in range(nsl):
                hi = max(hi, cat.dhi[cor.sl[k]])
            lo1, cap1 = win.lo[step + 1], win.hi[step + 1]
            hi = min(hi, cap1)
            if win.absorb:
                move_edges(cat, win, step + 1)
            elif lo1 != lo:
                patch_factor(cat.U, cat.dinv, win, lo1)
            front = hi
            for g in range(G):
                correct_rows(w, g, cat, cor, nsl, st.y, lo, hi)
                if lo1 != lo:
                    freeze_rows(w, g, True, hht, cat, st, lo, lo1, hi, win.Kb, win.cpl)
                # hht as a literal: the Newmark pass compiled without the HHT terms (fewer values live
                # across the row loop, fewer of them spilled to the stack)
                if hht and cat.mform:
                    f = update_rhs_forward(w, g, True, True, c, cat, st, lo1, hi, cap1, win.cpl, True)
                elif hht:
                    f = update_rhs_forward(w, g, True, True, c, cat, st, lo1, hi, cap1, win.cpl, False)
                elif cat.mform:
                    f = update_rhs_forward(w, g, True, False, c, cat, st, lo1, hi, cap1, win.cpl, True)
                else:
                    f = update_rhs_forward(w, g, True, False, c, cat, st, lo1, hi, cap1, win.cpl, False)
                front = max(front, f)
            t4 = cycles()
            pantograph_update_rhs(True, hht, c, pan, st, cor.hpc)
            t5 = cycles()
            prof[3] += t4 - t3
            prof[4] += t5 - t4
    return n_t
