"""The ``tactile`` command line: thin click commands over the library.

Units at this boundary are the paper's (mm, degrees, N); everything below is SI.
Exit status: 0 success, 1 bad data, 2 usage error, 130 interrupted.
"""

from __future__ import annotations

import math
import sys

import click

from . import __version__


from .options import (  # noqa: F401  (re-exported for the command modules)
    CONTROLLER_OPTIONS,
    DataError,
    _toml,
    build_controller_params,
    controller_options,
    output_path,
    run_options,
)


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="tactile")
def cli() -> None:
    """In-hand manipulation with tactile sensing on a Schunk SDH2 (Montaño & Suárez, Algorithm 1).

    \b
    Example:
      tactile simulate --object ellipse
    """


@cli.command()
@click.option("--object", "object_name", default=None,
              help="circle, ellipse (default), rounded-rectangle, or a JSON file of outline points [mm]")
@run_options
@click.option("--config", "config_file", default=None, help="TOML file with any of these options (paper units)")
@click.option("--seed", type=int, default=None, help="random seed (object pose, sensor noise); default 0")
@click.option("--output", "-o", default=None, help="recording to write (default OBJECT.mcap)")
@click.option("--force", is_flag=True, help="overwrite an existing output file")
@click.option("--quiet", "-q", is_flag=True, help="no progress on stderr")
def simulate(object_name, size, mass_g, corner_radius_mm, protocol, gravity, max_iterations, config_file, seed,
             output, force, quiet, **controller_values):
    """Run Algorithm 1 on the simulated SDH2 and write an MCAP recording.

    Blind grasp, then the protocol of Section IV (+5 and -5 deg with local curvatures,
    +5 and 0 deg without), recording joints, texels, the controller's steps and the
    simulation's ground truth.

    \b
    Example:
      tactile simulate --object ellipse --size 30x42 --seed 1 -o ellipse.mcap
    """
    from .objects import ObjectFileError
    from .runner import build_config, simulate as run_simulation

    config = _toml(config_file) if config_file else {}
    params = build_controller_params(config, controller_values)
    pick = lambda value, key, default=None: value if value is not None else config.get(key, default)  # noqa: E731
    try:
        run_config = build_config(
            object_name=pick(object_name, "object", "ellipse"), size=pick(size, "size"),
            mass_g=pick(mass_g, "mass_g"), corner_radius_mm=pick(corner_radius_mm, "corner_radius_mm"),
            protocol=pick(protocol, "protocol"), controller=params, gravity=pick(gravity, "gravity", True),
            max_iterations=pick(max_iterations, "max_iterations"), seed=pick(seed, "seed", 0),
        )
    except ObjectFileError as exc:
        raise DataError(str(exc)) from None
    except ValueError as exc:
        raise click.UsageError(str(exc)) from None
    out = output_path(output, f"{run_config.spec.name}.mcap", force)
    progress = None if quiet else _Progress(len(run_config.protocol))
    try:
        with _CtrlC() as ctrl_c:
            summary = run_simulation(run_config, out, progress, ctrl_c.is_set)
    except KeyboardInterrupt:
        if progress:
            progress.done()
        click.echo(f"interrupted: the recording so far is in {out} (marked incomplete)", err=True)
        sys.exit(130)
    if progress:
        progress.done()
    click.echo(format_summary(summary, out))
    if not summary.segments:
        raise DataError(f"{summary.reason}; nothing to manipulate (recording {out})")


class _CtrlC:
    """The first Ctrl-C asks the run to stop after the current iteration; a second one stops now."""

    def __enter__(self):
        import signal
        import threading

        self._event = threading.Event()
        self._signal = signal
        self._previous = signal.getsignal(signal.SIGINT)

        def handler(signum, frame):
            self._event.set()
            signal.signal(signal.SIGINT, self._previous)

        try:
            signal.signal(signal.SIGINT, handler)
        except ValueError:  # not the main thread: keep the default behaviour
            self._previous = None
        return self

    def is_set(self) -> bool:
        return self._event.is_set()

    def __exit__(self, *exc):
        if self._previous is not None:
            self._signal.signal(self._signal.SIGINT, self._previous)
        return False


class _Progress:
    """One status line on stderr: segment, iteration, force, orientation."""

    def __init__(self, segments: int):
        self.segments = segments
        self.tty = sys.stderr.isatty()
        self.last = -1

    def __call__(self, segment, record) -> None:
        k = record.iteration
        if self.tty:
            click.echo(f"\rsegment {segment + 1}/{self.segments}  iteration {k:4d}  F = {record.force_n:5.2f} N  "
                       f"gamma = {math.degrees(record.gamma_rad):+6.2f} deg -> "
                       f"{math.degrees(record.gamma_target_rad):+.1f}", err=True, nl=False)
        elif k // 50 != self.last:
            self.last = k // 50
            click.echo(f"segment {segment + 1}/{self.segments}, iteration {k}", err=True)

    def done(self) -> None:
        if self.tty:
            click.echo("", err=True)


def format_summary(summary, path) -> str:
    lines = [f"{summary.object} (seed {summary.seed}): {summary.iterations} iterations, "
             f"{summary.sim_time_s:.1f} s simulated, {summary.reason} -> {path}",
             "segment  target  curvatures  iterations  mean F [N]  var F [N^2]  gamma est  gamma true  termination"]
    for s in summary.segments:
        lines.append(
            f"{s.segment + 1:7d}  {math.degrees(s.gamma_target_rad):+5.1f}°  {'yes' if s.use_curvatures else 'no':>10}"
            f"  {s.iterations:10d}  {s.mean_force_n:10.3f}  {s.force_variance_n2:11.5f}"
            f"  {math.degrees(s.gamma_estimated_rad):+8.2f}°  {math.degrees(s.gamma_true_rad):+9.2f}°  {s.termination}"
        )
    return "\n".join(lines)


def _register() -> None:
    from .fitcmd import fit, report
    from .replaycmd import replay
    from .sweepcmd import sweep

    cli.add_command(fit)
    cli.add_command(report)
    cli.add_command(replay)
    cli.add_command(sweep)


_register()


def main() -> None:
    cli(prog_name="tactile")
