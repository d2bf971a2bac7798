"""The study report: one self-contained HTML page (figures embedded) and a Markdown version.

:class:`Report` collects a report's blocks (headings, tables, figures) as HTML and Markdown;
:func:`pantocli.steps.report.build_report` fills one from a study's output folder (each step's
section from its type) and :func:`pantocli.io.report.write_report` writes it.
The HTML page marks on ``<body>`` how many of its images decoded (``data-images-loaded``
of ``data-images-total``), which the browser test reads.
"""

from __future__ import annotations

import base64
import html
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from pantocli.config.schema import RunSettings
from pantocli.io.figures import figure_bytes

CSS = """body{font-family:system-ui,Segoe UI,Helvetica,Arial,sans-serif;max-width:1150px;margin:2em auto;
color:#222;line-height:1.4}table{border-collapse:collapse;margin:.6em 0;font-size:13px}
td,th{border:1px solid #ccc;padding:3px 7px;text-align:right}th{background:#f0f0f0}
td:first-child,th:first-child{text-align:left}pre{background:#f7f7f7;padding:.8em;overflow-x:auto;font-size:12px}
img{max-width:100%;border:1px solid #eee;margin:.4em 0}.fail{color:#b00;font-weight:bold}.pass{color:#070}
h2{border-bottom:2px solid #ddd;padding-bottom:.2em;margin-top:1.6em}"""

CHECK_SCRIPT = """<script>
window.addEventListener('load', function () {
  var imgs = document.images, ok = 0;
  for (var i = 0; i < imgs.length; i++) { if (imgs[i].complete && imgs[i].naturalWidth > 0) ok++; }
  document.body.setAttribute('data-images-loaded', ok);
  document.body.setAttribute('data-images-total', imgs.length);
  document.body.setAttribute('data-tables', document.getElementsByTagName('table').length);
});
</script>"""


def _fmt(v: Any) -> str:
    if isinstance(v, (bool, np.bool_)):
        return "pass" if v else "FAIL"
    if isinstance(v, (float, np.floating)):
        if not np.isfinite(v):
            return "" if np.isnan(v) else str(v)
        return f"{v:.5g}"
    return str(v)


@dataclass
class Report:
    title: str
    blocks_html: list[str] = field(default_factory=list)
    blocks_md: list[str] = field(default_factory=list)
    images: dict[str, bytes] = field(default_factory=dict)

    def heading(self, text: str, level: int = 2) -> None:
        self.blocks_html.append(f"<h{level}>{html.escape(text)}</h{level}>")
        self.blocks_md.append(f"{'#' * level} {text}\n")

    def para(self, text: str) -> None:
        self.blocks_html.append(f"<p>{html.escape(text)}</p>")
        self.blocks_md.append(f"{text}\n")

    def pre(self, text: str) -> None:
        self.blocks_html.append(f"<pre>{html.escape(text)}</pre>")
        self.blocks_md.append(f"```\n{text.rstrip()}\n```\n")

    def table(self, df: pd.DataFrame, caption: str | None = None) -> None:
        cols = [str(c) for c in df.columns]
        rows = [[_fmt(v) for v in r] for r in df.itertuples(index=False)]
        cls = {"pass": ' class="pass"', "FAIL": ' class="fail"'}
        h = "<table>" + (f"<caption>{html.escape(caption)}</caption>" if caption else "")
        h += "<tr>" + "".join(f"<th>{html.escape(c)}</th>" for c in cols) + "</tr>"
        for r in rows:
            h += "<tr>" + "".join(f"<td{cls.get(c, '')}>{html.escape(c)}</td>" for c in r) + "</tr>"
        self.blocks_html.append(h + "</table>")
        md = (f"*{caption}*\n\n" if caption else "") + "| " + " | ".join(cols) + " |\n"
        md += "|" + "---|" * len(cols) + "\n"
        md += "".join("| " + " | ".join(r) + " |\n" for r in rows)
        self.blocks_md.append(md)

    def figure(self, make, name: str, caption: str, reuse: Path | None = None) -> None:
        """Embed a figure: ``make()`` draws it, unless ``reuse`` names a PNG that `panto plot`
        drew from the same data (newer than every table and JSON file beside it)."""
        if reuse is not None and _fresh(reuse):
            png = reuse.read_bytes()
        else:

            fig = make()
            png = figure_bytes(fig, "png")
            plt.close(fig)
        self.images[f"{name}.png"] = png
        b64 = base64.b64encode(png).decode()
        self.blocks_html.append(f'<figure><img alt="{html.escape(caption)}" src="data:image/png;base64,{b64}">'
                                f"<figcaption>{html.escape(caption)}</figcaption></figure>")
        self.blocks_md.append(f"![{caption}](report_files/{name}.png)\n")

    def html(self) -> str:
        return (f"<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'><title>{html.escape(self.title)}</title>"
                f"<style>{CSS}</style></head><body><h1>{html.escape(self.title)}</h1>"
                + "\n".join(self.blocks_html) + CHECK_SCRIPT + "</body></html>")

    def markdown(self) -> str:
        return f"# {self.title}\n\n" + "\n".join(self.blocks_md)


