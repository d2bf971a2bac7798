"""The `panto` command line. The only module that imports click; it turns errors into one-line
messages and exit codes (2: bad input, 1: a failed run or check), tracebacks only under --debug.

Each command imports what it uses inside its own function (deferred: start-up time): `panto
--help` loads none of them and `panto simulate` only the model, the solver and the writers, not
pandas' study stack, matplotlib, SALib, pymoo or Dask (`benchmarks/bench_startup.py` measures it).
"""

from __future__ import annotations

import functools
import os
import sys
from pathlib import Path

import click
import numpy as np

from pantocli import __version__
from pantocli.errors import PantoError


def _handle_errors(fn):
    """Print PantoError (and bad-parameter errors) as one line; exit with its code."""

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        ctx = click.get_current_context()
        debug = bool(ctx.find_root().params.get("debug"))
        try:
            return fn(*args, **kwargs)
        except BrokenPipeError:
            _quiet_stdout()
            ctx.exit(0)
        except PantoError as exc:
            if debug:
                raise
            for line in str(exc).splitlines():
                click.echo(f"error: {_short(line)}", err=True)
            ctx.exit(exc.exit_code)
        except (OSError, ValueError) as exc:
            if debug:
                raise
            click.echo(f"error: {_short(str(exc))}", err=True)
            ctx.exit(1)
        except (click.exceptions.Exit, click.ClickException, KeyboardInterrupt, SystemExit):
            raise
        except Exception as exc:
            if debug:
                raise
            click.echo(f"internal error: {type(exc).__name__}: {_short(str(exc))} (run with --debug for the "
                       "traceback)", err=True)
            ctx.exit(1)

    return wrapper


def _quiet_stdout() -> None:
    """The reader of our output went away (``panto ... | head``): stop writing to it, quietly."""
    import os

    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, sys.stdout.fileno())


def _short(line: str, n: int = 1000) -> str:
    """One error line, cut short: an error never floods a terminal or a CI log."""
    return line if len(line) <= n else line[: n - 3] + "..."


def entry() -> None:
    """The ``panto`` console script: the click group, plus what a well-behaved Unix tool does
    around it. SIGTERM and SIGHUP end the run like Ctrl-C (the worker processes are stopped,
    nothing half-written is left: result folders are swapped in whole); a closed pipe
    (``panto ... | head``) ends it quietly. A finished command exits at once
    (:func:`_quick_exit`); one a signal ended exits with the shell's status for it, 128 + the
    signal (130 for Ctrl-C, 143 for SIGTERM, 129 for SIGHUP)."""
    import signal

    stopped_by: list[int] = []      # the signal that ended the command, if one did

    def _stop(signum, frame):
        stopped_by.append(signum)
        raise KeyboardInterrupt

    for sig in (signal.SIGTERM, signal.SIGHUP):
        signal.signal(sig, _stop)
    if signal.getsignal(signal.SIGINT) is signal.default_int_handler:     # (an ignored SIGINT stays ignored)
        signal.signal(signal.SIGINT, _stop)
    try:
        main()
    except BrokenPipeError:
        _quiet_stdout()
        sys.exit(0)
    except KeyboardInterrupt:
        _stop_workers()
        click.echo("interrupted", err=True)
        sys.exit(128 + (stopped_by[0] if stopped_by else signal.SIGINT))
    except SystemExit as exc:       # click ends every command so, its status in the exception
        # a command a signal ended (click printed "Aborted!" and gave 1): the shell's status for
        # it, 128 + the signal (130 Ctrl-C, 143 SIGTERM), so that a CI job or a script can tell a
        # cancelled study from a failed one
        _quick_exit(128 + stopped_by[0] if stopped_by else exc.code)


def _quick_exit(code) -> None:
    """Exit with ``code`` (as ``sys.exit`` takes it) without the interpreter's teardown: the
    workers are stopped (they would idle out), the exit handlers run (joblib's and loky's clean-up
    of their temporary folders and semaphores, logging's flush), the output streams are flushed,
    and the process ends. Every result file is closed and in place by then (written to a temporary
    file and renamed). What this skips, waiting for the worker pool's thread to wind the workers
    down and freeing every module, took some 0.6 s after ``panto study paper`` (measured: 0.91x
    its wall time, 6 pairs)."""
    import atexit
    import os

    if code is None:
        status = 0
    elif isinstance(code, int):
        status = code
    else:                           # sys.exit("message"): the message on stderr, status 1
        click.echo(str(code), err=True)
        status = 1
    _stop_workers()
    atexit._run_exitfuncs()
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (BrokenPipeError, OSError, ValueError):
            pass
    os._exit(status & 0xFF)


def _stop_workers() -> None:
    from pantocli.study.runner import stop_workers

    stop_workers()


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="panto")
@click.option("--debug", is_flag=True, help="Show full tracebacks.")
def main(debug: bool) -> None:
    """Pantograph-catenary interaction: simulations and design studies."""


def _resolve_config(name: str) -> Path:
    from pantocli.resources import run_file

    return run_file(name)


def _resolve_pantograph_or_run(name: str) -> Path:
    """A path, a pantograph name (configs/pantograph/NAME.yaml) or a run file name."""
    from pantocli.errors import ConfigError
    from pantocli.resources import data_root, piece_file, run_file

    if Path(name).is_file():
        return Path(name)
    try:
        return piece_file("pantograph", name, Path("configs") if Path("configs").is_dir() else data_root("configs"))
    except ConfigError:
        return run_file(name)


def _load(path: Path, sets: tuple[str, ...], speeds: tuple[float, ...] = (), fixed: dict | None = None):
    """Load a run file with --set and --speed-km-h overrides; errors name the option they came from."""
    from pantocli.config.loader import load_config, parse_set_options

    overrides = parse_set_options(sets)
    option_of = dict.fromkeys(overrides, "--set")
    if speeds:
        overrides["run.speeds_km_h"] = list(speeds)
        option_of["run.speeds_km_h"] = "--speed-km-h"
    for k, v in (fixed or {}).items():
        overrides[k] = v
        option_of[k] = "--set"
    return load_config(path, overrides, option_of), option_of


