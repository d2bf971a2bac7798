"""Where shipped and user files are found: the one place that turns a name into a path.

The shipped ``configs/`` and ``studies/`` live beside the package in a source checkout and inside
it (``pantocli/configs``, ``pantocli/studies``, package data) in an installed wheel; the same names
work in both. A name given on the command line is looked up as a path first, then in the working
directory's ``configs/`` (``studies/``), then in the shipped files.
"""

from __future__ import annotations

import difflib
from pathlib import Path

from pantocli.errors import ConfigError

_PKG = Path(__file__).resolve().parent


def data_root(kind: str) -> Path:
    """The shipped ``configs`` or ``studies`` folder."""
    for cand in (_PKG / kind, _PKG.parent / kind):
        if cand.is_dir():
            return cand
    raise ConfigError(f"the shipped {kind}/ folder is missing from this installation (looked in {_PKG})")


def _known(folder: Path) -> list[str]:
    return sorted(p.stem for p in folder.glob("*.yaml")) if folder.is_dir() else []


def _not_found(what: str, name: str, looked: list[Path], known: list[str]) -> ConfigError:
    hint = difflib.get_close_matches(name, known, n=1)
    msg = f"{name}: no such {what} (looked in {', '.join(str(p) for p in looked)}"
    msg += f"; known: {', '.join(known)})" if known else ")"
    if hint:
        msg += f"; did you mean '{hint[0]}'?"
    return ConfigError(msg)


def _named(name: str, folders: list[Path]) -> Path | None:
    for folder in folders:
        for cand in (folder / name, folder / f"{name}.yaml"):
            if cand.is_file():
                return cand
    return None


def _named_file(kind: str, what: str, name: str) -> Path:
    p = Path(name)
    if p.is_file():
        return p
    folders = [Path(kind), data_root(kind)]
    found = _named(name, folders) if "/" not in name else None
    if found is None:
        raise _not_found(what, name, [Path("."), *folders], _known(data_root(kind)))
    return found


def run_file(name: str) -> Path:
    """A run file given on the command line: a path, or a name in ./configs or the shipped configs."""
    return _named_file("configs", "run file", name)


def study_file(name: str) -> Path:
    """A study file: a path, or a name in ./studies or the shipped studies."""
    return _named_file("studies", "study file", name)


def piece_file(kind: str, ref: str, run_dir: Path) -> Path:
    """A catenary or pantograph named in a run file: a name, looked up in ``<run dir>/<kind>/`` and
    the shipped ``configs/<kind>/``; or a relative path inside the run file's folder (a file name
    ending in .yaml: beside the run file). Absolute
    paths and paths that climb out of the run file's folder are refused: a config names model
    pieces, not arbitrary files."""
    p = Path(ref)
    if p.is_absolute() or ".." in p.parts:
        raise ConfigError(f"{kind}: '{ref}' is not allowed: give the name of a file in configs/{kind}/ "
                          f"(e.g. {', '.join(_known(data_root('configs') / kind)[:3])}) or a path inside "
                          f"{run_dir}")
    folders = [run_dir / kind, data_root("configs") / kind]
    beside = run_dir / p if p.suffix in (".yaml", ".yml") else None   # a file next to the run file
    if beside is not None and beside.is_file():
        found: Path | None = beside
    elif len(p.parts) == 1:
        found = _named(ref, folders)
    else:
        found = next((c for c in (run_dir / p, run_dir / f"{p}.yaml") if c.is_file()), None)
    if found is None:
        known = sorted(set(_known(run_dir / kind)) | set(_known(data_root("configs") / kind)))
        raise _not_found(f"{kind} file", ref, folders, known)
    return found
