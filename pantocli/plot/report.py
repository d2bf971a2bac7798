"""The study report: one self-contained HTML page (figures embedded) and a Markdown version.

Built from a study's output folder alone (manifest.json, design, runs, effects, rsm, optimum,
sweep); returns the texts and the figures' PNG bytes, which :func:`pantocli.io.report.write_report`
writes. The HTML page marks on ``<body>`` how many of its images decoded (``data-images-loaded``
of ``data-images-total``), which the browser test reads.
"""

from __future__ import annotations

import base64
import html
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import yaml

from pantocli.config.schema import RunSettings
from pantocli.errors import ConfigError
from pantocli.io.figures import figure_bytes
from pantocli.plot import figures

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
            import matplotlib.pyplot as plt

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


def _plotted_optimum(folder: Path, model: dict[str, Any]) -> dict[str, float] | None:
    """The optimum `panto plot` marks on this surface's figures (see plot.folder)."""
    from pantocli.plot.folder import _optimum_near

    opt = _optimum_near(folder)
    return opt if opt and set(opt) == set(model["factors"]) else None


def _registered(kind: str):
    from pantocli.study.registry import all_types

    entry = all_types().get(kind)
    return entry if entry is not None and entry.marker else None


def _screening_ranks(folder: Path, study: dict[str, Any]) -> dict[str, dict[str, int]]:
    """Plackett-Burman ranks per response of the study's screening step(s), to set beside other rankings."""
    out: dict[str, dict[str, int]] = {}
    for s in study.get("steps", []):
        f = folder / (s.get("name") or s["type"]) / "effects.csv"
        if s["type"] == "plackett-burman" and f.is_file():
            eff = pd.read_csv(f)
            eff = eff[eff["factor"] != "intercept"]
            for resp, t in eff.groupby("response"):
                out.setdefault(resp, {}).update(dict(zip(t["factor"], t["rank"].astype(int), strict=True)))
    return out


def _read_json(p: Path) -> Any:
    return json.loads(p.read_text())


def _model_data(r: Report, cfg: dict[str, Any]) -> None:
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


def _runs_table(runs: pd.DataFrame, design: dict[str, Any]) -> pd.DataFrame:
    names = [f["name"] for f in design["factors"]]
    resp = [x["name"] for x in design["responses"]]
    cols = ["run_id", "status", *[n for n in names if n in runs], *[x for x in resp if x in runs]]
    return runs[cols]