def _model_error(exc, path: Path, option_of: dict[str, str]):
    """A ModelError as a ConfigError naming the file or option its field came from."""
    from pantocli.config.loader import blame, resolve_run_dict
    from pantocli.errors import ConfigError

    if not exc.field:
        return ConfigError(f"{path}: {exc}")
    _, sources = resolve_run_dict(path)
    where, rel = blame(exc.field, path, sources, option_of)
    return ConfigError(f"{where}: {rel}: {exc}")


def _simulate_checked(cfg, path: Path, option_of: dict[str, str], solver: str, quiet: bool):
    """Run the simulation (model errors named by their source), with a note on long first runs."""
    import threading

    from pantocli.errors import ModelError
    from pantocli.simulation import simulate as run_sim

    note = threading.Timer(3.0, lambda: click.echo(
        "note: still running (a first run on this machine also compiles the fast solver: about 30 s, cached "
        "afterwards)...", err=True))
    if solver == "fast" and not quiet:
        note.daemon = True
        note.start()
    try:
        return run_sim(cfg, solver=solver, progress=None if quiet else (lambda m: click.echo(m, err=True)))
    except ModelError as exc:
        raise _model_error(exc, path, option_of) from None
    finally:
        note.cancel()


def _default_out(cfg, path: Path, out_dir: str | None) -> Path:
    """--out, or results/<name>; a default folder that holds another config's results is refused
    (two run files with one name would overwrite each other)."""
    from pantocli.errors import ConfigError
    from pantocli.io.folders import check_target, is_ours, marker_info

    if out_dir:
        out = Path(out_dir)
        check_target(out, "--out")
        return out
    out = Path("results") / cfg.name
    check_target(out, "result folder")
    if is_ours(out):
        other = marker_info(out).get("config_file")
        if other and other != str(path.resolve()):
            raise ConfigError(f"{path}: name: '{cfg.name}' is also the name of {other}, whose results are in {out}/; "
                              f"give --out, or another name: in the run file")
    return out


_CHECKS = {"en50119": ("en50119_pass", "EN 50119: Fm + 3 sigma < 350 N and Fm - 3 sigma > 0"),
           "en50367": ("en50367_mean_below_upper_limit", "EN 50367: Fm <= 0.00097 v^2 + 70 N")}


def _check_verdicts(outcome_speeds, checks: tuple[str, ...]) -> list[str]:
    """One line per failed check: which speeds (and pantographs) fail it."""
    lines = []
    for name in checks:
        key, text = _CHECKS[name]
        bad = [f"{sp.speed_km_h:g} km/h" + (f" (pantograph {p.index + 1})" if len(sp.pantographs) > 1 else "")
               for sp in outcome_speeds for p in sp.pantographs if not p.checks[key]]
        if bad:
            lines.append(f"check {name} failed at {', '.join(bad)} ({text})")
    return lines


def _stats_table(outcome) -> str:
    from pantocli.post.statistics import STATISTIC_LABELS

    names = list(STATISTIC_LABELS)
    head = ["speed [km/h]", "panto"] + [STATISTIC_LABELS[n] for n in names] + ["EN 50119", "v/c"]
    rows = []
    for sp in outcome.speeds:
        for p in sp.pantographs:
            d = p.statistics.as_dict()
            verdict = "pass" if p.checks["en50119_pass"] else "FAIL"
            ratio = f"{p.checks['speed_over_wave_speed']:.2f}" + (" !" if p.checks["wave_speed_warning"] else "")
            rows.append([f"{sp.speed_km_h:g}", str(p.index + 1)] + [f"{d[n]:.1f}" for n in names]
                        + [verdict, ratio])
    widths = [max(len(r[i]) for r in [head, *rows]) for i in range(len(head))]
    lines = ["  ".join(h.rjust(w) for h, w in zip(head, widths))]
    lines += ["  ".join(c.rjust(w) for c, w in zip(r, widths)) for r in rows]
    return "\n".join(lines)


@main.command()
@click.argument("config")
@click.option("--speed-km-h", "speeds", type=float, multiple=True, help="Speed(s); default: the run file's.")
@click.option("--set", "sets", multiple=True, metavar="KEY=VALUE", help="Override a field by dotted path.")
@click.option("--solver", type=click.Choice(["fast", "reference"]), default="fast", show_default=True)
@click.option("--out", "out_dir", type=click.Path(file_okay=False), default=None,
              help="Result folder (default: results/<config name>).")
@click.option("--quiet", is_flag=True, help="Print nothing but errors.")
@click.option("--plot", is_flag=True, help="Also draw the contact force, head and uplift plots (PNG and SVG).")
@click.option("--check", "checks", multiple=True, type=click.Choice(sorted(_CHECKS)),
              help="Exit 1 when a speed fails this standard's check (en50119: Fm +/- 3 sigma; en50367: mean force).")
