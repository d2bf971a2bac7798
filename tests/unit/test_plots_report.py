"""Plots, `panto plot`, receptance (and its fit), and the study report opened in a real browser."""

from __future__ import annotations

import json
import os
import re
import shutil
import struct
import subprocess
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from click.testing import CliRunner

from pantocli.cli import main
from pantocli.config.loader import load_piece
from pantocli.model.receptance import fit_receptance, receptance, resonances_Hz
from tests.conftest import CONFIGS, DATA


def png_size(path: Path) -> tuple[int, int]:
    head = path.read_bytes()[:24]
    assert head[:8] == b"\x89PNG\r\n\x1a\n", path
    return struct.unpack(">II", head[16:24])


@pytest.fixture(scope="module")
def study_out(tmp_path_factory) -> Path:
    d = tmp_path_factory.mktemp("study")
    shutil.copy(DATA / "tiny.yaml", d / "tiny.yaml")
    shutil.copy(DATA / "tiny-study.yaml", d / "tiny-study.yaml")
    res = CliRunner().invoke(main, ["study", str(d / "tiny-study.yaml"), "--out", str(d / "out"), "--jobs", "2",
                                    "--quiet"])
    assert res.exit_code == 0, res.output
    return d / "out"


def test_simulate_plot_writes_images(tiny_path, tmp_path):
    res = CliRunner().invoke(main, ["simulate", str(tiny_path), "--plot", "--quiet", "--out", str(tmp_path)])
    assert res.exit_code == 0, res.output
    assert png_size(tmp_path / "contact_force.png") == (1100, 800)
    assert (tmp_path / "contact_force.svg").stat().st_size > 10_000
    up = pd.read_csv(tmp_path / "support_uplift.csv")
    assert list(up.columns) == ["time_s", "uplift_mm_at_60m", "uplift_mm_at_120m"]


def test_study_plots_and_sizes(study_out):
    expected = {
        "screening/pareto_sigma.png": (800, 500), "screening/pareto_Fm.png": (800, 500),
        "fit/main_effects_sigma.png": (600, 320), "fit/contours_sigma.png": (400, 300),
        "fit/predicted_vs_simulated_sigma.png": (550, 500), "de/de_history.png": (800, 500),
        "sweep/sweep.png": (1100, 480),
    }
    for rel, size in expected.items():
        p = study_out / rel
        assert p.is_file(), rel
        assert png_size(p) == size, rel
        assert p.with_suffix(".svg").stat().st_size > 5_000


def test_plot_command_redraws_and_names_missing_file(study_out, tmp_path):
    shutil.copytree(study_out / "fit", tmp_path / "fit")
    for f in (tmp_path / "fit").glob("*.png"):
        f.unlink()
    res = CliRunner().invoke(main, ["plot", str(tmp_path / "fit")])
    assert res.exit_code == 0, res.output
    assert len(list((tmp_path / "fit").glob("*.png"))) == 6
    (tmp_path / "fit" / "fit.csv").unlink()
    res = CliRunner().invoke(main, ["plot", str(tmp_path / "fit")])
    assert res.exit_code == 2
    assert "fit.csv: missing" in res.output
    sim = tmp_path / "sim"
    CliRunner().invoke(main, ["simulate", str(DATA / "tiny.yaml"), "--quiet", "--out", str(sim)])
    (sim / "support_uplift.csv").unlink()
    res = CliRunner().invoke(main, ["plot", str(sim)])
    assert res.exit_code == 2 and "support_uplift.csv: missing" in res.output
    res = CliRunner().invoke(main, ["plot", str(tmp_path / "nothing-here")])
    assert res.exit_code == 2


def _svg_text(path: Path) -> str:
    """An SVG without what differs from one drawing to the next: its date, matplotlib's ids."""
    return re.sub(r"<dc:date>.*?</dc:date>", "", re.sub(r"\b[pm][0-9a-f]{10}\b", "ID", path.read_text()))


