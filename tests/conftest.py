from __future__ import annotations

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
CONFIGS = ROOT / "configs"
DATA = Path(__file__).resolve().parent / "data"


@pytest.fixture
def tiny_path() -> Path:
    return DATA / "tiny.yaml"


def systems_of(path: Path, over: dict, variants: list[dict]) -> list:
    """One system per variant of the config at ``path`` (``over`` set first, then the variant's own
    fields), at the run's first speed."""
    from pantocli.config.loader import load_config
    from pantocli.model.system import build_system

    out = []
    for v in variants:
        cfg = load_config(path, {**over, **v})
        out.append(build_system(cfg, cfg.run.speeds_km_h[0]))
    return out