@_handle_errors
def simulate(config: str, speeds: tuple[float, ...], sets: tuple[str, ...], solver: str,
             out_dir: str | None, quiet: bool, plot: bool, checks: tuple[str, ...]) -> None:
    """Simulate CONFIG (a run file) and write time histories and summary.json."""
    from pantocli.io.folders import result_folder
    from pantocli.io.results import write_simulation

    path = _resolve_config(config)
    cfg, option_of = _load(path, sets, speeds)
    out = _default_out(cfg, path, out_dir)
    outcome = _simulate_checked(cfg, path, option_of, solver, quiet)
    with result_folder(out, {"kind": "simulation", "config_file": str(path.resolve()), "name": cfg.name},
                       "--out" if out_dir else "result folder") as stage:
        files = write_simulation(outcome, stage, path)
        if plot:
            from pantocli.plot.folder import simulation_plots

            files += simulation_plots(stage)
    if not quiet:
        mw = cfg.run.moving_window
        solved = (f", solving {mw.behind_m:g} m behind to {mw.ahead_m:g} m ahead of the pantographs (moving window), "
                  f"{mw.edges} ends" if mw is not None else "")
        click.echo(f"{cfg.name}: {cfg.catenary.name} / {cfg.pantograph.name}, solver {solver}, "
                   f"window {cfg.run.window_label()}{solved}")
        click.echo(_stats_table(outcome))
        if mw is not None:
            from pantocli.simulation import speeds_past_window_horizon, window_horizon_m

            end = cfg.window_m()[1]
            for v in speeds_past_window_horizon(cfg, [sp.speed_km_h for sp in outcome.speeds], end):
                click.echo(f"warning: {v:g} km/h: past x = {window_horizon_m(cfg, v):.0f} m the moving window's ends "
                           f"can reach the pantographs (the evaluation window ends at {end:g} m): its statistics are "
                           "approximate there (README, \"Long lines\"; a longer behind_m / ahead_m moves the horizon "
                           "on, the whole line is exact)", err=True)
        for sp in outcome.speeds:
            for p in sp.pantographs:
                if p.checks["wave_speed_warning"]:
                    click.echo(f"warning: {sp.speed_km_h:g} km/h is {p.checks['speed_over_wave_speed']:.0%} of the "
                               f"contact wire's wave speed ({p.checks['contact_wire_wave_speed_m_s']:.1f} m/s); "
                               "EN 50119 asks for at most 70 %", err=True)
                    break
        click.echo(f"wrote {len(files)} file(s) to {out}/ in {outcome.wall_time_s:.2f} s")
    failed = _check_verdicts(outcome.speeds, checks)
    for line in failed:
        click.echo(line, err=True)
    if failed:
        sys.exit(1)


@main.command()
@click.argument("case", type=click.Choice(["en50318"]))
@click.option("--set", "sets", multiple=True, metavar="KEY=VALUE", help="Override a field by dotted path.")
@click.option("--solver", type=click.Choice(["fast", "reference"]), default="fast", show_default=True)
@click.option("--out", "out_dir", type=click.Path(file_okay=False), default=None,
              help="Also write the results to this folder.")
@_handle_errors
def validate(case: str, sets: tuple[str, ...], solver: str, out_dir: str | None) -> None:
    """Run the EN 50318:2002 reference case at 250 and 300 km/h against its accepted ranges."""
    from pantocli.io.folders import check_target, result_folder
    from pantocli.io.results import write_simulation
    from pantocli.post import en50318

    path = _resolve_config(case)
    cfg, option_of = _load(path, sets, fixed={"run.speeds_km_h": list(en50318.SPEEDS_KM_H)})
    if out_dir:
        check_target(Path(out_dir), "--out")
    outcome = _simulate_checked(cfg, path, option_of, solver, False)
    if out_dir:
        with result_folder(Path(out_dir), {"kind": "simulation", "config_file": str(path.resolve()),
                                           "name": cfg.name}) as stage:
            write_simulation(outcome, stage, path)
    failed = 0
    click.echo(f"EN 50318:2002 reference case ({path}), solver {solver}")
    click.echo(f"{'quantity':<28}{'speed':>7}{'value':>10}{'range':>18}  verdict")
    for sp in outcome.speeds:
        for name, v, lo, hi, ok in en50318.compare(sp.pantographs[0].statistics, sp.speed_km_h):
            failed += not ok
            click.echo(f"{name:<28}{sp.speed_km_h:>7g}{v:>10.2f}{f'{lo:g} - {hi:g}':>18}  {'pass' if ok else 'FAIL'}")
    total = sum(len(en50318.RANGES) for _ in outcome.speeds)
    click.echo(f"{total - failed} of {total} inside their ranges: {'accepted' if not failed else 'NOT accepted'}")
    if failed:
        sys.exit(1)


# ---------------------------------------------------------------------------------------------
# design studies


def _study_options(fn):
    opts = [
        click.option("--out", "out_dir", type=click.Path(file_okay=False), default=None,
                     help="Output folder (wins over the study's `out`)."),
        click.option("--jobs", type=click.IntRange(min=1), default=None, help="Parallel runs (default: all cores)."),
        click.option("--resume", is_flag=True, help="Skip runs whose input hash is already in runs.csv."),
        click.option("--quiet", is_flag=True, help="No progress bar, no tables."),
        click.option("--allow-failures", is_flag=True, help="Exit 0 even when some runs failed."),
        click.option("--smoke", is_flag=True, help="The study in its smoke form (the file's smoke: block, or a coarse "
                     "mesh and tiny samples): a quick check of the whole chain, into <out>-smoke."),
        click.option("--batch", type=click.IntRange(min=1), default=None,
                     help="Runs per batch of the fast solver (default: from the run count and jobs; 1: one at a time)."),
        click.option("--backend", type=click.Choice(["loky", "dask"]), default="loky", show_default=True),
        click.option("--scheduler", default=None, help="Dask scheduler address (with --backend dask)."),
    ]
    for o in reversed(opts):
        fn = o(fn)
    return fn


