"""Physical parameters of the simulated hand (SI units); no physics engine is imported here.

:data:`PLANT_SPECS` names each parameter as users set it (``[plant]`` tables of a config
file, ``plant.KEY`` in a sweep grid), with its unit, its bounds and the source of its default.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ...specs import ParamSpec, check_fields
from ..limits import DT_SPEC, FRICTION_SPEC, LINK_WIDTH_SPEC, MAX_PERIOD_MS, SOLVER_SPEC, check_whole_steps


@dataclass(frozen=True)
class PlantParams:
    """Physical parameters of the simulated hand (SI)."""

    dt_s: float = 0.0005
    motion_time_s: float = 0.06
    ramp_time_s: float = 0.03
    max_joint_speed_rad_s: float = math.radians(100.0)
    joint_stiffness_nm_per_rad: tuple[float, float] = (40.0, 8.0)
    joint_damping_nms_per_rad: tuple[float, float] = (0.15, 0.02)
    torque_limit_nm: tuple[float, float] = (2.1, 1.4)
    link_mass_kg: tuple[float, float] = (0.167, 0.093)
    link_width_m: float = 0.016
    friction: float = 1.0
    gravity_m_s2: tuple[float, float] = (0.0, -9.81)
    solver_iterations: int = 30
    sensor_frame_s: float = 0.010  # the tactile frame integrates the contact over the motion's last 10 ms

    def __post_init__(self) -> None:
        check_fields(self, PLANT_SPECS, "plant.")
        check_whole_steps("motion_time_ms", self.motion_time_s, self.dt_s)
        check_whole_steps("sensor_frame_ms", self.sensor_frame_s, self.dt_s)

    @property
    def steps_per_motion(self) -> int:
        return int(round(self.motion_time_s / self.dt_s))

    @property
    def sensor_frame_steps(self) -> int:
        """The physics steps a tactile frame averages (the last of each motion)."""
        return int(round(self.sensor_frame_s / self.dt_s))


_DEG = math.pi / 180.0
#: the plant's parameters as users set them (``[plant]`` tables, ``plant.KEY`` in grids). The
#: joints' pairs and the speed limit may be infinite (no limit, a rigid joint), as they always could
PLANT_SPECS = (
    DT_SPEC,
    ParamSpec("motion_time_ms", "motion_time_s", "float", 1e-3, "ms", "hand motion per iteration",
              "Table I: 64-82 ms per iteration (60 ms simulated)", above=0, high=MAX_PERIOD_MS),
    ParamSpec("ramp_time_ms", "ramp_time_s", "float", 1e-3, "ms", "shortest motor ramp to a new target",
              "project choice", low=0),
    ParamSpec("max_joint_speed_deg_s", "max_joint_speed_rad_s", "float", _DEG, "deg/s", "motor speed limit",
              "SDHLibrary default velocity 100 deg/s", above=0, finite=False),
    ParamSpec("joint_stiffness_nm_per_rad", "joint_stiffness_nm_per_rad", "pair", 1.0, "N m/rad",
              "series-elastic joint stiffness (proximal, distal)",
              "chosen for a grasp stiffness of about 1 N/mm, measured in tests/test_plant.py", above=0, finite=False),
    ParamSpec("joint_damping_nms_per_rad", "joint_damping_nms_per_rad", "pair", 1.0, "N m s/rad",
              "joint spring damping (proximal, distal)", "project choice (no chatter)", low=0),
    ParamSpec("torque_limit_nm", "torque_limit_nm", "pair", 1.0, "N m", "motor torque limits (proximal, distal)",
              "RobWork SDH model: 2.1, 1.4 N m", above=0, finite=False),
    ParamSpec("link_mass_kg", "link_mass_kg", "pair", 1.0, "kg", "link masses (proximal, distal)",
              "schunk_description URDF: 0.167, 0.093 kg", above=0, finite=False),
    LINK_WIDTH_SPEC,
    FRICTION_SPEC,
    SOLVER_SPEC,
    ParamSpec("sensor_frame_ms", "sensor_frame_s", "float", 1e-3, "ms",
              "time over which a tactile frame averages the contact (the motion's last)",
              "project choice (10 ms; 5 steps of the first plant's 2 ms)", above=0),
)
