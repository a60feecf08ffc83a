"""Run options in the paper's units: the option set of ``simulate``, ``sweep`` and grids.

Every option of a run has a :class:`~tactile_cli.specs.ParamSpec`: the run's own
(:data:`RUN_SPECS`: object, size, protocol, seed, ``plant`` = the plant profile, ...), the
controller's (:data:`~tactile_cli.controller.params.CONTROLLER_SPECS`) and, in tables, the plant's and
the sensor's (``[plant]`` and ``[sensor]`` in a TOML file, ``plant.KEY`` / ``sensor.KEY`` in
a grid): every profile's keys are known (:mod:`tactile_cli.plant.profiles`), and
:func:`run_config` refuses a key of another profile than the run's. In a ``[plant]`` table
the profile is ``profile = "..."`` (TOML cannot have both ``plant = "..."`` and ``[plant]``).
F_d, the desired grasp force, is the key ``force_n`` (``ControllerParams.force_target_n``).

They form :data:`RUN`, an :class:`~tactile_cli.options.core.OptionSet` (the one option
system: :mod:`tactile_cli.options`):

* :func:`normalise` checks one value's type and returns it typed (no silent coercion:
  ``gravity = "no"``, ``seed = 1.5`` or ``force_n = true`` are errors);
* :func:`load_toml` reads a TOML file into a flat, normalised ``{key: value}``; an unknown
  key or table, or a value of the wrong type, is a :class:`~tactile_cli.errors.ConfigError`
  naming the file and the key (and the closest known keys);
* :func:`merge` lays command-line values (None = not given) over a file's;
* :func:`run_config` builds the :class:`~tactile_cli.run.config.RunConfig` of a flat dict,
  raising :class:`~tactile_cli.errors.ParameterError` whose ``field`` is the key;
* :func:`configured_run` does all of it for a command: a config file, the command line
  over it, the plant profile of the one against the tables of the other, and an
  out-of-range value of the file as a ConfigError naming the file;
* :func:`defaults` gives the default of each option, in the paper's units (for help).
"""

from __future__ import annotations

import dataclasses
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from .config import CURVATURES, PAPER_PROTOCOL, RunConfig, format_protocol, parse_protocol
from ..errors import ObjectError, ParameterError
from .grasp import grasp_pose
from ..model.objects import DEFAULT_CORNER_RADIUS_M, DEFAULTS as OBJECT_DEFAULTS, make_object
from ..controller.params import CONTROLLER_SPECS, ControllerParams
from ..estimation.calibration import CALIBRATION_SPECS
from ..options.core import Layers, OptionSet, merge  # noqa: F401 (merge: of this module too)
from ..options.reading import parse_stiffness
from ..specs import ParamSpec, apply_specs
from ..plant.profiles import DEFAULT_PROFILE, NAMES as PLANT_PROFILES, PROFILES, spec_union

#: the run's own options (paper units)
RUN_SPECS = (
    ParamSpec("object", "object", "str", None, "", "circle, ellipse, rounded-rectangle, or a JSON file "
              "of outline points [mm]"),
    ParamSpec("size", "size", "str", None, "mm", "WIDTHxHEIGHT [mm], width across the fingers (e.g. 30x42)"),
    ParamSpec("mass_g", "mass_g", "float", 1.0, "g", "object mass [g]"),
    ParamSpec("corner_radius_mm", "corner_radius_mm", "float", 1.0, "mm",
              "corner radius of the rounded rectangle [mm]"),
    ParamSpec("protocol", "protocol", "str", None, "deg",
              "segments in degrees, suffix c = with local curvatures (the default is Section IV's)"),
    ParamSpec("gravity", "gravity", "bool", None, "", "gravity in the grasp plane"),
    ParamSpec("max_iterations", "max_iterations", "int", 1, "iterations",
              "iteration limit per protocol segment"),
    ParamSpec("seed", "seed", "int", 1, "", "random seed (object pose, sensor noise)"),
    ParamSpec("plant", "plant", "str", None, "", f"plant profile: {' or '.join(PLANT_PROFILES)}",
              choices=PLANT_PROFILES),
    ParamSpec("curvatures", "curvatures", "str", None, "", "local curvatures of stage 2: the controller's "
              "estimates, or oracle: the plant's true curvature at each contact (an ablation; simulated runs only)",
              choices=CURVATURES),
)
#: tables of a TOML file / prefixes of a grid key, and their parameters (every profile's)
TABLES = {"plant": spec_union("plant"), "sensor": spec_union("sensor")}
#: in a ``[plant]`` table (or as ``plant.profile`` in a grid), the plant profile: ``plant = "..."``
PROFILE_IN_TABLE = "profile"
#: the options of the command line that a config file cannot hold
COMMAND_LINE_ONLY = ("output", "force", "quiet", "config")
#: the run options: a config file's, a grid's, the command line's
RUN = OptionSet((*RUN_SPECS, *CONTROLLER_SPECS), tables=TABLES, table_aliases={f"plant.{PROFILE_IN_TABLE}": "plant"},
                command_line_only=COMMAND_LINE_ONLY, section="simulate",
                parsers={"joint_stiffness": parse_stiffness})