def _context(study_name, out_dir, jobs, resume, quiet, backend, scheduler, batch=None, only=None, smoke=False):
    """Load and check a whole study (nothing written yet), and its run context (as the API opens
    one, :func:`pantocli.api._open_study`), with the command line's warnings and log."""
    from pantocli.api import _open_study

    log = None if quiet else (lambda s: click.echo(s, err=True))
    ctx = _open_study(study_name, out_dir, jobs, resume, backend=backend, scheduler=scheduler, batch=batch,
                      only=only, smoke=smoke, quiet=quiet, log=log, out_field="--out")
    if not quiet:
        cfg = ctx.study.config
        c = ctx.study.base.catenary.contact_wire.wave_speed_m_s
        speeds = sorted({v for r in cfg.responses for v in r.speeds}
                        | {v for st in cfg.steps for v in st.speeds()})
        fast = [v for v in speeds if v / 3.6 >= 0.7 * c]
        if fast:
            click.echo(f"warning: {', '.join(f'{v:g}' for v in fast)} km/h: at or above 70 % of the contact wire's wave "
                       f"speed ({c * 3.6:.0f} km/h); EN 50119 asks for at most 70 % ({0.7 * c * 3.6:.0f} km/h)", err=True)
        base = ctx.study.base
        if base.run.moving_window is not None:
            from pantocli.simulation import speeds_past_window_horizon

            end = max([base.window_m()[1]] + [r.window_m[1] for r in cfg.responses if r.window_m is not None])
            past = speeds_past_window_horizon(base, speeds, end)
            if past:
                click.echo(f"warning: {', '.join(f'{v:g}' for v in past)} km/h: the moving window's ends can reach the "
                           f"pantographs before the evaluation ends ({end:g} m): the statistics are approximate there "
                           "(README, \"Long lines\"; pantocli.simulation.window_horizon_m)", err=True)
    return ctx


def _study_folder(ctx):
    """Hold the study's output folder for this run and mark it as ours (the API's way)."""
    from pantocli.api import _held_folder

    return _held_folder(ctx)


def _report(ctx, step, result) -> None:
    """Print what a step produced: its type's summary (the steps themselves never print)."""
    from pantocli.steps.registry import step_type

    click.echo(f"\n== {step.type}: {step.folder} -> {ctx.folder(step)}/")
    for line in (step_type(step.type).summary or (lambda _r: []))(result):
        click.echo(line)


def _finish(ctx, allow_failures: bool) -> None:
    if ctx.failures:
        click.echo(f"{ctx.failures} run(s) failed (see status and message in runs.csv)", err=True)
        if not allow_failures:
            sys.exit(1)


def _start_workers(jobs, backend) -> None:
    """A study command's local workers, started now in the background, beside this process's
    loading of the study (:mod:`pantocli.study.workers`)."""
    if backend == "loky":
        from pantocli.study.workers import start_workers

        start_workers(jobs or os.cpu_count() or 1)


def _single_step(kind: str, study_name, out_dir, jobs, resume, quiet, allow_failures, backend, scheduler,
                 batch=None, smoke=False, **step_kw):
    from pantocli.steps.registry import run_step, step_type
    from pantocli.study.load import load_study

    steps = [s for s in load_study(study_name).config.steps if s.type == kind]
    ctx = _context(study_name, out_dir, jobs, resume, quiet, backend, scheduler, batch,
                   only=[steps[0].folder] if steps else [], smoke=smoke)
    if steps:
        step = steps[0]
    else:
        step = step_type(kind).schema(type=kind)     # the type's defaults: every factor and response
    with _study_folder(ctx):
        res = run_step(ctx, step)
    if not quiet:
        _report(ctx, step, res)
    _finish(ctx, allow_failures)


@main.command("plackett-burman")
@click.argument("study")
@_study_options
@_handle_errors
def plackett_burman_cmd(study, **kw):
    """Screening: the study's Plackett-Burman design, its runs and the ranked main effects."""
    _start_workers(kw["jobs"], kw["backend"])
    _single_step("plackett-burman", study, **kw)


@main.command("ccd")
@click.argument("study")
@_study_options
@_handle_errors
def ccd_cmd(study, **kw):
    """The study's central composite design and its runs."""
    _start_workers(kw["jobs"], kw["backend"])
    _single_step("ccd", study, **kw)


@main.command("fit-rsm")
@click.argument("runs_csv", type=click.Path(dir_okay=False))
@click.option("--response", "responses", multiple=True, required=True, help="Response column(s) to fit.")
@click.option("--out", "out_dir", type=click.Path(file_okay=False), default=None,
              help="Output folder (default: beside RUNS_CSV).")
@click.option("--quiet", is_flag=True)
@_handle_errors
def fit_rsm_cmd(runs_csv, responses, out_dir, quiet):
    """Full quadratic response surface of RUNS_CSV (design.json must sit beside it) with ANOVA."""
    import pandas as pd

    from pantocli.config.tables import read_csv, read_json_file
    from pantocli.errors import ConfigError
    from pantocli.io.folders import check_target
    from pantocli.steps.fit_rsm import fit_runs, write

    path = Path(runs_csv)
    info_path = path.parent / "design.json"
    if path.is_file() and not info_path.is_file():
        raise ConfigError(f"{info_path}: missing (fit-rsm needs the design's factor ranges beside runs.csv)")
    info = read_json_file(info_path, "design file") if info_path.is_file() else None
    names = [f["name"] for f in info["factors"]] if isinstance(info, dict) and "factors" in info else []
    if info is not None and not names:
        raise ConfigError(f"{info_path}: factors: missing (not a design.json written by panto)")
    runs = read_csv(path, "runs table", required=[*names, *responses], numeric=names, min_rows=2)
    ok = runs["status"] == "ok" if "status" in runs.columns else pd.Series(True, index=runs.index)
    for r in responses:
        vals = pd.to_numeric(runs[r], errors="coerce")
        bad = ok & vals.isna()
        if bad.any():
            k = int(bad.to_numpy().nonzero()[0][0])
            raise ConfigError(f"{path}: column {r!r}, row {k + 2}: {runs[r].iloc[k]!r} is not a number (status ok)")
        runs[r] = vals
    out = Path(out_dir) if out_dir else path.parent
    if out_dir:
        check_target(out, "--out")
    res = fit_runs(runs, info, list(responses), out, str(path))
    write(res, out)
    if not quiet:
        click.echo(f"wrote rsm.json, coefficients.csv, anova.csv to {out}/")
        for name, s in res.surfaces.items():
            st = s.stats
            click.echo(f"{name}: R^2 = {st['r2']:.5f}, adjusted {st['r2_adj']:.5f}, predicted {st['r2_pred']:.5f}")


