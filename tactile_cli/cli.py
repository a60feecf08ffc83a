"""The ``tactile`` command line: thin click commands over the library.

Units at this boundary are the paper's (mm, degrees, N); everything below is SI.
Exit status: 0 success, 1 bad data, 2 usage error, 130 interrupted.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import click

from . import __version__


class DataError(click.ClickException):
    """Bad data (exit status 1)."""

    exit_code = 1


def _toml(path: str) -> dict:
    try:
        import tomllib
    except ModuleNotFoundError:  # Python < 3.11
        import tomli as tomllib
    p = Path(path)
    if not p.is_file():
        raise click.BadParameter(f"{path}: no such file", param_hint="--config")
    try:
        data = tomllib.loads(p.read_text())
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        raise click.BadParameter(f"{path}: not a valid TOML file ({exc})", param_hint="--config") from None
    return data.get("simulate", data)


def output_path(path: str | None, default: str, force: bool) -> Path:
    """Check an output path: folder exists and is writable, no silent overwrite."""
    import os

    out = Path(path or default)
    if out.is_dir():
        raise click.BadParameter(f"{out} is a folder, expected a file name", param_hint="--output")
    parent = out.parent if str(out.parent) else Path(".")
    if not parent.is_dir():
        raise click.BadParameter(f"folder {parent} does not exist", param_hint="--output")
    if not os.access(parent, os.W_OK):
        raise click.BadParameter(f"folder {parent} is not writable", param_hint="--output")
    if out.exists() and not force:
        raise click.BadParameter(f"{out} exists (use --force to overwrite)", param_hint="--output")
    return out


#: controller options in the paper's units: (option, key of ControllerParams.from_paper_units, type, help)
CONTROLLER_OPTIONS = (
    ("--force-n", "force_n", float, "F_d, desired grasp force [N] (paper: 4)"),
    ("--mu", "mu", float, "friction coefficient assumed by the friction-cone test (paper: 0.4)"),
    ("--lambda-mm-per-n", "lambda_mm_per_n", float, "lambda of Eq. (14) [mm/N] (paper: 0.25)"),
    ("--dgamma-deg", "dgamma_deg", float, "Delta-gamma of Eq. (8) [deg] (paper: 0.25)"),
    ("--window", "window", int, "m: iterations before local curvatures, and fit window (paper: 30)"),
    ("--tolerance-deg", "tolerance_deg", float, "orientation reached when |eps_o| <= this [deg] (default 0.05)"),
    ("--patience", "patience", int, "stop after this many iterations without improvement (default 20)"),
    ("--estimator", "estimator", click.Choice(["rolling", "paper"]), "orientation estimator (E1; default rolling)"),
    ("--fit-method", "fit_method", click.Choice(["rolling", "tangent", "geometric", "hyper"]),
     "local-curvature estimate used in stage 2 (default rolling)"),
    ("--line-direction", "line_direction", click.Choice(["incremental", "absolute"]),
     "target contact-line direction (E11; default incremental)"),
)


def controller_options(func):
    for opt, key, typ, text in reversed(CONTROLLER_OPTIONS):
        func = click.option(opt, key, type=typ, default=None, help=text)(func)
    return func


def build_controller_params(config: dict, values: dict):
    from .params import ControllerParams, ParameterError

    merged = {k: config[k] for _, k, _, _ in CONTROLLER_OPTIONS if k in config}
    merged.update({k: v for k, v in values.items() if v is not None})
    try:
        return ControllerParams.from_paper_units(**merged)
    except ParameterError as exc:
        text = str(exc)
        field = text.split(" ", 1)[0]
        keys = [k for k, (name, _) in ControllerParams.PAPER_UNITS.items() if name == field]
        options = [opt for opt, key, _, _ in CONTROLLER_OPTIONS if keys and key == keys[0]]
        raise click.UsageError(f"{options[0]}: {text}" if options else text) from None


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
@click.option("--size", default=None, help="WIDTHxHEIGHT [mm], width across the fingers (e.g. 30x42)")
@click.option("--mass-g", type=float, default=None, help="object mass [g] (default 30)")
@click.option("--corner-radius-mm", type=float, default=None, help="corner radius of the rounded rectangle [mm]")
@click.option("--protocol", default=None,
              help="segments in degrees, suffix c = with local curvatures (default Section IV: +5c,-5c,+5,0)")
@controller_options
@click.option("--gravity/--no-gravity", default=None, help="gravity in the grasp plane (default on)")
@click.option("--max-iterations", type=click.IntRange(1, 100000), default=None,
              help="iteration limit per protocol segment (default 400)")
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
        summary = run_simulation(run_config, out, progress)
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

    cli.add_command(fit)
    cli.add_command(report)
    cli.add_command(replay)


_register()


def main() -> None:
    cli(prog_name="tactile")
