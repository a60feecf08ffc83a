"""``tactile experiment claim``: does using local curvatures lower the force variance (Table I)?"""

from __future__ import annotations

import click

from ..plant.profiles import DEFAULT_PROFILE, NAMES as PLANT_PROFILES
from .common import (DataError, StopSignals, UsageFailure, checked_folder, exit_interrupted, handle_errors,
                     one_executor, stdout_write)
from .group import Group, option
from .sweep import _SweepProgress


@click.group(cls=Group)
def experiment() -> None:
    """Experiments built on sweeps (one recording per run in a folder, resumable).

    \b
    Example:
      tactile experiment claim --objects circle,ellipse --seeds 10
    """


def _executor(out, workers, scheduler, quiet, failed: list):
    """The runner of the experiment's grids: what is not done yet, on the pool or the cluster;
    failed runs are appended to ``failed``."""
    from ..sweep import execute, grid  # the simulator only here

    def run(runs):
        _, todo = execute.plan(runs, out)
        progress = None if quiet or not todo else _SweepProgress(len(todo))
        outcomes = execute.execute(todo, out, workers=workers, scheduler=scheduler, on_outcome=progress)
        progress and progress.close()
        failed.extend(o for o in outcomes if o.status != grid.OK)
        return outcomes

    return run


@experiment.command(short_help="Does using local curvatures lower the force variance (Table I)?")
@click.option("--objects", default="circle,ellipse,rounded-rectangle", show_default=True,
              help="comma-separated: circle, ellipse, rounded-rectangle or JSON files of outline points [mm]")
@click.option("--seeds", type=click.IntRange(min=1), default=10, show_default=True, help="seeds 0 .. N-1 per object")
@click.option("--plant", type=click.Choice(PLANT_PROFILES), default=DEFAULT_PROFILE, show_default=True,
              help="plant profile")
@option("--output", "-o", default=None, default_text="claim-PLANT", help="folder of the recordings (resumable)")
@option("--workers", type=click.IntRange(min=1), default=None, default_text="the number of CPUs",
              help="local worker processes")
@option("--scheduler", default=None, default_text="none: local processes",
              help="address of a Dask scheduler to run on instead")
@click.option("--oracle/--no-oracle", default=False, show_default=True,
              help="also the runs with the true curvatures handed to the controller: rows oracle / without")
@click.option("--format", "style", type=click.Choice(["markdown", "json"]), default="markdown", show_default=True)
@click.option("--quiet", "-q", is_flag=True, help="no progress on stderr")
@handle_errors
def claim(objects, seeds, plant, output, workers, scheduler, oracle, style, quiet):
    """Paired runs per object and seed (same grasp and warm-up, then the same path with or
    without local curvatures), a matched-turning-speed variant and Table I's protocol in
    both orders; prints the variance ratio with a bootstrap 95 % interval and a verdict.
    With --oracle, the paired runs with curvatures once more with the plant's true
    curvatures in place of the estimates (an ablation), ratio and verdict beside.

    \b
    Example:
      tactile experiment claim --objects circle,ellipse --seeds 10 --output claim
    """
    from ..experiment.claim import Design, first_runs, run_claim
    from ..experiment.report import format_claim
    from ..experiment.summary import read_summary, write_summary
    from ..model.objects import make_object

    one_executor(workers, scheduler)
    names = tuple(o.strip() for o in objects.split(",") if o.strip())
    if not names:
        raise UsageFailure("--objects: no object named: give circle, ellipse, rounded-rectangle or JSON files, "
                           "comma-separated")
    for name in names:  # every object, before the folder exists (the error names the object)
        make_object(name)
    design = Design(names, seeds, plant, oracle=oracle)
    runs = first_runs(design)
    out = checked_folder(output or f"claim-{plant}", "--output")
    rows = read_summary(out, design, runs)  # a finished experiment: its summary, not every recording
    if rows is not None:
        if not quiet:
            click.echo(f"claim: finished in {out}, read from its summary", err=True)
        stdout_write(format_claim(rows, style))
        return
    failed: list = []
    with StopSignals(raise_interrupt=True) as signals:
        try:
            rows = run_claim(design, out, _executor(out, workers, scheduler, quiet, failed))
        except KeyboardInterrupt:
            exit_interrupted(signals.exit_code, f"\ninterrupted: run the same command again to resume ({out})")
    if not failed:
        write_summary(out, design, runs, rows)
    stdout_write(format_claim(rows, style))
    if failed:  # reported without them; the same command retries them
        raise DataError(f"{len(failed)} run(s) failed (first: {failed[0].name}: {failed[0].reason}; see "
                        f"{out}/*.failed.json); run the same command again to retry them")