@main.command("optimise-de")
@click.argument("study")
@click.option("--rsm", "rsm_path", type=click.Path(dir_okay=False), default=None,
              help="Surface to optimise (default: the study's fit step output).")
@_study_options
@_handle_errors
def optimise_de_cmd(study, rsm_path, out_dir, jobs, resume, quiet, allow_failures, smoke, batch, backend, scheduler):
    """Differential evolution on the study's surface, or on the simulator (step `objective: simulator`)."""
    from pantocli.errors import ConfigError
    from pantocli.steps.registry import run_step
    from pantocli.study.load import load_study

    steps = [s for s in load_study(study).config.steps if s.type == "optimise-de"]
    if not steps:
        raise ConfigError(f"{load_study(study).path}: steps: no optimise-de step in this study")
    if rsm_path and not Path(rsm_path).is_file():
        raise ConfigError(f"--rsm {rsm_path}: no such file")
    ctx = _context(study, out_dir, jobs, resume, quiet, backend, scheduler, batch, only=[steps[0].folder], smoke=smoke)
    with _study_folder(ctx):
        res = run_step(ctx, steps[0], surface_path=Path(rsm_path) if rsm_path else None)
    if not quiet:
        _report(ctx, steps[0], res)
    _finish(ctx, allow_failures)


@main.command("study")
@click.argument("name")
@click.option("--steps", "only", default=None, help="Comma-separated step names to run (default: all).")
@click.option("--no-report", is_flag=True, help="Skip report.html / report.md at the end.")
@click.option("--check", "checks", multiple=True, type=click.Choice(sorted(_CHECKS)),
              help="Exit 1 when a variant of a sweep step fails this standard's check at a speed (listed).")
@_study_options
@_handle_errors
def study_cmd(name, only, no_report, checks, out_dir, jobs, resume, quiet, allow_failures, smoke, batch, backend,
              scheduler):
    """Run studies/NAME.yaml (or a path) end to end, each step in its own subfolder."""
    import contextlib
    import time

    _start_workers(jobs, backend)
    from pantocli.errors import ConfigError
    from pantocli.steps.folders import StudyPlots
    from pantocli.steps.registry import run_step

    wanted = [s.strip() for s in only.split(",")] if only else None
    ctx = _context(name, out_dir, jobs, resume, quiet, backend, scheduler, batch, only=wanted, smoke=smoke)
    steps = [s for s in ctx.study.config.steps if wanted is None or s.folder in wanted]
    if checks and not any(s.type == "sweep" for s in steps):
        raise ConfigError(f"--check: {ctx.study.path} runs no sweep step{'s' if wanted else ''}; the check judges a "
                          "sweep's variants at its speeds")
    t0 = time.perf_counter()
    # each step's plots are drawn by a forked child while the next steps run (StudyPlots)
    with _study_folder(ctx), (contextlib.nullcontext() if no_report else StudyPlots(ctx.out, steps)) as plots:
        for step in steps:
            if not quiet:
                click.echo(f"step {step.folder} ({step.type})...", err=True)
            res = run_step(ctx, step)
            if not quiet:
                _report(ctx, step, res)
            if plots is not None:
                plots.step_done(step)
        if plots is not None:
            from pantocli.io.report import write_report
            from pantocli.steps.report import build_report

            if not quiet:
                click.echo("drawing the plots and the report...", err=True)
            plots.finish()
            write_report(ctx.out, build_report(ctx.out))
    if not quiet:
        click.echo(f"\nstudy {ctx.study.config.name}: {len(steps)} step(s) in {time.perf_counter() - t0:.1f} s -> {ctx.out}/"
                   + ("" if no_report else f" (report: {ctx.out / 'report.html'})"))
    failed = []
    for name_ in checks:
        col, text = {"en50119": "en50119_pass", "en50367": "en50367_pass"}[name_], _CHECKS[name_][1]
        for st in steps:
            if st.type == "sweep":
                t = ctx.state[st.folder].table
                bad = t[~t[col].astype(bool)]
                if len(bad):
                    failed.append(f"check {name_} failed in {st.folder} at "
                                  + ", ".join(f"{r['variant']} {r['speed_km_h']:g} km/h" for _, r in bad.iterrows())
                                  + f" ({text})")
    for line in failed:
        click.echo(line, err=True)
    _finish(ctx, allow_failures)
    if failed:
        sys.exit(1)


@main.command("plot")
@click.argument("result_dir", type=click.Path())
@_handle_errors
def plot_cmd(result_dir):
    """Redraw the plots of an existing output folder (simulation, study step, study or receptance)."""
    from pantocli.steps.folders import plot_folder

    files = plot_folder(Path(result_dir))
    click.echo(f"wrote {len(files)} figure file(s) under {result_dir}/")


@main.command("report")
@click.argument("study_output_dir", type=click.Path())
@_handle_errors
def report_cmd(study_output_dir):
    """Write report.html (self-contained) and report.md for a study's output folder."""
    from pantocli.io.report import write_report
    from pantocli.steps.report import build_report

    files = write_report(Path(study_output_dir), build_report(Path(study_output_dir)))
    click.echo(f"wrote {files[-2]} and {files[-1]}")


# the tool's own default tolerances for --check (not a standard's): EN 50318 names the statistics to
# compare with a measurement; these bounds are a starting point, set them with --tolerance
DEFAULT_TOLERANCES = {"mean_contact_force_N": (10.0, "percent"), "std_contact_force_N": (20.0, "percent"),
                      "stat_max_contact_force_N": (20.0, "percent"), "stat_min_contact_force_N": (20.0, "percent")}


