"""Write a study report: report.html (self-contained), report.md and report_files/*.png."""

from __future__ import annotations

from pathlib import Path

from pantocli.io.writers import atomic_write, atomic_write_bytes


def write_report(folder: Path, report) -> list[Path]:
    folder = Path(folder)
    files = []
    for name, data in report.images.items():
        files.append(atomic_write_bytes(folder / "report_files" / name, data))
    files.append(atomic_write(folder / "report.html", lambda fh: fh.write(report.html())))
    files.append(atomic_write(folder / "report.md", lambda fh: fh.write(report.markdown())))
    return files
