"""A measured contact-force record beside the model: the same filter, window and statistics.

Steps (:func:`prepare_record`, :func:`align`, :func:`compare`):

1. The record -- ``time_s`` or ``position_m`` (or both) and ``contact_force_N``, optionally the
   uplift at supports (``uplift_mm_at_<x>m``) -- is checked (increasing time or position, a
   sampling rate above twice the filter's cutoff) and put on a uniform grid: uneven sampling is
   resampled linearly at its median interval; NaN samples and short gaps (at most
   ``MAX_GAP_S``) are bridged linearly for the filter only and left out of the statistics;
   longer gaps split the record into segments, each filtered on its own.
2. The offset between the record's positions and the model's spans: the record is slid along the
   model's force (both filtered, mean removed, on one grid of 0.05 m) and the normalised
   cross-correlation is maximised within half a span of the starting guess (its own positions, or
   for a record in time only, the placement that centres it on the window); the peak is refined
   to a parabola's vertex. On a uniform line the force repeats span by span, so only the offset
   within a span is identifiable and the guess chooses the span. A line that repeats nothing
   (spans of their own, point masses, worn wire, irregularities: :func:`periodic`) is searched
   over its whole length, so the offset is found absolutely. It is reported, and can be given
   instead.
3. The same statistics over the window (placed by position, in the model's coordinates) for the
   record and the model; differences, relative differences and tolerances; power spectral
   densities (Welch) of both over the window; histograms.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from pantocli.errors import ConfigError
from pantocli.post.filters import butter_sos, sosfiltfilt
from pantocli.post.statistics import WINDOW_TOL_M, window_m, window_statistics

MAX_GAP_S = 0.1          # gaps up to this long are bridged for the filter (and never counted)
GRID_M = 0.05            # the grid on which the record is slid along the model
UNEVEN = 0.01            # sampling intervals varying by more than 1 % are resampled


@dataclass
class Record:
    """A measured record on a uniform grid (index i: time i / fs, position x0 + v t)."""

    source: str
    speed_km_h: float
    sampling_Hz: float
    t_s: NDArray[np.float64]
    position_m: NDArray[np.float64]          # the record's own positions (before the offset)
    force_N: NDArray[np.float64]             # raw, linearly bridged over masked samples
    valid: NDArray[np.bool_]                 # measured samples (not masked, not in a gap)
    segments: list[tuple[int, int]]          # [start, stop) of the pieces between long gaps
    has_position: bool
    uplift_mm: dict[float, NDArray[np.float64]] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)


def runs_of(mask: NDArray[np.bool_]) -> list[tuple[int, int]]:
    """[start, stop) of the runs of True in a boolean array."""
    m = np.concatenate([[False], mask, [False]]).astype(int)
    d = np.diff(m)
    return list(zip(np.flatnonzero(d == 1), np.flatnonzero(d == -1), strict=True))


def filter_record(rec: Record, cutoff_Hz: float, order: int) -> NDArray[np.float64]:
    """The record filtered as the model's force is; NaN outside the segments long enough to filter."""
    sos = butter_sos(order, cutoff_Hz, rec.sampling_Hz)
    pad = 3 * (2 * sos.shape[0] + 1)
    out = np.full(len(rec.force_N), np.nan)
    kept = 0
    for a, b in rec.segments:
        if b - a > pad:
            out[a:b] = sosfiltfilt(sos, rec.force_N[a:b])
            kept += 1
    if not kept:
        raise ConfigError(f"{rec.source}: no stretch of the record between gaps is long enough to filter "
                          f"({pad + 1} samples at {rec.sampling_Hz:.4g} Hz)")
    return out


def periodic(config) -> bool:
    """True when the line repeats span by span (a uniform line as designed): its force does too."""
    cat = config.catenary
    return cat.uniform_mesh and cat.irregularity is None