def _tolerances(items: tuple[str, ...]) -> dict[str, tuple[float, str]]:
    """``STAT=PCT`` (relative, in %) or ``STAT=VALUEabs`` (absolute, in the statistic's unit: for
    statistics that can be zero, such as loss of contact), over the defaults."""
    from pantocli.errors import ConfigError
    from pantocli.post.statistics import STATISTIC_LABELS, STATISTIC_NAMES

    # a statistic is named by its short label too (sigma=20%)
    aliases = {label.split(" [")[0]: name for name, label in STATISTIC_LABELS.items()}

    out = dict(DEFAULT_TOLERANCES)
    for item in items:
        if "=" not in item:
            raise ConfigError(f"--tolerance: {item[:60]!r} must look like STAT=PERCENT (e.g. sigma=15) or "
                              "STAT=VALUEabs (e.g. loss=0.5abs)")
        k, v = (x.strip() for x in item.split("=", 1))
        kind = "abs" if v.lower().endswith("abs") else "percent"
        v = v[:-3].strip() if kind == "abs" else v
        stat = aliases.get(k, k)
        if stat not in STATISTIC_NAMES:
            raise ConfigError(f"--tolerance: {k[:40]!r} is not a statistic (allowed: "
                              f"{', '.join([*aliases, *STATISTIC_NAMES])})")
        unit = "percent" if kind == "percent" else "value (in the statistic's unit)"
        try:
            pct = float(v)
        except ValueError:
            raise ConfigError(f"--tolerance {k}: {v[:30]!r} is not a number ({unit})") from None
        if not (np.isfinite(pct) and 0 <= pct < 1e4) or (kind == "percent" and pct == 0):
            raise ConfigError(f"--tolerance {k}: {pct:g} must be a finite {unit}, positive (an absolute tolerance may "
                              "be 0) and below 10000")
        out[stat] = (pct, kind)
    return out


@main.command("compare")
@click.argument("config")
@click.argument("measured")
@click.option("--speed-km-h", "speed", type=float, default=None, help="The record's speed (default: its header).")
@click.option("--sampling-Hz", "sampling", type=float, default=None,
              help="The record's sampling rate (default: its header, or its time column).")
@click.option("--offset-m", "offset", type=float, default=None,
              help="Model position = record position + offset (default: estimated by cross-correlation).")
@click.option("--set", "sets", multiple=True, metavar="KEY=VALUE", help="Override a field of the run file.")
@click.option("--tolerance", "tolerances", multiple=True, metavar="STAT=PCT",
              help="Allowed relative difference, e.g. sigma=15 (defaults: Fm 10 %, sigma and Fm +/- 3 sigma 20 %), "
              "or an absolute one in the statistic's unit, e.g. loss=0.5abs.")
@click.option("--check", is_flag=True, help="Exit 1 when a statistic is outside its tolerance.")
@click.option("--out", "out_dir", type=click.Path(file_okay=False), default=None,
              help="Output folder (default: results/compare/<config name>).")
@click.option("--quiet", is_flag=True)
@_handle_errors
def compare_cmd(config, measured, speed, sampling, offset, sets, tolerances, check, out_dir, quiet):
    """Compare a measured contact-force record (MEASURED.csv) with the model of CONFIG at the
    record's speed: the same filter, window and statistics, offset found by cross-correlation."""
    from pantocli.errors import ConfigError
    from pantocli.io.figures import save_figure
    from pantocli.io.folders import check_target, result_folder
    from pantocli.io.records import read_record
    from pantocli.io.results import write_comparison
    from pantocli.plot.figures import comparison_figure
    from pantocli.post.compare import compare

    path = _resolve_config(config)
    cfg, option_of = _load(path, sets)
    tol = _tolerances(tolerances)
    problems = []
    for opt, val in (("--speed-km-h", speed), ("--sampling-Hz", sampling)):
        if val is not None and not (np.isfinite(val) and val > 0):
            problems.append(f"{opt}: {val:g} must be a finite, positive number")
    if offset is not None and not np.isfinite(offset):
        problems.append(f"--offset-m: {offset:g} must be a finite distance [m]")
    if problems:
        raise ConfigError(problems)
    rec = read_record(measured, speed, sampling, cfg.run.filter_cutoff_Hz, cfg.run.element_length_m)
    cfg, option_of = _load(path, sets, (rec.speed_km_h,))
    out = Path(out_dir) if out_dir else Path("results") / "compare" / cfg.name
    check_target(out, "--out" if out_dir else "result folder")
    outcome = _simulate_checked(cfg, path, option_of, "fast", quiet)
    cmp = compare(cfg, outcome.speeds[0], rec, tol, offset)
    with result_folder(out, {"kind": "comparison", "config_file": str(path.resolve()), "record": str(measured)},
                       "--out" if out_dir else "result folder") as stage:
        write_comparison(cmp, stage)
        save_figure(comparison_figure(cmp), stage / "comparison")
    if not quiet:
        click.echo(f"{measured} against {cfg.name} at {rec.speed_km_h:g} km/h: offset {cmp.offset_m:+.2f} m "
                   f"({cmp.offset_source}" + (f", correlation {cmp.correlation:.3f})" if cmp.correlation is not None
                                               else ")"))
        for note in cmp.notes:
            click.echo(f"note: {note}", err=True)
        head = f"{'statistic':<28}{'measured':>10}{'simulated':>11}{'diff':>9}{'rel':>8}{'tol':>7}  verdict"
        click.echo(head)
        for r in cmp.rows:
            tolv = r["tolerance"] or ""
            verdict = {True: "inside", False: "OUTSIDE", None: "no verdict" if r["tolerance"] else ""}[
                r["inside_tolerance"]]
            rel = "" if not np.isfinite(r["relative_difference"]) else f"{100 * r['relative_difference']:+.1f}%"
            click.echo(f"{r['statistic']:<28}{r['measured']:>10.2f}{r['simulated']:>11.2f}{r['difference']:>9.2f}"
                       f"{rel:>8}{tolv:>7}  {verdict}")
        click.echo(f"wrote comparison.csv, comparison.json, psd.csv and the plots to {out}/")
    if check and (cmp.failed or cmp.unjudged):
        # --check judges what it was asked to: a tolerance it cannot evaluate fails, it does not pass
        if cmp.failed:
            click.echo(f"check failed: {', '.join(r['statistic'] for r in cmp.failed)} outside tolerance", err=True)
        for r in cmp.unjudged:
            click.echo(f"check failed: {r['statistic']} (tolerance {r['tolerance']}) cannot be judged: "
                       f"{r['why_no_verdict']}", err=True)
        sys.exit(1)


