"""Every class of bad input is refused up front: exit 2, no traceback, the file or option and the
field named, a short message, and the --out folder untouched; no simulation starts.

Each case builds its files in a fresh folder and runs the command in-process (click's CliRunner).
"No simulation starts" is asserted, not timed: the solvers are replaced by functions that fail the
test if they are called. The cases follow the classes of the trust issue: paths from data,
non-finite and absurd numbers, YAML, late checks of studies, blame, CSV input, CLI options.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest
import yaml
from click.testing import CliRunner

from pantocli.cli import main
from tests.conftest import CONFIGS, DATA, ROOT

MAX_MESSAGE = 2000


def _no_solver(*args, **kwargs):
    raise AssertionError("a simulation started for bad input")


@pytest.fixture(autouse=True)
def _solvers_forbidden(monkeypatch):
    import pantocli.solve.fast as fast
    import pantocli.solve.reference as reference

    monkeypatch.setattr(fast, "simulate_batch", _no_solver)
    monkeypatch.setattr(fast, "simulate_fast", _no_solver)
    monkeypatch.setattr(reference, "simulate_reference", _no_solver)


class Case:
    """A bad input: ``files(tmp)`` writes what it needs and returns the command line (with
    ``{out}`` for the output folder); ``expect`` are substrings of the error."""

    def __init__(self, files, expect: list[str]):
        self.files, self.expect = files, expect


def _run_file(tmp: Path, edit=None, text: str | None = None, name: str = "run.yaml") -> Path:
    """The tiny run file (3 spans of the EN 50318 line) in tmp, edited."""
    data = yaml.safe_load((DATA / "tiny.yaml").read_text())
    if edit:
        edit(data)
    p = tmp / name
    p.write_text(text if text is not None else yaml.safe_dump(data))
    return p


def _sim(edit=None, *extra, text=None):
    def files(tmp):
        return ["simulate", str(_run_file(tmp, edit, text)), "--out", "{out}", *extra]
    return files


def _set(path: str, value):
    def edit(d):
        node = d
        keys = path.split(".")
        for k in keys[:-1]:
            node = node.setdefault(k, {})
        node[keys[-1]] = value
    return edit


def _piece(kind: str, edit):
    """A run file with its own copy of a shipped piece, edited."""
    def files(tmp):
        src = CONFIGS / kind / ("en50318-2002.yaml")
        (tmp / kind).mkdir()
        piece = yaml.safe_load(src.read_text())
        edit(piece)
        (tmp / kind / "mine.yaml").write_text(yaml.safe_dump(piece))
        run = _run_file(tmp, lambda d: d.__setitem__(kind, "mine"))
        return ["simulate", str(run), "--out", "{out}"]
    return files


def _study(edit=None, *extra, text=None):
    def files(tmp):
        shutil.copy(DATA / "tiny.yaml", tmp / "tiny.yaml")
        data = yaml.safe_load((DATA / "tiny-study.yaml").read_text())
        if edit:
            edit(data)
        p = tmp / "study.yaml"
        p.write_text(text if text is not None else yaml.safe_dump(data))
        return ["study", str(p), "--out", "{out}", "--jobs", "1", *extra]
    return files


def _step(i, **kw):
    return lambda d: d["steps"][i].update(kw)


def _csv(text: str | bytes, *cmd):
    """fit-rsm on a runs.csv (with a real design.json beside it) holding ``text``."""
    def files(tmp):
        (tmp / "d").mkdir()
        design = {"kind": "ccd", "factors": [{"name": "M1", "low": 6.48, "high": 7.92},
                                             {"name": "K1", "low": 3780.0, "high": 4620.0}],
                  "responses": [{"name": "sigma"}]}
        (tmp / "d" / "design.json").write_text(json.dumps(design))
        p = tmp / "d" / "runs.csv"
        p.write_bytes(text if isinstance(text, bytes) else text.encode())
        return ["fit-rsm", str(p), "--response", "sigma", "--out", "{out}", *cmd]
    return files


def _measured(text: str | bytes | None, *extra):
    def files(tmp):
        p = tmp / "measured.csv"
        if text is not None:
            p.write_bytes(text if isinstance(text, bytes) else text.encode())
        return ["receptance", "en50318-2002", "--measured", str(p), "--out", "{out}", *extra]
    return files


GOOD_CSV = "run_id,status,M1,K1,sigma\n" + "".join(f"r{i},ok,{6.5 + 0.1 * i},{4000 + 50 * i},{25 + i}\n"
                                                   for i in range(12))
ALIAS_BOMB = "a: &a ['x','x','x','x','x','x','x','x','x']\nb: &b [*a,*a,*a,*a,*a,*a,*a,*a,*a]\n" \
             "c: &c [*b,*b,*b,*b,*b,*b,*b,*b,*b]\nname: *c\n"
TINY = (DATA / "tiny.yaml").read_text()

CASES: dict[str, Case] = {
    # --- paths from data ---------------------------------------------------------------------------
    "name_absolute_path": Case(_sim(None, "--set", "name=/tmp/elsewhere"), ["--set name", "plain folder name"]),
    "name_climbs_out": Case(_sim(_set("name", "../../../x")), ["run.yaml: name:", "plain folder name"]),
    "name_empty": Case(_sim(_set("name", "")), ["run.yaml: name:", "plain folder name"]),
    "name_hidden": Case(_sim(_set("name", ".hidden")), ["run.yaml: name:", "not starting with a dot"]),
    "name_with_slash": Case(_sim(_set("name", "a/b")), ["run.yaml: name:"]),
    "piece_absolute_path": Case(_sim(lambda d: d.__setitem__("catenary", "/etc/passwd")),
                                ["run.yaml: catenary: '/etc/passwd' is not allowed"]),
    "piece_climbs_out": Case(_sim(lambda d: d.__setitem__("pantograph", "../../pantograph/x.yaml")),
                             ["run.yaml: pantograph:", "is not allowed"]),
    "piece_unknown_name": Case(_sim(lambda d: d.__setitem__("pantograph", "en50318-2020")),
                               ["run.yaml: en50318-2020: no such pantograph file", "did you mean 'en50318-2002'"]),
    "piece_not_a_name": Case(_sim(lambda d: d.__setitem__("pantograph", 12)),
                             ["run.yaml: pantograph: expected a file name or a mapping"]),
    "out_is_someone_elses_folder": Case(lambda tmp: (tmp.joinpath("theirs").mkdir(),
                                                     tmp.joinpath("theirs", "notes.txt").write_text("x"),
                                                     ["simulate", str(_run_file(tmp)), "--out",
                                                      str(tmp / "theirs")])[-1],
                                        ["--out", "was not written by panto"]),
    "out_is_a_file": Case(lambda tmp: (tmp.joinpath("f").write_text("x"),
                                       ["simulate", str(_run_file(tmp)), "--out", str(tmp / "f")])[-1],
                          ["--out", "is a file"]),
    # --- non-finite and absurd numbers --------------------------------------------------------------
    "mass_inf": Case(_piece("pantograph", lambda p: p.__setitem__("masses_kg", [float("inf"), 15.0])),
                     ["mine.yaml: masses_kg[0]:", "finite"]),
    "tension_inf": Case(_piece("catenary", lambda c: c["contact_wire"].__setitem__("tension_N", float("inf"))),
                        ["mine.yaml: contact_wire.tension_N:"]),
    "start_nan": Case(_sim(_set("run.start_position_m", float("nan"))), ["run.yaml: run.start_position_m:"]),
    "static_force_huge": Case(_sim(None, "--set", "pantograph.static_force_N=1e308"),
                              ["--set pantograph.static_force_N", "less than or equal to 10000"]),
    "gravity_huge": Case(_sim(_set("run.gravity_m_s2", 1e308)), ["run.yaml: run.gravity_m_s2:"]),
    "contact_stiffness_huge": Case(_sim(_set("run.contact_stiffness_N_m", 1e308)),
                                   ["run.yaml: run.contact_stiffness_N_m:"]),
    "start_far_before_line": Case(_sim(_set("run.start_position_m", -1e6)), ["run.yaml: run.start_position_m:"]),
    "n_spans_huge": Case(_sim(None, "--set", "catenary.n_spans=10000000"), ["--set catenary.n_spans"]),
    "element_longer_than_gaps": Case(_sim(_set("run.element_length_m", 20.0)),
                                     ["run.yaml: run.element_length_m:", "shortest gap"]),
    "too_many_unknowns": Case(_sim(None, "--set", "catenary.n_spans=500", "--set", "run.element_length_m=0.005",
                                   "--set", "run.time_step_s=1e-5"), ["run.element_length_m", "unknowns"]),
    "too_many_steps": Case(_sim(_set("run.time_step_s", 1e-7)), ["run.yaml: run.time_step_s:", "steps"]),
    "trailing_pantograph_misses_window": Case(_sim(_set("train.pantograph_offsets_m", [0.0, 150.0])),
                                              ["run.yaml: train.pantograph_offsets_m:", "never crosses the window"]),
    "speed_above_wave_speed": Case(_sim(None, "--speed-km-h", "500"),
                                   ["--speed-km-h: run.speeds_km_h:", "wave speed"]),
    "speed_negative": Case(_sim(None, "--speed-km-h", "-5"), ["--speed-km-h: run.speeds_km_h[0]:"]),
    "speed_zero": Case(_sim(None, "--speed-km-h", "0"), ["--speed-km-h: run.speeds_km_h[0]:"]),
    "masses_empty": Case(_piece("pantograph", lambda p: p.__setitem__("masses_kg", [])), ["mine.yaml: masses_kg:"]),
    "stiffness_count": Case(_piece("pantograph", lambda p: p.__setitem__("stiffnesses_N_m", [1.0])),
                            ["mine.yaml:", "stiffnesses_N_m needs one value per mass"]),
    "hht_alpha_too_big": Case(_sim(_set("run.hht_alpha", 0.5)), ["run.yaml: run.hht_alpha:"]),
    "window_from_zero": Case(_sim(_set("run.window_spans", [0, 1])), ["run.yaml: run.window_spans:"]),
    "droppers_not_increasing": Case(_piece("catenary", lambda c: c.__setitem__("dropper_positions_m", [5.0, 4.0])),
                                    ["mine.yaml: dropper_positions_m"]),
    "text_for_a_number": Case(_piece("catenary", lambda c: c["contact_wire"].__setitem__("tension_N", "lots")),
                              ["mine.yaml: contact_wire.tension_N:", "'lots'"]),
    "long_value_echoed_short": Case(_piece("catenary", lambda c: c["contact_wire"].__setitem__("tension_N", "9" * 10 ** 5 + "x")),
                                    ["mine.yaml: contact_wire.tension_N:", "..."]),
    # --- blame: the option or file a value came from -----------------------------------------------
    "set_list_blames_option": Case(_sim(None, "--set", "pantograph.masses_kg=[1,2,3]"),
                                   ["--set pantograph.masses_kg: pantograph:", "one value per mass"]),
    "set_unknown_field": Case(_sim(None, "--set", "run.contct_stiffness_N_m=1"),
                              ["run.contct_stiffness_N_m", "unknown field; did you mean 'contact_stiffness_N_m'"]),
    "set_no_such_path": Case(_sim(None, "--set", "pantograph.masses_kg[9]=1"), ["--set", "no such field or index"]),
    "set_without_equals": Case(_sim(None, "--set", "run.time_step_s"), ["--set:", "key=value"]),
    "filter_cutoff_blamed": Case(_sim(_set("run.filter_cutoff_Hz", 600.0)),
                                 ["run.yaml: run.filter_cutoff_Hz:", "too high for the time step"]),
    "presag_model_error_names_file": Case(_piece("catenary", lambda c: c.__setitem__("presag_m", 0.5)),
                                          ["mine.yaml: presag_m:", "in compression"]),
    "encumbrance_model_error_names_option": Case(
        _sim(None, "--set", "catenary.encumbrance_m=0.001", "--set", "catenary.presag_m=0.2"),
        ["--set catenary.", "catenary."]),
    "unknown_key_did_you_mean": Case(_sim(_set("run.contact_stifness_N_m", 5e4)),
                                     ["run.yaml: run.contact_stifness_N_m: unknown field; did you mean"]),
    # --- YAML -------------------------------------------------------------------------------------
    "duplicate_key": Case(_sim(text=TINY + "name: again\nname: twice\n"), ["run.yaml: not valid YAML", "appears twice"]),
    "duplicate_nested_key": Case(_sim(text=TINY.replace("run:\n", "run:\n  time_step_s: 0.002\n  time_step_s: 0.001\n")),
                                 ["run.yaml", "time_step_s", "appears twice"]),
    "alias_bomb": Case(_sim(text=ALIAS_BOMB), ["run.yaml: not valid YAML", "anchor"]),
    "alias_simple": Case(_sim(text="x: &v 1\n" + TINY.replace("n_spans: 3", "n_spans: *v")), ["run.yaml", "not allowed"]),
    "binary_file": Case(_sim(text="\x00\x01\x02 binary"), ["run.yaml: binary data"]),
    "latin1_bytes": Case(lambda tmp: (tmp.joinpath("run.yaml").write_bytes(TINY.encode() + b"# caf\xe9\n"),
                                      ["simulate", str(tmp / "run.yaml"), "--out", "{out}"])[-1],
                         ["run.yaml: not UTF-8 text", "0xe9"]),
    "empty_file": Case(_sim(text=""), ["run.yaml: empty file"]),
    "top_level_list": Case(_sim(text="- 1\n- 2\n"), ["run.yaml: expected a mapping"]),
    "yaml_syntax": Case(_sim(text="run: {speeds_km_h: [250\n"), ["run.yaml: not valid YAML: line"]),
    "python_tag": Case(_sim(text="name: !!python/object/apply:os.system ['echo hi']\n"), ["run.yaml: not valid YAML"]),
    "huge_file": Case(_sim(text="# " + "x" * (1 << 20) + "\n" + TINY), ["run.yaml: larger than 1 MiB"]),
    "run_file_missing": Case(lambda tmp: ["simulate", str(tmp / "nope.yaml"), "--out", "{out}"],
                             ["nope.yaml: no such run file"]),
    # --- studies: everything checked before the first file ----------------------------------------
    "de_strategy_unknown": Case(_study(_step(3, strategy="rand9bin")), ["study.yaml: steps[3] (de).strategy:", "rand9bin"]),
    "de_population_too_small": Case(_study(_step(3, popsize=4, factors=["M1"], objective="simulator", surface=None)),
                                    ["steps[3] (de).popsize:", "at least 5"]),
    "sweep_variant_bad_path": Case(_study(lambda d: d["steps"][4]["variants"].append(
        {"name": "x", "set": {"pantograph.massez_kg[0]": 5.0}})), ["steps[4] (sweep).variants[2] (x)",
                                                                   "'pantograph.massez_kg[0]': no such field"]),
    "sweep_variant_bad_value": Case(_study(lambda d: d["steps"][4]["variants"].append(
        {"name": "neg", "set": {"pantograph.masses_kg[0]": -5.0}})), ["steps[4] (sweep).variants[2] (neg)",
                                                                      "greater than 0"]),
    "sweep_speed_above_wave_speed": Case(_study(_step(4, speeds_km_h=[250, 480])), ["steps[4] (sweep)", "wave speed"]),
    "design_point_invalid": Case(_study(lambda d: (d["factors"][2].update({"low": 0.0, "high": 110.0}),
                                                   d["steps"][1].update({"factors": ["M1", "C2"], "alpha": "rotatable",
                                                                         "variant": "circumscribed"}))),
                                 ["steps[1] (ccd): 1 of 9 design points are not valid models", "dampings_Ns_m"]),
    "dask_without_scheduler": Case(_study(None, "--backend", "dask"), ["--backend dask needs --scheduler"]),
    "dask_unreachable": Case(_study(None, "--backend", "dask", "--scheduler", "tcp://127.0.0.1:9"),
                             ["--scheduler tcp://127.0.0.1:9: cannot reach the scheduler"]),
    "study_name_with_slash": Case(_study(lambda d: d.__setitem__("name", "../x")), ["study.yaml: name:"]),
    "study_out_absolute": Case(lambda tmp: [*_study(lambda d: d.__setitem__("out", "/tmp/x"))(tmp)[:2], "--jobs", "1"],
                               ["study.yaml: out:", "relative folder"]),
    "study_base_config_missing": Case(_study(lambda d: d.__setitem__("base_config", "nope.yaml")),
                                      ["study.yaml: base_config: no such file"]),
    "study_factor_path_unknown": Case(_study(lambda d: d["factors"][0].__setitem__("path", "pantograph.mass[0]")),
                                      ["study.yaml: factors[0].path:", "not a field"]),
    "study_unknown_response": Case(_study(_step(2, responses=["sigmaa"])), ["unknown response 'sigmaa'"]),
    "study_duplicate_key": Case(_study(text=(DATA / "tiny-study.yaml").read_text() + "seed: 8\n"),
                                ["study.yaml: not valid YAML", "appears twice"]),
    "study_steps_unknown": Case(_study(None, "--steps", "screenin"), ["--steps: unknown step 'screenin'"]),
    "study_response_speed_above_wave_speed": Case(_study(lambda d: d["responses"][0].__setitem__("speed_km_h", 470.0)),
                                                  ["design points are not valid models", "wave speed"]),
    "study_low_above_high": Case(_study(lambda d: d["factors"][2].update({"low": 110.0, "high": 70.0})),
                                 ["study.yaml: factors[2]", "did you swap them"]),
    "study_percent_100": Case(_study(lambda d: d["factors"][0].__setitem__("percent", 100)),
                              ["study.yaml: factors[0].percent:"]),
    # --- CSV input ----------------------------------------------------------------------------------
    "fit_rsm_empty_csv": Case(_csv(""), ["runs.csv: empty file"]),
    "fit_rsm_binary_csv": Case(_csv(b"\x00\xff\x00binary"), ["runs.csv: binary data"]),
    "fit_rsm_latin1_csv": Case(_csv(GOOD_CSV.encode() + b"r99,ok,6.5,4000,caf\xe9\n"), ["runs.csv: not UTF-8"]),
    "fit_rsm_text_in_factor": Case(_csv(GOOD_CSV.replace("6.6,", "six,", 1)), ["runs.csv: column 'M1', row 3",
                                                                               "'six' is not a finite number"]),
    "fit_rsm_missing_response": Case(_csv(GOOD_CSV.replace("sigma", "sigmo")), ["runs.csv: column 'sigma' is missing"]),
    "fit_rsm_missing_file": Case(lambda tmp: ["fit-rsm", str(tmp / "runs.csv"), "--response", "sigma",
                                              "--out", "{out}"], ["runs.csv: no such file"]),
    "fit_rsm_no_design": Case(lambda tmp: (tmp.joinpath("runs.csv").write_text(GOOD_CSV),
                                           ["fit-rsm", str(tmp / "runs.csv"), "--response", "sigma",
                                            "--out", "{out}"])[-1], ["design.json: missing"]),
    "fit_rsm_too_few_rows": Case(_csv("run_id,status,M1,K1,sigma\nr1,ok,6.5,4000,25\n"), ["runs.csv", "at least 2"]),
    "measured_missing_file": Case(_measured(None), ["measured.csv: no such file"]),
    "measured_empty": Case(_measured(""), ["measured.csv: empty file"]),
    "measured_wrong_columns": Case(_measured("f,mag\n1,2\n"), ["measured.csv: column 'frequency_Hz' is missing"]),
    "measured_text_in_numbers": Case(_measured("frequency_Hz,magnitude_m_N\n" + "1,1e-3\n" * 5 + "2,big\n"),
                                     ["measured.csv: column 'magnitude_m_N', row 7"]),
    "measured_negative_magnitude": Case(_measured("frequency_Hz,magnitude_m_N\n" + "".join(
        f"{i},{-1e-3 if i == 3 else 1e-3}\n" for i in range(1, 8))), ["measured.csv: column 'magnitude_m_N', row 4",
                                                                    "must be positive"]),
    "measured_binary": Case(_measured(b"\x00\x01"), ["measured.csv: binary data"]),
    "receptance_bounds_swapped": Case(_measured("frequency_Hz,magnitude_m_N\n" + "".join(
        f"{i},1e-3\n" for i in range(1, 8)), "--fit", "--bounds", "2,0.5"), ["--bounds: '2,0.5'", "0 < lo < 1 < hi"]),
    "receptance_bounds_not_numbers": Case(_measured("frequency_Hz,magnitude_m_N\n1,1\n", "--fit", "--bounds", "a,b"),
                                          ["--bounds: 'a,b' must be two factors"]),
    "receptance_fit_without_measured": Case(lambda tmp: ["receptance", "en50318-2002", "--fit", "--out", "{out}"],
                                            ["--fit needs --measured"]),
    # --- CLI options (click refuses them, naming the option) ---------------------------------------
    "jobs_zero": Case(_study(None, "--jobs", "0"), ["'--jobs'"]),
    "batch_zero": Case(_study(None, "--batch", "0"), ["'--batch'"]),
    "speed_not_a_number": Case(_sim(None, "--speed-km-h", "fast"), ["'--speed-km-h'"]),
    "fmax_negative": Case(lambda tmp: ["receptance", "en50318-2002", "--fmax-Hz", "-1", "--out", "{out}"],
                          ["'--fmax-Hz'"]),
    "check_unknown": Case(_sim(None, "--check", "en50999"), ["'--check'"]),
}


# --- the global steps' settings (checked before any run) -------------------------------------------
def _global(step: dict):
    return _study(lambda d: d.__setitem__("steps", [step]))


CASES.update({
    "sobol_n_not_power_of_two": Case(_global({"type": "sobol", "name": "s", "n": 100}),
                                     ["study.yaml: steps[0].n:", "not a power of two"]),
    "nsga2_one_objective": Case(_global({"type": "nsga2", "name": "f", "objectives": [{"response": "sigma"}]}),
                                ["steps[0].objectives:", "NSGA-II needs two or more"]),
    "nsga2_constraint_unknown_response": Case(_global({"type": "nsga2", "name": "f", "objectives": [
        {"response": "sigma"}, {"response": "Fm"}], "constraints": [{"response": "Fmax", "max": 350}]}),
        ["steps[0]: unknown response 'Fmax'"]),
    "uncertainty_unknown_factor": Case(_global({"type": "uncertainty", "name": "u", "tolerances": [
        {"factor": "M9", "normal": {"sd_percent": 3}}]}), ["steps[0].tolerances[0].factor: unknown factor 'M9'"]),
    "uncertainty_two_distributions": Case(_global({"type": "uncertainty", "name": "u", "tolerances": [
        {"factor": "M1", "normal": {"sd_percent": 3}, "uniform": {"percent": 5}}]}),
        ["steps[0].tolerances[0]:", "give normal"]),
    "morris_odd_levels": Case(_global({"type": "morris", "name": "m", "levels": 5}), ["steps[0].levels:"]),
    "morris_optimal_without_candidates": Case(_global({"type": "morris", "name": "m", "optimal_trajectories": 4,
                                                       "trajectories": 4}), ["steps[0]:", "candidates"]),
    "surface_objective_without_surface": Case(_global({"type": "sobol", "name": "s", "objective": "surface"}),
                                              ["steps[0]:", "needs `surface:`"]),
    "response_both_speed_fields": Case(_study(lambda d: d["responses"][0].update({"speeds_km_h": [250, 300]})),
                                       ["study.yaml: responses[0]:", "give speed_km_h, or speeds_km_h"]),
    "de_on_a_per_speed_response": Case(_study(lambda d: (d["responses"][1].pop("speed_km_h"),
                                                         d["responses"][1].update({"speeds_km_h": [200, 250],
                                                                                   "aggregate": "each"}))),
                                       ["steps[3]: response 'sigma' has one value per speed"]),
})


# --- real lines: spans as built, local properties, irregularities ---------------------------------
def _spans(spans, **more):
    """The tiny run's catenary given span by span (piece file catenary/mine.yaml)."""
    def edit(c):
        c.pop("n_spans", None)
        c.pop("span_length_m", None)
        c["spans"] = spans
        c.update(more)
    return _piece("catenary", edit)


