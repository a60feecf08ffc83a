"""The one codec of the ``tactile.*`` metadata records of a recording.

Every key is written by :func:`tactile_cli.run.metadata.run_metadata` (the run's parameters,
the calibration, the hand, the platform) and :func:`encode_status`, and read by
:func:`decode`, into typed values (:class:`RecordingInfo`). A key whose value cannot be read
or is out of range is a :class:`~tactile_cli.errors.RecordingError` naming the record and
the key; a record or key that is absent (a recording from a real hand has none) is an
explicit assumption, listed in :attr:`RecordingInfo.assumptions` for the command to print
once. Nothing falls back to a default without saying so.

Records (MCAP ``Metadata``, string to string; values are Python literals, SI unless the key
names a unit):

================  =====================================================================
``tactile.format``  ``format_version``
``tactile.run``     ``tool_version``, ``seed``, ``protocol``, ``max_iterations_per_segment``,
                    ``drop_distance_mm``, ``plant`` (the plant profile); ``controller.FIELD``
                    (SI), ``paper.KEY`` (the same in paper units, for people),
                    ``plant.FIELD`` (SI, every field of the profile's plant parameters),
                    ``sensor.KEY`` (paper units, every key of the profile's sensor table),
                    ``grasp.FIELD``, and the object: ``object``, ``object_kind``,
                    ``object_width_mm``, ``object_height_mm``, ``object_mass_g``,
                    ``object_corner_radius_mm``, ``object_vertices_mm`` (JSON),
                    ``object_source``
``tactile.sensor``  the pad calibration: ``force_per_count_n``, ``texel_pitch_mm``,
                    ``cells_x``, ``cells_y``, ``max_count``, and the simulated sensor model
``tactile.hand``    the hand geometry, one key per :class:`~tactile_cli.model.hand.HandGeometry` field
``tactile.status``  ``complete``, ``reason``, ``iterations``, ``sim_time_s``, ``segments``,
                    ``segments_reached``, ``friction_needed`` (per segment, comma-separated)
``tactile.platform`` what decides the run's floats to the bit (:mod:`~tactile_cli.recording.platform`)
================  =====================================================================
"""

from __future__ import annotations

import ast
import json
import math
from dataclasses import asdict, dataclass, fields, replace
from typing import Any

from ..errors import RecordingError
from ..model.hand import HandGeometry
from ..model.objects import ObjectSpec
from ..model.pad import CELLS_X, CELLS_Y, MAX_COUNT, PadLayout
from ..controller.params import ControllerParams
from ..model.records import RunStatus
from .schema import FORMAT_VERSION

META_RUN = "tactile.run"
META_SENSOR = "tactile.sensor"
META_HAND = "tactile.hand"
META_STATUS = "tactile.status"
META_FORMAT = "tactile.format"
META_PLATFORM = "tactile.platform"

#: SDH2 defaults used when a recording has no ``tactile.sensor`` values (2.9 N full scale per texel at 12 bits, the DSA 9205 datasheet figure quoted by the Schunk ROS package).
DEFAULT_FORCE_PER_COUNT_N = 2.9 / 4095
DEFAULT_TEXEL_PITCH_MM = 3.4


# ------------------------------------------------------------------------------ encoding


def encode_sensor(layout: PadLayout) -> dict[str, str]:
    """``tactile.sensor``: the pad calibration (a simulated run adds its sensor model's keys,
    :func:`tactile_cli.run.metadata.run_metadata`)."""
    return {
        "force_per_count_n": repr(layout.force_per_count_n),
        "texel_pitch_mm": repr(layout.pitch_m * 1e3),
        "cells_x": str(CELLS_X),
        "cells_y": str(CELLS_Y),
        "max_count": str(MAX_COUNT),
    }


def encode_hand(hand: HandGeometry) -> dict[str, str]:
    """``tactile.hand``: every geometry field."""
    return {k: repr(v) for k, v in asdict(hand).items()}


#: the keys of ``tactile.status``, all written by :func:`encode_status` ("" for a count not known)
STATUS_KEYS = ("complete", "reason", "iterations", "sim_time_s", "segments", "segments_reached", "friction_needed")
#: the keys a status of format 1 or 2 (or of another tool) always has; the others it may lack
_STATUS_KEYS_OLD = STATUS_KEYS[:3]


def status_data(status: RunStatus | None) -> dict | None:
    """A decoded status as typed JSON-ready data (``tactile info --format json``)."""
    if status is None:
        return None
    return {"complete": status.complete, "ending": status.ending.value, "reason": status.reason,
            "iterations": status.iterations, "sim_time_s": status.sim_time_s, "segments": status.segments,
            "segments_reached": status.segments_reached, "friction_needed": list(status.friction_needed)}