@main.command("elasticity")
@click.argument("config")
@click.option("--force-N", "force", type=float, default=100.0, show_default=True,
              help="Static upward force on the contact wire [N] (small against the dropper forces keeps it linear).")
@click.option("--from-m", "x_from", type=float, default=None, help="First position [m] (default: the window's start).")
@click.option("--to-m", "x_to", type=float, default=None, help="Last position [m] (default: the window's end).")
@click.option("--step-m", "step", type=float, default=1.0, show_default=True, help="Step between positions [m].")
@click.option("--set", "sets", multiple=True, metavar="KEY=VALUE", help="Override a field by dotted path.")
@click.option("--out", "out_dir", type=click.Path(file_okay=False), default=None,
              help="Output folder (default: results/elasticity/<config name>).")
@click.option("--quiet", is_flag=True, help="Print nothing but errors.")
@_handle_errors
def elasticity_cmd(config, force, x_from, x_to, step, sets, out_dir, quiet):
    """The catenary's static elasticity: the contact wire's uplift per newton of a static upward
    force moved along the line (default: every span of the evaluation window, 1 m steps)."""
    from pantocli.errors import ConfigError, ModelError
    from pantocli.io.figures import save_figure
    from pantocli.io.folders import check_target, result_folder
    from pantocli.io.results import write_elasticity
    from pantocli.model.catenary import build_catenary
    from pantocli.model.elasticity import elasticity
    from pantocli.plot.figures import elasticity_figure
    from pantocli.post.statistics import window_m

    path = _resolve_config(config)
    cfg, option_of = _load(path, sets, ())
    length = cfg.catenary.length_m
    a, b = window_m(cfg)
    x_from = a if x_from is None else x_from
    x_to = b if x_to is None else x_to
    problems = []
    if hasattr(cfg.catenary, "sections"):
        raise ConfigError(f"{path}: catenary: a line of tension sections ({', '.join(s.name for s in cfg.catenary.sections)}); "
                          "the static elasticity is computed on one section's catenary: give a run file with that "
                          "section's piece")
    if not (np.isfinite(force) and 0 < force <= 1e4):
        problems.append(f"--force-N: {force:g} must be a force in (0, 10000] N")
    for opt, v in (("--from-m", x_from), ("--to-m", x_to)):
        if not (np.isfinite(v) and 0 <= v <= length):
            problems.append(f"{opt}: {v:g} m must lie on the line, 0 - {length:g} m")
    if not problems and x_to <= x_from:
        problems.append(f"--to-m: {x_to:g} m must lie after --from-m ({x_from:g} m)")
    if not (np.isfinite(step) and 0 < step):
        problems.append(f"--step-m: {step:g} must be a positive distance [m]")
    elif not problems and (x_to - x_from) / step > 100_000:
        problems.append(f"--step-m: {step:g} m over {x_to - x_from:g} m makes more than 100,000 positions; allowed at "
                        "most 100,000 (a longer step or a shorter stretch)")
    if problems:
        raise ConfigError(problems)
    out = Path(out_dir) if out_dir else Path("results") / "elasticity" / cfg.name
    check_target(out, "--out" if out_dir else "result folder")
    x = np.arange(x_from, x_to + 1e-9 * step, step)
    try:
        model = build_catenary(cfg.catenary, cfg.run)
    except ModelError as exc:
        raise _model_error(exc, path, option_of) from None
    el = elasticity(model, np.array(cfg.catenary.support_positions_m), x, force)
    with result_folder(out, {"kind": "elasticity", "config_file": str(path.resolve())},
                       "--out" if out_dir else "result folder") as stage:
        write_elasticity(el, cfg, path, stage)
        save_figure(elasticity_figure(el, cfg.catenary.name), stage / "elasticity")
    if quiet:
        return
    click.echo(f"{cfg.catenary.name}: static elasticity under {force:g} N, {x_from:g} - {x_to:g} m every {step:g} m")
    click.echo("span   from [m]    to [m]  max [mm/N]  at [m]  min [mm/N]  at [m]  mean [mm/N]  uniformity")
    for s in el.spans:
        click.echo(f"{s.span:4d}  {s.start_m:9.1f} {s.end_m:9.1f}  {s.max_mm_N:10.4f} {s.max_at_m:7.1f}  "
                   f"{s.min_mm_N:10.4f} {s.min_at_m:7.1f}  {s.mean_mm_N:11.4f}  {s.uniformity:10.3f}")
    slack = el.slack_droppers > 0
    if np.any(slack):
        click.echo(f"note: under {force:g} N, droppers go slack for the force at {int(slack.sum())} position(s) between "
                   f"{el.position_m[slack][0]:g} and {el.position_m[slack][-1]:g} m: the elasticity there is not "
                   "linear in the force (a smaller --force-N gives the linear figure)")
    click.echo(f"wrote elasticity.csv, elasticity.json and the plot to {out}/")


