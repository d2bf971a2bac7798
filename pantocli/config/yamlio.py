"""Reading YAML input strictly: every problem is a :class:`~pantocli.errors.ConfigError` naming the
file (and the line), never a parser traceback.

Refused, beyond what ``yaml.safe_load`` refuses (``!!python`` tags and the like):

- files over 1 MiB, files that are not UTF-8 text (the offending byte is named), empty files;
- a key given twice in one mapping (YAML's "last one wins" hides typos and merges gone wrong);
- anchors and aliases (``&a`` / ``*a``): pantocli files do not need them, and nested aliases
  expand exponentially (a few lines can ask for gigabytes).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml
from yaml.events import AliasEvent

from pantocli.errors import ConfigError

MAX_BYTES = 1 << 20
ECHO = 60   # at most this many characters of a given value are echoed in an error


def clip(value: Any, n: int = ECHO) -> str:
    """``repr(value)`` cut to ``n`` characters (an error message repeats what was given, briefly)."""
    text = repr(value)
    return text if len(text) <= n else text[: n - 3] + "..."


class _StrictLoader(yaml.SafeLoader):
    """SafeLoader without anchors, aliases or duplicate keys."""

    def compose_node(self, parent, index):
        if self.check_event(AliasEvent):
            event = self.peek_event()
            raise yaml.composer.ComposerError(None, None, f"alias *{event.anchor} is not allowed "
                                              "(anchors and aliases are not supported)", event.start_mark)
        event = self.peek_event()
        anchor = getattr(event, "anchor", None)
        if anchor is not None:
            raise yaml.composer.ComposerError(None, None, f"anchor &{anchor} is not allowed "
                                              "(anchors and aliases are not supported)", event.start_mark)
        return super().compose_node(parent, index)

    def construct_mapping(self, node, deep=False):
        seen: dict[Any, Any] = {}
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=True)
            try:
                hash(key)
            except TypeError:
                raise yaml.constructor.ConstructorError(None, None, "a mapping key must be a plain value",
                                                        key_node.start_mark) from None
            if key in seen:
                raise yaml.constructor.ConstructorError(
                    None, None, f"key {clip(key)} appears twice in one mapping (first on line "
                    f"{seen[key].line + 1}); give each field once", key_node.start_mark)
            seen[key] = key_node.start_mark
        return super().construct_mapping(node, deep=deep)


def _describe(exc: yaml.YAMLError) -> str:
    mark = getattr(exc, "problem_mark", None)
    problem = getattr(exc, "problem", None) or str(exc)
    where = f"line {mark.line + 1}, column {mark.column + 1}: " if mark is not None else ""
    return f"{where}{problem}".replace("\n", " ")


def parse_yaml(text: str, source: str) -> Any:
    """Parse YAML text strictly; ``source`` names where it came from in errors."""
    try:
        return yaml.load(text, Loader=_StrictLoader)   # a SafeLoader subclass
    except yaml.YAMLError as exc:
        raise ConfigError(f"{source}: not valid YAML: {_describe(exc)}") from None
    except RecursionError:
        raise ConfigError(f"{source}: nested too deeply") from None


def decode_utf8(data: bytes, path: Path | str, unit: str, hint: str, codec: str = "utf-8") -> str:
    """Bytes as UTF-8 text, or an error naming the offending byte and its line (or row)."""
    try:
        return data.decode(codec)
    except UnicodeDecodeError as exc:
        line = data[: exc.start].count(b"\n") + 1
        raise ConfigError(f"{path}: not UTF-8 text (byte 0x{data[exc.start]:02x} at offset {exc.start}, "
                          f"{unit} {line}); {hint}") from None


def read_text(path: Path | str, what: str = "file") -> str:
    """Read a UTF-8 text file of at most 1 MiB; a clear error otherwise."""
    path = Path(path)
    try:
        if path.is_dir():
            raise ConfigError(f"{path}: is a folder, not a {what}")
        with open(path, "rb") as fh:
            data = fh.read(MAX_BYTES + 1)
    except OSError as exc:
        raise ConfigError(f"{path}: cannot read {what} ({exc.strerror or exc})") from None
    if len(data) > MAX_BYTES:
        raise ConfigError(f"{path}: larger than {MAX_BYTES >> 20} MiB: not a {what} this tool reads")
    text = decode_utf8(data, path, "line", "save it as UTF-8")
    if "\x00" in text:
        raise ConfigError(f"{path}: binary data (a NUL byte), not a {what}")
    return text


def read_yaml_mapping(path: Path | str, what: str = "YAML file") -> dict[str, Any]:
    """Read a YAML file whose top level is a mapping of fields."""
    text = read_text(path, what)
    if not text.strip():
        raise ConfigError(f"{path}: empty file (expected a mapping of fields)")
    data = parse_yaml(text, str(path))
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: expected a mapping of fields at the top, got {type(data).__name__}")
    bad = [k for k in data if not isinstance(k, str)]
    if bad:
        raise ConfigError(f"{path}: field names must be text (given {clip(bad[0])})")
    return data
