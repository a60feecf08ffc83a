import math

import pytest

from tactile_cli.errors import ParameterError
from tactile_cli.controller.params import CONTROLLER_SPECS, ControllerParams


def test_paper_defaults():
    p = ControllerParams()
    assert p.force_target_n == 4.0 and p.mu == 0.4 and p.window == 30
    assert p.lambda_m_per_n == pytest.approx(0.25e-3)
    assert p.dgamma_rad == pytest.approx(math.radians(0.25))


def test_paper_units_convert_once():
    p = ControllerParams.from_paper_units(force_n=3, lambda_mm_per_n=0.5, dgamma_deg=0.5, window=10)
    assert p.lambda_m_per_n == pytest.approx(0.5e-3) and p.dgamma_rad == pytest.approx(math.radians(0.5))
    back = p.to_paper_units()
    assert back["lambda_mm_per_n"] == pytest.approx(0.5) and back["window"] == 10


@pytest.mark.parametrize(
    "kwargs, name",
    [
        ({"force_target_n": 0.0}, "force_target_n"),
        ({"mu": -0.1}, "mu"),
        ({"lambda_m_per_n": 0.0}, "lambda"),
        ({"window": 2}, "window"),
        ({"dgamma_rad": 0.0}, "dgamma"),
        ({"dgamma_rad": float("nan")}, "dgamma"),
        ({"estimator": "magic"}, "estimator"),
        ({"fit_method": "kasa"}, "fit_method"),
    ],
)
def test_bad_values_are_rejected_with_their_name(kwargs, name):
    with pytest.raises(ParameterError, match=name) as info:
        ControllerParams(**kwargs)
    assert info.value.field in {spec.key for spec in CONTROLLER_SPECS}  # the key users give


def test_unknown_paper_unit_key():
    with pytest.raises(ParameterError, match="unknown"):
        ControllerParams.from_paper_units(colour=3)


def test_every_controller_field_has_a_paper_unit_key():
    from dataclasses import fields

    keyed = {spec.field for spec in CONTROLLER_SPECS}
    assert {f.name for f in fields(ControllerParams)} - keyed == set()
    for spec in CONTROLLER_SPECS:
        value = getattr(ControllerParams(), spec.field)
        if value is None:  # the hand calibration and method left to the hand
            assert spec.optional and spec.to_si(spec.to_paper(value)) is None
            continue
        assert spec.to_si(spec.to_paper(value)) == (pytest.approx(value) if spec.kind == "float" else value)


def test_unset_calibration_is_the_hands_nominal_and_a_set_value_wins():
    from tactile_cli.estimation.calibration import UNCALIBRATED
    from tactile_cli.model.pad import PadLayout
    from tactile_cli.plant.profiles import PROFILES

    p = ControllerParams()
    assert p.calibration == UNCALIBRATED and p.method == "rolling" and p.stiffness == (40.0, 8.0)
    sdh2 = PROFILES["sdh2"]
    cal, method = sdh2.hand_calibration(*sdh2.defaults(), PadLayout())
    resolved = ControllerParams(joint_stiffness_nm_per_rad=(300.0, 60.0)).resolved(cal, method)
    assert resolved.fit_method == "pad" and resolved.joint_stiffness_nm_per_rad == (300.0, 60.0)  # the user's
    assert resolved.calibration.response == cal.response and resolved.unresolved() == ()
    assert cal.joint_stiffness_nm_per_rad == sdh2.defaults()[0].joint_stiffness_nm_per_rad
