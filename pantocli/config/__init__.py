"""Configuration: schema, loading, overrides."""

from __future__ import annotations

from pantocli.config.loader import load_config
from pantocli.config.schema import SimulationConfig

__all__ = ["SimulationConfig", "load_config"]
