"""The `panto` command line. The only module that imports click; it turns errors into one-line
messages and exit codes (2: bad input, 1: a failed run or check), tracebacks only under --debug."""

from __future__ import annotations

import functools
import sys
from pathlib import Path

import click

from pantocli import __version__
from pantocli.errors import PantoError

SHORT = {
    "mean_contact_force_N": "Fm [N]",
    "std_contact_force_N": "sigma [N]",
    "stat_max_contact_force_N": "Fm+3s [N]",
    "stat_min_contact_force_N": "Fm-3s [N]",
    "max_contact_force_N": "max [N]",
    "min_contact_force_N": "min [N]",
    "loss_of_contact_percent": "loss [%]",
    "max_support_uplift_mm": "uplift [mm]",
}


def _handle_errors(fn):
    """Print PantoError (and bad-parameter errors) as one line; exit with its code."""

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        ctx = click.get_current_context()
        debug = bool(ctx.find_root().params.get("debug"))
        try:
            return fn(*args, **kwargs)
        except PantoError as exc:
            if debug:
                raise
            for line in str(exc).splitlines():
                click.echo(f"error: {line}", err=True)
            ctx.exit(exc.exit_code)
        except (OSError, ValueError) as exc:
            if debug:
                raise
            click.echo(f"error: {exc}", err=True)
            ctx.exit(1)

    return wrapper


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="panto")
@click.option("--debug", is_flag=True, help="Show full tracebacks.")
def main(debug: bool) -> None:
    """Pantograph-catenary interaction: simulations and design studies."""


def _resolve_config(name: str) -> Path:
    """A path, or the name of a run file under ./configs or the package's configs."""
    from pantocli.config.loader import CONFIG_ROOT
    from pantocli.errors import ConfigError

    p = Path(name)
    for cand in (p, Path("configs") / name, Path("configs") / f"{name}.yaml", CONFIG_ROOT / name,
                 CONFIG_ROOT / f"{name}.yaml"):
        if cand.is_file():
            return cand
    raise ConfigError(f"{name}: no such run file (looked in ., ./configs and {CONFIG_ROOT})")


def _stats_table(outcome) -> str:
    names = list(SHORT)
    head = ["speed [km/h]", "panto"] + [SHORT[n] for n in names] + ["EN 50119", "v/c"]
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
@_handle_errors
def simulate(config: str, speeds: tuple[float, ...], sets: tuple[str, ...], solver: str,
             out_dir: str | None, quiet: bool) -> None:
    """Simulate CONFIG (a run file) and write time histories and summary.json."""
    from pantocli.config.loader import load_config, parse_set_options
    from pantocli.io.results import write_simulation
    from pantocli.simulation import simulate as run_sim

    path = _resolve_config(config)
    overrides = parse_set_options(sets)
    if speeds:
        overrides["run.speeds_km_h"] = list(speeds)
    cfg = load_config(path, overrides)
    outcome = run_sim(cfg, solver=solver)
    out = Path(out_dir) if out_dir else Path("results") / cfg.name
    files = write_simulation(outcome, out, path)
    if not quiet:
        click.echo(f"{cfg.name}: {cfg.catenary.name} / {cfg.pantograph.name}, solver {solver}, "
                   f"window spans {cfg.run.window_spans[0]}-{cfg.run.window_spans[1]}")
        click.echo(_stats_table(outcome))
        for sp in outcome.speeds:
            for p in sp.pantographs:
                if p.checks["wave_speed_warning"]:
                    click.echo(f"warning: {sp.speed_km_h:g} km/h is {p.checks['speed_over_wave_speed']:.0%} of the "
                               f"contact wire's wave speed ({p.checks['contact_wire_wave_speed_m_s']:.1f} m/s); "
                               "EN 50119 asks for at most 70 %", err=True)
                    break
        click.echo(f"wrote {len(files)} file(s) to {out}/ in {outcome.wall_time_s:.2f} s")


@main.command()
@click.argument("case", type=click.Choice(["en50318"]))
@click.option("--set", "sets", multiple=True, metavar="KEY=VALUE", help="Override a field by dotted path.")
@click.option("--solver", type=click.Choice(["fast", "reference"]), default="fast", show_default=True)
@click.option("--out", "out_dir", type=click.Path(file_okay=False), default=None,
              help="Also write the results to this folder.")
@_handle_errors
def validate(case: str, sets: tuple[str, ...], solver: str, out_dir: str | None) -> None:
    """Run the EN 50318:2002 reference case at 250 and 300 km/h against its accepted ranges."""
    from pantocli.config.loader import load_config, parse_set_options
    from pantocli.io.results import write_simulation
    from pantocli.post import en50318
    from pantocli.simulation import simulate as run_sim

    path = _resolve_config(case)
    overrides = parse_set_options(sets)
    overrides["run.speeds_km_h"] = list(en50318.SPEEDS_KM_H)
    cfg = load_config(path, overrides)
    outcome = run_sim(cfg, solver=solver)
    if out_dir:
        write_simulation(outcome, Path(out_dir), path)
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


if __name__ == "__main__":  # pragma: no cover
    main()
