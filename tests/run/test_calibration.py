"""The hand calibration follows the simulated hand; a value the user gives wins; it is recorded."""

import math

import pytest

from tactile_cli.controller.params import ControllerParams
from tactile_cli.estimation.calibration import UNCALIBRATED
from tactile_cli.model.objects import make_object
from tactile_cli.plant.profiles import PROFILES
from tactile_cli.recording import decode
from tactile_cli.run.config import RunConfig
from tactile_cli.run.metadata import run_metadata
from tactile_cli.run.options import run_config


def test_the_calibration_default_is_the_simulated_hands():
    sdh2 = RunConfig(make_object("circle"))
    c = sdh2.controller
    assert c.joint_stiffness_nm_per_rad == sdh2.plant.joint_stiffness_nm_per_rad == (400.0, 80.0)
    assert c.fit_method == "pad" and c.unresolved() == ()
    sensor = sdh2.sensor
    assert c.pad_lag_slow_s == pytest.approx(sensor.response_slow_s * sensor.response_scale)
    assert c.pad_threshold_counts == sensor.threshold_counts and c.pad_spread_m == sensor.spread_m
    ideal = RunConfig(make_object("circle"), profile="ideal").controller
    assert ideal.joint_stiffness_nm_per_rad == (40.0, 8.0) and ideal.fit_method == "rolling"
    assert ideal.calibration.response == UNCALIBRATED.response  # instant pads
    # a plant with other joints: the calibration follows it, not the profile's defaults
    stiff = run_config({"object": "circle", "plant.joint_stiffness_nm_per_rad": [300.0, 60.0]})
    assert stiff.controller.joint_stiffness_nm_per_rad == (300.0, 60.0)


def test_a_calibration_given_wins_and_is_recorded():
    config = run_config({"object": "circle", "joint_stiffness": (200.0, 50.0), "pad_lag_slow_s": 0.3,
                         "fit_method": "rolling"})
    c = config.controller
    assert c.joint_stiffness_nm_per_rad == (200.0, 50.0) and c.pad_lag_slow_s == 0.3 and c.fit_method == "rolling"
    cal, _ = PROFILES["sdh2"].hand_calibration(config.plant, config.sensor, config.layout)
    assert c.pad_lag_fast_s == cal.response.t2_s  # the one not given: the hand's
    meta = run_metadata(config)
    run = meta["tactile.run"]
    assert run["controller.pad_lag_slow_s"] == "0.3" and run["paper.joint_stiffness"] == "(200.0, 50.0)"
    assert decode(meta).controller == c  # read back as recorded, nothing assumed
    assert not [a for a in decode(meta).assumptions if getattr(a, "about", "") in ("pad_calibration", "joint_stiffness")]


def test_a_recording_without_the_calibration_keys_assumes_its_plants_nominal():
    meta = run_metadata(RunConfig(make_object("circle")))
    run = {k: v for k, v in meta["tactile.run"].items() if not k.startswith(("controller.pad_", "paper.pad_"))}
    info = decode({**meta, "tactile.run": run})
    sdh2 = PROFILES["sdh2"].hand_calibration(*PROFILES["sdh2"].defaults(), info.layout)[0]
    assert info.controller.calibration.response == sdh2.response
    assert any("has no pad_lag_slow_s" in a and "sdh2 twin's nominal pads" in a for a in info.assumptions)
    assert ControllerParams().calibration == UNCALIBRATED and math.isinf(ControllerParams(
        joint_stiffness_nm_per_rad=(math.inf, math.inf)).stiffness[0])