def encode_status(status: RunStatus) -> dict[str, str]:
    """``tactile.status``: every key of :data:`STATUS_KEYS`."""
    def count(v):
        return "" if v is None else str(v)

    return {"complete": "true" if status.complete else "false", "reason": status.reason,
            "iterations": str(status.iterations),
            "sim_time_s": "" if status.sim_time_s is None else repr(status.sim_time_s),
            "segments": count(status.segments), "segments_reached": count(status.segments_reached),
            "friction_needed": ",".join(f"{v:.4g}" for v in status.friction_needed)}


# ------------------------------------------------------------------------------ decoding


_NAMES = {"inf": math.inf, "nan": math.nan, "True": True, "False": False, "None": None}


def literal(text: str) -> Any:
    """A Python literal as written by ``repr`` (numbers, strings, tuples, lists, inf, nan)."""

    def value(node):
        if isinstance(node, ast.Constant):
            return node.value
        if isinstance(node, (ast.Tuple, ast.List)):
            items = [value(e) for e in node.elts]
            return tuple(items) if isinstance(node, ast.Tuple) else items
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
            v = value(node.operand)
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                raise ValueError("a sign before a non-number")
            return -v if isinstance(node.op, ast.USub) else v
        if isinstance(node, ast.Name) and node.id in _NAMES:
            return _NAMES[node.id]
        raise ValueError(f"{type(node).__name__} is not a literal")

    try:
        return value(ast.parse(text.strip(), mode="eval").body)
    except (SyntaxError, ValueError, RecursionError) as exc:
        raise ValueError(f"{text!r} is not a value ({exc})") from None


class Assumption(str):
    """One assumed calibration or parameter (the text), and what it is about (``about``:
    ``"run"``, ``"joint_stiffness"``, ``"hand"``, ``"sensor"``), so that a command given the
    value leaves it out."""

    about: str

    def __new__(cls, text: str, about: str) -> "Assumption":
        obj = super().__new__(cls, text)
        obj.about = about
        return obj


@dataclass(frozen=True)
class Calibration:
    """Calibration given by the user for a recording that has none (None = the recording's)."""

    force_per_count_n: float | None = None


@dataclass(frozen=True)
class RecordingInfo:
    """What a recording's metadata say, decoded; ``assumptions`` lists what was absent."""

    format_version: str | None
    controller: ControllerParams
    hand: HandGeometry
    layout: PadLayout
    object_name: str | None
    object_spec: ObjectSpec | None
    seed: int | None
    protocol: str | None
    status: RunStatus | None
    assumptions: tuple[str, ...]
    run: dict[str, str]
    max_count: int = MAX_COUNT

    @property
    def has_run(self) -> bool:
        return bool(self.run)

    @property
    def curvatures(self) -> str:
        """The curvatures the run's stage 2 used: ``"oracle"`` (the simulation's truth handed to
        the controller, an ablation) or ``"estimated"`` (the controller's own; also a recording
        that does not say)."""
        return self.run.get("curvatures", "estimated")


#: how a field that may be unset (default None) is typed, by its annotation's first type
_UNSET_KINDS = {"float": 0.0, "int": 0, "str": "", "tuple": (0.0, 0.0)}


def _bad(record: str, key: str, text: Any, why: str, path) -> RecordingError:
    where = f"{path}: " if path else ""
    return RecordingError(f"{where}{record}: {key} = {text!r}: {why}", path=path)


def _decode_fields(cls, base, record: str, prefix: str, values: dict[str, str], path, missing: list[str]):
    """``base`` with the fields of ``cls`` found as ``prefix + field`` in ``values``."""
    changes = {}
    for f in fields(cls):
        key = prefix + f.name
        if key not in values:
            missing.append(f.name)
            continue
        text = values[key]
        try:
            value = literal(text)
        except ValueError as exc:
            raise _bad(record, key, text, str(exc), path) from None
        if isinstance(value, list):
            value = tuple(value)
        default = getattr(base, f.name)
        if default is None:  # a field whose value may be left unset: its kind from its type
            default = _UNSET_KINDS.get(str(f.type).split(" | ")[0].strip("'\""), value)
        if isinstance(default, bool) or isinstance(value, bool):
            ok = isinstance(value, bool) == isinstance(default, bool)
        elif isinstance(default, (int, float)):
            ok = isinstance(value, (int, float))
        elif isinstance(default, tuple):
            ok = isinstance(value, tuple) and all(isinstance(v, (int, float)) for v in value)
        else:
            ok = isinstance(value, type(default))
        if not ok:
            raise _bad(record, key, text, f"expected a value like {default!r}", path)
        if isinstance(default, float) and isinstance(value, int):
            value = float(value)
        changes[f.name] = value
    try:
        return replace(base, **changes)
    except (ValueError, TypeError) as exc:
        raise RecordingError(f"{f'{path}: ' if path else ''}{record}: {exc}", path=path) from None


