"""The ``sdh2`` plant profile (the default): the SDH2's axis controller, pad rubber and DSA pads.

The SDH2's synchronised, restarted point-to-point moves (:mod:`~tactile_cli.plant.sdh2.servo`),
compliant joints and hysteretic, stiffening pad rubber on a body of its own
(:class:`~tactile_cli.plant.sdh2.params.SDH2Params`), the DSA 9205 pads with offsets, drift,
threshold, gain mismatch, response lag, creep, hysteresis and their own frame clock
(:class:`~tactile_cli.plant.sdh2.dsa.DSAModel`), stepped by
:class:`~tactile_cli.plant.sdh2.loop.SDH2Loop`; and a blind grasp tuned for them.
"""

from __future__ import annotations

import math
from dataclasses import replace

from ...errors import ParameterError
from ..profile import Profile
from .dsa import DSA_SPECS, DSAModel
from .loop import SDH2Loop
from .params import SDH2_SPECS, SDH2Params


class SDH2Profile(Profile):
    name = "sdh2"
    help = "the SDH2's restarted synchronous moves, pad rubber and DSA 9205 pads"
    plant_class, plant_specs = SDH2Params, SDH2_SPECS
    sensor_class, sensor_specs = DSAModel, DSA_SPECS
    rubber = True
    converged_dt_s = 0.00025

    def check(self, plant: SDH2Params, sensor: DSAModel) -> None:
        """The tactile frame period must be at least one physics step (else endless frames a step)."""
        period, dt = sensor.frame_period_s, plant.dt_s
        if period < dt:
            raise ParameterError(f"the tactile frame period must be at least one physics "
                                                           f"step ({dt * 1e3:g} ms), got {period * 1e3!r} ms",
                                 field="sensor.frame_period_ms")

    def loop(self, plant, q_open) -> SDH2Loop:
        return SDH2Loop(plant, q_open)

    def hand_calibration(self, plant: SDH2Params, sensor: DSAModel, layout):
        """The DSA response (the fitted step response scaled by the response scale, the creep),
        its static map (spread, dead zone, gain, the mean of the uniform no-load offsets at the
        start of a run, threshold) and the joints; the ``pad`` estimate."""
        from ...estimation.calibration import HandCalibration, PadResponse, PadStatics

        scale = sensor.response_scale
        return HandCalibration(
            tuple(plant.joint_stiffness_nm_per_rad),
            PadResponse(sensor.response_slow_s * scale, sensor.response_fast_s * scale, sensor.creep_rate_per_s,
                        sensor.creep_time_s),
            PadStatics(sensor.spread_m, sensor.dead_zone_pa, sensor.gain_counts_per_pa,
                       0.5 * sensor.offset_max(0.0), float(sensor.threshold_counts))), "pad"

    def grasp(self, base):
        """The sdh2's pads answer slowly (a step takes about half a second to half its value) and
        its grasp is stiff, so its fingers close slower, on the hold current (0.2 of the 1 A
        limit, SDHLibrary sdhserial.cpp), and squeeze both fingers together with a smaller
        gain until the mean force has stayed near F_d for 5 steps."""
        return replace(base, close_speed_rad_s=math.radians(5.0), squeeze_gain_rad_per_n=0.0003,
                       max_squeeze_steps=300, settle_s=0.5, max_close_s=5.0, balanced=True, settled_steps=5,
                       squeeze_tolerance_n=0.25, close_torque_share=0.2)


SDH2 = SDH2Profile()