@pytest.mark.skipif(not hasattr(os, "fork"), reason="figures are written by forked children only where fork is")
def test_figures_written_by_forked_children_equal_those_written_here(study_out, tmp_path, monkeypatch):
    """plot_study hands each figure to a forked child (pantocli.io.figures.figures_in_parallel):
    every figure is on disk when it returns, each PNG equal to the byte, each SVG but for its
    date and ids, to the one drawn and written in this process."""
    import pantocli.io.figures as figs
    from pantocli.steps.folders import plot_study

    serial, forked = tmp_path / "serial", tmp_path / "forked"
    for d in (serial, forked):
        shutil.copytree(study_out, d)
        for f in [*d.rglob("*.png"), *d.rglob("*.svg")]:
            if f.parent != d / "report_files":
                f.unlink()
    monkeypatch.setattr(figs, "_parallel_children", lambda: 0)
    files_serial = plot_study(serial)
    monkeypatch.setattr(figs, "_parallel_children", lambda: 2)
    forks = []
    real_fork = os.fork
    monkeypatch.setattr(os, "fork", lambda: forks.append(1) or real_fork())
    files_forked = plot_study(forked)
    assert len(forks) == len(files_forked) // 2 > 4          # every figure a child's (PNG and SVG)
    assert [f.relative_to(forked) for f in files_forked] == [f.relative_to(serial) for f in files_serial]
    for a, b in zip(files_serial, files_forked, strict=True):
        assert b.is_file(), b
        if a.suffix == ".png":
            assert a.read_bytes() == b.read_bytes(), b
        else:
            assert _svg_text(a) == _svg_text(b), b


@pytest.mark.skipif(not hasattr(os, "fork"), reason="figures are written by forked children only where fork is")
def test_a_study_draws_its_plots_while_it_goes_on_the_same_figures(study_out, tmp_path, monkeypatch):
    """`panto study` draws each step's plots in a forked child while the next steps run
    (pantocli.steps.folders.StudyPlots): the figures are those that plot_study draws afterwards,
    in this process, from the same files (PNG to the byte, SVG but for its date and ids): the
    fit's, which mark the DE step's optimum, among them (drawn once that step was done)."""
    import pantocli.io.figures as figs
    from pantocli.steps.folders import plot_study

    serial = tmp_path / "serial"
    shutil.copytree(study_out, serial)
    drawn = sorted(f for f in [*serial.rglob("*.png"), *serial.rglob("*.svg")] if f.parent != serial / "report_files")
    for f in drawn:
        f.unlink()
    monkeypatch.setattr(figs, "_parallel_children", lambda: 0)
    assert sorted(plot_study(serial)) == drawn
    assert len(drawn) > 10
    for f in drawn:
        g = study_out / f.relative_to(serial)
        if f.suffix == ".png":
            assert f.read_bytes() == g.read_bytes(), g
        else:
            assert _svg_text(f) == _svg_text(g), g


class _Step:
    def __init__(self, type_: str, folder: str) -> None:
        self.type, self.folder = type_, folder


def test_study_plots_wait_for_the_steps_they_read(tmp_path, monkeypatch):
    """A step's plots are drawn as soon as it is done, unless a step still to run is of a type
    they read (StepType.plots_read: a fit's plots read the DE step's optimum); on one core (or
    without fork) nothing is drawn until finish, which draws every folder then."""
    import pantocli.io.figures as figs
    import pantocli.steps.folders as folders

    steps = [_Step("plackett-burman", "screening"), _Step("fit-rsm", "fit"), _Step("ccd", "ccd"),
             _Step("optimise-de", "de"), _Step("sweep", "sweep")]
    monkeypatch.setattr(figs, "_parallel_children", lambda: 2)
    seen: list[list[str]] = []
    monkeypatch.setattr(folders.StudyPlots, "_draw", lambda self, name: seen[-1].append(name))
    plots = folders.StudyPlots(tmp_path, steps)
    for st in steps:
        seen.append([])
        plots.step_done(st)
    assert seen == [["screening"], [], ["ccd"], ["fit", "de"], ["sweep"]]
    # a fit with no DE step after it (the DE step ran before, or is not in this run): drawn at once
    plots = folders.StudyPlots(tmp_path, steps[1:3])
    seen = [[]]
    plots.step_done(steps[1])
    assert seen == [["fit"]]
    monkeypatch.setattr(figs, "_parallel_children", lambda: 0)
    finished = []
    monkeypatch.setattr(folders, "plot_study", lambda folder: finished.append(folder))
    plots = folders.StudyPlots(tmp_path, steps)
    seen = [[]]
    for st in steps:
        plots.step_done(st)
    plots.finish()
    assert seen == [[]] and finished == [tmp_path]


