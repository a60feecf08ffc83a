"""What one run is: the object, the protocol, and every parameter of controller, plant and grasp.

:class:`RunConfig` is the frozen description of a ``simulate`` run (SI units); it is what the
runner executes, what a sweep pickles to its workers and what the recording's ``tactile.run``
metadata encodes (:mod:`tactile_cli.recording.metadata`). Building one from the command line,
a TOML file or a grid cell, in the paper's units, is :func:`tactile_cli.run.options.run_config`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from ..errors import ParameterError
from ..model.hand import HandGeometry
from ..model.objects import ObjectSpec
from ..model.pad import PadLayout
from ..controller.params import ControllerParams
from ..plant.profiles import DEFAULT_PROFILE, PROFILES, profile_for

#: what the fingers can turn an object: protocol targets beyond this are refused
MAX_PROTOCOL_DEG = 30.0
#: the curvatures stage 2 uses: the controller's estimates, or (an ablation) the plant's
#: true curvature at each contact of the same iteration, handed to the controller
CURVATURES = ("estimated", "oracle")


@dataclass(frozen=True)
class Segment:
    """One call of Algorithm 1: turn to ``gamma_rad`` with or without local curvatures."""

    gamma_rad: float
    use_curvatures: bool


#: Section IV: +5 and -5 deg with local curvatures, then +5 and 0 deg without them.
PAPER_PROTOCOL = (
    Segment(math.radians(5.0), True),
    Segment(math.radians(-5.0), True),
    Segment(math.radians(5.0), False),
    Segment(0.0, False),
)


def parse_protocol(text: str) -> tuple[Segment, ...]:
    """``"+5c,-5c,+5,0"``: angles in degrees, suffix ``c`` = with local curvatures.

    Raises ParameterError (field ``protocol``) for an empty text, an empty item, a value
    that is not an angle, or an angle beyond :data:`MAX_PROTOCOL_DEG`.
    """
    if not isinstance(text, str):
        raise ParameterError(f"protocol must be a text such as \"+5c,-5c,+5,0\", got {text!r}", field="protocol")
    if not text.strip():
        raise ParameterError("protocol is empty: give segments such as \"+5c,-5c,+5,0\"", field="protocol")
    segments = []
    for n, item in enumerate(text.replace(" ", "").split(",")):
        if not item:
            raise ParameterError(f"protocol item {n + 1} of {text!r} is empty", field="protocol")
        use = item.lower().endswith("c")
        number = item[:-1] if use else item
        try:
            angle = float(number)
        except ValueError:
            raise ParameterError(f"protocol item {item!r}: expected an angle in degrees, "
                                             "optionally with suffix c", field="protocol") from None
        if not (math.isfinite(angle) and abs(angle) <= MAX_PROTOCOL_DEG):
            raise ParameterError(f"protocol angle {angle:g} deg is beyond what the fingers can turn "
                                             f"(abs(angle) <= {MAX_PROTOCOL_DEG:g} deg)", field="protocol")
        segments.append(Segment(math.radians(angle), use))
    return tuple(segments)


def format_protocol(protocol) -> str:
    """The text of a protocol (inverse of :func:`parse_protocol`)."""
    return ",".join(f"{math.degrees(s.gamma_rad):+g}{'c' if s.use_curvatures else ''}" for s in protocol)


@dataclass(frozen=True)
class GraspParams:
    """The blind grasp: where the object is brought, how the fingers close and squeeze."""

    contact_s_m: float = 0.020  # pad coordinate where the pads are meant to meet the object
    open_rad: float = math.radians(10.0)  # how far the proximal joints start opened
    close_speed_rad_s: float = math.radians(20.0)
    contact_force_n: float = 0.3
    jitter_xy_m: tuple[float, float] = (0.001, 0.002)
    jitter_angle_rad: float = math.radians(3.0)
    squeeze_force_n: float | None = None  # grasp force before iteration 0 (None: F_d)
    squeeze_tolerance_n: float = 0.15
    max_squeeze_steps: int = 80
    settle_s: float = 0.2
    #: proximal correction per newton of force error and squeeze step; 0.6 x 0.004 rad/N
    #: (about the finger compliance along the grasp line over its lever)
    squeeze_gain_rad_per_n: float = 0.6 * 0.004
    max_close_s: float = 2.0
    #: squeeze both fingers by their mean force error, done after ``settled_steps`` steps
    #: within the tolerance (False: each finger by its own error, done at the first)
    balanced: bool = False
    settled_steps: int = 1
    #: share of the motor torque limits while closing (1: full; less: a current-limited grip)
    close_torque_share: float = 1.0


@dataclass(frozen=True)
class RunConfig:
    """Everything that shapes one run; seeded, so one config gives one result.

    ``profile`` names the plant profile (:mod:`tactile_cli.plant.profiles`: ``sdh2``, the
    default, or ``ideal``); ``plant`` and ``sensor`` are that profile's parameter objects
    (None: its defaults). Without ``profile``, the profile is the one of the ``plant`` /
    ``sensor`` given, else the default. ``grasp`` None: the profile's blind grasp
    (:meth:`~tactile_cli.plant.profile.Profile.grasp` of the defaults). The controller's
    hand calibration and curvature estimate left unset (None) are the simulated hand's
    nominal ones (:func:`tactile_cli.estimation.calibration.nominal`): a set value wins.
    ``curvatures``: ``"estimated"`` (Algorithm 1) or ``"oracle"``, the ablation in which the
    runner hands the controller the plant's true curvature at each contact (:data:`CURVATURES`).
    """

    spec: ObjectSpec
    controller: ControllerParams = ControllerParams()
    plant: Any = None
    sensor: Any = None
    layout: PadLayout = PadLayout()
    hand: HandGeometry = HandGeometry()
    grasp: GraspParams | None = None
    protocol: tuple[Segment, ...] = PAPER_PROTOCOL
    seed: int = 0
    max_iterations_per_segment: int = 400
    drop_distance_m: float = 0.015
    profile: str | None = None
    curvatures: str = "estimated"

    def __post_init__(self) -> None:
        self._resolve_profile()
        if self.curvatures not in CURVATURES:
            raise ParameterError("curvatures", f"curvatures must be {' or '.join(CURVATURES)}, got {self.curvatures!r}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or not 0 <= self.seed < 2 ** 63:
            raise ParameterError(f"seed must be an integer 0 ... 2**63 - 1, got {self.seed!r}", field="seed")
        limit = self.max_iterations_per_segment
        if isinstance(limit, bool) or not isinstance(limit, int) or limit < 1:
            raise ParameterError(f"max_iterations must be an integer >= 1, got {limit!r}", field="max_iterations")
        if not self.protocol:
            raise ParameterError("protocol is empty", field="protocol")

    def _resolve_profile(self) -> None:
        """Fill ``profile``, ``plant``, ``sensor`` and ``grasp`` (frozen: through object.__setattr__)."""
        if self.profile is not None:
            profile = PROFILES.get(self.profile)
            if profile is None:
                raise ParameterError(f"plant profile must be one of {', '.join(PROFILES)}, "
                                              f"got {self.profile!r}", field="plant")
        elif self.plant is None and self.sensor is None:
            profile = PROFILES[DEFAULT_PROFILE]
        else:
            profile = profile_for(self.plant, self.sensor)
            if profile is None:
                raise ParameterError(f"plant {type(self.plant).__name__} and sensor "
                                              f"{type(self.sensor).__name__} belong to different plant profiles",
                                     field="plant")
        default_plant, default_sensor = profile.defaults()
        plant = default_plant if self.plant is None else self.plant
        sensor = default_sensor if self.sensor is None else self.sensor
        if not profile.owns(plant, sensor):
            raise ParameterError(f"the {profile.name} plant profile needs {profile.plant_class.__name__} "
                                 f"and {profile.sensor_class.__name__} parameters", field="plant")
        profile.check(plant, sensor)
        calibration, method = profile.hand_calibration(plant, sensor, self.layout)
        # the controller's hand calibration: what was set, else the simulated hand's nominal figures
        object.__setattr__(self, "controller", self.controller.resolved(calibration, method))
        if self.grasp is None:
            object.__setattr__(self, "grasp", profile.grasp(GraspParams()))
        object.__setattr__(self, "profile", profile.name)
        object.__setattr__(self, "plant", plant)
        object.__setattr__(self, "sensor", sensor)
