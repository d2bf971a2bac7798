"""Plain-text tables for a step's console summary (pure: strings in, strings out)."""

from __future__ import annotations


def fmt(v) -> str:
    if isinstance(v, float):
        return f"{v:.4g}" if abs(v) < 1e5 else f"{v:.4e}"
    return str(v)


def table(df, columns=None) -> str:
    columns = columns or list(df.columns)
    cells = [[str(c) for c in columns]] + [[fmt(r[c]) for c in columns] for _, r in df.iterrows()]
    w = [max(len(row[i]) for row in cells) for i in range(len(columns))]
    return "\n".join("  ".join(c.rjust(wi) for c, wi in zip(row, w, strict=True)) for row in cells)
