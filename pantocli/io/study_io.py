"""Files of study steps: manifest.json, runs.csv (rewritten atomically after every run), tables."""

from __future__ import annotations

import hashlib
import json
import os
import platform
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import pandas as pd

from pantocli.errors import ConfigError
from pantocli.io.writers import versions, write_csv, write_json


def now_iso() -> str:
    return datetime.now(UTC).isoformat(timespec="seconds")


def write_manifest(folder: Path, study, step: str, seed: int, jobs: int, started: str, ended: str | None,
                   extra: dict[str, Any] | None = None) -> Path:
    data = {
        **versions(),
        "study_file": str(study.path),
        "study_sha256": hashlib.sha256(study.text.encode()).hexdigest(),
        "study_text": study.text,
        "step": step,
        "base_config_file": str(study.base_path),
        "base_config": study.base.model_dump(mode="json"),
        "seed": seed,
        "jobs": jobs,
        "cores_available": os.cpu_count(),
        "host": platform.node(),
        "started": started,
        "ended": ended,
        **(extra or {}),
    }
    return write_json(folder / "manifest.json", data)


class RunsTable:
    """runs.csv of a step: rows in design order, rewritten atomically as each batch of runs ends."""

    def __init__(self, path: Path, order: list[str] | None, resume: bool):
        """``order``: the run ids in design order; None keeps every recorded row in file order."""
        self.path = path
        self.order = {rid: i for i, rid in enumerate(order or [])}
        self.rows: dict[str, dict[str, Any]] = {}
        if resume and path.is_file():
            try:
                old = pd.read_csv(path)
            except (pd.errors.EmptyDataError, pd.errors.ParserError):
                old = pd.DataFrame()
            for rec in old.to_dict("records"):
                if order is None or rec.get("run_id") in self.order:
                    rec["message"] = "" if pd.isna(rec.get("message")) else rec["message"]
                    self.rows[rec["run_id"]] = rec
                    self.order.setdefault(rec["run_id"], len(self.order))

    def known_hashes(self) -> set[str]:
        return {str(r["input_hash"]) for r in self.rows.values()}

    def add(self, rows: list[dict[str, Any]]) -> None:
        """Record the rows of a finished batch and rewrite the file (once per batch: rewriting it
        per row made a 1,500-run study quadratic in its run count)."""
        for row in rows:
            self.rows[row["run_id"]] = row
        self.write()

    def frame(self) -> pd.DataFrame:
        rows = sorted(self.rows.values(), key=lambda r: self.order.get(r["run_id"], 1 << 30))
        df = pd.DataFrame(rows)
        if df.empty:
            return df
        first = [c for c in ("run_id", "input_hash", "status", "message") if c in df.columns]
        return df[first + [c for c in df.columns if c not in first]]

    def write(self) -> None:
        write_csv(self.path, self.frame())


def write_table(path: Path, rows: list[dict[str, Any]] | pd.DataFrame) -> Path:
    df = rows if isinstance(rows, pd.DataFrame) else pd.DataFrame(rows)
    return write_csv(path, df)


def need_file(path: Path) -> Path:
    """``path``, or a clear error that a step's file is missing (its step has not run)."""
    if not path.is_file():
        raise ConfigError(f"{path}: missing (run the step first)")
    return path


def write_points(folder: Path, X, factors: list[str], name: str = "design.csv") -> Path:
    """A step's points (one row each, a column per factor)."""
    return write_table(folder / name, pd.DataFrame(X, columns=factors))


def read_json(path: Path) -> Any:
    return json.loads(Path(path).read_text())
