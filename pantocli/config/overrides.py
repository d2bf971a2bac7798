"""Dotted-path overrides of a config mapping (``a.b[2].c``): what ``--set``, study factors and
:meth:`pantocli.config.schema.SimulationConfig.updated` change. Pure: dicts in, a dict out."""

from __future__ import annotations

import copy
import re
from typing import Any

from pantocli.errors import ConfigError

_TOKEN = re.compile(r"([^.\[\]]+)|\[(\d+)\]")


def apply_overrides(data: dict[str, Any], changes: dict[str, Any], source: str) -> dict[str, Any]:
    """Set dotted-path fields (``a.b[2].c``) in a copy of ``data``; strings are parsed as YAML
    scalars when they come from the command line."""
    out = copy.deepcopy(data)
    problems = []
    for key, value in changes.items():
        tokens = [(m.group(1), m.group(2)) for m in _TOKEN.finditer(key)]
        if not tokens:
            problems.append(f"{source}: '{key}': empty field path")
            continue
        node: Any = out
        try:
            for i, (name, idx) in enumerate(tokens):
                last = i == len(tokens) - 1
                if name is not None:
                    if not isinstance(node, dict):
                        raise KeyError(name)
                    if last:
                        node[name] = value
                    else:
                        if node.get(name) is None:   # an absent optional mapping: setting a field creates it
                            node[name] = {}
                        node = node[name]
                else:
                    j = int(idx)
                    if not isinstance(node, list) or j >= len(node):
                        raise IndexError(j)
                    if last:
                        node[j] = value
                    else:
                        node = node[j]
        except (KeyError, IndexError):
            problems.append(f"{source}: '{key}': no such field or index")
    if problems:
        raise ConfigError(problems)
    return out


def get_path(data: dict[str, Any], path: str) -> Any:
    """Value at a dotted path of a config mapping (KeyError / IndexError when absent)."""
    node: Any = data
    for name, idx in ((m.group(1), m.group(2)) for m in _TOKEN.finditer(path)):
        node = node[name] if name is not None else node[int(idx)]
    return node