@pytest.mark.skipif(not hasattr(os, "fork"), reason="figures are written by forked children only where fork is")
def test_a_step_plots_child_error_is_raised_at_finish_as_itself(study_out, tmp_path, monkeypatch):
    """A step whose plots fail in their child fails the study's plots at finish with the plots'
    own error (a ConfigError naming the missing file: exit status 2, as when drawn here); the
    folders no step of this run drew (an earlier run's) are drawn at finish."""
    import pantocli.io.figures as figs
    from pantocli.errors import ConfigError
    from pantocli.steps.folders import StudyPlots

    for name in ("fit", "screening"):
        shutil.copytree(study_out / name, tmp_path / name)
        for f in [*(tmp_path / name).glob("*.png"), *(tmp_path / name).glob("*.svg")]:
            f.unlink()
    (tmp_path / "fit" / "fit.csv").unlink()
    monkeypatch.setattr(figs, "_parallel_children", lambda: 2)
    plots = StudyPlots(tmp_path, [_Step("fit-rsm", "fit")])
    plots.step_done(_Step("fit-rsm", "fit"))
    with pytest.raises(ConfigError, match=r"fit\.csv: missing"):
        plots.finish()
    assert not list((tmp_path / "screening").glob("*.png"))      # the error came first
    (tmp_path / "fit" / "fit.csv").write_bytes((study_out / "fit" / "fit.csv").read_bytes())
    plots = StudyPlots(tmp_path, [_Step("fit-rsm", "fit")])
    plots.step_done(_Step("fit-rsm", "fit"))
    plots.finish()
    assert len(list((tmp_path / "fit").glob("*.png"))) == 6
    assert len(list((tmp_path / "screening").glob("*.png"))) == 2     # an earlier run's step: drawn at finish


@pytest.mark.skipif(not hasattr(os, "fork"), reason="figures are written by forked children only where fork is")
def test_a_study_stopped_stops_its_plots_children_leaving_no_file_half_written(tmp_path, monkeypatch):
    """A study that fails (or is stopped) while a step's plots are being drawn stops their child
    (SIGTERM, which ends it by an exception there): the file it was writing is removed, and the
    study does not wait for the drawing to finish."""
    import time

    import pantocli.io.figures as figs
    import pantocli.steps.folders as folders
    from pantocli.io.writers import atomic_write

    (tmp_path / "screening").mkdir()
    (tmp_path / "screening" / "effects.csv").write_text("x\n")
    started = tmp_path / "started"

    def slow_plots(folder):         # writes a figure that takes a minute
        def write(fh):
            started.write_text("yes")
            time.sleep(60)
        atomic_write(folder / "slow.png", write)

    monkeypatch.setattr(figs, "_parallel_children", lambda: 2)
    monkeypatch.setattr(folders, "_plot_folder", slow_plots)
    t0 = time.perf_counter()
    with pytest.raises(RuntimeError, match="a step failed"):
        with folders.StudyPlots(tmp_path, [_Step("plackett-burman", "screening"), _Step("ccd", "ccd")]) as plots:
            plots.step_done(_Step("plackett-burman", "screening"))
            while not started.exists():
                time.sleep(0.01)
            raise RuntimeError("a step failed")
    assert time.perf_counter() - t0 < 30
    assert sorted(p.name for p in (tmp_path / "screening").iterdir()) == ["effects.csv"]


@pytest.mark.skipif(not hasattr(os, "fork"), reason="figures are written by forked children only where fork is")
def test_a_figure_a_child_cannot_write_is_an_error_naming_it(tmp_path):
    import matplotlib.pyplot as plt

    from pantocli.io.figures import figures_in_parallel, save_figure

    (tmp_path / "not-a-folder").write_text("a file")
    fine = tmp_path / "fine"
    with pytest.raises(OSError, match="not-a-folder/fig: the figure was not written"):
        with figures_in_parallel(2):
            save_figure(plt.figure(), fine)
            save_figure(plt.figure(), tmp_path / "not-a-folder" / "fig")
    assert fine.with_suffix(".png").is_file() and fine.with_suffix(".svg").is_file()


@pytest.mark.skipif(not hasattr(os, "fork"), reason="figures are written by forked children only where fork is")
def test_a_child_dies_of_a_stop_signal_without_running_this_process_handler(tmp_path):
    """A forked figure writer takes SIGTERM's default action (the command line's handler, which
    stops the study's workers, is this process's alone), and its death is an error naming the
    figure."""
    import signal

    import matplotlib.pyplot as plt

    from pantocli.io.figures import figures_in_parallel, save_figure

    marker = tmp_path / "handler-ran"
    old = signal.signal(signal.SIGTERM, lambda signum, frame: marker.write_text(str(os.getpid())))
    try:
        fig = plt.figure()
        fig.savefig = lambda *a, **k: os.kill(os.getpid(), signal.SIGTERM)
        with pytest.raises(OSError, match=r"fig: the figure was not written .*exited with -15"):
            with figures_in_parallel(1):
                save_figure(fig, tmp_path / "fig")
    finally:
        signal.signal(signal.SIGTERM, old)
    assert not marker.exists()