def _irregular(irr: dict, csv: str | None = None, name: str = "height.csv"):
    def files(tmp):
        if csv is not None:
            (tmp / name).write_text(csv)
        run = _run_file(tmp, lambda d: d["catenary"].__setitem__("irregularity", irr))
        return ["simulate", str(run), "--out", "{out}"]
    return files


SPANS3 = [{"length_m": 60.0}, {"length_m": 60.0}, {"length_m": 60.0}]
CASES.update({
    "spans_and_span_length": Case(_spans(SPANS3, span_length_m=60.0),
                                  ["mine.yaml: span_length_m:", "either spans or span_length_m"]),
    "spans_count_disagrees": Case(_spans(SPANS3, n_spans=4), ["mine.yaml: n_spans:", "does not match the 3 spans"]),
    "span_dropper_outside": Case(_spans([{"length_m": 60.0}, {"length_m": 30.0}, {"length_m": 60.0}]),
                                 ["mine.yaml: spans[1].dropper_positions_m:", "inside the span"]),
    "last_anchor_raised_on_uniform_line": Case(_sim(_set("catenary.last_anchor_height_m", 0.4)),
                                               ["run.yaml: catenary.last_anchor_height_m:", "span by span"]),
    "dropper_heights_count": Case(_spans([{"length_m": 60.0, "dropper_heights_m": [0.0, 0.1]}, {"length_m": 60.0}]),
                                  ["mine.yaml: spans[0].dropper_heights_m:", "one height per dropper"]),
    "span_length_negative": Case(_spans([{"length_m": -60.0}]), ["mine.yaml: spans[0].length_m:"]),
    "point_mass_outside_line": Case(_sim(_set("catenary.point_masses", [{"position_m": 500.0, "mass_kg": 5.0}])),
                                    ["run.yaml: catenary.point_masses[0].position_m:", "inside the line"]),
    "point_mass_stiff_without_length": Case(_sim(_set("catenary.point_masses", [
        {"position_m": 50.0, "mass_kg": 5.0, "bending_stiffness_Nm2": 1000.0}])),
        ["run.yaml: catenary.point_masses[0].length_m:"]),
    "worn_removes_everything": Case(_sim(_set("catenary.worn_sections", [
        {"from_m": 10.0, "to_m": 20.0, "remaining_area_fraction": 0.0}])),
        ["run.yaml: catenary.worn_sections[0].remaining_area_fraction:"]),
    "worn_backwards": Case(_sim(_set("catenary.worn_sections", [
        {"from_m": 30.0, "to_m": 20.0, "remaining_area_fraction": 0.8}])),
        ["run.yaml: catenary.worn_sections[0].to_m:", "end after it starts"]),
    "worn_beyond_line": Case(_sim(_set("catenary.worn_sections", [
        {"from_m": 150.0, "to_m": 900.0, "remaining_area_fraction": 0.8}])),
        ["run.yaml: catenary.worn_sections[0].to_m:", "beyond the end"]),
    "profile_not_increasing": Case(_irregular({"profile_csv": "height.csv"},
                                              "position_m,deviation_mm\n0,0\n100,1\n90,2\n180,0\n"),
                                   ["catenary.irregularity.profile.position_m:", "increase strictly", "height.csv"]),
    "profile_outside_line": Case(_irregular({"profile_csv": "height.csv"}, "position_m,deviation_mm\n20,0\n100,1\n"),
                                 ["catenary.irregularity.profile:", "cover the whole line"]),
    "profile_text_in_column": Case(_irregular({"profile_csv": "height.csv"},
                                              "position_m,deviation_mm\n0,0\n100,lots\n180,0\n"),
                                   ["height.csv: column 'deviation_mm', row 3"]),
    "profile_missing_file": Case(_irregular({"profile_csv": "nothere.csv"}), ["nothere.csv: no such file"]),
    "profile_climbs_out": Case(_irregular({"profile_csv": "../../etc/passwd"}),
                               ["catenary.irregularity.profile_csv:", "relative path without .."]),
    "random_seed_not_integer": Case(_irregular({"random": {"rms_mm": 1.0, "wavelength_min_m": 1.0,
                                                           "wavelength_max_m": 10.0, "seed": 1.5}}),
                                    ["run.yaml: catenary.irregularity.random.seed:"]),
    "random_band_backwards": Case(_irregular({"random": {"rms_mm": 1.0, "wavelength_min_m": 10.0,
                                                         "wavelength_max_m": 1.0, "seed": 1}}),
                                  ["catenary.irregularity.random.wavelength_max_m:", "max > min"]),
    "dropper_errors_count": Case(_irregular({"droppers": {"errors_mm": [1.0, 2.0]}}),
                                 ["catenary.irregularity.droppers.errors_mm:", "one error per dropper"]),
    "dropper_sd_without_seed": Case(_irregular({"droppers": {"sd_mm": 5.0}}),
                                    ["catenary.irregularity.droppers.seed:", "needs a seed"]),
    "elasticity_force_negative": Case(lambda tmp: ["elasticity", str(_run_file(tmp)), "--force-N", "-5",
                                                   "--out", "{out}"], ["--force-N:"]),
    "elasticity_outside_line": Case(lambda tmp: ["elasticity", str(_run_file(tmp)), "--from-m", "-10",
                                                 "--to-m", "900", "--out", "{out}"], ["--from-m:", "--to-m:"]),
    "elasticity_step_nan": Case(lambda tmp: ["elasticity", str(_run_file(tmp)), "--step-m", "nan",
                                             "--out", "{out}"], ["--step-m:"]),
    "line_tolerances_on_a_surface": Case(_global({"type": "uncertainty", "name": "u", "objective": "surface",
                                                  "surface": "fit", "line": {"dropper_length_sd_mm": 5.0}}),
                                         ["steps[0]", "need objective: simulator"]),
    "stitch_wire_longer_than_gap": Case(_sim(_set("catenary.stitch_wire", {
        "length_m": 130.0, "tension_N": 3000.0, "line_density_kg_m": 0.3, "dropper_positions_m": [-3.0, 3.0]})),
        ["run.yaml: catenary.stitch_wire.length_m:", "longer than the gap it spans"]),
    "stitch_dropper_behind_its_end": Case(_sim(_set("catenary.stitch_wire", {
        "length_m": 14.0, "tension_N": 3000.0, "line_density_kg_m": 0.3, "dropper_positions_m": [-3.0, 8.0]})),
        ["run.yaml: catenary.stitch_wire.dropper_positions_m:", "behind the stitch wire's end"]),
    "stitch_on_an_anchor": Case(_sim(_set("catenary.stitch_wire", {
        "length_m": 14.0, "tension_N": 3000.0, "line_density_kg_m": 0.3, "dropper_positions_m": [-3.0, 3.0],
        "supports": [3]})), ["run.yaml: catenary.stitch_wire.supports:", "not an intermediate support"]),
    "stitch_dropper_on_a_dropper": Case(_sim(_set("catenary.stitch_wire", {
        "length_m": 14.0, "tension_N": 3000.0, "line_density_kg_m": 0.3, "dropper_positions_m": [-5.0, 5.0]})),
        ["run.yaml: catenary.stitch_wire.dropper_positions_m:", "lies on a dropper"]),
    "elasticity_model_error_names_file": Case(lambda tmp: ["elasticity", str(_run_file(tmp)), "--set",
                                                           "catenary.presag_m=0.5", "--out", "{out}"],
                                              ["--set catenary.presag_m", "compression"]),
    "smoke_names_an_unknown_step": Case(_study(lambda d: d.__setitem__("smoke", {"steps": {"sreening": {}}})),
                                        ["study.yaml: smoke.steps: 'sreening' is not a step", "did you mean 'screening'"]),
    "base_config_not_yaml": Case(lambda tmp: (tmp.joinpath("data.txt").write_text("x"), _study(
        lambda d: d.__setitem__("base_config", str(tmp / "data.txt")))(tmp))[1],
        ["study.yaml: base_config:", "is not a run file"]),
    "measured_file_absolute": Case(_global({"type": "calibrate", "name": "c", "unknowns": ["M1"],
                                            "measured": {"file": "/etc/passwd"}}),
                                   ["study.yaml: steps[0].measured", "not an absolute path"]),
    "line_tolerances_empty": Case(_global({"type": "uncertainty", "name": "u", "line": {}}),
                                  ["steps[0].line:", "dropper_length_sd_mm"]),
})


