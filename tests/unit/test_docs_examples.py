"""The docs' examples run: every ```python block of docs/*.md is executed (from the checkout's
root, where its paths point), so a changed API breaks the build. The site itself is built with
`mkdocs build --strict` in CI."""

from __future__ import annotations

import re

import pytest

from tests.conftest import ROOT

BLOCK = re.compile(r"```python\n(.*?)```", re.S)
EXAMPLES = [(p.name, k, code) for p in sorted((ROOT / "docs").glob("*.md"))
            for k, code in enumerate(BLOCK.findall(p.read_text()))]


def test_the_docs_have_examples():
    assert {name for name, _, _ in EXAMPLES} >= {"api.md", "index.md"}


@pytest.mark.parametrize(("page", "k", "code"), EXAMPLES, ids=[f"{p}-{k}" for p, k, _ in EXAMPLES])
def test_docs_example_runs(page, k, code, monkeypatch, capsys):
    monkeypatch.chdir(ROOT)
    # compiled as a script of its own (not under this file's `from __future__ import annotations`)
    exec(compile(code, f"docs/{page}, example {k + 1}", "exec", dont_inherit=True), {"__name__": "__docs__"})
    assert capsys.readouterr().out.strip() or "assert" in code     # it showed or checked something