def build_report(folder: Path) -> Report:
    folder = Path(folder)
    manifests = sorted(folder.glob("*/manifest.json"))
    if not manifests:
        raise ConfigError(f"{folder}: no study steps here (no */manifest.json): give a study's output folder")
    first = _read_json(manifests[0])
    study = yaml.safe_load(first["study_text"])
    steps = [s.get("name") or s["type"] for s in study.get("steps", [])]
    steps = [s for s in steps if (folder / s / "manifest.json").is_file()]
    r = Report(title=f"Study report: {study.get('name', folder.name)}")
    r.para(f"Output folder: {folder}. Steps: {', '.join(steps)}.")
    screening_ranks = _screening_ranks(folder, study)
    r.heading("Study file")
    r.pre(first["study_text"])
    r.heading("Model")
    _model_data(r, first["base_config"])
    for name in steps:
        d = folder / name
        m = _read_json(d / "manifest.json")
        kind = next((s["type"] for s in study["steps"] if (s.get("name") or s["type"]) == name), "")
        r.heading(f"{name} ({kind})")
        if (d / "design.json").is_file():
            design = _read_json(d / "design.json")
            if kind == "ccd":
                r.para(f"Central composite design: {design['n_factorial']} factorial + {design['n_star']} star + "
                       f"{design['n_center']} centre runs, alpha = {design['alpha']:.4f} ({design['alpha_rule']}, "
                       f"{design['variant']}).")
            r.table(pd.DataFrame(design["factors"]), "factors and levels")
            runs = pd.read_csv(d / "runs.csv")
            r.table(_runs_table(runs, design), f"runs ({(runs['status'] == 'ok').sum()} of {len(runs)} ok)")
        if (d / "effects.csv").is_file():
            eff = pd.read_csv(d / "effects.csv")
            for resp in eff["response"].unique():
                t = eff[(eff["response"] == resp) & (eff["factor"] != "intercept")].sort_values("rank")
                r.table(t[["rank", "factor", "coef_coded", "effect", "coef_physical"]], f"main effects on {resp}, ranked")
                r.figure(lambda eff=eff, resp=resp: figures.pareto_figure(eff, resp), f"{name}_pareto_{resp}",
                         f"Pareto chart of the effects on {resp}", d / f"pareto_{resp}.png")
        if (d / "rsm.json").is_file():
            models = _read_json(d / "rsm.json")["models"]
            fit = pd.read_csv(d / "fit.csv")
            coef = pd.read_csv(d / "coefficients.csv")
            opt = next((_read_json(folder / s / "optimum.json")["x"] for s in steps
                        if (folder / s / "optimum.json").is_file()), None)
            for resp, model in models.items():
                st = model["stats"]
                r.para(f"{resp}: R^2 = {st['r2']:.5f}, adjusted R^2 = {st['r2_adj']:.5f}, predicted R^2 = "
                       f"{st['r2_pred']:.5f} ({model['n_runs']} runs, {len(model['terms'])} terms).")
                r.table(pd.DataFrame(st["anova"]), f"ANOVA of {resp}")
                r.table(coef[coef["response"] == resp].drop(columns=["response"]), f"coefficients of {resp}")
                x = opt if opt and set(opt) == set(model["factors"]) else None
                at = np.array([x[n] for n in model["factors"]]) if x else None
                r.figure(lambda model=model, at=at: figures.main_effects_figure(model, at), f"{name}_main_{resp}",
                         f"main effects of {resp}", d / f"main_effects_{resp}.png" if x == _plotted_optimum(d, model) else None)
                r.figure(lambda model=model, x=x: figures.contour_figure(model, x), f"{name}_contours_{resp}",
                         f"contours of {resp}", d / f"contours_{resp}.png" if x == _plotted_optimum(d, model) else None)
                r.figure(lambda fit=fit, resp=resp: figures.predicted_vs_simulated_figure(fit, resp), f"{name}_pvs_{resp}",
                         f"{resp}: predicted against simulated for the design runs", d / f"predicted_vs_simulated_{resp}.png")
        if (d / "optimum.json").is_file():
            o = _read_json(d / "optimum.json")
            rows = [{"factor": k, "original": o["original"].get(k), "optimum": v} for k, v in o["x"].items()]
            r.table(pd.DataFrame(rows), f"optimum of {o['response']} on the {o['objective']} "
                                        f"(f = {o['f']:.5g}, {o['nfev']} evaluations, {o['generations']} generations, "
                                        f"{'converged' if o['success'] else 'not converged'})")
            if o.get("verification"):
                r.table(pd.DataFrame(o["verification"]), "verification: predicted beside simulated")
            if (d / "history.csv").is_file():
                r.figure(lambda o=o, d=d: figures.de_history_figure(pd.read_csv(d / "history.csv"), o["response"]),
                         f"{name}_history", "best value per generation", d / "de_history.png")
        if (d / "sweep.csv").is_file():
            sw = pd.read_csv(d / "sweep.csv")
            adm = _read_json(d / "sweep.json")["highest_admissible_speed_km_h"]
            r.table(sw[["variant", "speed_km_h", "mean_contact_force_N", "std_contact_force_N",
                        "stat_max_contact_force_N", "stat_min_contact_force_N", "en50119_pass"]],
                    "speed sweep with the EN 50119 verdict")
            r.table(pd.DataFrame([{"variant": k, "highest admissible speed [km/h]": "none" if v is None else v}
                                  for k, v in adm.items()]), "highest admissible speed (EN 50119)")
            r.figure(lambda sw=sw: figures.sweep_figure(sw), f"{name}_sweep", "sigma and Fm +/- 3 sigma against speed",
                     d / "sweep.png")
        entry = _registered(kind)
        if entry is not None and entry.report is not None and entry.read is not None:
            entry.report(r, entry.read(d), {"screening_ranks": screening_ranks})
        r.para(f"Step ran {m['started']} to {m['ended']} with {m['jobs']} job(s).")
    r.heading("Provenance")
    prov = {k: first[k] for k in ("tool", "version", "python", "study_file", "study_sha256", "base_config_file",
                                   "seed", "host", "cores_available") if k in first}
    prov.update({f"package {k}": v for k, v in first["packages"].items()})
    r.table(pd.DataFrame(list(prov.items()), columns=["item", "value"]))
    return r
