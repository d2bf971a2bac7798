"""The package's layers: every import (at the top of a file or inside a function) runs down the
stack, and no file imports itself back through others.

    errors, version, resources <- config <- model <- solve <- post <- simulation <- study
    <- io <- plot <- steps <- api <- cli

``study`` is pure (no files written, no figures): designs, surfaces, optimisers, sensitivity
methods, the runner; ``io`` writes and reads files, ``plot`` draws (and may save through io);
``steps`` joins them (one module per step type); ``api`` and ``cli`` face the user.
"""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2] / "pantocli"
ORDER = ["errors", "version", "resources", "config", "model", "solve", "post", "simulation", "study", "io", "plot",
         "steps", "api", "cli", "__init__"]


def _layer(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else "__init__"


def _module_of(path: Path) -> str:
    rel = path.relative_to(ROOT.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts = parts[:-1] if len(parts) > 1 else parts
    return ".".join(parts)


def _imports(path: Path) -> list[tuple[str, int]]:
    """(module, line) of every pantocli import of a file (``from pantocli import x`` names x)."""
    tree = ast.parse(path.read_text(), str(path))
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out += [(a.name, node.lineno) for a in node.names if a.name.startswith("pantocli")]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0 and node.module.startswith("pantocli"):
            if node.module == "pantocli":
                out += [(f"pantocli.{a.name}", node.lineno) for a in node.names]
            else:
                out.append((node.module, node.lineno))
                out += [(f"{node.module}.{a.name}", node.lineno) for a in node.names
                        if (ROOT.parent / f"{node.module}.{a.name}".replace(".", "/")).with_suffix(".py").is_file()]
    return out


def _graph() -> dict[str, list[tuple[str, int]]]:
    files = {_module_of(p): p for p in ROOT.rglob("*.py")}
    return {m: [(t, ln) for t, ln in _imports(p) if t in files and t != m] for m, p in files.items()}


def test_every_import_runs_down_the_layers():
    bad = []
    for mod, targets in _graph().items():
        for t, line in targets:
            if ORDER.index(_layer(t)) > ORDER.index(_layer(mod)):
                bad.append(f"{mod}:{line} imports {t} ({_layer(mod)} -> {_layer(t)} runs up)")
    assert not bad, "\n".join(bad)


def test_no_import_circle():
    graph = {m: sorted({t for t, _ in ts}) for m, ts in _graph().items()}
    state: dict[str, int] = {}
    cycles = []

    def visit(m: str, path: list[str]) -> None:
        state[m] = 1
        for t in graph.get(m, []):
            if state.get(t) == 1:
                cycles.append(" -> ".join([*path[path.index(t):], m, t]) if t in path else f"{m} -> {t}")
            elif t not in state:
                visit(t, [*path, m])
        state[m] = 2

    for m in graph:
        if m not in state:
            visit(m, [])
    assert not cycles, "\n".join(cycles)


def test_the_study_layer_writes_no_file_and_draws_nothing():
    """No module of pantocli.study opens a file for writing or imports matplotlib."""
    bad = []
    for p in (ROOT / "study").glob("*.py"):
        text = p.read_text()
        for needle in ("matplotlib", "open(", ".write_text(", ".write_bytes(", "to_csv("):
            if needle in text:
                bad.append(f"{p.name}: {needle}")
    assert not bad, bad


def test_the_wheel_lists_every_package():
    """Each folder of the package is named in pyproject.toml's packages (else the wheel lacks it)."""
    import tomllib

    listed = set(tomllib.loads((ROOT.parent / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"])
    found = {_module_of(p) for p in ROOT.rglob("__init__.py")}
    assert found <= listed, sorted(found - listed)
