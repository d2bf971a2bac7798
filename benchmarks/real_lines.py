"""The README's "Real lines" figures, printed from the model (not a test; nothing here is timed).

- The static elasticity (50 N, 1 m steps, the window's spans) of the shipped lines: EN 50318, the
  seed paper's s50-1, the stitched Re330, and the Re330 made simple (its stitch droppers, 4.5 m
  from the supports, hung from the messenger instead): max, min, where, mean and uniformity.
- The stitched Re330 against its simple twin at 330 km/h with the seed paper's pantograph
  (statistics over spans 9-10, EN 50119 and EN 50367 verdicts).
- The seed line as designed at 305 and 350 km/h (the tolerance study's reference).

    python benchmarks/real_lines.py
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from pantocli.config.loader import load_config  # noqa: E402
from pantocli.model.catenary import build_catenary  # noqa: E402
from pantocli.model.elasticity import elasticity  # noqa: E402
from pantocli.post.statistics import window_m  # noqa: E402
from pantocli.simulation import simulate  # noqa: E402

SIMPLE_RE330 = {"catenary.stitch_wire": None,
                "catenary.dropper_positions_m": [4.5, 9.0, 18.4, 27.8, 37.2, 46.6, 56.0, 60.5]}
LINES = {
    "EN 50318:2002 (en50318.yaml)": ("en50318.yaml", {}),
    "s50-1 (s50-1-305.yaml)": ("s50-1-305.yaml", {}),
    "Re330 stitched (re330-330.yaml)": ("re330-330.yaml", {}),
    "Re330 made simple (stitch droppers on the messenger)": ("re330-330.yaml", SIMPLE_RE330),
}


def main() -> None:
    print("static elasticity under 50 N, 1 m steps over the window's spans (one span shown: they repeat)")
    print(f"{'line':54s}{'max mm/N':>9s}{'at m':>7s}{'min mm/N':>9s}{'at m':>7s}{'mean':>7s}{'u':>7s}{'slack':>6s}")
    for label, (run, over) in LINES.items():
        cfg = load_config(ROOT / "configs" / run, over)
        a, b = window_m(cfg)
        el = elasticity(build_catenary(cfg.catenary, cfg.run), np.array(cfg.catenary.support_positions_m),
                        np.arange(a, b + 1e-9, 1.0), 50.0)
        s = el.spans[0]
        print(f"{label:54s}{s.max_mm_N:9.3f}{s.max_at_m - s.start_m:7.1f}{s.min_mm_N:9.3f}{s.min_at_m - s.start_m:7.1f}"
              f"{s.mean_mm_N:7.3f}{s.uniformity:7.3f}{int((el.slack_droppers > 0).sum()):6d}")
    print("\nRe330 at 330 km/h, the seed paper's pantograph, spans 9-10")
    for label, over in (("stitched", {}), ("made simple", SIMPLE_RE330)):
        out = simulate(load_config(ROOT / "configs" / "re330-330.yaml", over))
        p = out.speeds[0].pantographs[0]
        st = p.statistics
        print(f"  {label:12s} Fm {st.mean_contact_force_N:6.1f} N  sigma {st.std_contact_force_N:5.1f} N  "
              f"Fm+3s {st.stat_max_contact_force_N:6.1f}  Fm-3s {st.stat_min_contact_force_N:6.1f}  "
              f"max {st.max_contact_force_N:6.1f}  min {st.min_contact_force_N:6.1f}  uplift "
              f"{st.max_support_uplift_mm:5.1f} mm  EN 50119 {'pass' if p.checks['en50119_pass'] else 'FAIL'}  "
              f"EN 50367 {'pass' if p.checks['en50367_mean_below_upper_limit'] else 'FAIL'}  "
              f"({out.speeds[0].result.solver}, {out.wall_time_s:.0f} s)")
    print("\nthe seed line as designed (the tolerance study's reference)")
    out = simulate(load_config(ROOT / "configs" / "s50-1-305.yaml"), speeds_km_h=[305.0, 350.0])
    for sp in out.speeds:
        st = sp.pantographs[0].statistics
        print(f"  {sp.speed_km_h:g} km/h: sigma {st.std_contact_force_N:.2f} N, Fm+3s {st.stat_max_contact_force_N:.1f}, "
              f"Fm-3s {st.stat_min_contact_force_N:.1f}, uplift {st.max_support_uplift_mm:.1f} mm")


if __name__ == "__main__":
    main()
