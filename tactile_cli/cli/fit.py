"""``tactile fit``: the offline object-frame mapping and curvature fits of a recording."""

from __future__ import annotations

from pathlib import Path

import click

from ..estimation.fits import FIT_METHODS
from .common import DataError, UsageFailure, checked_outputs, handle_errors, output, render, warn
from .group import Command, option
from .options import reading_of, reading_options

_SUFFIX_FORMAT = {".json": "json", ".csv": "csv", ".txt": "table"}


def output_format(style: str | None, output: str | None, default: str, choices) -> str:
    """``--format``, else inferred from the output's suffix, else ``default``; a clash is an error."""
    inferred = _SUFFIX_FORMAT.get(Path(output).suffix.lower()) if output else None
    if inferred is not None and inferred not in choices:
        inferred = None
    if style is not None and inferred is not None and style != inferred:
        raise UsageFailure(f"--format {style} does not match the output file {output} (a {inferred} name)")
    return style or inferred or default


@click.command(cls=Command)
@click.argument("recording", metavar="RECORDING", type=click.Path(path_type=Path))
@option("--window", type=click.IntRange(min=3), default=None, metavar="M", default_text="the recording's",
              help="m: mapped points per circle fit (paper: 30)")
@option("--method", type=click.Choice(FIT_METHODS), default=None, default_text="the recording's",
              help="curvature estimate: pad (the normal's rate of turn per rolled arc with the pads' response "
                   "undone; offline: from past and future frames; the sdh2 controller's default), rolling (the same "
                   "from the raw barycenter; the ideal plant's default), tangent "
                   "(circle tangent to the pad), geometric (the paper's free regression, Hyper + orthogonal), "
                   "hyper (algebraic only)")
@option("--format", "style", type=click.Choice(["table", "csv", "json"]), default=None,
              default_text="from the --output suffix, else table", help="output format")
@option("--output", "-o", "output_path", default=None, metavar="FILE", default_text="stdout",
              help="write to this file instead of stdout")
@click.option("--force", is_flag=True, help="overwrite an existing --output / --rerun file")
@option("--rerun", "rrd", default=None, metavar="OUT.rrd", default_text="none",
              help="also save the run and the offline fits as a rerun .rrd file")
@reading_options(stiffness=True, phases=True)
@handle_errors
def fit(recording, window, method, style, output_path, force, rrd, **values):
    """Re-run contact points, object-frame mapping and circle fits offline, from joints and texels only.

    RECORDING is an MCAP file, a ROS 1 bag or a rosbag2 folder. Needs only the joint states and
    the tactile frames, so it reads real-hand recordings too (streamed: memory does not grow
    with the recording). With /truth every fit method is scored; on a recording made by
    `simulate` the offline circles are checked against the ones the controller used online.

    \b
    With the run's phases (--phases or --phase-topic) each iteration says its mode and the
    output ends with Table I's figures per mode.

    \b
    Examples:
      tactile fit ellipse.mcap --method geometric --window 20 --format json -o fit.json
      tactile fit run.bag --pads 3,5 --joint-stiffness inf,inf
      tactile fit left.bag --joint-prefix left_ --phases 0-31.5:with,31.5-:without
    """
    from ..offline.fit import fit_file
    from ..views.fit import FitOutput

    reading = reading_of(values)
    selection, stiffness = reading.selection, reading.settings.get("joint_stiffness")
    timeline = _timeline(recording, reading.phases)
    style = output_format(style, output_path, "table", ("table", "csv", "json"))
    outs = checked_outputs({"--output": output_path, "--rerun": rrd}, force, inputs=(recording,))
    out, rrd_out = outs["--output"], outs["--rerun"]
    with output(out, force, inputs=(recording,)) as write:
        view = FitOutput(style, write, timeline)
        report = fit_file(recording, method, window, stiffness, selection, view.iteration, reading.pad_calibration)
        for w in report.warnings:
            warn(f"{recording}: {render(w)}")
        view.finish(report)
    if rrd_out is not None:
        _save_rrd(recording, rrd_out, (method, window, stiffness, reading.pad_calibration), selection, force)


def _timeline(recording, phases):
    """The run's phases in the recording (None without phases)."""
    if phases is None:
        return None
    from ..recording.phases import timeline_of

    return timeline_of(recording, phases)


def _save_rrd(recording, rrd_out, fit: tuple, selection, force: bool) -> None:
    """The run and the offline fit as a .rrd, streamed from the file (the fit computed again on the way)."""
    try:
        from ..views.replay_viewer import OfflineFit, save_replay  # rerun only when asked for
    except ImportError as exc:
        raise DataError(f"--rerun: cannot load the rerun export (rerun-sdk): {exc}") from None
    click.echo(f"wrote {save_replay(recording, rrd_out, selection, fit=OfflineFit(*fit), force=force).target}",
               err=True)
