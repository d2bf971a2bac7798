"""Writing figures: PNG and SVG, each to a temporary file renamed into place."""

from __future__ import annotations

import io
from pathlib import Path

from pantocli.io.writers import atomic_write_bytes

FORMATS = ("png", "svg")


def figure_bytes(fig, fmt: str = "png") -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format=fmt)
    return buf.getvalue()


def save_figure(fig, stem: Path, formats: tuple[str, ...] = FORMATS) -> list[Path]:
    """Save ``fig`` as stem.png and stem.svg; closes it."""
    # deferred: matplotlib loads only when a figure is saved
    import matplotlib.pyplot as plt

    out = []
    try:
        for fmt in formats:
            data = figure_bytes(fig, fmt)
            path = Path(f"{stem}.{fmt}")
            atomic_write_bytes(path, data)
            out.append(path)
    finally:
        plt.close(fig)
    return out
