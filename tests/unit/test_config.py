"""Config loading: every shipped file loads, overrides revalidate, bad input gets one clear line."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
import yaml
from click.testing import CliRunner
from pydantic import ValidationError

from pantocli.cli import main
from pantocli.config.loader import load_config, load_piece
from pantocli.config.schema import SimulationConfig
from pantocli.errors import ConfigError
from tests.conftest import CONFIGS, DATA


@pytest.mark.parametrize("path", [*sorted(CONFIGS.glob("*.yaml")), DATA / "tiny.yaml"], ids=lambda p: p.name)
def test_every_run_file_loads(path):
    cfg = load_config(path)
    assert isinstance(cfg, SimulationConfig)


@pytest.mark.parametrize("path", sorted(CONFIGS.glob("catenary/*.yaml")) + sorted(CONFIGS.glob("pantograph/*.yaml")),
                         ids=lambda p: p.name)
def test_every_piece_loads(path):
    load_piece(path, path.parent.name)


def test_updated_returns_revalidated_copy():
    cfg = load_config(CONFIGS / "s50-1-305.yaml")
    new = cfg.updated({"pantograph.masses_kg[0]": 5.4})
    assert new.pantograph.masses_kg[0] == 5.4 and cfg.pantograph.masses_kg[0] == 6.0
    with pytest.raises(ValidationError, match="greater than 0"):
        cfg.updated({"pantograph.masses_kg[0]": -1.0})
    with pytest.raises(ValidationError, match="frozen"):
        cfg.pantograph.masses_kg = [1.0]


def test_run_file_can_override_piece_fields():
    cfg = load_config(CONFIGS / "s50-1-305.yaml")
    assert cfg.catenary.n_spans == 13          # the run file overrides the line's 10 spans
    assert cfg.catenary.span_length_m == 50.0  # and keeps the rest


def test_wire_from_E_and_area():
    cfg = load_config(CONFIGS / "s50-1-305.yaml")
    import math

    assert cfg.catenary.contact_wire.EI_Nm2 == pytest.approx(1.8e11 * 1.5e-4**2 / (4 * math.pi))


def _setup(tmp_path: Path, run: dict, pantograph_edit=None) -> Path:
    (tmp_path / "pantograph").mkdir()
    shutil.copy(CONFIGS / "catenary" / "en50318-2002.yaml", tmp_path / "cat.yaml")
    pan = yaml.safe_load((CONFIGS / "pantograph" / "en50318-2002.yaml").read_text())
    if pantograph_edit:
        pantograph_edit(pan)
    (tmp_path / "pantograph" / "pan.yaml").write_text(yaml.safe_dump(pan))
    base = {"catenary": "cat.yaml", "pantograph": "pan",
            "run": {"speeds_km_h": [250.0], "window_spans": [5, 6]}}
    for k, v in run.items():
        if k == "run":
            base["run"].update(v)
        else:
            base[k] = v
    path = tmp_path / "run.yaml"
    path.write_text(yaml.safe_dump(base))
    return path


BAD = {
    "missing_field": ({}, lambda p: p.pop("static_force_N"), "pan.yaml: static_force_N: required field is missing"),
    "negative_mass": ({}, lambda p: p.__setitem__("masses_kg", [7.2, -15.0]), "pan.yaml: masses_kg[1]:"),
    "unknown_key": ({"run": {"contact_stifness_N_m": 5e4}}, None,
                    "run.yaml: run.contact_stifness_N_m: unknown field; did you mean 'contact_stiffness_N_m'?"),
    "window_outside": ({"run": {"window_spans": [9, 11]}}, None, "run.yaml: run.window_spans: [9, 11] is outside"),
    "time_step_too_large": ({"run": {"time_step_s": 0.01}}, None, "run.yaml: run.time_step_s: 0.01 s is too large"),
}


@pytest.mark.parametrize("case", list(BAD))
def test_bad_input_one_clear_line_exit_2(tmp_path, case):
    run, edit, expected = BAD[case]
    path = _setup(tmp_path, run, edit)
    res = CliRunner().invoke(main, ["simulate", str(path), "--out", str(tmp_path / "out")])
    assert res.exit_code == 2, res.output
    err = res.stderr if hasattr(res, "stderr") else res.output
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1, lines
    assert lines[0].startswith("error: ") and expected in lines[0], lines[0]
    assert "Traceback" not in res.output
    assert not (tmp_path / "out").exists()


def test_debug_shows_traceback(tmp_path):
    path = _setup(tmp_path, {"run": {"time_step_s": 0.01}})
    res = CliRunner().invoke(main, ["--debug", "simulate", str(path)])
    assert res.exit_code != 0 and isinstance(res.exception, ConfigError)


def test_set_option_is_validated(tiny_path, tmp_path):
    res = CliRunner().invoke(main, ["simulate", str(tiny_path), "--set", "pantograph.masses_kg[0]=-2",
                                    "--out", str(tmp_path)])
    assert res.exit_code == 2
    assert "error: --set pantograph.masses_kg[0]: Input should be greater than 0 (given -2)" in res.output
    res = CliRunner().invoke(main, ["simulate", str(tiny_path), "--set", "nonsense"])
    assert res.exit_code == 2 and "key=value" in res.output


def test_unknown_piece_name_suggests(tmp_path):
    path = _setup(tmp_path, {"pantograph": "en50318-2020"})
    with pytest.raises(ConfigError, match="did you mean 'en50318-2002'"):
        load_config(path)