def align(model_x: NDArray, model_f: NDArray, rec_x: NDArray, rec_f: NDArray, span_m: float,
          guess_m: float) -> tuple[float, float]:
    """The offset d (model position = record position + d) within ``span_m / 2`` of ``guess_m``
    that maximises the normalised cross-correlation of the two filtered forces; and its correlation.

    A search on a lattice of ``GRID_M`` (both signals interpolated onto it), then the maximum of the
    correlation of the record's own samples with the model interpolated at their shifted positions,
    within one lattice step (bounded Brent search to 1e-6 m)."""

    ok = np.isfinite(rec_f)
    xr, yr = rec_x[ok], rec_f[ok] - np.mean(rec_f[ok])
    gx = np.arange(np.ceil(model_x.min() / GRID_M), np.floor(model_x.max() / GRID_M) + 1) * GRID_M
    fm = np.interp(gx, model_x, model_f)
    fm = fm - fm.mean()
    rx = np.arange(np.ceil(xr.min() / GRID_M), np.floor(xr.max() / GRID_M) + 1) * GRID_M
    fr = np.interp(rx, xr, yr)
    half = round(span_m / 2 / GRID_M)
    base = round((rx[0] + guess_m - gx[0]) / GRID_M)
    best, best_c = None, -np.inf
    for lag in range(base - half, base + half + 1):
        a = max(0, -lag)
        b = min(len(fr), len(fm) - lag)
        if b - a < max(20, len(fr) // 3):
            continue
        r, m = fr[a:b], fm[a + lag:b + lag]
        den = np.sqrt(np.dot(r, r) * np.dot(m, m))
        c = float(np.dot(r, m) / den) if den > 0 else -np.inf
        if c > best_c:
            best, best_c = lag, c
    if best is None:
        raise ConfigError("the record and the model do not overlap enough to align them; give --offset-m")
    coarse = gx[0] + best * GRID_M - rx[0]

    def neg_corr(d: float) -> float:
        inside = (xr + d >= model_x[0]) & (xr + d <= model_x[-1])
        m = np.interp(xr[inside] + d, model_x, model_f)
        m = m - m.mean()
        r = yr[inside] - yr[inside].mean()
        den = np.sqrt(np.dot(r, r) * np.dot(m, m))
        return -float(np.dot(r, m) / den) if den > 0 else 0.0

    # deferred: scipy.optimize (0.5 s) loads only where a record is aligned, not with every study worker
    from scipy.optimize import minimize_scalar

    res = minimize_scalar(neg_corr, bounds=(coarse - GRID_M, coarse + GRID_M), method="bounded",
                          options={"xatol": 1e-6})
    return float(res.x), -float(res.fun)


def stats_of(pos: NDArray, raw: NDArray, filt: NDArray, valid: NDArray, a: float, b: float,
             uplift_max_mm: float = float("nan")) -> dict[str, float]:
    """The window's statistics as :func:`pantocli.post.statistics.statistics` computes them."""

    inside = (pos >= a - WINDOW_TOL_M) & (pos <= b + WINDOW_TOL_M) & valid & np.isfinite(filt)
    fw, rw = filt[inside], raw[inside]
    if fw.size < 2:
        raise ConfigError("no measured sample inside the window")
    return window_statistics(fw, rw, uplift_max_mm).as_dict()


def welch_psd(x: NDArray, fs: float) -> tuple[NDArray, NDArray]:
    """Welch's PSD with segments of half the record (Hann, half overlap: three averages), which
    keeps a resolution of about 2 fs / n for the short windows of a contact-force evaluation."""
    # deferred: scipy.signal (0.8 s) loads only where a spectrum is asked for, not with every study worker
    from scipy.signal import welch

    n = max(8, (len(x) // 2) & ~1)
    return welch(x - np.mean(x), fs=fs, nperseg=min(n, len(x)))


def band_powers(f: NDArray, p: NDArray, bands: list[tuple[float, float]]) -> list[float]:
    """Power in each frequency band [N^2]: the PSD integrated over it."""
    out = []
    for lo, hi in bands:
        m = (f >= lo) & (f < hi)
        out.append(float(np.trapezoid(p[m], f[m])) if m.sum() > 1 else float("nan"))
    return out


@dataclass
class Comparison:
    rows: list[dict[str, Any]]
    offset_m: float
    offset_source: str
    correlation: float | None
    window_m: tuple[float, float]
    record: Record
    record_filtered: NDArray[np.float64]
    model_position_m: NDArray[np.float64]
    model_force_N: NDArray[np.float64]
    model_filtered_N: NDArray[np.float64]
    psd: dict[str, NDArray[np.float64]]
    notes: list[str]

    @property
    def failed(self) -> list[dict[str, Any]]:
        return [r for r in self.rows if r["inside_tolerance"] is False]

    @property
    def unjudged(self) -> list[dict[str, Any]]:
        """Statistics with a tolerance that cannot be evaluated (a value missing, or a relative
        tolerance on a measured zero): no verdict, and ``why``."""
        return [r for r in self.rows if r["tolerance"] is not None and r["inside_tolerance"] is None]


def judge(measured: float, simulated: float, tol: tuple[float, str] | None) -> tuple[bool | None, str]:
    """Inside the tolerance ``(value, "percent" | "abs")``? None (with the reason) when it cannot be
    evaluated: a value is missing (NaN), or a relative tolerance meets a measured zero."""
    if tol is None:
        return None, ""
    value, kind = tol
    if not (np.isfinite(measured) and np.isfinite(simulated)):
        which = "measured" if not np.isfinite(measured) else "simulated"
        return None, f"the {which} value is missing (the record has no such data, or it is not finite)"
    if kind == "abs":
        return bool(abs(simulated - measured) <= value), ""
    if measured == 0.0:
        return None, "the measured value is 0, so a relative difference means nothing; give an absolute tolerance " \
                     "(e.g. --tolerance loss=0.5abs)"
    return bool(abs(simulated - measured) / abs(measured) * 100.0 <= value), ""


def compare(config, outcome, rec: Record, tolerances: dict[str, tuple[float, str]],
            offset_m: float | None = None) -> Comparison:
    """The record against the simulated speed ``outcome`` (a SpeedOutcome of ``config``).
    ``tolerances``: per statistic ``(value, "percent")`` (relative) or ``(value, "abs")`` (in the
    statistic's unit)."""

    res = outcome.result
    a, b = window_m(config)
    span = max(np.diff(config.catenary.support_positions_m))   # the longest span: the force's period on a uniform line
    mx, mf = res.position_m[:, 0], outcome.filtered_N[:, 0]
    rf = filter_record(rec, config.run.filter_cutoff_Hz, config.run.filter_order)
    notes = list(rec.notes)
    if offset_m is None and rec.has_position and (rec.position_m[-1] < a or rec.position_m[0] > b):
        raise ConfigError(f"{rec.source}: the record covers {rec.position_m[0]:.1f} - {rec.position_m[-1]:.1f} m of the "
                          f"line, not the whole window {a:g} - {b:g} m (give --offset-m if its positions are shifted)")
    if offset_m is None:
        length = rec.position_m[-1] - rec.position_m[0]
        guess = 0.0 if rec.has_position else (a + b) / 2 - (rec.position_m[0] + length / 2)
        settle = mx >= mx[0] + span            # leave the model's first span (the start-up) out of the match
        # a line that repeats nothing: search every placement over the line (the offset is absolute)
        reach = span if periodic(config) else 2.0 * config.catenary.length_m
        if not periodic(config):
            notes.append("the line repeats nothing span by span: the offset was searched over the whole line "
                         "(absolute, not only within a span)")
        try:
            offset, corr = align(mx[settle], mf[settle], rec.position_m, rf, reach, guess)
        except ConfigError as exc:
            raise ConfigError(f"{rec.source}: {exc}") from None
        source = "estimated by cross-correlation"
    else:
        offset, corr, source = float(offset_m), None, "given"
    pos = rec.position_m + offset
    if pos[0] > a + 1e-6 or pos[-1] < b - 1e-6:
        raise ConfigError(f"{rec.source}: the record covers {pos[0]:.1f} - {pos[-1]:.1f} m of the line (offset "
                          f"{offset:+.2f} m), not the whole window {a:g} - {b:g} m")
    up_meas = float("nan")
    if rec.uplift_mm:
        inside = (pos >= a) & (pos <= b)
        vals = [np.nanmax(u[inside]) for x, u in rec.uplift_mm.items() if a <= x <= b and np.isfinite(u[inside]).any()]
        up_meas = float(max(vals)) if vals else float("nan")
    meas = stats_of(pos, rec.force_N, rf, rec.valid, a, b, up_meas)
    sim_stats = outcome.pantographs[0].statistics.as_dict()
    rows = []
    for k, mv in meas.items():
        sv = sim_stats[k]
        diff = sv - mv
        rel = diff / abs(mv) if np.isfinite(mv) and mv != 0 else float("nan")
        tol = tolerances.get(k)
        inside, why = judge(mv, sv, tol)
        rows.append({"statistic": k, "measured": mv, "simulated": sv, "difference": diff, "relative_difference": rel,
                     "tolerance": None if tol is None else f"{tol[0]:g}{'%' if tol[1] == 'percent' else ' abs'}",
                     "tolerance_percent": tol[0] if tol is not None and tol[1] == "percent" else None,
                     "tolerance_abs": tol[0] if tol is not None and tol[1] == "abs" else None,
                     "inside_tolerance": inside, "why_no_verdict": why})
    # spectra over the window, each at its own sampling
    win_r = (pos >= a) & (pos <= b) & np.isfinite(rf)
    win_m = (mx >= a) & (mx <= b)
    fr, pr = welch_psd(rf[win_r], rec.sampling_Hz)
    fm, pm = welch_psd(mf[win_m], 1.0 / config.run.time_step_s)
    return Comparison(rows=rows, offset_m=offset, offset_source=source, correlation=corr, window_m=(a, b), record=rec,
                      record_filtered=rf, model_position_m=mx, model_force_N=res.contact_force_N[:, 0],
                      model_filtered_N=mf, psd={"f_measured": fr, "measured": pr, "f_simulated": fm, "simulated": pm},
                      notes=notes)
