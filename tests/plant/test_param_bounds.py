"""Parameter bounds live in the specs: every class is validated once from its table."""

import math

import pytest

from tactile_cli.controller.params import CONTROLLER_SPECS, ControllerParams
from tactile_cli.errors import ParameterError
from tactile_cli.plant.ideal.params import PLANT_SPECS, PlantParams
from tactile_cli.plant.ideal.sensor import SENSOR_SPECS, SensorModel
from tactile_cli.plant.sdh2.dsa import DSA_SPECS, DSAModel
from tactile_cli.plant.sdh2.params import SDH2_SPECS, SDH2Params
from tactile_cli.specs import ParamSpec

CLASSES = [(PlantParams, PLANT_SPECS, "plant."), (SDH2Params, SDH2_SPECS, "plant."),
           (SensorModel, SENSOR_SPECS, "sensor."), (DSAModel, DSA_SPECS, "sensor."),
           (ControllerParams, CONTROLLER_SPECS, "")]


def _beyond(spec: ParamSpec):
    """Values (SI) just outside each of the spec's bounds, and NaN / infinity where refused."""
    out = []
    for bound, step in ((spec.low, -1), (spec.above, 0), (spec.high, 1), (spec.below, 0)):
        if bound is not None:
            out.append(bound + step * max(1.0, abs(bound)) if step else bound)
    if spec.kind in ("float", "pair"):
        out.append(math.nan)
        if spec.finite:
            out.append(math.inf)
    si = [spec.to_si((v, v)) if spec.kind == "pair" else spec.to_si(v) for v in out if spec.kind != "int"]
    return si + ([int(v) for v in out] if spec.kind == "int" else [])


@pytest.mark.parametrize("cls, specs, prefix", CLASSES, ids=lambda x: getattr(x, "__name__", None))
def test_every_bound_of_every_table_is_enforced_with_the_key(cls, specs, prefix):
    for spec in specs:
        for value in _beyond(spec):
            with pytest.raises(ParameterError) as info:
                cls(**{spec.field: value})
            assert info.value.field == prefix + spec.key, (spec.key, value)
            assert str(info.value).startswith(f"{spec.label or spec.key} must be "), str(info.value)
        if spec.choices:
            with pytest.raises(ParameterError, match="must be one of"):
                cls(**{spec.field: "no such choice"})


def test_the_defaults_are_within_their_bounds():
    for cls, specs, _ in CLASSES:
        base = cls()
        assert all(spec.accepts(getattr(base, spec.field)) for spec in specs), cls.__name__


def test_bounds_are_in_the_paper_unit_and_quoted_in_it():
    spec = next(s for s in SDH2_SPECS if s.key == "dt_ms")
    assert spec.accepts(1e-5) and spec.accepts(0.1) and not spec.accepts(0.99e-5) and not spec.accepts(0.11)
    assert spec.requirement() == "0.01 ... 100 ms"
    with pytest.raises(ParameterError, match=r"^dt_ms must be 0.01 \.\.\. 100 ms, got 200 ms$"):
        SDH2Params(dt_s=0.2)
    with pytest.raises(ParameterError, match=r"must be in \(0, 10\] deg, got 12 deg"):
        ControllerParams(dgamma_rad=math.radians(12))


def test_requirements_in_words():
    def req(**kw):
        kind, factor, unit = kw.pop("kind", "float"), kw.pop("factor", 1.0), kw.pop("unit", "")
        return ParamSpec("k", "k", kind, factor, unit, **kw).requirement()

    assert req(above=0) == "a finite number > 0"
    assert req(above=0, finite=False) == "a number > 0 (inf allowed)"
    assert req(kind="pair", low=0) == "two finite numbers >= 0"
    assert req(kind="int", low=1, high=1000) == "an integer 1 ... 1000"
    assert req(low=0, below=1) == "in [0, 1)"
    assert req(above=0, high=10, factor=math.pi / 180, unit="deg") == "in (0, 10] deg"
    assert req(low=3, factor=1e-3, unit="mm") == "a finite number >= 3 mm"
    assert req(low=0, factor=1e-3, unit="mm") == "a finite number >= 0"  # no unit on a bound of 0
    assert req() == "a finite number"
    assert req(kind="str", choices=("a", "b")) == "one of a, b"


def test_kinds_are_checked_not_only_ranges():
    with pytest.raises(ParameterError, match="an integer"):
        PlantParams(solver_iterations=30.0)
    with pytest.raises(ParameterError, match="an integer"):
        DSAModel(texel_seed=True)
    with pytest.raises(ParameterError, match="two numbers"):
        ControllerParams(joint_stiffness_nm_per_rad=(40.0,))
    with pytest.raises(ParameterError, match="got 'x'"):
        ControllerParams(mu="x")
    # what could always be infinite still can (no limit on the ideal plant's joints and speed)
    unlimited = PlantParams(torque_limit_nm=(math.inf, math.inf), max_joint_speed_rad_s=math.inf)
    assert unlimited.torque_limit_nm[0] == math.inf
    assert ControllerParams(joint_stiffness_nm_per_rad=(math.inf, math.inf)).joint_stiffness_nm_per_rad[1] == math.inf


@pytest.mark.parametrize("cls, kwargs, key, words", [
    (PlantParams, {"motion_time_s": 0.0001}, "plant.motion_time_ms", "at least one physics step (0.5 ms), got 0.1 ms"),
    (PlantParams, {"motion_time_s": 0.0052}, "plant.motion_time_ms", "whole multiple of the physics step (0.5 ms)"),
    (PlantParams, {"sensor_frame_s": 0.0052}, "plant.sensor_frame_ms", "whole multiple of the physics step (0.5 ms)"),
    (SDH2Params, {"period_s": 0.0723}, "plant.period_ms", "whole multiple of the physics step"),
    (SDH2Params, {"restart_delay_s": 0.0012}, "plant.restart_delay_ms", "whole multiple of the physics step"),
    (SDH2Params, {"restart_delay_s": 0.1}, "plant.restart_delay_ms", "shorter than the period (72 ms), got 100 ms"),
    (SDH2Params, {"pad_mass_kg": 0.1}, "plant.pad_mass_g", "below the link's (93 g), got 100 g"),
    (ControllerParams, {"min_fit_radius_m": 0.3}, "min_fit_radius_mm", "smaller than max_fit_radius_m (250 mm)"),
])
def test_the_checks_that_relate_two_fields(cls, kwargs, key, words):
    with pytest.raises(ParameterError, match=words.replace("(", r"\(").replace(")", r"\)")) as info:
        cls(**kwargs)
    assert info.value.field == key
