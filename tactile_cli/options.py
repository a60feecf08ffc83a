"""Pieces shared by the ``tactile`` commands: errors, output paths, config files, options.

Units at this boundary are the paper's (mm, degrees, N); the conversion to SI happens in
:meth:`tactile_cli.params.ControllerParams.from_paper_units`.
"""

from __future__ import annotations

from pathlib import Path

import click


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


def run_options(func):
    """The object and protocol options that ``simulate`` and ``sweep`` share (paper units)."""
    options = [
        click.option("--size", default=None, help="WIDTHxHEIGHT [mm], width across the fingers (e.g. 30x42)"),
        click.option("--mass-g", type=float, default=None, help="object mass [g] (default 30)"),
        click.option("--corner-radius-mm", type=float, default=None,
                     help="corner radius of the rounded rectangle [mm]"),
        click.option("--protocol", default=None,
                     help="segments in degrees, suffix c = with local curvatures (default Section IV: +5c,-5c,+5,0)"),
        controller_options,
        click.option("--gravity/--no-gravity", default=None, help="gravity in the grasp plane (default on)"),
        click.option("--max-iterations", type=click.IntRange(1, 100000), default=None,
                     help="iteration limit per protocol segment (default 400)"),
    ]
    for option in reversed(options):
        func = option(func)
    return func
