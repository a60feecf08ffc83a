"""The ``tactile sweep`` command (options -> :mod:`tactile_cli.sweep` -> report on stdout).

Registered on the group in :mod:`tactile_cli.cli`; ``cli`` is imported inside the command
(apart from the shared option decorator) so that this module can be imported from there.
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

import click

from .options import run_options


class _Progress:
    """Runs done, failed, rate and ETA on stderr: one updating line on a tty, sparse lines otherwise."""

    def __init__(self, total: int):
        self.total, self.done, self.failed = total, 0, 0
        self.tty = sys.stderr.isatty()
        self.t0 = self.last_t = time.monotonic()
        self.last_n = 0

    def __call__(self, outcome) -> None:
        self.done += 1
        self.failed += outcome.status != "ok"
        if outcome.status != "ok":
            text = f"failed: {outcome.name}: {outcome.reason}"
            click.echo(f"\r{text}\x1b[K" if self.tty else text, err=True)
        now = time.monotonic()
        step = max(1, self.total // 10)
        if self.tty or self.done == self.total or self.done - self.last_n >= step or now - self.last_t >= 30:
            self.last_n, self.last_t = self.done, now
            rate = self.done / max(now - self.t0, 1e-9)
            eta = (self.total - self.done) / rate
            text = (f"sweep: {self.done}/{self.total} runs, {self.failed} failed, {rate:.2f} runs/s, "
                    f"ETA {int(eta) // 60}:{int(eta) % 60:02d}")
            click.echo(f"\r{text}\x1b[K" if self.tty else text, err=True, nl=not self.tty)

    def close(self) -> None:
        if self.tty and self.done:
            click.echo("", err=True)


def _output_dir(path: str) -> Path:
    out = Path(path)
    if out.exists() and not out.is_dir():
        raise click.BadParameter(f"{out} exists and is not a folder", param_hint="--output")
    if not out.exists():
        parent = out.parent if str(out.parent) else Path(".")
        if not parent.is_dir():
            raise click.BadParameter(f"folder {parent} does not exist", param_hint="--output")
        out.mkdir()
    if not os.access(out, os.W_OK):
        raise click.BadParameter(f"folder {out} is not writable", param_hint="--output")
    return out


@click.command()
@click.option("--grid", "grid_file", default=None,
              help="TOML file: objects = [...], seeds = N or [...], and a [parameters] table of values or lists")
@click.option("--object", "objects", multiple=True,
              help="circle, ellipse, rounded-rectangle or a JSON file of outline points [mm]; repeatable")
@click.option("--seeds", type=click.IntRange(min=1), default=None,
              help="seeds 0 .. N-1 per cell (default: the grid file's, else 1)")
@run_options
@click.option("--workers", type=click.IntRange(min=1), default=None,
              help="local worker processes (default: the number of CPUs)")
@click.option("--scheduler", default=None,
              help="address of a Dask scheduler (e.g. tcp://host:8786) to run on instead (needs tactile-cli[cluster])")
@click.option("--output", "-o", default="sweep", show_default=True,
              help="folder of the recordings (created if missing; run again with the same folder to resume)")
@click.option("--format", "fmt", type=click.Choice(["markdown", "csv", "json"]), default="markdown",
              show_default=True)
@click.option("--quiet", "-q", is_flag=True, help="no progress on stderr")
def sweep(grid_file, objects, seeds, size, mass_g, corner_radius_mm, protocol, gravity, max_iterations, workers,
          scheduler, output, fmt, quiet, **controller_values):
    """Run a grid of simulations (objects x parameter values x seeds) and print their Table I.

    One recording per run in the --output folder, named after the run
    (e.g. ellipse__lambda_mm_per_n=0.5__seed=3.mcap); runs already complete there are
    skipped, so the same command resumes an interrupted sweep. A failed run leaves
    NAME.failed.json and the exit status 1, after the report of the others. The report
    has one column per object and parameter cell (mean ± 95 % CI over the seeds).

    \b
    Example:
      tactile sweep --object circle --object ellipse --seeds 20 --output sweep20
      tactile sweep --grid grid.toml --workers 2 --format json
    """
    from . import sweep as lib
    from .options import DataError, _toml, build_controller_params
    from .recording import RecordingError

    if workers is not None and scheduler:
        raise click.UsageError("--workers and --scheduler exclude each other (the cluster has its own workers)")
    data = {}
    if grid_file:
        try:
            data = _toml(grid_file)
        except click.BadParameter as exc:
            exc.param_hint = "--grid"
            raise
    build_controller_params({}, controller_values)  # the command line's own values, checked first
    values = {**controller_values, "size": size, "mass_g": mass_g, "corner_radius_mm": corner_radius_mm,
              "protocol": protocol, "gravity": gravity, "max_iterations": max_iterations}
    try:
        runs = lib.expand(lib.make_grid(data, Path(grid_file).parent if grid_file else None, objects, seeds, values))
        out = _output_dir(output)
        done, todo = lib.plan(runs, out)
    except lib.GridError as exc:
        raise click.UsageError(str(exc)) from None
    n_workers = min(workers or os.cpu_count() or 1, len(todo))
    where = f"the Dask cluster at {scheduler}" if scheduler else f"{n_workers} worker process(es)"
    if not quiet:
        click.echo(f"sweep: {len(runs)} runs, {len(done)} already complete in {out}, {len(todo)} to run"
                   + (f" on {where}" if todo else ""), err=True)
    progress = None if quiet else _Progress(len(todo))
    try:
        outcomes = lib.execute(todo, out, workers=workers, scheduler=scheduler, on_outcome=progress)
        if progress:
            progress.close()
        failed = [o for o in outcomes if o.status != lib.OK]
        early = [o for o in outcomes if o.status == lib.OK and o.reason != "complete"]
        if early:
            click.echo(f"warning: {len(early)} run(s) stopped before the end of the protocol and are reported as "
                       f"they are (first: {early[0].name}: {early[0].reason})", err=True)
        ok = {o.name for o in outcomes if o.status == lib.OK} | {r.name for r in done}
        if not ok:
            raise DataError(f"all {len(runs)} runs failed (see {out}/*.failed.json)")
        rows = lib.report_rows([r for r in runs if r.name in ok], out, lambda w: click.echo(f"warning: {w}", err=True))
    except lib.SweepError as exc:
        raise DataError(str(exc)) from None
    except RecordingError as exc:
        raise DataError(f"no report: {exc}") from None
    except KeyboardInterrupt:
        click.echo(f"\ninterrupted: run the same command again to resume (finished runs are kept in {out})", err=True)
        sys.exit(130)
    click.echo(lib.format_report(rows, fmt))
    if failed:
        raise DataError(f"{len(failed)} of {len(runs)} runs failed (see {out}/*.failed.json); "
                        "run the same command again to retry them")