def _fresh(png: Path) -> bool:
    """True when ``png`` exists and is newer than the data files of its folder."""
    if not png.is_file():
        return False
    data = [p.stat().st_mtime for p in png.parent.iterdir() if p.suffix in (".csv", ".json")]
    return png.stat().st_mtime >= max(data, default=0.0)


def model_data(r: Report, cfg: dict[str, Any]) -> None:
    cat, pan, run = cfg["catenary"], cfg["pantograph"], cfg["run"]
    line = cat["name"]
    if "sections" in cat:      # a line of tension sections: the rows below are the first section's
        line += " (tension sections " + ", ".join(
            f"{s['name']} {s['start_m']:g} m - {s['start_m'] + sum(p['length_m'] for p in s['catenary']['spans']):g} m"
            if s["catenary"].get("spans") else s["name"] for s in cat["sections"]) + "; below: the first's data)"
        cat = cat["sections"][0]["catenary"]
    cw, mw = cat["contact_wire"], cat["messenger_wire"]
    rows = [
        ("line", line),
        ("spans x length", f"{cat['n_spans']} x {cat['span_length_m']:g} m" if cat.get("spans") is None else
         f"{len(cat['spans'])} spans of {min(s['length_m'] for s in cat['spans']):g} - "
         f"{max(s['length_m'] for s in cat['spans']):g} m"),
        ("encumbrance", f"{cat['encumbrance_m']:g} m"),
        ("contact wire", f"{cw['tension_N']:g} N, {cw['line_density_kg_m']:g} kg/m"),
        ("messenger wire", f"{mw['tension_N']:g} N, {mw['line_density_kg_m']:g} kg/m"),
        ("droppers per span", f"{len(cat['dropper_positions_m'])} at {cat['dropper_positions_m']} m"),
        ("pre-sag / stagger", f"{cat['presag_m'] * 1e3:g} mm / +/- {cat['stagger_m'] * 1e3:g} mm"),
        ("steady arm", f"{cat['steady_arm']['mass_kg']:g} kg, {cat['steady_arm']['stiffness_N_m']:g} N/m"),
        ("pantograph", pan["name"]), ("masses", f"{pan['masses_kg']} kg"),
        ("stiffnesses", f"{pan['stiffnesses_N_m']} N/m"), ("dampings", f"{pan['dampings_Ns_m']} N s/m"),
        ("static force", f"{pan['static_force_N']:g} N on mass {pan['static_force_mass'] + 1}"),
        ("element / time step", f"{run['element_length_m']:g} m / {run['time_step_s'] * 1e3:g} ms, {run['integrator']}"),
        ("window", RunSettings.model_validate(run).window_label()),
        ("filter", f"Butterworth order {run['filter_order']} forward-backward, {run['filter_cutoff_Hz']:g} Hz"),
    ]
    r.table(pd.DataFrame(rows, columns=["item", "value"]))
