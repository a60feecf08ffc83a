"""Parameters of the ``sdh2`` plant profile: the SDH2's axis controller, joints and pad rubber (SI).

:data:`SDH2_SPECS` is the one table of their names (paper units), units and sources; a
default is a library or datasheet figure, a public measurement, or was fitted to Table I's
without-curvatures statistics by ``python -m tactile_cli.experiment.calibrate`` (source
"calibrated"). No physics engine is imported here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from ...errors import ParameterError
from ...specs import ParamSpec, check_fields
from ..limits import DT_SPEC, FRICTION_SPEC, LINK_WIDTH_SPEC, MAX_PERIOD_MS, SOLVER_SPEC, check_whole_steps
from .servo import PROFILES

_DEG = math.pi / 180.0
CALIBRATED = "fitted to Table I without curvatures (python -m tactile_cli.experiment.calibrate)"
#: the pad stiffness (tangent at 4 N, N/mm) in which one pad compresses at most 1.35 mm at 4.5 N and a
#: finger with the default joints has the secant stiffness of the public grasp recordings, 2.6-7.4 N/mm
#: (``python -m tactile_cli.experiment.calibrate --chain``)
PAD_STIFFNESS_RANGE = (4.8, 11.0)
#: the rubber's viscous damping: no public figure; an elastomer's loss factor eta = c w / k at the pad's own
#: frequency w = sqrt(k / m), i.e. c = eta sqrt(k m) (k the tangent near 5 N, m the pad with its link: 7.3 g)
PAD_DAMPING_SOURCE = ("assumed: no public figure; an elastomer loss factor of about 0.15 at the pad's own frequency "
                      "(c = eta sqrt(k m), k the rubber's tangent near 5 N, m the pad's mass with the link's); "
                      "range: loss factors 0.1-0.5")
PAD_DAMPING_RANGE = (0.0008, 0.004)


@dataclass(frozen=True)
class SDH2Params:
    """The simulated SDH2 (``sdh2`` profile), SI units; see :data:`SDH2_SPECS` for sources.

    The iteration period covers measure, compute and move: at the start of each period the
    joints are read and the latest tactile frame taken, the controller computes the new
    targets, the running move is stopped and, ``restart_delay_s`` later, the new move
    starts from rest (the ROS driver's ``Stop()``, ``SetAxisTargetAngle``,
    ``MoveHand(false)``).
    """

    dt_s: float = 0.00025
    period_s: float = 0.072
    restart_delay_s: float = 0.022
    velocity_rad_s: float = 40.0 * _DEG
    accel_rad_s2: float = 100.0 * _DEG
    velocity_profile: str = "ramp"
    deadband_rad: float = 0.0
    command_resolution_rad: float = 0.001 * _DEG
    encoder_resolution_rad: float = 0.001 * _DEG
    ramp_time_s: float = 0.03
    joint_stiffness_nm_per_rad: tuple[float, float] = (400.0, 80.0)
    joint_damping_nms_per_rad: tuple[float, float] = (0.15, 0.02)
    torque_limit_nm: tuple[float, float] = (2.1, 1.4)
    link_mass_kg: tuple[float, float] = (0.167, 0.093)
    link_width_m: float = 0.016
    pad_mass_kg: float = 0.008
    pad_stiffness_n_per_m: float = 11000.0
    pad_exponent: float = 1.5
    pad_max_stiffness_n_per_m: float = math.inf
    pad_hysteresis: float = 0.1
    pad_hysteresis_width: float = 0.2
    pad_travel_m: float = 0.0015
    pad_damping_ns_per_m: float = 1.2
    pad_update_steps: int = 1
    friction: float = 1.0
    gravity_m_s2: tuple[float, float] = (0.0, -9.81)
    solver_iterations: int = 30

    def __post_init__(self) -> None:
        check_fields(self, SDH2_SPECS, "plant.")
        check_whole_steps("period_ms", self.period_s, self.dt_s)
        check_whole_steps("restart_delay_ms", self.restart_delay_s, self.dt_s, at_least_one=False)
        if not self.restart_delay_s < self.period_s:
            raise ParameterError("the restart delay must be shorter than the period "
                                                           f"({self.period_s * 1e3:g} ms), got "
                                                           f"{self.restart_delay_s * 1e3:.12g} ms",
                                 field="plant.restart_delay_ms")
        if not self.pad_mass_kg < self.link_mass_kg[1]:
            raise ParameterError("the pad is part of the distal link: its mass must be below "
                                                     f"the link's ({self.link_mass_kg[1] * 1e3:g} g), got "
                                                     f"{self.pad_mass_kg * 1e3:.12g} g", field="plant.pad_mass_g")

    @property
    def motion_time_s(self) -> float:
        """The runner's and the grasp's time per iteration: the period."""
        return self.period_s

    @property
    def steps_per_motion(self) -> int:
        return int(round(self.period_s / self.dt_s))

    @property
    def restart_steps(self) -> int:
        return int(round(self.restart_delay_s / self.dt_s))


#: the ``sdh2`` plant's parameters as users set them (``[plant]`` tables, ``plant.KEY`` in grids)
SDH2_SPECS = (
    replace(DT_SPEC, plausible=(0, 0.25),
            source="converged at the profile's defaults: every figure of python -m benchmarks converge agrees at "
                   "0.25 ms with 0.125 ms (at 0.5 ms the ellipse's force variance is 1.7x its 0.25 ms value)"),
    ParamSpec("period_ms", "period_s", "float", 1e-3, "ms", "iteration period: measure, compute, move",
              "Table I: 63.7-81.8 ms per iteration, mean 71.4 ms (72: a whole number of steps)", above=0,
              high=MAX_PERIOD_MS, plausible=(63.7, 81.8)),
    ParamSpec("restart_delay_ms", "restart_delay_s", "float", 1e-3, "ms",
              "time per iteration the axes stand between Stop() and the new MoveHand()",
              f"{CALIBRATED}; no public figure (the driver's serial round trips and readings; range: up to half the "
              "period)", low=0, plausible=(10, 36)),
    ParamSpec("velocity_deg_s", "velocity_rad_s", "float", _DEG, "deg/s", "target velocity of the slowest axis",
              "SDHLibrary sdh.h SetController: eCT_POSE default 40 deg/s (firmware limits 158-200 deg/s)", above=0,
              plausible=(40, 40)),
    ParamSpec("accel_deg_s2", "accel_rad_s2", "float", _DEG, "deg/s^2", "target acceleration (ramp profile)",
              "SDHLibrary sdh.h SetController: eCT_POSE default 100 deg/s^2 (firmware limits 400-1500 deg/s^2)",
              above=0, plausible=(100, 100)),
    ParamSpec("velocity_profile", "velocity_profile", "str", None, "", "axis velocity profile: ramp or sin2",
              "SDHLibrary eVP_RAMP / eVP_SIN_SQUARE; the ROS driver sets none; ramp, where the acceleration acts",
              PROFILES),
    ParamSpec("deadband_deg", "deadband_rad", "float", _DEG, "deg",
              "an axis whose target is within this does not move",
              "assumed 0: no public figure (an unanswered driver issue reports 0.1-0.2 deg through the ROS driver, "
              "0.001 deg through the vendor's interface)", low=0, plausible=(0, 0.2)),
    ParamSpec("command_resolution_deg", "command_resolution_rad", "float", _DEG, "deg",
              "resolution of commanded angles", "SDHLibrary sdhserial.cpp AxisCommand: %12.3f deg", low=0,
              plausible=(0.001, 0.001)),
    ParamSpec("encoder_resolution_deg", "encoder_resolution_rad", "float", _DEG, "deg",
              "resolution of the reported (motor-side) axis angles",
              "SDHLibrary sdh.cpp: readings such as -0.001 deg near the limits; the smallest steps in "
              "peter-kiechle/tactile-sensors' angle logs are 0.0009-0.0012 deg", low=0, plausible=(0.0009, 0.0012)),
    ParamSpec("ramp_time_ms", "ramp_time_s", "float", 1e-3, "ms",
              "shortest closing move of the blind grasp (not scored)", "project choice, as the ideal plant", low=0),
    ParamSpec("joint_stiffness_nm_per_rad", "joint_stiffness_nm_per_rad", "pair", 1.0, "N m/rad",
              "joint (gear) stiffness between motor and link (proximal, distal)",
              "assumed: no public figure; the grasp recordings of peter-kiechle/tactile-sensors bound the whole "
              "finger (pad and joints together, see pad_stiffness_n_per_mm), not the split", above=0,
              plausible=((100, 1000), (30, 300))),
    ParamSpec("joint_damping_nms_per_rad", "joint_damping_nms_per_rad", "pair", 1.0, "N m s/rad",
              "joint spring damping (proximal, distal)",
              "assumed: no public figure; a little viscous loss in the gears, as the ideal plant", low=0,
              plausible=((0, 0.3), (0, 0.04))),
    ParamSpec("torque_limit_nm", "torque_limit_nm", "pair", 1.0, "N m", "motor torque limits (proximal, distal)",
              "RobWork SDH model: 2.1, 1.4 N m (no datasheet figure)", above=0, plausible=((2.1, 2.1), (1.4, 1.4))),
    ParamSpec("link_mass_kg", "link_mass_kg", "pair", 1.0, "kg", "link masses (proximal, distal with its pad)",
              "schunk_description URDF: 0.167, 0.093 kg (CAD volumes at the density of aluminium)", above=0,
              plausible=((0.167, 0.167), (0.093, 0.093))),
    replace(LINK_WIDTH_SPEC, plausible=(16, 16)),
    ParamSpec("pad_mass_g", "pad_mass_kg", "float", 1e-3, "g", "mass of the pad rubber and sensor (part of the distal link)",
              "no public figure; estimated: a 20.4 x 44.2 mm rubber 2-4 mm thick (2-5 g) and its circuit board "
              "(1-2 g): 3-8 g; the top of it: a lighter pad's own mode, far above anything the controller sees, "
              "needs a smaller physics step (with 5 g the ellipse's force variance at 0.5 ms is 1.8x its value at "
              "0.125 ms)", above=0, plausible=(3, 8)),
    ParamSpec("pad_stiffness_n_per_mm", "pad_stiffness_n_per_m", "float", 1e3, "N/mm",
              "tangent stiffness of one pad's rubber at 4 N",
              f"{CALIBRATED}; no public figure for the pad alone. Range: in the rigid-object grasps of "
              "peter-kiechle/tactile-sensors both pads together compress at most 1.3-2.7 mm at 4-5 N (one pad at "
              "most 1.35 mm at 4.5 N: >= 4.8) and a whole finger has a secant stiffness of 2.6-7.4 N/mm, which the "
              "default joints give up to 11 (python -m tactile_cli.experiment.calibrate --chain)", above=0,
              plausible=PAD_STIFFNESS_RANGE),
    ParamSpec("pad_exponent", "pad_exponent", "float", 1.0, "",
              "rubber stiffening: F proportional to compression^n",
              "assumed 1.5: no public figure; a Hertz-like curved pad (n = 1 / (2 gamma) >= 1.5 for the soft-finger "
              "power law of Xydas and Kao 1999; a thin bonded layer under a flat face tends to 1)", above=0,
              plausible=(1.2, 2.5)),
    ParamSpec("pad_max_stiffness_n_per_mm", "pad_max_stiffness_n_per_m", "float", 1e3, "N/mm",
              "where the rubber's stiffening stops (linear beyond)",
              "none (inf): no public figure of a limit; the power law holds up to the travel", above=0, finite=False),
    ParamSpec("pad_hysteresis", "pad_hysteresis", "float", 1.0, "",
              "rubber hysteresis: loading force (1 + h), unloading (1 - h) times the elastic force",
              "assumed 10 %: no public figure for the pad; a common elastomer loss", low=0, below=1,
              plausible=(0, 0.15)),
    ParamSpec("pad_hysteresis_width", "pad_hysteresis_width", "float", 1.0, "",
              "compression change, relative to the compression, over which the rubber switches branch",
              "project choice", above=0),
    ParamSpec("pad_travel_mm", "pad_travel_m", "float", 1e-3, "mm", "largest rubber compression (then rigid)",
              "no public figure; RobWorkSim's DSA model: 1.5 mm largest penetration; both pads together compress "
              "at most 1.3-2.7 mm at 4-5 N in the grasp recordings of peter-kiechle/tactile-sensors", above=0,
              plausible=(1, 2)),
    ParamSpec("pad_damping_ns_per_mm", "pad_damping_ns_per_m", "float", 1e3, "N s/mm", "rubber damping",
              PAD_DAMPING_SOURCE, low=0, plausible=PAD_DAMPING_RANGE),
    ParamSpec("pad_update_steps", "pad_update_steps", "int", 1, "steps",
              "physics steps between updates of the rubber's stiffness and hysteresis", "project choice", low=1),
    replace(FRICTION_SPEC, source="assumed 1: no measurement of the pad; the paper: above its controller's 0.4 "
                                  "(rubber fingertips); rubber on dry plastic or wood 0.6-1.2", plausible=(0.6, 1.2)),
    SOLVER_SPEC,
)
