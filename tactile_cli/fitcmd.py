"""The ``tactile fit`` and ``tactile report`` commands (options -> :mod:`tactile_cli.report` -> echo).

Registered on the group in :mod:`tactile_cli.cli`; ``cli`` is imported inside the commands
so that this module can be imported from there at any point.
"""

from __future__ import annotations

import os
import sys
import tempfile
from pathlib import Path

import click

from .params import FIT_METHODS


def _warn(text: str) -> None:
    click.echo(f"warning: {text}", err=True)


def _write_atomic(out: Path, text: str) -> None:
    """Write ``text`` to a temporary file next to ``out``, then rename it over ``out``."""
    fd, tmp = tempfile.mkstemp(dir=out.parent if str(out.parent) else ".", prefix=f".{out.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
        os.replace(tmp, out)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _checked_output(path: str | None, force: bool, option: str) -> Path | None:
    from .options import output_path

    if path is None:
        return None
    try:
        return output_path(path, path, force)
    except click.BadParameter as exc:
        exc.param_hint = option
        raise


@click.command()
@click.argument("recording", metavar="RUN.mcap", type=click.Path(dir_okay=True, path_type=Path))
@click.option("--window", type=click.IntRange(min=3), default=None, metavar="M",
              help="m: mapped points per circle fit (default: the recording's, paper: 30)")
@click.option("--method", type=click.Choice(FIT_METHODS), default=None,
              help="curvature estimate: rolling (normal's rate of turn per rolled arc, the default), tangent "
                   "(circle tangent to the pad), geometric (the paper's free regression, Hyper + orthogonal), "
                   "hyper (algebraic only); default: the recording's")
@click.option("--format", "fmt", type=click.Choice(["table", "csv", "json"]), default="table", show_default=True)
@click.option("--output", "-o", default=None, metavar="FILE", help="write to this file instead of stdout")
@click.option("--force", is_flag=True, help="overwrite an existing --output / --rerun file")
@click.option("--rerun", "rrd", default=None, metavar="OUT.rrd",
              help="also save the run and the offline fits as a rerun .rrd file")
@click.option("--joint-stiffness", "stiffness", default=None, metavar="PROXIMAL,DISTAL",
              help="hand calibration for the compliance compensation [N m/rad], e.g. 40,8 (the simulated "
                   "hand) or inf,inf (none); default: the recording's, else 40,8")
def fit(recording, window, method, fmt, output, force, rrd, stiffness):
    """Re-run contact points, object-frame mapping and circle fits offline, from joints and texels only.

    Needs only /joint_states and /tactile_data, so it reads real-hand recordings too. With
    /truth every fit method is scored; on a recording made by `simulate` the offline circles
    are checked against the ones the controller used online.

    \b
    Example:
      tactile fit ellipse.mcap --method geometric --window 20 --format json -o fit.json
    """
    from .options import DataError
    from .recording import RecordingError
    from .report import fit_file, format_fit

    out = _checked_output(output, force, "--output")
    rrd_out = _checked_output(rrd, force, "--rerun")
    joint_stiffness = None
    if stiffness is not None:
        try:
            joint_stiffness = tuple(float(v) for v in stiffness.split(","))
            if len(joint_stiffness) != 2 or not all(v > 0 for v in joint_stiffness):
                raise ValueError
        except ValueError:
            raise click.BadParameter(f"{stiffness!r}: expected two numbers > 0 (or inf), e.g. 40,8",
                                     param_hint="--joint-stiffness") from None
    try:
        result = fit_file(recording, method=method, window=window, joint_stiffness_nm_per_rad=joint_stiffness)
    except RecordingError as exc:
        raise DataError(str(exc)) from None
    for w in result.warnings:
        _warn(f"{recording}: {w}")
    text = format_fit(result, fmt)
    if out is None:
        click.echo(text)
    else:
        _write_atomic(out, text + "\n")
        click.echo(f"wrote {out}", err=True)
    if rrd_out is not None:
        try:
            from .replay import save_rrd
        except ImportError as exc:
            raise DataError(f"--rerun: cannot load the rerun export (tactile_cli.replay / rerun-sdk): {exc}") from None
        click.echo(f"wrote {save_rrd(result.recording, rrd_out, fit_result=result.result)}", err=True)


def _plots_dir(ctx, param, value):
    if value is None:
        return None
    p = Path(value)
    if p.exists() and not p.is_dir():
        raise click.BadParameter(f"{p} exists and is not a folder", ctx, param)
    if not p.exists():
        parent = p.parent if str(p.parent) else Path(".")
        if not parent.is_dir():
            raise click.BadParameter(f"folder {parent} does not exist", ctx, param)
        p.mkdir()
    return p


@click.command()
@click.argument("paths", nargs=-1, type=click.Path(path_type=Path))
@click.option("--format", "fmt", type=click.Choice(["markdown", "csv", "json"]), default="markdown",
              show_default=True)
@click.option("--plots", "plots", default=None, metavar="DIR", callback=_plots_dir,
              help="write the paper's Fig. 6 of each recording as DIR/NAME.png (DIR is created)")
def report(paths, fmt, plots):
    """Table I of one or many recordings: force mean and variance, iterations, time per iteration.

    PATHS are recordings or folders (their *.mcap, not recursive; default recordings/).
    Runs of one object (e.g. several seeds) are averaged, with a 95 % confidence interval.
    Recordings without /manipulation/step (a real hand) are reported from their tactile
    frames with mode null.

    \b
    Example:
      tactile report recordings/ --plots figures
    """
    from .options import DataError
    from .recording import RecordingError
    from .report import format_rows, table_rows

    tty = sys.stderr.isatty()

    def progress(n, total, f):
        if tty and total > 1:
            click.echo(f"\rreading {n + 1}/{total} {f.name}\x1b[K", err=True, nl=n + 1 == total)

    try:
        rows = table_rows(paths or ("recordings",), on_warning=_warn, plots_dir=plots, on_progress=progress)
    except RecordingError as exc:
        raise DataError(str(exc)) from None
    click.echo(format_rows(rows, fmt))