def test_receptance_command(tmp_path):
    res = CliRunner().invoke(main, ["receptance", str(CONFIGS / "s50-1-305.yaml"), "--out", str(tmp_path)])
    assert res.exit_code == 0, res.output
    t = pd.read_csv(tmp_path / "receptance.csv")
    assert len(t) == 400 and t["frequency_Hz"].max() == pytest.approx(20.0)
    meta = json.loads((tmp_path / "receptance.json").read_text())
    assert len(meta["resonances_Hz"]) == 2 and "6.480 Hz" in res.output
    # a resonance is where the magnitude peaks (light damping)
    for f0 in meta["resonances_Hz"]:
        near = t[(t["frequency_Hz"] - f0).abs() < 1.0]
        assert abs(near.loc[near["magnitude_m_N"].idxmax(), "frequency_Hz"] - f0) < 0.4
    assert png_size(tmp_path / "receptance.png") == (800, 600)


def test_receptance_fit_recovers_known_pantograph(tmp_path):
    """Receptance of the Table 1 pantograph with 1 % magnitude noise and 0.5 deg phase noise, fitted
    from a start 15-40 % off: every parameter within 2 % (the noise limits it to ~0.5 %)."""
    true = load_piece(CONFIGS / "pantograph" / "lee-park-3dof.yaml", "pantograph")
    f = np.linspace(0.5, 20, 200)
    H = receptance(true, f)
    rng = np.random.default_rng(1)
    meas = pd.DataFrame({"frequency_Hz": f, "magnitude_m_N": np.abs(H) * (1 + 0.01 * rng.standard_normal(len(f))),
                         "phase_deg": np.degrees(np.angle(H)) + 0.5 * rng.standard_normal(len(f))})
    meas.to_csv(tmp_path / "measured.csv", index=False)
    start = true.model_copy(update={"masses_kg": [7.0, 10.0, 12.0], "stiffnesses_N_m": [10000.0, 16000.0, 0.0],
                                    "dampings_Ns_m": [40.0, 0.0, 50.0]})
    r = fit_receptance(start, meas["frequency_Hz"], meas["magnitude_m_N"], meas["phase_deg"], seed=0)
    for field in ("masses_kg", "stiffnesses_N_m", "dampings_Ns_m"):
        got, want = np.array(getattr(r.pantograph, field)), np.array(getattr(true, field))
        assert np.allclose(got, want, rtol=0.02), field
    assert r.pantograph.stiffnesses_N_m[2] == 0.0 and r.pantograph.dampings_Ns_m[1] == 0.0
    assert resonances_Hz(r.pantograph, 20) == pytest.approx(resonances_Hz(true, 20), rel=0.01)
    # the same through the command line, writing a YAML ready for configs/pantograph/
    start_yaml = tmp_path / "start.yaml"
    import yaml

    start_yaml.write_text(yaml.safe_dump(start.model_dump(mode="json")))
    res = CliRunner().invoke(main, ["receptance", str(start_yaml), "--measured", str(tmp_path / "measured.csv"),
                                    "--fit", "--out", str(tmp_path / "fit")])
    assert res.exit_code == 0, res.output
    fitted = load_piece(tmp_path / "fit" / "fitted_pantograph.yaml", "pantograph")
    assert np.allclose(fitted.masses_kg, true.masses_kg, rtol=0.02)
    assert png_size(tmp_path / "fit" / "receptance.png") == (800, 600)


def test_report_written(study_out):
    html = (study_out / "report.html").read_text()
    md = (study_out / "report.md").read_text()
    for text in ("Study file", "Model", "ANOVA of sigma", "main effects on sigma", "optimum of sigma",
                 "speed sweep with the EN 50119 verdict", "Provenance"):
        assert text in html and text in md, text
    n_img = html.count("<img ")
    assert n_img >= 10 and html.count("data:image/png;base64,") == n_img
    for ref in re.findall(r"\(report_files/([^)]+)\)", md):
        assert (study_out / "report_files" / ref).is_file()


def _chromium() -> str | None:
    for name in ("chromium", "chromium-browser", "google-chrome"):
        if shutil.which(name):
            return shutil.which(name)
    return None


def test_report_in_headless_browser(study_out, tmp_path):
    browser = _chromium()
    if browser is None:
        pytest.skip("no Chromium on this machine (.ci/run installs Debian's chromium where it can)")
    cmd = [browser, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
           "--disable-background-networking", "--disable-component-update", "--disable-sync",
           f"--user-data-dir={tmp_path / 'profile'}", "--virtual-time-budget=10000", "--dump-dom",
           (study_out / "report.html").resolve().as_uri()]
    dom = subprocess.run(cmd, capture_output=True, text=True, timeout=120, env={**os.environ, "HOME": str(tmp_path)}).stdout
    m = re.search(r'data-images-loaded="(\d+)"[^>]*data-images-total="(\d+)"[^>]*data-tables="(\d+)"', dom)
    assert m, dom[:500]
    loaded, total, tables = map(int, m.groups())
    assert total >= 10 and loaded == total
    assert tables >= 10
