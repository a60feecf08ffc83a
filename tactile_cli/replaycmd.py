"""``tactile replay``: show a recording in the rerun viewer, or save it as an ``.rrd`` file.

Thin: options -> :mod:`tactile_cli.replay` (imported here lazily, since it imports rerun).
"""

from __future__ import annotations

import click



@click.command()
@click.argument("recording_path", metavar="RUN.mcap")
@click.option("--save", "save_path", default=None, metavar="OUT.rrd",
              help="write a rerun .rrd file (with the default layout) instead of opening the viewer")
@click.option("--force", is_flag=True, help="overwrite an existing --save file")
def replay(recording_path, save_path, force):
    """Replay a recording in rerun: hand, object, contacts, fitted circles, pads, plots.

    Everything comes from the recording (no simulator): the fingers by FK of the recorded
    joints, the object at its true pose (simulation only), the contact points and their
    history, the targets P* and P_k+1, the fitted circles in the hand frame and in the
    object frame, the two pads as 13 x 6 texel-force images, and F_k, gamma_k and the
    fitted radii against F_d, gamma_d and the truth, on the timelines `iteration` and
    `sim_time`. Without --save the viewer is spawned (it needs a display).

    \b
    Examples:
      tactile replay ellipse.mcap
      tactile replay ellipse.mcap --save ellipse.rrd && rerun ellipse.rrd
    """
    from .options import DataError, output_path
    from .recording import RecordingError, read_recording

    out = None
    if save_path is not None:
        try:
            out = output_path(save_path, save_path, force)
        except click.BadParameter as exc:
            exc.param_hint = "--save"  # output_path names --output
            raise
    try:
        recording = read_recording(recording_path)
    except RecordingError as exc:
        raise DataError(str(exc)) from None
    for warning in recording.warnings:
        click.echo(f"warning: {recording.path}: {warning}", err=True)
    from . import replay as replay_lib

    if out is not None:
        replay_lib.save_rrd(recording, out)
        click.echo(f"{recording.path} -> {out} (open it with: rerun {out})")
        return
    try:
        replay_lib.spawn(recording)
    except replay_lib.ReplayError as exc:
        raise DataError(str(exc)) from None
