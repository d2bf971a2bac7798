"""`panto compare` against known answers, and malformed measured files.

- The model against its own time history (written at full precision): zero differences to
  round-off (1e-9 relative), offset estimated at zero (1e-6 m).
- A synthetic "measured" record: the model with two hidden catenary values (contact-wire tension
  and steady-arm stiffness), 3 % noise on the force, an unknown position offset and gaps. Compared
  with the nominal model, the offset comes back within one element (the issue's bound), and the
  record's statistics equal the hidden model's within the noise: the 3 % white noise, filtered at
  20 Hz out of a 250 Hz band, adds about 1 N rms, which moves sigma by well under 2 % and the mean
  by under 0.5 % (bounds used); the gaps only remove samples.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from click.testing import CliRunner

from pantocli.cli import main
from pantocli.config.loader import load_config
from pantocli.simulation import simulate
from tests.conftest import DATA

# the tiny line on a finer mesh (one element = 0.5 m), 5 spans so that a window has room around it
RUN = {"catenary.n_spans": 5, "run.element_length_m": 0.5, "run.time_step_s": 0.002, "run.window_spans": [3, 3]}
HIDDEN = {"catenary.contact_wire.tension_N": 22_000.0, "catenary.steady_arm.stiffness_N_m": 900.0}


def _run_file(tmp: Path, extra: dict | None = None) -> Path:
    import yaml

    data = yaml.safe_load((DATA / "tiny.yaml").read_text())
    data["catenary"]["n_spans"] = 5
    data["run"].update({"element_length_m": 0.5, "time_step_s": 0.002, "window_spans": [3, 3]})
    for k, v in (extra or {}).items():
        node = data
        *path, last = k.split(".")
        for p in path:
            node = node.setdefault(p, {})
        node[last] = v
    p = tmp / "run.yaml"
    p.write_text(yaml.safe_dump(data))
    return p


def _write(path: Path, df: pd.DataFrame, header: dict[str, object]) -> Path:
    with open(path, "w") as fh:
        for k, v in header.items():
            fh.write(f"# {k}: {v}\n")
        df.to_csv(fh, index=False, float_format="%.17g")
    return path


def test_compare_of_the_model_with_itself(tmp_path):
    cfg = load_config(DATA / "tiny.yaml", RUN)
    sp = simulate(cfg).speeds[0]
    rec = _write(tmp_path / "self.csv", pd.DataFrame({"time_s": sp.result.t_s, "position_m": sp.result.position_m[:, 0],
                                                      "contact_force_N": sp.result.contact_force_N[:, 0]}),
                 {"speed_km_h": 250})
    res = CliRunner().invoke(main, ["compare", str(_run_file(tmp_path)), str(rec), "--out", str(tmp_path / "o"),
                                    "--check", "--quiet"])
    assert res.exit_code == 0, res.output
    out = json.loads((tmp_path / "o" / "comparison.json").read_text())
    assert abs(out["offset_m"]) < 1e-6
    for row in out["statistics"]:
        if row["statistic"] != "max_support_uplift_mm":        # the record has no uplift columns
            assert abs(row["difference"]) <= 1e-9 * max(1.0, abs(row["measured"])), row
    for f in ("comparison.csv", "psd.csv", "aligned.csv", "comparison.png", "comparison.svg"):
        assert (tmp_path / "o" / f).is_file()


def _synthetic(tmp_path: Path, offset_m: float, drop: list[tuple[int, int]], noise: float = 0.03):
    cfg = load_config(DATA / "tiny.yaml", {**RUN, **HIDDEN})
    sp = simulate(cfg).speeds[0]
    rng = np.random.default_rng(5)
    f = sp.result.contact_force_N[:, 0]
    meas = f + noise * np.mean(f) * rng.standard_normal(len(f))
    df = pd.DataFrame({"time_s": sp.result.t_s, "position_m": sp.result.position_m[:, 0] - offset_m,
                       "contact_force_N": meas})
    for a, b in drop:
        df.loc[a:b, "contact_force_N"] = np.nan                # missing samples
    df = df.drop(index=range(drop[-1][0], drop[-1][1] + 1)) if drop else df   # and a stretch with no rows
    return _write(tmp_path / "measured.csv", df, {"speed_km_h": 250, "sampling_Hz": 500}), sp


def test_compare_recovers_offset_and_statistics(tmp_path):
    offset = 13.7                                              # not a multiple of the span (60 m) or element
    path, truth = _synthetic(tmp_path, offset, [(500, 510), (1000, 1003), (1200, 1220)])
    res = CliRunner().invoke(main, ["compare", str(_run_file(tmp_path)), str(path), "--out", str(tmp_path / "o"),
                                    "--quiet"])
    assert res.exit_code == 0, res.output
    out = json.loads((tmp_path / "o" / "comparison.json").read_text())
    assert abs(out["offset_m"] - offset) <= 0.5                 # one element
    meas = {r["statistic"]: r["measured"] for r in out["statistics"]}
    true = truth.pantographs[0].statistics
    assert meas["mean_contact_force_N"] == pytest.approx(true.mean_contact_force_N, rel=0.005)
    assert meas["std_contact_force_N"] == pytest.approx(true.std_contact_force_N, rel=0.02)
    assert any("missing" in n for n in out["notes"])
    # and the nominal model differs from the hidden one: the comparison shows it
    sim = {r["statistic"]: r["simulated"] for r in out["statistics"]}
    assert abs(sim["std_contact_force_N"] - true.std_contact_force_N) > 0.2


def test_uneven_sampling_is_resampled(tmp_path):
    cfg = load_config(DATA / "tiny.yaml", RUN)
    sp = simulate(cfg).speeds[0]
    keep = np.ones(len(sp.result.t_s), bool)
    keep[np.random.default_rng(2).choice(np.arange(10, len(keep) - 10), 40, replace=False)] = False
    rec = _write(tmp_path / "uneven.csv", pd.DataFrame({"time_s": sp.result.t_s[keep],
                                                        "position_m": sp.result.position_m[keep, 0],
                                                        "contact_force_N": sp.result.contact_force_N[keep, 0]}),
                 {"speed_km_h": 250, "sampling_Hz": 500})
    res = CliRunner().invoke(main, ["compare", str(_run_file(tmp_path)), str(rec), "--out", str(tmp_path / "o")])
    assert res.exit_code == 0, res.output
    out = json.loads((tmp_path / "o" / "comparison.json").read_text())
    assert any("uneven sampling" in n for n in out["notes"])
    sigma = next(r for r in out["statistics"] if r["statistic"] == "std_contact_force_N")
    assert abs(sigma["relative_difference"]) < 0.01


def test_check_fails_outside_tolerance(tmp_path):
    path, _ = _synthetic(tmp_path, 0.0, [(100, 101)])
    res = CliRunner().invoke(main, ["compare", str(_run_file(tmp_path)), str(path), "--out", str(tmp_path / "o"),
                                    "--check", "--tolerance", "sigma=0.5", "--quiet"])
    assert res.exit_code == 1
    assert "std_contact_force_N outside tolerance" in res.output


def test_check_cannot_pass_what_it_cannot_judge(tmp_path):
    """A requested tolerance that cannot be evaluated fails the check, naming the statistic and
    why: uplift on a record without uplift columns, and a relative tolerance on a loss of contact
    measured 0 %; an absolute tolerance judges a zero (loss=0.5abs). Before, both passed."""
    path, _ = _synthetic(tmp_path, 0.0, [(100, 101)])
    base = ["compare", str(_run_file(tmp_path)), str(path), "--check", "--quiet",
            "--tolerance", "sigma=50", "--tolerance", "Fm=50", "--tolerance", "Fm+3s=50", "--tolerance", "Fm-3s=50"]
    res = CliRunner().invoke(main, [*base, "--out", str(tmp_path / "a"), "--tolerance", "uplift=1"])
    assert res.exit_code == 1, res.output
    assert "max_support_uplift_mm (tolerance 1%) cannot be judged: the measured value is missing" in res.output
    res = CliRunner().invoke(main, [*base, "--out", str(tmp_path / "b"), "--tolerance", "loss=5"])
    assert res.exit_code == 1, res.output
    assert "loss_of_contact_percent (tolerance 5%) cannot be judged: the measured value is 0" in res.output
    res = CliRunner().invoke(main, [*base, "--out", str(tmp_path / "c"), "--tolerance", "loss=0.5abs"])
    assert res.exit_code == 0, res.output
    out = json.loads((tmp_path / "c" / "comparison.json").read_text())
    loss = next(r for r in out["statistics"] if r["statistic"] == "loss_of_contact_percent")
    assert loss["inside_tolerance"] is True and loss["tolerance_abs"] == 0.5


GOOD = "time_s,contact_force_N\n" + "".join(f"{i / 500:.3f},{120 + 10 * np.sin(i / 7):.4f}\n" for i in range(3000))


def _bad(text: str | bytes, *extra: str, header: str = "# speed_km_h: 250\n"):
    def files(tmp: Path):
        p = tmp / "measured.csv"
        data = text if isinstance(text, bytes) else (header + text).encode()
        p.write_bytes(data)
        return [str(p), *extra]
    return files


MALFORMED = {
    "wrong_columns": (_bad("t,f\n1,2\n2,3\n"), ["measured.csv", "time_s or position_m"]),
    "no_force_column": (_bad("time_s,force\n0,1\n0.002,2\n"), ["measured.csv", "'contact_force_N' is missing"]),
    "text_in_numbers": (_bad(GOOD.replace("0.010,", "ten,", 1)), ["measured.csv", "column 'time_s', row 8"]),
    "text_in_force": (_bad(GOOD.replace(",120.0000\n", ",high\n", 1)), ["column 'contact_force_N', row 3",
                                                                        "'high' is not a number"]),
    "empty": (_bad(b""), ["measured.csv: empty file"]),
    "header_only": (_bad("time_s,contact_force_N\n"), ["measured.csv", "0 data row(s)"]),
    "one_sample": (_bad("time_s,contact_force_N\n0,120\n"), ["measured.csv", "at least 2"]),
    "all_nan": (_bad("time_s,contact_force_N\n" + "".join(f"{i / 500},NaN\n" for i in range(50))),
                ["column 'contact_force_N': no numbers in it"]),
    "time_not_increasing": (_bad(GOOD.replace("0.010,", "0.004,", 1)), ["column 'time_s', row 8", "does not increase"]),
    "time_repeated": (_bad(GOOD.replace("0.010,", "0.008,", 1)), ["column 'time_s', row 8", "does not increase"]),
    "sampling_below_twice_cutoff": (_bad("time_s,contact_force_N\n" + "".join(f"{i / 30:.5f},120\n" for i in range(900))),
                                    ["measured.csv: sampling at 30 Hz is not above twice the filter's 20 Hz cutoff"]),
    "record_outside_the_line": (_bad("position_m,contact_force_N\n" + "".join(
        f"{1000 + i * 0.139:.3f},{120 + 10 * np.sin(i / 7):.3f}\n" for i in range(2000))), ["measured.csv",
                                                                                          "not the whole window"]),
    "record_shorter_than_window": (_bad("position_m,contact_force_N\n" + "".join(
        f"{125 + i * 0.139:.3f},{120 + 10 * np.sin(i / 7):.3f}\n" for i in range(200))), ["measured.csv",
                                                                                        "not the whole window"]),
    "no_speed": (_bad(GOOD, header=""), ["measured.csv: the record's speed is not given"]),
    "bad_speed_header": (_bad(GOOD, header="# speed_km_h: fast\n"), ["header '# speed_km_h: fast' is not a number"]),
    "speed_above_wave_speed": (_bad(GOOD, header="# speed_km_h: 470\n"), ["--speed-km-h: run.speeds_km_h:",
                                                                         "wave speed"]),
    "binary": (_bad(b"\x00\x01\x02"), ["measured.csv: binary data"]),
    "latin1": (_bad(GOOD.encode() + b"# caf\xe9\n", header=""), ["measured.csv: not UTF-8"]),
    "missing_file": (lambda tmp: [str(tmp / "nope.csv")], ["nope.csv: no such file"]),
    "bad_tolerance_stat": (_bad(GOOD, "--tolerance", "sigmaa=10"), ["--tolerance: 'sigmaa' is not a statistic"]),
    "bad_tolerance_value": (_bad(GOOD, "--tolerance", "sigma=-3"), ["--tolerance sigma: -3 must be a finite percent"]),
    "bad_abs_tolerance": (_bad(GOOD, "--tolerance", "loss=nanabs"), ["--tolerance loss: nan must be a finite value"]),
    "negative_speed_option": (_bad(GOOD, "--speed-km-h", "-250"), ["--speed-km-h: -250 must be a finite, positive"]),
    "sampling_nan": (_bad(GOOD, "--sampling-Hz", "nan"), ["--sampling-Hz: nan must be a finite, positive number"]),
    "offset_nan": (_bad(GOOD, "--offset-m", "nan"), ["--offset-m: nan must be a finite distance"]),
    "inf_in_force": (_bad(GOOD.replace(",120.0000\n", ",inf\n", 1)), ["column 'contact_force_N', row 3",
                                                                        "not a finite number"]),
    "position_backwards_time_forwards": (_bad("time_s,position_m,contact_force_N\n" + "".join(
        f"{i / 500:.3f},{300 - i * 0.139:.3f},120\n" for i in range(3000))), ["column 'position_m', row 4",
                                                                                "does not increase"]),
    "time_and_position_disagree": (_bad("time_s,position_m,contact_force_N\n" + "".join(
        f"{i / 500:.3f},{i * 0.139 * (1 + i / 3000):.3f},120\n" for i in range(3000))),
        ["column 'position_m'", "disagrees with the time column"]),
    "text_in_uplift": (_bad("time_s,contact_force_N,uplift_mm_at_120m\n" + "".join(
        f"{i / 500:.3f},120,{'lots' if i == 5 else 1.0}\n" for i in range(3000))),
        ["column 'uplift_mm_at_120m', row 8", "'lots' is not a number"]),
}


@pytest.mark.parametrize("name", list(MALFORMED))
def test_malformed_measured_file(name, tmp_path):
    files, expect = MALFORMED[name]
    args = files(tmp_path)
    out = tmp_path / "out"
    res = CliRunner().invoke(main, ["compare", str(_run_file(tmp_path)), *args, "--out", str(out)])
    assert res.exit_code == 2, res.output
    lines = [ln for ln in res.output.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: ") and "Traceback" not in res.output, res.output
    for piece in expect:
        assert piece in lines[0], (piece, lines[0])
    assert not out.exists()


def test_at_least_fifteen_malformed_files():
    assert len(MALFORMED) >= 15


def test_offset_on_an_irregular_line_is_found_absolutely(tmp_path):
    """A record of an irregular line (a random waviness and dropper errors), its positions shifted by
    1.45 spans: on a line that repeats nothing the offset is searched over the whole line, so it comes
    back absolutely (within one element), where a periodic line could only give it within a span."""
    irr = {"catenary.irregularity": {"random": {"rms_mm": 3.0, "wavelength_min_m": 2.0, "wavelength_max_m": 15.0,
                                                "seed": 9}, "droppers": {"sd_mm": 5.0, "seed": 4}}}
    cfg = load_config(DATA / "tiny.yaml", {**RUN, **irr})
    sp = simulate(cfg).speeds[0]
    offset = 87.3                                              # 1.455 spans of 60 m
    rng = np.random.default_rng(3)
    f = sp.result.contact_force_N[:, 0]
    df = pd.DataFrame({"time_s": sp.result.t_s, "position_m": sp.result.position_m[:, 0] - offset,
                       "contact_force_N": f + 0.02 * np.mean(f) * rng.standard_normal(len(f))})
    rec = _write(tmp_path / "measured.csv", df, {"speed_km_h": 250, "sampling_Hz": 500})
    extra = {"catenary.irregularity": {"random": {"rms_mm": 3.0, "wavelength_min_m": 2.0, "wavelength_max_m": 15.0,
                                                  "seed": 9}, "droppers": {"sd_mm": 5.0, "seed": 4}}}
    res = CliRunner().invoke(main, ["compare", str(_run_file(tmp_path, extra)), str(rec), "--out", str(tmp_path / "o"),
                                    "--quiet"])
    assert res.exit_code == 0, res.output
    out = json.loads((tmp_path / "o" / "comparison.json").read_text())
    assert abs(out["offset_m"] - offset) <= 0.5, out["offset_m"]
    assert any("repeats nothing" in n for n in out["notes"])
