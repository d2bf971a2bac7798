"""The only module that writes files. Every write goes to a temporary file beside the target and is
renamed into place, so no result file is ever left half-written."""

from __future__ import annotations

import functools
import hashlib
import json
import os
import platform
import tempfile
from collections.abc import Callable
from importlib import metadata
from pathlib import Path
from typing import Any, TextIO

import numpy as np

from pantocli.version import __version__

PACKAGES = ("numpy", "scipy", "numba", "pandas", "pydantic", "click", "pyyaml", "joblib")


def umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def public(path: Path | str, directory: bool = False) -> None:
    """Give a file (or folder) the permissions a plain ``open`` (``mkdir``) would have."""
    os.chmod(path, (0o777 if directory else 0o666) & ~umask())


def atomic_write(path: Path | str, write: Callable[[TextIO], None]) -> Path:
    """Call ``write(fh)`` on a temporary file in the target's folder, then rename it into place."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "w", newline="", encoding="utf-8") as fh:
            write(fh)
            fh.flush()
            os.fsync(fh.fileno())
        public(tmp)                 # mkstemp makes the file private; results are for the umask to decide
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise
    return path


def atomic_write_bytes(path: Path | str, data: bytes) -> Path:
    """Write bytes to a temporary file in the target's folder, then rename it into place."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        public(tmp)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def _json_default(obj: Any) -> Any:
    if isinstance(obj, (np.floating, np.integer)):
        return obj.item()
    if isinstance(obj, np.bool_):
        return bool(obj)
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, Path):
        return str(obj)
    raise TypeError(f"not JSON serialisable: {type(obj).__name__}")


def finite(obj: Any) -> Any:
    """A copy with every NaN or infinite float replaced by None: strict JSON has no NaN."""
    if isinstance(obj, float | np.floating):
        return float(obj) if np.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: finite(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [finite(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return finite(obj.tolist())
    return obj


def write_json(path: Path | str, data: Any) -> Path:
    """Strict JSON (NaN and infinities written as null), atomically."""
    clean = finite(data)
    return atomic_write(path, lambda fh: json.dump(clean, fh, indent=2, default=_json_default, allow_nan=False))


_CSV_ROWS = 4096    # rows formatted at a time: a long run's time histories never sit in memory as text


def write_columns_csv(fh: Any, columns: dict[str, Any]) -> None:
    """Write equal-length numeric columns as CSV text (``%.9g``, as the DataFrame writer) to an
    open text file, a block of rows at a time: the time histories are written this way, without
    importing pandas (0.14 s of a `panto simulate`), and the formatted text and its Python floats
    never exceed one block (formatting the whole uplift table of a 104-span run at once took
    some 300 MB)."""
    names = list(columns)
    table = np.column_stack([np.asarray(c, dtype=float) for c in columns.values()])
    row = ",".join(["%.9g"] * len(names)) + "\n"
    fh.write(",".join(names) + "\n")
    for a in range(0, table.shape[0], _CSV_ROWS):
        fh.write("".join([row % tuple(r) for r in table[a:a + _CSV_ROWS].tolist()]))


def write_csv(path: Path | str, frame: Any) -> Path:
    """Write a DataFrame, or a mapping of equal-length numeric columns, as CSV."""
    if isinstance(frame, dict):
        return atomic_write(path, lambda fh: write_columns_csv(fh, frame))
    return atomic_write(path, lambda fh: frame.to_csv(fh, index=False, float_format="%.9g"))


def sha256_file(path: Path | str) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


@functools.lru_cache(maxsize=1)
def _package_versions() -> tuple[tuple[str, str | None], ...]:
    """The installed versions of :data:`PACKAGES`, looked up once a process (a lookup walks the
    installed distributions' metadata: some 25 ms, once for every manifest a study writes)."""
    out = []
    for name in PACKAGES:
        try:
            out.append((name, metadata.version(name)))
        except metadata.PackageNotFoundError:
            out.append((name, None))
    return tuple(out)


def versions() -> dict[str, Any]:
    """Tool, Python and package versions for provenance."""
    return {"tool": "pantocli", "version": __version__, "python": platform.python_version(),
            "packages": dict(_package_versions())}
