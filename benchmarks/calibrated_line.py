"""The README's "The paper's line, calibrated" figures, printed from the model (not a test).

- The seed case on the assumed line (configs/s50-1-305.yaml) and on the calibrated one
  (configs/s50-1-305-calibrated.yaml, the calibrate step's output as written) against the line
  test of the paper's Table 3: Fm, sigma, Fm +/- 3 sigma at 305 km/h.
- The screening of sigma (the paper's 12-run Plackett-Burman, `panto study paper` and
  `paper-calibrated`, step screening): each line's ranking of the six factors by |coded effect|,
  and its Spearman rank correlation with the paper's ranking M1 > M2 > M3 > C3 > K1 > K2 (Table 5).

    python benchmarks/calibrated_line.py [--jobs 2]
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
from pathlib import Path

import pandas as pd
from scipy.stats import spearmanr

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from pantocli.config.loader import load_config  # noqa: E402
from pantocli.simulation import simulate  # noqa: E402

LINE_TEST = {"mean_contact_force_N": 145.8, "std_contact_force_N": 39.5, "stat_max_contact_force_N": 264.3,
             "stat_min_contact_force_N": 27.3}               # the paper's Table 3, 305 km/h
PAPER_RANKING = ["M1", "M2", "M3", "C3", "K1", "K2"]         # its Table 5, sigma


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--jobs", default="2")
    args = ap.parse_args()
    print("seed case at 305 km/h: Fm / sigma / Fm + 3 sigma / Fm - 3 sigma [N]")
    for name, run in (("assumed line", "s50-1-305.yaml"), ("calibrated line", "s50-1-305-calibrated.yaml")):
        st = simulate(load_config(ROOT / "configs" / run)).speeds[0].pantographs[0].statistics.as_dict()
        print(f"  {name:16s} " + " / ".join(f"{st[k]:.1f}" for k in LINE_TEST))
    print(f"  {'line test':16s} " + " / ".join(f"{v:.1f}" for v in LINE_TEST.values()))
    print("screening of sigma (12-run Plackett-Burman, coded effects), and Spearman's rank correlation with the "
          "paper's " + " > ".join(PAPER_RANKING))
    panto = Path(sys.executable).with_name("panto")
    for study in ("paper", "paper-calibrated"):
        out = Path(tempfile.mkdtemp()) / study
        subprocess.run([str(panto), "study", study, "--steps", "screening", "--no-report", "--quiet", "--jobs",
                        args.jobs, "--out", str(out)], cwd=ROOT, check=True)
        eff = pd.read_csv(out / "screening" / "effects.csv")
        eff = eff[(eff["response"] == "sigma") & (eff["factor"] != "intercept")].copy()
        eff["size"] = eff["coef_coded"].abs()
        eff = eff.sort_values("size", ascending=False)
        order = list(eff["factor"])
        rho = spearmanr([order.index(f) for f in PAPER_RANKING], range(len(PAPER_RANKING))).statistic
        print(f"  {study:16s} " + " > ".join(f"{f} {c:+.2f}" for f, c in zip(eff["factor"], eff["coef_coded"],
                                                                              strict=True))
              + f"   Spearman {rho:.2f}")


if __name__ == "__main__":
    main()
