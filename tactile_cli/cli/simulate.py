"""``tactile simulate``: run Algorithm 1 on the simulated SDH2 and write a recording."""

from __future__ import annotations

import math

import click

from .common import (DataError, Progress, StopSignals, checked_output, exit_interrupted, handle_errors, stdout_write,
                     warn)
from .group import Command, option
from .options import config_option, run_option, run_options


class _RunProgress(Progress):
    def __init__(self, segments: int):
        super().__init__()
        self.segments = segments
        self.block = -1

    def __call__(self, segment, record) -> None:
        k = record.iteration
        if self.tty:
            self.show(f"segment {segment + 1}/{self.segments}  iteration {k:4d}  F = {record.force_n:5.2f} N  "
                      f"gamma = {math.degrees(record.gamma_rad):+6.2f} deg -> "
                      f"{math.degrees(record.gamma_target_rad):+.1f}")
        elif k // 50 != self.block:
            self.block = k // 50
            self.show(f"segment {segment + 1}/{self.segments}, iteration {k}", force=True)


@click.command(cls=Command)
@run_option("object")
@run_options
@config_option("TOML file with any of these options (paper units); options given here win")
@run_option("seed")
@option("--output", "-o", default=None, default_text="OBJECT.mcap", help="recording to write")
@click.option("--force", is_flag=True, help="overwrite an existing output file")
@click.option("--quiet", "-q", is_flag=True, help="no progress on stderr")
@handle_errors
def simulate(config, output, force, quiet, **values):
    """Run Algorithm 1 on the simulated SDH2 and write an MCAP recording.

    Blind grasp, then the protocol of Section IV (+5 and -5 deg with local curvatures,
    +5 and 0 deg without), recording joints, texels, the controller's steps and the
    simulation's ground truth.

    \b
    Example:
      tactile simulate --object ellipse --size 30x42 --seed 1 -o ellipse.mcap
    """
    from ..run.options import configured_run
    from ..run.runner import simulate as run_simulation  # the simulator only for simulate (fit must not load it)
    from ..views.summary import format_summary, not_reached, slip_warnings

    config = configured_run(config, values)
    out = checked_output(output if output is not None else f"{config.spec.name}.mcap", force, "--output")
    progress = None if quiet else _RunProgress(len(config.protocol))
    with StopSignals() as signals:
        try:
            summary = run_simulation(config, out, progress, signals.is_set, force=force)
        except KeyboardInterrupt as exc:
            progress and progress.close()
            kept = getattr(exc, "recording", None)
            if kept is None:  # interrupted again while the file was being finished
                exit_interrupted(signals.exit_code, f"interrupted ({signals.name}) while finishing the recording: "
                                                    f"what was written is in a temporary file beside {out}")
            also = "" if kept == out else f"; {out} is left as it was"
            exit_interrupted(signals.exit_code, f"interrupted ({signals.name}): the recording so far is in {kept} "
                                                f"(marked incomplete){also}")
    progress and progress.close()
    stdout_write(format_summary(summary, out, _span(out)))
    if config.curvatures == "oracle":
        warn("curvatures = oracle: stage 2 used the plant's true curvature at each contact, not the controller's "
             "estimate (an ablation; recorded in the metadata)")
    if not summary.segments:
        raise DataError(f"{summary.reason}; nothing to manipulate (recording {out})")
    for text in slip_warnings(summary, config.plant.friction, config.controller.mu):
        warn(text)
    text = not_reached(summary, len(config.protocol))
    if text is not None:
        warn(text)


def _span(path):
    """The log times of a recording's first and last messages (None when it cannot say)."""
    from ..recording.containers import open_source

    try:
        with open_source(path) as src:
            return src.time_range()
    except Exception:  # noqa: BLE001 - the summary goes without the split
        return None
