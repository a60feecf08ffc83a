"""The reading options of ``fit``, ``report``, ``replay`` and ``info``: how to read a
recording from a real hand (topics, pads, calibration, stamps).

On the command line or in a reading configuration file (TOML: ``joint_topic``,
``tactile_topic``, ``pads = [3, 5]``, ``force_per_count_mn``, ``joint_stiffness = [40, 8]``
(N m/rad; ``fit`` only), the pads' calibration ``pad_lag_slow_s`` ... ``pad_threshold_counts``
(:data:`~tactile_cli.estimation.calibration.CALIBRATION_SPECS`; ``fit`` only) and ``stamps``);
the command line's win (:func:`reading`).

How a hand names its joints (:data:`NAMING_SPECS`): ``joint_prefix`` (``"left_"`` reads
``left_sdh_finger_12_joint`` as ``sdh_finger_12_joint``) or, in the file only, a full
mapping ``joint_names`` (``{sdh_finger_12_joint = "l_f12", ...}``: this tool's name ->
the recording's). The phases of a real run (:data:`PHASE_SPECS`, ``fit`` and ``report``):
``phases = "0-31.5:with,31.5-:without"`` (or a list of ranges) or ``phase_topic``, a
marker topic (:mod:`tactile_cli.recording.phases`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from ..errors import ParameterError
from ..estimation.calibration import CALIBRATION_SPECS
from ..specs import ParamSpec
from .core import Layers, OptionSet

STAMPS = ("header", "log")

READING_SPECS = (
    ParamSpec("joint_topic", "joint_topic", "str", None, "", "the sensor_msgs/JointState topic (when the recording "
              "has several)"),
    ParamSpec("tactile_topic", "tactile_topic", "str", None, "", "the schunk_sdh/TactileSensor topic (when the "
              "recording has several)"),
    ParamSpec("pads", "pads", "pair", None, "", "matrix ids of the distal pads of f1 and f2"),
    ParamSpec("force_per_count_mn", "force_per_count_n", "float", 1e-3, "mN",
              "tactile calibration per count, for a recording without one"),
    ParamSpec("joint_stiffness", "joint_stiffness_nm_per_rad", "pair", 1.0, "N m/rad",
              "hand calibration for the compliance compensation [N m/rad], e.g. 40,8 (the simulated hand) or inf,inf "
              "(none)"),
    ParamSpec("stamps", "stamps", "str", None, "", "pair joint states and tactile frames by their header stamps or "
              "by the times they were logged (for stamps from two clocks)", choices=STAMPS),
    *(spec for spec in CALIBRATION_SPECS if spec.key != "joint_stiffness"),
)
#: the reading options that are hand calibration (``fit`` only)
CALIBRATION_KEYS = ("joint_stiffness", *(spec.key for spec in CALIBRATION_SPECS if spec.key != "joint_stiffness"))


#: how a hand names its joints (``joint_names``: in a file only)
NAMING_SPECS = (
    ParamSpec("joint_prefix", "joint_prefix", "str", None, "", "a prefix of every joint name of the hand (e.g. left_ "
              "for left_sdh_finger_12_joint)"),
    ParamSpec("joint_names", "joint_names", "str", None, "", "this tool's joint names -> the recording's (a table "
              "of the reading configuration file)"),
)
#: the phases of a real run (``fit`` and ``report``)
PHASE_SPECS = (
    ParamSpec("phases", "phases", "str", None, "", "which spans used local curvatures: START-END:with|without, "
              "comma-separated, in seconds from the recording's first message (END left out: to the last message)"),
    ParamSpec("phase_topic", "phase_topic", "str", None, "", "a marker topic of the mode (std_msgs/Bool: true = with "
              "local curvatures; std_msgs/String: with / without)"),
)
#: the keys of a reading configuration file that the command line has no option for
FILE_ONLY = ("joint_names",)
READING_SPECS = READING_SPECS + NAMING_SPECS + PHASE_SPECS


def parse_pads(text) -> tuple[int, int]:
    """``"3,5"`` (or ``[3, 5]``) -> (3, 5): two different matrix ids; ValueError if not."""
    items = text.split(",") if isinstance(text, str) else list(text) if isinstance(text, (list, tuple)) else [text]
    try:
        pads = tuple(int(str(v).strip()) for v in items)
    except ValueError:
        pads = ()
    if len(pads) != 2 or pads[0] == pads[1] or not all(0 <= p < 256 for p in pads) \
            or any(isinstance(v, (bool, float)) for v in items):
        raise ValueError(f"{text!r}: expected two different matrix ids F1,F2 (the distal pads of f1 and f2), e.g. 3,5")
    return pads


def parse_stiffness(text) -> tuple[float, float]:
    """``"40,8"`` / ``[40, 8]`` / ``"inf,inf"`` -> (proximal, distal) N m/rad; ValueError if not."""
    items = text.split(",") if isinstance(text, str) else list(text) if isinstance(text, (list, tuple)) else [text]
    try:
        pair = tuple(float(v) for v in items)
    except (TypeError, ValueError):
        pair = ()
    if len(pair) != 2 or not all(v > 0 for v in pair) or any(isinstance(v, bool) for v in items):
        raise ValueError(f"{text!r}: expected two numbers > 0 (or inf), e.g. 40,8")
    return pair


def parse_per_count(value) -> float:
    """A calibration in mN per count: a number > 0; ValueError if not."""
    if isinstance(value, bool) or not isinstance(value, (int, float, str)):
        raise ValueError(f"expected a number, got {value!r}")
    try:
        v = float(value)
    except ValueError:
        raise ValueError(f"expected a number, got {value!r}") from None
    if not (math.isfinite(v) and v > 0):
        raise ValueError(f"expected a number > 0, got {value!r}")
    return v


def parse_topic(value) -> str:
    if not isinstance(value, str) or not value:
        raise ValueError(f"expected a topic name, got {value!r}")
    return value


def parse_stamps(value) -> str:
    """``"header"`` or ``"log"``; ValueError if not."""
    if value not in STAMPS:
        raise ValueError(f"expected 'header' or 'log', got {value!r}")
    return value


def parse_prefix(value) -> str:
    """A joint-name prefix: a text without spaces; ValueError if not."""
    if not isinstance(value, str) or not value or any(c.isspace() for c in value):
        raise ValueError(f"expected a prefix of the joint names (a text without spaces), got {value!r}")
    return value


def parse_joint_names(value) -> tuple[tuple[str, str], ...]:
    """``{sdh_finger_12_joint = "l12", ...}`` -> ((this tool's name, the recording's), ...),
    for any of the hand's joints; ValueError if not."""
    from ..recording.samples import HAND_JOINTS

    if not isinstance(value, dict) or not value:
        raise ValueError("expected a table of joint names: this tool's name = the recording's, e.g. "
                         "sdh_finger_12_joint = \"left_f12\"")
    unknown = [k for k in value if k not in HAND_JOINTS]
    if unknown:
        raise ValueError(f"{', '.join(map(str, unknown))}: not a joint of the hand (its joints: "
                         f"{', '.join(sorted(HAND_JOINTS))})")
    if not all(isinstance(v, str) and v for v in value.values()):
        raise ValueError("expected each joint's name in the recording as a text")
    if len(set(value.values())) != len(value):
        raise ValueError("two joints are given the same name in the recording")
    return tuple(sorted(value.items()))


