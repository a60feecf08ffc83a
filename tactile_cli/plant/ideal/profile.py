"""The ``ideal`` plant profile: the project's first plant, at a converged physics step.

Smoothstep servo ramps (:class:`~tactile_cli.plant.ideal.loop.IdealLoop`), series-elastic
joints, pads without rubber and a noise-and-floor texel model
(:class:`~tactile_cli.plant.ideal.params.PlantParams`,
:class:`~tactile_cli.plant.ideal.sensor.SensorModel`); the blind grasp's defaults.
"""

from __future__ import annotations

from ..profile import Profile
from .loop import IdealLoop
from .params import PLANT_SPECS, PlantParams
from .sensor import SENSOR_SPECS, SensorModel


class IdealProfile(Profile):
    name = "ideal"
    help = "smooth servo ramps, series-elastic joints, noise-and-floor texels"
    plant_class, plant_specs = PlantParams, PLANT_SPECS
    sensor_class, sensor_specs = SensorModel, SENSOR_SPECS  # no pad rubber: the base's rubber = False
    converged_dt_s = 0.0005

    def hand_calibration(self, plant, sensor, layout):
        """Pads without lag or creep whose cells read their load per count above the floor, the
        series-elastic joints; the ``rolling`` estimate (measured within 2 % there)."""
        from ...estimation.calibration import HandCalibration, PadResponse, PadStatics

        gain = layout.pitch_m * layout.pitch_m / layout.force_per_count_n  # counts per pascal on a cell
        return HandCalibration(tuple(plant.joint_stiffness_nm_per_rad), PadResponse(),
                               PadStatics(sensor.spread_m, 0.0, gain, 0.0, float(sensor.floor_counts))), "rolling"

    def loop(self, plant, q_open) -> IdealLoop:
        return IdealLoop(plant, q_open)


IDEAL = IdealProfile()