def _decode_layout(sensor: dict[str, str], path, assumptions: list[str], given: Calibration) -> PadLayout:
    out = {}
    for key, default, per_unit in (("force_per_count_n", DEFAULT_FORCE_PER_COUNT_N, 1.0),
                                   ("texel_pitch_mm", DEFAULT_TEXEL_PITCH_MM, 1000.0)):
        text = sensor.get(key)
        try:
            value = default if text is None else float(text)
        except ValueError:
            value = math.nan
        if not (math.isfinite(value) and value > 0):
            raise _bad(META_SENSOR, key, text, "must be a positive number", path)
        out[key] = value / per_unit
    if given.force_per_count_n is not None:
        out["force_per_count_n"] = given.force_per_count_n
    elif not sensor:
        assumptions.append(Assumption(
            f"no {META_SENSOR}: assumed the SDH2 DSA 9205 calibration ({DEFAULT_FORCE_PER_COUNT_N * 1e3:.3f} mN per "
            f"count = 2.9 N per texel at full scale, {DEFAULT_TEXEL_PITCH_MM} mm texels)", "sensor"))
    return PadLayout(pitch_m=out["texel_pitch_mm"], force_per_count_n=out["force_per_count_n"])


def _max_count(sensor: dict[str, str], path) -> int:
    text = sensor.get("max_count")
    if text is None:
        return MAX_COUNT
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value <= 0:
        raise _bad(META_SENSOR, "max_count", text, "must be a positive integer", path)
    return value


def _decode_object(run: dict[str, str], path) -> ObjectSpec | None:
    if "object_kind" not in run:
        return None
    try:
        mm = lambda key: float(run.get(key, "0") or 0) * 1e-3  # noqa: E731
        vertices = tuple((x * 1e-3, y * 1e-3) for x, y in json.loads(run.get("object_vertices_mm", "[]")))
        spec = ObjectSpec(run["object_kind"], mm("object_width_mm"), mm("object_height_mm"),
                          float(run.get("object_mass_g", "0") or 0) * 1e-3, mm("object_corner_radius_mm"),
                          vertices, run.get("object_source", ""))
        spec.outline()
    except (KeyError, ValueError, TypeError) as exc:
        raise _bad(META_RUN, "object_*", run.get("object_kind"), f"not an object description ({exc})", path) \
            from None
    return spec


def _decode_status(status: dict[str, str] | None, path, own_version: str | None) -> RunStatus | None:
    """The typed ``tactile.status``; in a recording of this tool's current format every key
    must be there (a missing one is an error); older formats (and other versions) may have only the
    first three."""
    if status is None:
        return None
    required = STATUS_KEYS if own_version == FORMAT_VERSION else _STATUS_KEYS_OLD
    missing = [k for k in required if k not in status]
    if missing:
        raise _bad(META_STATUS, missing[0], None, f"missing (the record has {', '.join(sorted(status)) or 'no keys'})",
                   path)
    if status["complete"] not in ("true", "false"):
        raise _bad(META_STATUS, "complete", status["complete"], "must be true or false", path)

    def count(key, kind=int):
        text = status.get(key, "")
        if text == "":
            return None
        try:
            value = kind(text)
        except ValueError:
            raise _bad(META_STATUS, key, text, f"not {'an integer' if kind is int else 'a number'}", path) from None
        if not (math.isfinite(value) and value >= 0):
            raise _bad(META_STATUS, key, text, "must be a finite number >= 0", path)
        return value

    iterations = count("iterations")
    if iterations is None:
        raise _bad(META_STATUS, "iterations", "", "not an integer", path)
    try:
        friction = tuple(float(v) for v in status.get("friction_needed", "").split(",") if v.strip())
    except ValueError:
        raise _bad(META_STATUS, "friction_needed", status["friction_needed"], "not numbers separated by commas",
                   path) from None
    return RunStatus.from_reason(status["complete"] == "true", status["reason"], iterations,
                                 sim_time_s=count("sim_time_s", float), segments=count("segments"),
                                 segments_reached=count("segments_reached"), friction_needed=friction)


