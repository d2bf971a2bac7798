"""MkDocs hook: the reference pages are generated from the code when the site is built, so they
cannot drift from it -- the config reference from the pydantic schema's field descriptions, the
commands from click's own help, the step types from the study schema."""

from __future__ import annotations

import sys
import typing
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))


def _type_name(a) -> str:
    """A field's type in words: float, list of float, pair of float, none or SpanConfig, ..."""
    import types

    origin, args = typing.get_origin(a), typing.get_args(a)
    if origin is typing.Annotated:
        return _type_name(args[0])
    if origin in (typing.Union, types.UnionType):
        return " or ".join(_type_name(x) for x in args)
    if origin is list:
        return f"list of {_type_name(args[0])}" if args else "list"
    if origin is tuple:
        return "pair of " + _type_name(args[0]) if len(args) == 2 and args[0] == args[1] else \
            "(" + ", ".join(_type_name(x) for x in args) + ")"
    if origin is typing.Literal:
        return " or ".join(repr(x) for x in args)
    if a is type(None):
        return "none"
    return getattr(a, "__name__", str(a))


def _fields_table(model) -> str:
    rows = ["| field | type | default | what |", "|---|---|---|---|"]
    for name, f in model.model_fields.items():
        default = "required" if f.is_required() else repr(f.get_default(call_default_factory=True))
        desc = (f.description or "").replace("|", "\\|").replace("\n", " ")
        kind = _type_name(f.annotation).replace("|", "\\|")
        rows.append(f"| `{name}` | {kind} | `{default}` | {desc} |")
    return "\n".join(rows)


def _models(root) -> list:
    """Every model reachable from root's fields, root first, each once."""
    from pydantic import BaseModel

    seen, order, todo = set(), [], [root]
    while todo:
        m = todo.pop(0)
        if m in seen:
            continue
        seen.add(m)
        order.append(m)
        for f in m.model_fields.values():
            stack = [f.annotation]
            while stack:
                a = stack.pop()
                if isinstance(a, type) and issubclass(a, BaseModel):
                    todo.append(a)
                stack += list(typing.get_args(a))
    return order


def config_reference() -> str:
    from pantocli.config.schema import SimulationConfig

    out = []
    for m in _models(SimulationConfig):
        doc = " ".join((m.__doc__ or "").strip().split("\n\n")[0].split())
        out.append(f"## {m.__name__}\n\n{doc}\n\n{_fields_table(m)}\n")
    return "\n".join(out)


def step_reference() -> str:
    from pantocli.study import schema

    out = []
    for m in _models(schema.StudyConfig):
        if m is schema.StudyConfig:
            continue
        doc = " ".join((m.__doc__ or "").strip().split("\n\n")[0].split())
        out.append(f"### {m.__name__}\n\n{doc}\n\n{_fields_table(m)}\n")
    return "\n".join(out)


def commands_reference() -> str:
    import click

    from pantocli.cli import main

    ctx = click.Context(main, info_name="panto")
    out = []
    for name in sorted(main.list_commands(ctx)):
        cmd = main.get_command(ctx, name)
        sub = click.Context(cmd, info_name=f"panto {name}", parent=ctx)
        out.append(f"## panto {name}\n\n```text\n{cmd.get_help(sub)}\n```\n")
    return "\n".join(out)


MARKERS = {"<!-- config-reference -->": config_reference, "<!-- commands-reference -->": commands_reference,
           "<!-- step-reference -->": step_reference}


def on_page_markdown(markdown: str, page, config, files) -> str:
    for marker, make in MARKERS.items():
        if marker in markdown:
            markdown = markdown.replace(marker, make())
    return markdown