# --- overlaps: lines of tension sections ------------------------------------------------------------
def _overlap(edit=None, run_edit=None):
    """The shipped overlap run (configs/s50-1-overlap-305.yaml) with its line inline, edited."""
    def files(tmp):
        run = yaml.safe_load((CONFIGS / "s50-1-overlap-305.yaml").read_text())
        line = yaml.safe_load((CONFIGS / "catenary" / "s50-1-overlap.yaml").read_text())
        if edit:
            edit(line)
        run["catenary"] = line
        if run_edit:
            run_edit(run)
        p = tmp / "run.yaml"
        p.write_text(yaml.safe_dump(run))
        return ["simulate", str(p), "--out", "{out}"]
    return files


def _overlap_study(tmp, window, steps=None):
    study = yaml.safe_load((ROOT / "studies" / "overlap.yaml").read_text())
    study["base_config"] = str(CONFIGS / "s50-1-overlap-305.yaml")
    study["responses"][0]["window_m"] = window
    if steps is not None:
        study["steps"] = steps
    p = tmp / "study.yaml"
    p.write_text(yaml.safe_dump(study))
    return ["study", str(p), "--out", "{out}"]


def _b_spans(k, **kw):
    return lambda line: line["sections"][1]["catenary"]["spans"][k].update(kw)


