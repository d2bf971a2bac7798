"""Rows of a line built node by node: the zero fifth factor entry of the even rows, and M's columns
from the row pattern (:mod:`pantocli.solve.kernels`, "Rows of a line built node by node").

Where the arrays have that structure the fused pass and the backward sweep leave the zero entry
out and read M's columns from the pattern; the runs must be those of the general code to the bit
(a dropped term was an exact zero, and the rounding of the expression beside it is kept with an
explicit fused multiply-add). The general code is had by making :func:`fast.regular_rows` report no
structure. The structure itself is found on the arrays, never assumed: a factor, a band or an ELL
pattern without it turns it off.
"""

from __future__ import annotations

import numpy as np
import pytest

from pantocli.solve import fast
from tests.conftest import systems_of

# loss of contact and slack droppers (the active sets at work); lanes of their own catenaries. The
# tiny line's 1 m elements are of unequal length around its droppers (M then has six entries on some
# rows, and the pattern is not used): 0.5 m elements are all equal, as on the shipped lines.
HARD = {"run.speeds_km_h": [400.0], "pantograph.static_force_N": 200.0, "run.element_length_m": 0.5}
CATENARY_VARIANTS = [{}, {"catenary.contact_wire.tension_N": 22_000.0},
                     {"catenary.messenger_wire.tension_N": 14_000.0, "catenary.dropper_stiffness_N_m": 50_000.0}]
PANTOGRAPH_VARIANTS = [{}, {"pantograph.masses_kg[0]": 9.0}, {"pantograph.static_force_N": 150.0},
                       {"pantograph.stiffnesses_N_m[0]": 9000.0}, {"pantograph.dampings_Ns_m[1]": 60.0}]
WINDOW = {"catenary.n_spans": 8, "run.window_spans": [4, 5], "run.start_position_m": 60.0,
          "run.moving_window": {"behind_m": 60.0, "ahead_m": 60.0}}

CASES = {
    "single": ({}, [{}]),
    "pantograph lanes": ({}, PANTOGRAPH_VARIANTS),          # one shared factor, 8 lanes
    "catenary lanes": ({}, CATENARY_VARIANTS),              # a factor per lane
    "hht": ({"run.integrator": "hht", "run.hht_alpha": 0.1}, CATENARY_VARIANTS[:2]),
    "window, absorbing ends": ({**WINDOW}, CATENARY_VARIANTS[:2]),     # the old form, cuts, refactorised rows
    "window, fixed ends": ({**WINDOW, "run.moving_window": {**WINDOW["run.moving_window"], "edges": "fixed"}},
                           [{}]),
}


def _systems(tiny_path, over: dict, variants: list[dict]):
    return systems_of(tiny_path, {**HARD, **over}, variants)


@pytest.mark.parametrize("case", list(CASES))
def test_the_regular_rows_give_the_general_codes_runs_to_the_bit(tiny_path, monkeypatch, case):
    over, variants = CASES[case]
    systems = _systems(tiny_path, over, variants)
    seen = []
    found = fast.regular_rows

    def spy(*args, **kw):
        seen.append(found(*args, **kw))
        return seen[-1]

    monkeypatch.setattr(fast, "regular_rows", spy)
    regular = fast.simulate_batch(systems)
    par = seen[-1]
    n = systems[0].cat.n
    assert par[0] == 1                                  # the even rows' fifth entries are zero
    if "window" not in case:                            # the mass form: M's pattern on all rows but the ends
        assert par[1] == 1 and par[2] <= 10 and par[3] >= n - 10
    else:
        assert par[1] == 0                              # the old form reads M's and C's columns
    monkeypatch.setattr(fast, "regular_rows", lambda *a, **k: np.zeros(2, dtype=np.int64))
    general = fast.simulate_batch(systems)
    for a, b in zip(regular, general, strict=True):
        assert np.array_equal(a.contact_force_N, b.contact_force_N)
        assert np.array_equal(a.support_height_m, b.support_height_m)
        assert np.array_equal(a.head_displacement_m, b.head_displacement_m)
        assert a.active_set_iterations == b.active_set_iterations
    assert np.mean(regular[0].contact_force_N == 0.0) > 0.005 or "window" in case   # contact was lost


def _batch_arrays(tiny_path, variants: list[dict]):
    """The arrays of a batch as simulate_batch builds them: the factor, M's ELL pattern, the window."""
    systems = _systems(tiny_path, {}, variants)
    got = {}
    real = fast.regular_rows

    def keep(U, cols, win, windowed, mform):
        got.update(U=U, cols=cols, win=win, windowed=windowed, mform=mform)
        return real(U, cols, win, windowed, mform)

    fast.regular_rows = keep
    try:
        fast.simulate_batch(systems)
    finally:
        fast.regular_rows = real
    return got


@pytest.mark.parametrize("variants", [[{}], CATENARY_VARIANTS], ids=["shared factor", "factor per lane"])
def test_the_structure_is_found_on_the_arrays_and_only_where_it_holds(tiny_path, variants):
    a = _batch_arrays(tiny_path, variants)
    U, cols, win = a["U"].copy(), a["cols"].copy(), a["win"]
    n = cols.shape[0]
    par = fast.regular_rows(U, cols, win, False, True)
    assert par[0] == 1 and par[1] == 1
    # one even row's fifth entry not zero (in one lane): no row leaves it out
    bad = U.copy()
    if bad.ndim == 2:
        bad[n // 2 - (n // 2) % 2, 5] = 1e-300
    else:
        bad[0, n // 2 - (n // 2) % 2, 4, -1] = 1e-300
    assert fast.regular_rows(bad, cols, win, False, True)[0] == 0
    # an odd row's may be anything
    odd = U.copy()
    if odd.ndim == 2:
        odd[n // 2 + 1 - (n // 2) % 2, 5] = 0.5
    else:
        odd[0, n // 2 + 1 - (n // 2) % 2, 4, 0] = 0.5
    assert fast.regular_rows(odd, cols, win, False, True)[0] == 1
    # a row of M off the pattern splits the runs around it
    r = n // 2
    c2 = cols.copy()
    c2[r] = np.sort(np.array([r - 4, r - 3, r, r + 1, r + 4]))
    p2 = fast.regular_rows(U, c2, win, False, True)
    assert p2[1] == 2 and p2[3] == r and p2[4] == r + 1
    # the old form (or rows of another width) reads the ELL columns everywhere
    assert fast.regular_rows(U, cols, win, False, False)[1] == 0
    assert fast.regular_rows(U, np.concatenate([cols, cols[:, :1]], axis=1), win, False, True)[1] == 0


def test_a_windows_band_without_the_structure_turns_it_off(tiny_path):
    a = _batch_arrays(tiny_path, [{**WINDOW}])
    assert a["windowed"] and a["win"].absorb
    U, cols, win = a["U"], a["cols"], a["win"]
    assert fast.regular_rows(U, cols, win, True, False)[0] == 1
    n = cols.shape[0]
    Ab = win.Ab.copy()
    Ab[n // 2 - (n // 2) % 2, 5] = 1.0          # the rows refactorised there would have the entry
    assert fast.regular_rows(U, cols, win._replace(Ab=Ab), True, False)[0] == 0
    # a cut that changes an even row's entry five columns back
    band, row = win.band.copy(), win.row.copy()
    dA = win.dA.copy()
    band[0], row[0], dA[0] = 5, 2 * (row[0] // 2), 1.0
    assert fast.regular_rows(U, cols, win._replace(band=band, row=row, dA=dA), True, False)[0] == 0
