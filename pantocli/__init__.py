"""pantocli: pantograph-catenary interaction studies from the command line."""

from __future__ import annotations

__version__ = "0.1.0"