def _nominal_hand(controller: ControllerParams, run: dict[str, str], layout: PadLayout, path,
                 assumptions: list[str]) -> ControllerParams:
    """``controller`` with its unset hand calibration and curvature estimate taken from the
    recorded plant's nominal hand (its ``plant.`` and ``sensor.`` values where recorded), or,
    without ``tactile.run``, from the default (SDH2) twin's: each named in an assumption."""
    from ..plant.profiles import DEFAULT_PROFILE, PROFILES
    from ..specs import apply_specs

    name = run.get("plant") or DEFAULT_PROFILE
    profile = PROFILES.get(name, PROFILES[DEFAULT_PROFILE])
    plant, sensor = profile.defaults()
    if run:
        try:
            plant = _decode_fields(profile.plant_class, plant, META_RUN, "plant.", run, path, [])
            sensor = apply_specs(sensor, profile.sensor_specs, {spec.key: literal(run[f"sensor.{spec.key}"])
                                                                for spec in profile.sensor_specs
                                                                if f"sensor.{spec.key}" in run})
        except (RecordingError, ValueError, TypeError):
            plant, sensor = profile.defaults()  # values the run's own checks refused: the profile's
    cal, method = profile.hand_calibration(plant, sensor, layout)
    unset = controller.unresolved()
    resolved = controller.resolved(cal, method)
    where = f"no {META_RUN}" if not run else f"{META_RUN} has no {', '.join(unset)}"
    k1, k2 = resolved.joint_stiffness_nm_per_rad
    if "joint_stiffness_nm_per_rad" in unset:
        assumptions.append(Assumption(f"{'no joint calibration' if not run else where}: the compliance compensation "
                                      f"assumes the {profile.name} twin's joint stiffness {k1:g}, {k2:g} N m/rad",
                                      "joint_stiffness"))
    pads = [f for f in unset if f.startswith("pad_")]
    if pads or "fit_method" in unset:
        r = resolved.calibration.response
        text = (f"the {profile.name} twin's nominal pads (lags {r.t1_s * 1e3:.3g} and {r.t2_s * 1e3:.3g} ms, creep "
                f"{r.creep_rate_per_s * 100:.3g} %/s, static map)" if pads else "")
        method_text = f"the {resolved.fit_method} curvature estimate" if "fit_method" in unset else ""
        assumptions.append(Assumption(f"{'no hand calibration' if not run else where}: assumed "
                                      f"{' and '.join(t for t in (text, method_text) if t)}", "pad_calibration"))
    return resolved


def decode(metadata: dict[str, dict[str, str]], path=None, calibration: Calibration | None = None) -> RecordingInfo:
    """Decode every ``tactile.*`` record of ``metadata`` (see the module docstring).

    ``calibration`` overrides the recording's (its values are not assumptions then). Raises
    RecordingError (naming the record and the key) for a value that cannot be read.
    """
    calibration = calibration or Calibration()
    assumptions: list[str] = []
    run = dict(metadata.get(META_RUN, {}))
    missing: list[str] = []
    controller = _decode_fields(ControllerParams, ControllerParams(), META_RUN, "controller.", run, path, missing)
    layout = _decode_layout(metadata.get(META_SENSOR, {}), path, assumptions, calibration)
    unset = controller.unresolved()
    missing = [m for m in missing if m not in unset]
    if not run:
        assumptions.append(Assumption(f"no {META_RUN}: the controller parameters are the defaults (F_d = "
                                      f"{controller.force_target_n:g} N, m = {controller.window})", "run"))
    elif missing:
        assumptions.append(Assumption(f"{META_RUN} has no controller.{', controller.'.join(missing)}: defaults used",
                                      "run"))
    if unset:
        controller = _nominal_hand(controller, run, layout, path, assumptions)
    hand_meta = metadata.get(META_HAND)
    hand_missing: list[str] = []
    hand = _decode_fields(HandGeometry, HandGeometry(), META_HAND, "", hand_meta or {}, path, hand_missing)
    if hand_meta is None:
        assumptions.append(Assumption(f"no {META_HAND}: assumed the SDH2 geometry (links {hand.l1_m * 1e3:g} and "
                                      f"{hand.l2_m * 1e3:g} mm, bases {hand.base_distance_m * 1e3:g} mm apart)", "hand"))
    seed = None
    if "seed" in run:
        try:
            seed = int(run["seed"])
        except ValueError:
            raise _bad(META_RUN, "seed", run["seed"], "not an integer", path) from None
    version = metadata.get(META_FORMAT, {}).get("format_version")
    return RecordingInfo(version, controller, hand, layout, run.get("object") or None, _decode_object(run, path),
                         seed, run.get("protocol"), _decode_status(metadata.get(META_STATUS), path, version),
                         tuple(assumptions), run, _max_count(metadata.get(META_SENSOR, {}), path))
