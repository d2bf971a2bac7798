"""Reading CSV input (a runs table for ``fit-rsm``, a measured receptance or contact-force record):
every problem is a :class:`~pantocli.errors.ConfigError` naming the file, the column and the row.

Rows are numbered as a spreadsheet shows them: the header is row 1, the first data row is row 2
(comment lines starting with ``#`` are counted too).
"""

from __future__ import annotations

import io
import json
from pathlib import Path

import numpy as np

from pantocli.config.yamlio import clip, decode_utf8
from pantocli.errors import ConfigError

MAX_CSV_BYTES = 200 << 20


def read_csv_text(path: Path | str, what: str) -> str:
    path = Path(path)
    if not path.exists():
        raise ConfigError(f"{path}: no such file ({what})")
    if path.is_dir():
        raise ConfigError(f"{path}: is a folder, not a {what}")
    try:
        size = path.stat().st_size
        if size > MAX_CSV_BYTES:
            raise ConfigError(f"{path}: {size >> 20} MiB is larger than the {MAX_CSV_BYTES >> 20} MiB a {what} may be")
        data = path.read_bytes()
    except OSError as exc:
        raise ConfigError(f"{path}: cannot read {what} ({exc.strerror or exc})") from None
    if b"\x00" in data:
        raise ConfigError(f"{path}: binary data (a NUL byte), not a CSV {what}")
    text = decode_utf8(data, path, "row", f"save the {what} as UTF-8 CSV", codec="utf-8-sig")
    if not text.strip():
        raise ConfigError(f"{path}: empty file (a {what} needs a header row and data rows)")
    return text


def read_csv(path: Path | str, what: str, required: list[str], numeric: list[str] | None = None,
             min_rows: int = 1, comment: str | None = "#"):
    """A DataFrame of a CSV file with the ``required`` columns; the ``numeric`` columns (default:
    the required ones) must hold numbers in every row (an empty cell is an error too)."""
    # deferred: pandas stays off the start-up of `panto simulate` (configs load before any table)
    import pandas as pd

    text = read_csv_text(path, what)
    lines = text.splitlines()
    skipped = [i for i, ln in enumerate(lines) if comment and ln.lstrip().startswith(comment)]
    try:
        df = pd.read_csv(io.StringIO(text), comment=comment, skip_blank_lines=True)
    except (pd.errors.ParserError, pd.errors.EmptyDataError, ValueError) as exc:
        raise ConfigError(f"{path}: not a CSV table: {str(exc).splitlines()[0]}") from None
    df.columns = [str(c).strip() for c in df.columns]
    missing = [c for c in required if c not in df.columns]
    if missing:
        raise ConfigError(f"{path}: column {missing[0]!r} is missing (a {what} needs {', '.join(required)}; "
                          f"given {', '.join(clip(c, 30) for c in df.columns[:12])})")
    if len(df) < min_rows:
        raise ConfigError(f"{path}: {len(df)} data row(s); a {what} needs at least {min_rows}")
    header_line = next(i for i, ln in enumerate(lines) if i not in skipped and ln.strip())
    data_lines = [i for i, ln in enumerate(lines) if i > header_line and i not in skipped and ln.strip()]
    for col in numeric if numeric is not None else required:
        raw = df[col]
        vals = pd.to_numeric(raw, errors="coerce")
        bad = np.flatnonzero(vals.isna().to_numpy() | ~np.isfinite(vals.to_numpy(dtype=float, na_value=np.nan)))
        if len(bad):
            k = int(bad[0])
            row = data_lines[k] + 1 if k < len(data_lines) else k + 2
            given = raw.iloc[k]
            given = "an empty cell" if pd.isna(given) else clip(given, 30)
            raise ConfigError(f"{path}: column {col!r}, row {row}: {given} is not a finite number"
                              + (f" ({len(bad)} such rows)" if len(bad) > 1 else ""))
        df[col] = vals.astype(float)
    return df


def read_json_file(path: Path | str, what: str):
    """A JSON file this tool wrote (design.json, rsm.json, ...), or a clear error."""
    text = read_csv_text(path, what)
    try:
        return json.loads(text)
    except ValueError as exc:
        raise ConfigError(f"{path}: not valid JSON ({exc}); was the {what} edited by hand?") from None