SPECS: dict[str, ParamSpec] = RUN.specs


def known_keys() -> list[str]:
    return RUN.keys()


def normalise(key: str, value: Any) -> Any:
    """``value`` as the kind of option ``key``; ValueError (a sentence without the key) if not."""
    return RUN.normalise(key, value)


def load_toml(path: str | Path) -> dict[str, Any]:
    """A TOML file of run options as a flat ``{key: value}`` (tables as ``plant.KEY``).

    A top-level ``[simulate]`` table, if present, is the file's options. Raises ConfigError
    (file and key) for a missing or unreadable file, a syntax error, an unknown key or table,
    or a value of the wrong type.
    """
    return RUN.load(path)


def flatten(data: dict[str, Any], source: str) -> dict[str, Any]:
    """Check and flatten a TOML table of run options (see :func:`load_toml`)."""
    return RUN.flatten(data, source)


def defaults() -> dict[str, Any]:
    """The default of each run option of the command line, in the paper's units (a text
    where it depends on another option)."""
    sizes = ", ".join(f"{name} {w * 1e3:g}" + ("" if name == "circle" else f"x{h * 1e3:g}")
                      for name, ((w, h), _) in OBJECT_DEFAULTS.items() if name != "polygon")
    masses = {m for _, m in OBJECT_DEFAULTS.values()}
    limit = next(f.default for f in dataclasses.fields(RunConfig) if f.name == "max_iterations_per_segment")
    out = {"object": "ellipse", "size": sizes, "mass_g": (next(iter(masses)) * 1e3 if len(masses) == 1 else None),
           "corner_radius_mm": f"{DEFAULT_CORNER_RADIUS_M * 1e3:g}, at most 0.4 x the smaller side",
           "protocol": format_protocol(PAPER_PROTOCOL), "gravity": True, "max_iterations": limit, "seed": 0,
           "plant": DEFAULT_PROFILE, "curvatures": CURVATURES[0]}
    out.update(ControllerParams().to_paper_units())
    out["fit_method"] = "the one that measures best on the plant: pad on sdh2, rolling on ideal"
    for spec in CALIBRATION_SPECS:  # the hand calibration: the simulated hand's nominal figures
        out[spec.key] = "the plant's nominal"
    return out


def configured_run(config: str | Path | None, given: dict[str, Any]) -> RunConfig:
    """The RunConfig of a config file's options (``config``; None for none) with the
    command line's (``given``; None = not given) over them.

    A plant profile chosen on the command line against ``[plant]`` / ``[sensor]`` values of
    another profile in the file is a ParameterError (``plant``); a bad value that came from
    the file is a ConfigError naming the file and the key; one of the command line a
    ParameterError whose ``field`` is its key.
    """
    layers: Layers = RUN.layers(config, given)
    chosen, in_file = layers.given.get("plant"), layers.file.get("plant")
    if chosen is not None and in_file is not None and chosen != in_file and any(
            k.startswith(("plant.", "sensor.")) for k in layers.file):
        raise ParameterError(f"{chosen} conflicts with {layers.path}, whose [plant] / [sensor] values are for the "
                             f"{in_file} profile (drop one of the two)", field="plant")
    try:
        return run_config(layers.values)
    except ParameterError as exc:
        raise layers.blame(exc) from None