@main.command("receptance")
@click.argument("config")
@click.option("--fmax-Hz", "fmax", type=click.FloatRange(min=0, min_open=True), default=20.0, show_default=True)
@click.option("--points", type=click.IntRange(min=10), default=400, show_default=True)
@click.option("--measured", type=click.Path(dir_okay=False), default=None,
              help="CSV with frequency_Hz, magnitude_m_N and optionally phase_deg.")
@click.option("--fit", is_flag=True, help="Fit masses, stiffnesses and dampings to --measured.")
@click.option("--bounds", default="0.5,2.0", show_default=True,
              help="Each fitted value within these factors of its starting value.")
@click.option("--seed", type=int, default=0, show_default=True)
@click.option("--out", "out_dir", type=click.Path(file_okay=False), default=None,
              help="Output folder (default: results/receptance/<name>).")
@_handle_errors
def receptance_cmd(config, fmax, points, measured, fit, bounds, seed, out_dir):
    """The pantograph's head receptance (magnitude and phase, 0 to fmax) with its resonances; with
    --measured --fit, a pantograph fitted to a measured receptance, written as YAML."""
    import numpy as np
    import pandas as pd
    import yaml as _yaml

    from pantocli.config.loader import load_config, load_piece, read_yaml
    from pantocli.config.tables import read_csv
    from pantocli.errors import ConfigError
    from pantocli.io.figures import save_figure
    from pantocli.io.folders import check_target, result_folder
    from pantocli.io.writers import atomic_write, write_csv, write_json
    from pantocli.model.receptance import fit_receptance, receptance, resonances_Hz
    from pantocli.plot.figures import receptance_figure

    path = _resolve_pantograph_or_run(config)
    data = read_yaml(path)
    pan = load_piece(path, "pantograph") if "masses_kg" in data else load_config(path).pantograph
    if fit and not measured:
        raise ConfigError("--fit needs --measured FILE.csv")
    lo = hi = None
    if fit:
        try:
            lo, hi = (float(v) for v in bounds.split(","))
        except ValueError:
            raise ConfigError(f"--bounds: {bounds!r} must be two factors like 0.5,2.0") from None
        if not (np.isfinite(lo) and np.isfinite(hi) and 0 < lo < 1 < hi <= 100):
            raise ConfigError(f"--bounds: {bounds!r}: each fitted value ranges from lo to hi times its start, so "
                              "0 < lo < 1 < hi <= 100 (e.g. 0.5,2.0)")
    out = Path(out_dir) if out_dir else Path("results") / "receptance" / path.stem
    check_target(out, "--out" if out_dir else "result folder")
    f = np.linspace(fmax / points, fmax, points)
    meas = None
    if measured:
        meas = read_csv(measured, "measured receptance", required=["frequency_Hz", "magnitude_m_N"], min_rows=5)
        if "phase_deg" in meas.columns:
            meas = read_csv(measured, "measured receptance", required=["frequency_Hz", "magnitude_m_N", "phase_deg"],
                            min_rows=5)
        if (meas["frequency_Hz"] <= 0).any() or (meas["magnitude_m_N"] <= 0).any():
            col = "frequency_Hz" if (meas["frequency_Hz"] <= 0).any() else "magnitude_m_N"
            k = int((meas[col] <= 0).to_numpy().nonzero()[0][0])
            raise ConfigError(f"{measured}: column {col!r}, row {k + 2}: {meas[col].iloc[k]:g} must be positive")
    H = receptance(pan, f)
    table = pd.DataFrame({"frequency_Hz": f, "magnitude_m_N": np.abs(H), "phase_deg": np.degrees(np.angle(H))})
    res_hz = resonances_Hz(pan, fmax)
    fitted_H = None
    meta = {"title": f"receptance of {pan.name}", "pantograph": pan.model_dump(), "resonances_Hz": res_hz}
    r = None
    if fit:
        r = fit_receptance(pan, meas["frequency_Hz"], meas["magnitude_m_N"], meas.get("phase_deg"), (lo, hi), seed)
        fitted_H = receptance(r.pantograph, f)
        table["fitted_magnitude_m_N"] = np.abs(fitted_H)
        table["fitted_phase_deg"] = np.degrees(np.angle(fitted_H))
        meta.update({"fitted": r.pantograph.model_dump(), "fit_rms_log_magnitude": r.rms_log_magnitude,
                     "fit_success": r.success, "fitted_resonances_Hz": resonances_Hz(r.pantograph, fmax)})
    with result_folder(out, {"kind": "receptance", "config_file": str(path.resolve())},
                       "--out" if out_dir else "result folder") as stage:
        if meas is not None:
            write_csv(stage / "measured.csv", meas)
        if r is not None:
            text = "# fitted by `panto receptance --fit` to " + str(measured) + "\n" + _yaml.safe_dump(
                r.pantograph.model_dump(mode="json"), sort_keys=False)
            atomic_write(stage / "fitted_pantograph.yaml", lambda fh: fh.write(text))
        write_csv(stage / "receptance.csv", table)
        write_json(stage / "receptance.json", meta)
        save_figure(receptance_figure(f, H, res_hz, meta["title"], meas, fitted_H), stage / "receptance")
    click.echo(f"{pan.name}: resonances below {fmax:g} Hz: " + (", ".join(f"{v:.3f} Hz" for v in res_hz) or "none"))
    if r is not None:
        p = r.pantograph
        click.echo(f"fitted: masses {np.round(p.masses_kg, 4).tolist()} kg, stiffnesses "
                   f"{np.round(p.stiffnesses_N_m, 1).tolist()} N/m, dampings {np.round(p.dampings_Ns_m, 3).tolist()} N s/m "
                   f"(rms log-magnitude misfit {r.rms_log_magnitude:.4f}) -> {out / 'fitted_pantograph.yaml'}")
    click.echo(f"wrote receptance.csv, receptance.json and the plot to {out}/")


if __name__ == "__main__":  # pragma: no cover  (python -m pantocli.cli: the console script's behaviour)
    entry()