CASES.update({
    "overlap_sections_apart": Case(_overlap(lambda line: line["sections"][1].__setitem__("start_m", 600.0)),
                                   ["run.yaml: catenary.sections[1].start_m:", "does not overlap section A"]),
    "overlap_one_shared_support": Case(_overlap(lambda line: line["sections"][1].__setitem__("start_m", 500.0)),
                                       ["catenary.sections[1].start_m:", "share 0 support(s) that hold both wires"]),
    "overlap_wire_below_working_height": Case(_overlap(_b_spans(2, support_height_m=-0.05)),
                                              ["run.yaml: catenary.sections[1].catenary.spans[2].support_height_m:",
                                               "below working height", "x = 400 m"]),
    "overlap_anchor_in_window": Case(_overlap(run_edit=lambda r: r["run"].update(window_spans=[6, 10])),
                                     ["run.yaml: run.window_spans:", "anchor of section B at 300 m"]),
    "overlap_anchor_in_window_m": Case(_overlap(run_edit=lambda r: r["run"].update(window_spans=None,
                                                                                   window_m=[400.0, 560.0])),
                                       ["run.yaml: run.window_m:", "anchor of section A at 550 m"]),
    "overlap_span_lists_differ": Case(_overlap(_b_spans(1, length_m=48.0)),
                                      ["run.yaml: catenary.sections[1].catenary.spans:", "their supports differ"]),
    "overlap_names_repeat": Case(_overlap(lambda line: line["sections"][1].__setitem__("name", "A")),
                                 ["run.yaml: catenary.sections:", "'A' is used twice"]),
    "overlap_name_not_a_column": Case(_overlap(lambda line: line["sections"][1].__setitem__("name", "B 2")),
                                      ["run.yaml: catenary.sections[1].name:", "output columns"]),
    "overlap_first_not_at_zero": Case(_overlap(lambda line: line["sections"][0].__setitem__("start_m", 10.0)),
                                      ["catenary.sections[0].start_m:", "first anchor"]),
    "overlap_section_piece_missing": Case(_overlap(lambda line: line["sections"][1]["catenary"].__setitem__(
        "base", "s50-2")), ["run.yaml: catenary.sections[1].catenary: s50-2: no such catenary file"]),
    "overlap_window_beyond_line": Case(_overlap(run_edit=lambda r: r["run"].update(window_spans=None,
                                                                                   window_m=[600.0, 700.0])),
                                       ["run.yaml: run.window_m:", "beyond the line"]),
    "overlap_elasticity": Case(lambda tmp: ["elasticity", str(CONFIGS / "s50-1-overlap-305.yaml"), "--out", "{out}"],
                               ["s50-1-overlap-305.yaml: catenary: a line of tension sections"]),
    "overlap_response_window_on_an_anchor": Case(lambda tmp: _overlap_study(tmp, [520.0, 600.0]),
                                                 ["responses[0].window_m:", "anchor of section A at 550 m"]),
    "overlap_response_window_not_run": Case(lambda tmp: _overlap_study(tmp, [10.0, 100.0]),
                                            ["responses[0].window_m:", "is not all run over"]),
    "overlap_line_tolerances": Case(lambda tmp: _overlap_study(tmp, [400.0, 450.0], steps=[
        {"type": "uncertainty", "name": "u", "line": {"dropper_length_sd_mm": 5.0}, "samples": 4}]),
        ["steps[0] (u).line:", "a line of tension sections (A, B)"]),
    "overlap_two_windows": Case(_overlap(run_edit=lambda r: r["run"].update(window_m=[350.0, 500.0])),
                                ["run.yaml: run.window_spans:", "one of them"]),
})


