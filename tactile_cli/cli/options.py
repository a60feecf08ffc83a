"""Click options made from the library's option sets, with their defaults in the help.

The run options (:data:`tactile_cli.run.options.RUN`) of ``simulate`` and ``sweep`` and the
reading options (:data:`tactile_cli.options.reading.READING`) of ``fit``, ``report``,
``replay`` and ``info``: each a ``--key-with-dashes`` of its ParamSpec key, typed as the
spec says, default None (= not given: the config file's value, else the default, which the
help shows in the paper's units).
"""

from __future__ import annotations

import click

from ..controller.params import CONTROLLER_SPECS
from ..options.core import CONFIG_KEY
from ..options.reading import CALIBRATION_KEYS, FILE_ONLY, PHASE_SPECS, READING, READING_SPECS
from ..run.options import RUN, RUN_SPECS, defaults
from .common import key_flag
from .group import option

#: what the reading options default to (the library's rules, in words)
READING_DEFAULTS = {
    "joint_topic": "the recording's one of that type",
    "tactile_topic": "the recording's one of that type",
    "pads": "the driver's 3,5; 1,5 in this tool's format-1 recordings",
    "force_per_count_mn": "the recording's, else the DSA 9205 datasheet's 0.708",
    "joint_stiffness": "the recording's, else the SDH2 twin's 400,80",
    "stamps": "header",
    "joint_prefix": "none: the driver's names (sdh_finger_12_joint, ...)",
    "phases": "none: one row of the whole recording",
    "phase_topic": "none",
    **{key: "the recording's, else the SDH2 twin's nominal" for key in CALIBRATION_KEYS if key != "joint_stiffness"},
}
_READING_METAVARS = {"joint_topic": "TOPIC", "tactile_topic": "TOPIC", "pads": "F1,F2", "force_per_count_mn": "MN",
                     "joint_stiffness": "PROXIMAL,DISTAL", "joint_prefix": "PREFIX", "phases": "RANGES",
                     "phase_topic": "TOPIC"}


def default_text_of(value) -> str | None:
    """A default as the help shows it (paper units; None: no default to show)."""
    if value is None:
        return None
    if isinstance(value, bool):
        return "on" if value else "off"
    if isinstance(value, float):
        return f"{value:.6g}"
    if isinstance(value, (tuple, list)):
        return ",".join(default_text_of(v) for v in value)
    return str(value)


def _click_type(spec):
    if spec.choices:
        return click.Choice(spec.choices)
    return {"float": float, "int": int, "str": str}.get(spec.kind, str)


def _help(spec, extra: str = "") -> str:
    shown = spec.unit and spec.kind != "str" and f"[{spec.unit}]" not in spec.help  # not twice
    unit = f" [{spec.unit}]" if shown else ""
    return ((spec.help + unit) if spec.help else spec.key) + extra


def _parsed_by(option_set, key):
    """A click callback typing the value by the option set's rule for ``key``."""

    def callback(ctx, param, value):
        if value is None:
            return None
        try:
            return option_set.normalise(key, value)
        except ValueError as exc:
            raise click.BadParameter(str(exc)) from None

    return callback


def spec_option(spec, default=None, *, default_text: str | None = None, extra_help: str = "", **settings):
    """The click option of one ParamSpec (default None = not given); the help shows
    ``default_text``, else ``default``; ``dest``: the argument's name (default the key)."""
    shown = default_text if default_text is not None else default_text_of(default)
    common = dict(default=None, help=_help(spec, extra_help), default_text=shown)
    dest = settings.pop("dest", spec.key)
    if spec.kind == "bool":
        name = spec.key.replace("_", "-")
        return option(f"--{name}/--no-{name}", dest, **common, **settings)
    return option(key_flag(spec.key), dest, type=settings.pop("type", _click_type(spec)), **common, **settings)


def spec_options(specs, defaults_: dict, option_set=None):
    """The click options of ParamSpecs, in their order, with their defaults shown; a pair
    (``PROXIMAL,DISTAL``) is typed by ``option_set``'s rule for its key."""

    def decorate(func):
        for spec in reversed(specs):
            settings = {}
            if spec.kind == "pair" and option_set is not None:
                settings = {"type": str, "callback": _parsed_by(option_set, spec.key), "metavar": "PROXIMAL,DISTAL"}
            func = spec_option(spec, defaults_.get(spec.key), **settings)(func)
        return func

    return decorate


_RUN_DEFAULTS = defaults()
_BY_KEY = {s.key: s for s in (*RUN_SPECS, *CONTROLLER_SPECS)}
#: the options of a run that ``simulate`` and ``sweep`` share (object and seed are their own)
SHARED_RUN_SPECS = tuple(s for s in RUN_SPECS if s.key not in ("object", "seed")) + CONTROLLER_SPECS
run_options = spec_options(SHARED_RUN_SPECS, _RUN_DEFAULTS, RUN)


def run_option(key: str, **settings):
    """The option of one run key (``object``, ``seed``) with its default shown."""
    settings.setdefault("default", _RUN_DEFAULTS.get(key))
    return spec_option(_BY_KEY[key], **settings)


def config_option(text: str):
    """``--config FILE.toml`` (the key ``config``: an error about the file name names it)."""
    return option("--config", CONFIG_KEY, default=None, metavar="FILE.toml", help=text, default_text="none")


def reading_options(stiffness: bool = False, phases: bool = False):
    """The reading options (``--joint-topic``, ``--tactile-topic``, ``--pads``,
    ``--force-per-count-mn``, ``--stamps``, ``--joint-prefix``; with ``stiffness`` the hand
    calibration, ``--joint-stiffness`` and the pads' ``--pad-...``; ``--phases`` and
    ``--phase-topic`` with ``phases``) and their ``--config`` (which may hold every key,
    ``joint_names`` too)."""
    left_out = set(FILE_ONLY) | (set() if stiffness else set(CALIBRATION_KEYS)) \
        | (set() if phases else {s.key for s in PHASE_SPECS})
    keys = [s.key for s in READING_SPECS if s.key not in left_out]

    def decorate(func):
        for spec in reversed([s for s in READING_SPECS if s.key in keys]):
            settings = {"metavar": _READING_METAVARS[spec.key]} if spec.key in _READING_METAVARS else {}
            if spec.kind == "pair" or spec.key == "phases":
                settings.update(type=str, callback=_parsed_by(READING, spec.key))
            func = spec_option(spec, READING_DEFAULTS[spec.key], **settings)(func)
        return config_option(f"reading settings of a hand ({', '.join(READING.keys())}); options given here "
                             "win")(func)

    return decorate


def reading_of(values: dict):
    """Pop the reading options and ``config`` from a command's arguments: the library's
    :class:`~tactile_cli.options.reading.Reading` (the command line over the file)."""
    from ..options.reading import reading

    given = {k: values.pop(k) for k in READING.keys() if k in values}
    return reading(values.pop(CONFIG_KEY, None), given)