def parse_phase_ranges(value):
    """Phase ranges (:func:`tactile_cli.recording.phases.parse_phases`); ValueError if not."""
    from ..recording.phases import parse_phases

    return parse_phases(value)


READING = OptionSet(READING_SPECS, parsers={
    "joint_topic": parse_topic, "tactile_topic": parse_topic, "pads": parse_pads,
    "force_per_count_mn": parse_per_count, "joint_stiffness": parse_stiffness, "stamps": parse_stamps,
    "joint_prefix": parse_prefix, "joint_names": parse_joint_names, "phases": parse_phase_ranges,
    "phase_topic": parse_topic,
})


@dataclass(frozen=True)
class Reading:
    """The reading settings (paper units, as given) and where each came from."""

    layers: Layers

    @property
    def settings(self) -> dict[str, Any]:
        return self.layers.values

    @property
    def selection(self):
        """The :class:`~tactile_cli.recording.Selection` of these settings."""
        from ..recording import Calibration, Selection  # the reader only when something is read

        s = self.settings
        per_count = s.get("force_per_count_mn")
        return Selection(s.get("joint_topic"), s.get("tactile_topic"), s.get("pads"),
                         Calibration(force_per_count_n=None if per_count is None else per_count * 1e-3),
                         s.get("stamps"), joint_names=self.joint_names)

    @property
    def joint_names(self) -> tuple[tuple[str, str], ...]:
        """(this tool's joint name, the recording's) of the names that differ (``joint_names``
        over ``joint_prefix``); () for the driver's names."""
        from ..recording.samples import HAND_JOINTS

        s = self.settings
        prefix = s.get("joint_prefix") or ""
        names = {j: prefix + j for j in HAND_JOINTS} if prefix else {}
        names.update(dict(s.get("joint_names") or ()))
        return tuple(sorted((k, v) for k, v in names.items() if k != v))

    @property
    def phases(self):
        """The phases given (:class:`~tactile_cli.recording.phases.PhaseRanges` or
        :class:`~tactile_cli.recording.phases.PhaseTopic`), None for none. Raises
        ParameterError (``field`` ``phases``) when both ranges and a marker topic are given."""
        from ..recording.phases import PhaseTopic

        s = self.settings
        ranges, topic = s.get("phases"), s.get("phase_topic")
        if ranges is not None and topic is not None:
            raise self.layers.blame(ParameterError("phase ranges and a phase marker topic exclude each other: give "
                                                   "one", field="phases"))
        return ranges if ranges is not None else PhaseTopic(topic) if topic is not None else None

    @property
    def pad_calibration(self) -> dict:
        """The pads' hand calibration given, as SI values of :class:`~tactile_cli.controller.params.ControllerParams`
        fields (the joints' stiffness apart: ``settings["joint_stiffness"]``)."""
        by_key = {spec.key: spec for spec in CALIBRATION_SPECS}
        return {by_key[k].field: by_key[k].to_si(v) for k, v in self.settings.items()
                if k in by_key and k != "joint_stiffness" and v is not None}


def reading(config, given: dict[str, Any]) -> Reading:
    """The reading settings of a configuration file (``config``, None for none) with the
    command line's (``given``; None = not given) over them.

    Raises ConfigError for the file (its name and the key), ParameterError (``field``: the
    key) for a value of the command line.
    """
    typed = {}
    for key, value in given.items():
        try:
            typed[key] = None if value is None else READING.normalise(key, value)
        except ValueError as exc:
            raise ParameterError(str(exc), field=key) from None
    return Reading(READING.layers(config, typed))