# --- calibration targets' uncertainties, response windows, files named by study files -----------------
def _cal(**step):
    return _global({"type": "calibrate", "name": "c", "unknowns": ["M1"],
                    "targets": [{"statistic": "std_contact_force_N", "speed_km_h": 250, "value": 20.0}], **step})


CASES.update({
    "target_uncertainty_zero": Case(_cal(targets=[{"statistic": "std_contact_force_N", "speed_km_h": 250,
                                                   "value": 20.0, "uncertainty": 0.0}]),
                                    ["study.yaml: steps[0].targets[0].uncertainty:"]),
    "target_uncertainty_nan": Case(_cal(targets=[{"statistic": "std_contact_force_N", "speed_km_h": 250,
                                                  "value": 20.0, "uncertainty": float("nan")}]),
                                   ["study.yaml: steps[0].targets[0].uncertainty:"]),
    "target_uncertainty_percent_over_100": Case(_cal(targets=[{"statistic": "std_contact_force_N", "speed_km_h": 250,
                                                               "value": 20.0, "uncertainty_percent": 300}]),
                                                ["study.yaml: steps[0].targets[0].uncertainty_percent:"]),
    "calibrate_refine_rounds_huge": Case(_cal(refine_rounds=1000), ["study.yaml: steps[0].refine_rounds:"]),
    "calibrate_old_near_optimal_setting": Case(_cal(near_optimal=0.5), ["study.yaml: steps[0].near_optimal:",
                                                                        "unknown field"]),
    "calibrate_unknown_not_a_factor": Case(_cal(unknowns=["M9"]), ["study.yaml:", "M9"]),
    "response_window_backwards": Case(_study(lambda d: d["responses"][0].__setitem__("window_m", [120.0, 60.0])),
                                      ["study.yaml: responses[0].window_m:", "must run forward"]),
    "response_window_not_run": Case(_study(lambda d: d["responses"][0].__setitem__("window_m", [0.0, 500.0])),
                                    ["study.yaml: responses[0].window_m:", "is not all run over"]),
    "measured_file_is_a_folder": Case(lambda tmp: (tmp.joinpath("rec").mkdir(), _global(
        {"type": "calibrate", "name": "c", "unknowns": ["M1"], "measured": {"file": "rec"}})(tmp))[1],
        ["rec"]),
    "support_uplift_unknown": Case(_sim(_set("run.support_uplift", "every")),
                                   ["run.yaml: run.support_uplift:", "'window' or 'all'"]),
    "support_uplift_from_set": Case(_sim(None, "--set", "run.support_uplift=some"),
                                    ["--set run.support_uplift", "'window' or 'all'"]),
    "moving_window_too_short": Case(_sim(_set("run.moving_window", {"behind_m": 10.0})),
                                    ["run.yaml: run.moving_window", "behind_m: 10 m is too short", "at least 50 m"]),
    "moving_window_unknown_field": Case(_sim(_set("run.moving_window", {"behind": 300.0})),
                                        ["run.yaml: run.moving_window.behind"]),
    "moving_window_edges_unknown": Case(_sim(_set("run.moving_window", {"edges": "open"})),
                                        ["run.yaml: run.moving_window.edges:", "'absorbing' or 'fixed'"]),
    "moving_window_absorbing_on_a_stitched_line": Case(
        lambda tmp: ["simulate", str(CONFIGS / "re330-330.yaml"), "--set", "run.moving_window={}", "--out", "{out}"],
        ["run.moving_window.edges", "given 'absorbing' on a stitched line", "'fixed'"]),
    "moving_window_on_the_reference_solver": Case(_sim(_set("run.moving_window", {}), "--solver", "reference"),
                                                  ["run.moving_window", "reference solver solves the whole line"]),
    "moving_window_in_a_reference_study": Case(lambda tmp: (
        _study(lambda d: d.update(solver="reference"))(tmp),
        (tmp / "tiny.yaml").write_text((tmp / "tiny.yaml").read_text().replace("run:", "run:\n  moving_window: {}", 1)),
    )[0], ["study.yaml: base_config:", "run.moving_window", "reference solver"]),
    "base_config_is_a_folder": Case(lambda tmp: (tmp.joinpath("conf.yaml").mkdir(), _study(
        lambda d: d.__setitem__("base_config", "conf.yaml"))(tmp))[1], ["study.yaml: base_config:"]),
})


@pytest.mark.parametrize("name", list(CASES))
def test_bad_input_is_refused_up_front(name, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    case = CASES[name]
    out = tmp_path / "out"
    args = [a.replace("{out}", str(out)) for a in case.files(tmp_path)]
    res = CliRunner().invoke(main, args)
    text = res.output
    assert res.exit_code == 2, text
    assert "Traceback" not in text and not isinstance(res.exception, AssertionError), text
    assert len(text) < MAX_MESSAGE, text[:300]
    for piece in case.expect:
        assert piece in text, f"{piece!r} not in {text!r}"
    assert not out.exists(), "the --out folder was written"
    assert not list(tmp_path.glob("results*")), "a default result folder was written"
