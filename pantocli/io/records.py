"""Reading a measured contact-force record for `panto compare` and the calibrate step: the file,
its header comments (``# speed_km_h: 305``, ``# sampling_Hz: 1000``), its columns, and the clean-up
onto a uniform grid (see :mod:`pantocli.post.compare`). Every problem names the file, the column
and the row."""

from __future__ import annotations

import io
import re

import numpy as np
import pandas as pd

from pantocli.config.tables import read_csv, read_csv_text
from pantocli.errors import ConfigError
from pantocli.post.compare import MAX_GAP_S, UNEVEN, Record, runs_of

_COLUMN = re.compile(r"^[A-Za-z_][A-Za-z0-9_.@+-]{0,60}$")


def _header(text: str) -> dict[str, str]:
    """``# key: value`` comment lines at the top of a CSV."""
    out = {}
    for line in text.splitlines():
        s = line.strip()
        if not s.startswith("#"):
            if s:
                break
            continue
        body = s.lstrip("#").strip()
        if ":" in body:
            k, v = body.split(":", 1)
            out[k.strip()] = v.strip()
    return out


def read_record(path, speed_km_h: float | None, sampling_Hz: float | None, cutoff_Hz: float,
                element_length_m: float = 0.25) -> Record:
    """Read and prepare a measured record (see the module docstring); every problem names the
    file, the column and the row. A record with both time and position keeps its positions (a
    speed that varied does not shift the window), and is refused where the two disagree by more
    than ``element_length_m`` at the record's speed."""

    text = read_csv_text(path, "measured record")
    head = _header(text)

    try:
        cols = list(pd.read_csv(io.StringIO(text), comment="#", nrows=0).columns)
    except (pd.errors.ParserError, pd.errors.EmptyDataError, ValueError) as exc:
        raise ConfigError(f"{path}: not a CSV table: {str(exc).splitlines()[0]}") from None
    cols = [str(c).strip() for c in cols]
    axis = [c for c in ("time_s", "position_m") if c in cols]
    # name the columns found, never the file's content: a header that is no list of column names
    # (someone's other file) is described, not echoed
    names = [c for c in cols if _COLUMN.match(c)]
    given = (f"columns found: {', '.join(names[:10])}" if names and len(names) == len(cols)
             else f"{len(cols)} column(s), not a header of column names")
    if not axis:
        raise ConfigError(f"{path}: needs a column time_s or position_m ({given})")
    if "contact_force_N" not in cols:
        raise ConfigError(f"{path}: column 'contact_force_N' is missing ({given})")
    uplift_cols = [c for c in cols if c.startswith("uplift_mm_at_") and c.endswith("m")]
    df = read_csv(path, "measured record", required=[*axis, "contact_force_N"], numeric=axis, min_rows=2)

    def samples(col: str) -> np.ndarray:
        """A column of samples: numbers, or empty / NaN for a missing one; text and infinities refused."""
        vals = pd.to_numeric(df[col], errors="coerce")
        raw = df[col].astype(str).str.strip()
        text_cells = vals.isna() & df[col].notna() & (raw != "") & ~raw.str.lower().isin(["nan", "na", "null"])
        if text_cells.any():
            k = int(np.flatnonzero(text_cells.to_numpy())[0])
            raise ConfigError(f"{path}: column {col!r}, row {_row(text, k)}: {str(df[col].iloc[k])[:30]!r} is not a "
                              "number (leave a cell empty or NaN for a missing sample)")
        out = vals.to_numpy(float)
        if np.isinf(out).any():
            k = int(np.flatnonzero(np.isinf(out))[0])
            raise ConfigError(f"{path}: column {col!r}, row {_row(text, k)}: {out[k]} is not a finite number (an "
                              "infinity is no measurement; leave the cell empty for a missing sample)")
        return out

    force = samples("contact_force_N")

    def number(key: str, given: float | None, option: str) -> float | None:
        if given is not None:
            return float(given)
        if key in head:
            try:
                v = float(head[key])
            except ValueError:
                raise ConfigError(f"{path}: header '# {key}: {head[key][:30]}' is not a number") from None
            if not np.isfinite(v) or v <= 0:
                raise ConfigError(f"{path}: header '# {key}: {head[key][:30]}' must be a positive number")
            return v
        return None

    speed = number("speed_km_h", speed_km_h, "--speed-km-h")
    if speed is None:
        raise ConfigError(f"{path}: the record's speed is not given: add a '# speed_km_h: 305' header line or give "
                          "--speed-km-h")
    v = speed / 3.6
    for col in axis:
        xc = df[col].to_numpy(float)
        d = np.diff(xc)
        if np.any(d <= 0):
            k = int(np.flatnonzero(d <= 0)[0]) + 1
            raise ConfigError(f"{path}: column {col!r}, row {_row(text, k)}: {xc[k]:g} does not increase (previous "
                              f"{xc[k - 1]:g}); sort the record")
    x = df[axis[0]].to_numpy(float)
    t = x if axis[0] == "time_s" else (x - x[0]) / v
    if len(axis) == 2:
        pos_col = df["position_m"].to_numpy(float)
        drift = np.abs(pos_col - (pos_col[0] + v * (t - t[0])))
        if np.max(drift) > element_length_m:
            k = int(np.argmax(drift > element_length_m))
            raise ConfigError(f"{path}: column 'position_m', row {_row(text, k)}: {pos_col[k]:g} m disagrees with the "
                              f"time column at {speed:g} km/h by {drift[k]:.2f} m (more than an element, "
                              f"{element_length_m:g} m): the record's speed varied, or a column is wrong; give a "
                              "record at constant speed, or one axis only")
    dt = np.diff(t)
    fs_file = 1.0 / float(np.median(dt))
    fs = number("sampling_Hz", sampling_Hz, "--sampling-Hz") or fs_file
    notes = []
    if fs <= 2.0 * cutoff_Hz:
        raise ConfigError(f"{path}: sampling at {fs:.4g} Hz is not above twice the filter's {cutoff_Hz:g} Hz cutoff: "
                          f"the 0-{cutoff_Hz:g} Hz band cannot be recovered from it")
    grid_t = np.arange(0.0, t[-1] - t[0] + 0.5 / fs, 1.0 / fs)
    if grid_t.size < 2:
        raise ConfigError(f"{path}: one sample: a record needs at least two")
    uneven = float(np.max(np.abs(dt * fs - 1.0))) > UNEVEN or abs(fs - fs_file) / fs > UNEVEN
    good = np.isfinite(force)
    if good.sum() < 2:
        raise ConfigError(f"{path}: column 'contact_force_N': no numbers in it (all empty or NaN)")
    tt = t - t[0]
    if uneven:
        notes.append(f"uneven sampling resampled linearly at {fs:.6g} Hz")
        raw = np.interp(grid_t, tt[good], force[good])
        # a grid point is measured where a measured sample lies within half an interval... or the
        # neighbours on both sides are close enough to bridge
        idx = np.searchsorted(tt, grid_t).clip(1, len(tt) - 1)
        gap = tt[idx] - tt[idx - 1]
        near_good = good[idx] & good[idx - 1]
        valid = near_good & (gap <= 2.0 / fs_file + 1e-12)
    else:
        n = min(len(grid_t), len(force))
        grid_t = grid_t[:n]
        raw = force[:n].copy()
        valid = good[:n].copy()
        if (~valid).any():
            raw[~valid] = np.interp(grid_t[~valid], grid_t[valid], raw[valid])
    # gaps: runs of unmeasured samples; long ones split the record
    segments, start = [], 0
    bad = ~valid
    runs = runs_of(bad)
    long_runs = [(a, b) for a, b in runs if (b - a) / fs > MAX_GAP_S]
    n_masked = int(bad.sum())
    if n_masked:
        notes.append(f"{n_masked} sample(s) missing or NaN ({len(runs)} gap(s)); left out of the statistics"
                     + (f"; {len(long_runs)} gap(s) longer than {MAX_GAP_S:g} s split the record" if long_runs else ""))
    for a, b in long_runs:
        if a > start:
            segments.append((start, a))
        start = b
    if start < len(raw):
        segments.append((start, len(raw)))
    if len(axis) == 2:        # the position column is the record's own: kept (on the grid)
        positions = np.interp(grid_t, tt, df["position_m"].to_numpy(float))
    else:
        pos0 = float(df["position_m"].iloc[0]) if "position_m" in axis else 0.0
        positions = pos0 + v * grid_t
    uplift = {}
    for c in uplift_cols:
        try:
            xs = float(c[len("uplift_mm_at_"):-1])
        except ValueError:
            continue
        u = samples(c)
        uplift[xs] = np.interp(grid_t, tt[np.isfinite(u)], u[np.isfinite(u)]) if np.isfinite(u).sum() > 1 else \
            np.full(len(grid_t), np.nan)
    return Record(source=str(path), speed_km_h=speed, sampling_Hz=fs, t_s=grid_t, position_m=positions, force_N=raw,
                  valid=valid, segments=segments, has_position="position_m" in axis, uplift_mm=uplift, notes=notes)


def _row(text: str, k: int) -> int:
    """The spreadsheet row (header = row 1, comments counted) of data row k (0-based)."""
    seen = -1
    for i, line in enumerate(text.splitlines()):
        s = line.strip()
        if not s or s.startswith("#"):
            continue
        if seen == k:
            return i + 1
        seen += 1
    return k + 2