def run_config(values: dict[str, Any]) -> RunConfig:
    """The RunConfig of flat, normalised option values (paper units; missing = default).

    Raises ParameterError (``field`` = the option's key) or ObjectError for an invalid
    value; ObjectFileError for an object file without a usable outline.
    """
    unknown = [k for k in values if k not in SPECS]
    if unknown:
        raise ParameterError(f"unknown parameter {unknown[0]!r}{RUN.hint(unknown[0])}",
                             field=unknown[0])
    v = dict(values)
    if v.get("object") == "":
        raise ObjectError("the object name is empty: choose circle, ellipse, rounded-rectangle or a JSON file of "
                          "points", field="object")
    spec = make_object(v.pop("object", None) or "ellipse", v.pop("size", None), v.pop("mass_g", None),
                       v.pop("corner_radius_mm", None))
    protocol = v.pop("protocol", None)
    gravity = v.pop("gravity", None)
    max_iterations = v.pop("max_iterations", None)
    seed = v.pop("seed", None)
    profile = PROFILES[v.pop("plant", None) or DEFAULT_PROFILE]
    curvatures = v.pop("curvatures", None) or CURVATURES[0]
    tables = {t: {k.partition(".")[2]: x for k, x in v.items() if k.startswith(f"{t}.")} for t in TABLES}
    controller = apply_specs(ControllerParams(), CONTROLLER_SPECS,
                             {k: x for k, x in v.items() if "." not in k})
    plant_base, sensor_base = profile.defaults()
    plant = apply_specs(plant_base, _profile_specs(profile, "plant", tables["plant"]), tables["plant"])
    if gravity is False:
        plant = replace(plant, gravity_m_s2=(0.0, 0.0))
    sensor = apply_specs(sensor_base, _profile_specs(profile, "sensor", tables["sensor"]), tables["sensor"])
    config = RunConfig(spec, controller=controller, plant=plant, sensor=sensor, seed=0 if seed is None else seed,
                       profile=profile.name, curvatures=curvatures)
    if protocol is not None:
        config = replace(config, protocol=parse_protocol(protocol))
    if max_iterations is not None:
        config = replace(config, max_iterations_per_segment=max_iterations)
    check_stage_2_reachable(config)
    check_graspable(config)
    return config


def _profile_specs(profile, table: str, values: dict[str, Any]):
    """The profile's specs of ``table``; ParameterError for a key another profile has."""
    specs = profile.plant_specs if table == "plant" else profile.sensor_specs
    known = {s.key for s in specs}
    for key in values:
        if key not in known:
            others = [p.name for p in PROFILES.values()
                      if key in {s.key for s in (p.plant_specs if table == "plant" else p.sensor_specs)}]
            raise ParameterError(f"{key} is a parameter of the {' and '.join(others)} plant, not of the "
                                 f"{profile.name} plant (choose it with plant)", field=f"{table}.{key}")
    return specs


def check_stage_2_reachable(config: RunConfig) -> None:
    """ParameterError (``window``) when a segment asks for local curvatures the run can never reach.

    Stage 2 starts after m iterations counted over the whole run (E7), and a segment has at
    most ``max_iterations`` of them: a window as long as every iteration before the last
    segment with curvatures could run makes ``c`` meaningless.
    """
    limit = config.max_iterations_per_segment
    last = max((i for i, seg in enumerate(config.protocol) if seg.use_curvatures), default=None)
    if last is not None and config.controller.window >= (last + 1) * limit:
        raise ParameterError(f"window (m) = {config.controller.window} is not below the {(last + 1) * limit} "
                             f"iterations the protocol can run up to its last segment with curvatures: stage 2 "
                             f"could never start (lower the window or raise max_iterations)", field="window")


def check_graspable(config: RunConfig) -> None:
    """ObjectError when the hand cannot hold the object (fails before anything runs)."""
    grasp_pose(config, np.random.default_rng(0))
