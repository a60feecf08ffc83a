"""Plant profiles: ideal is the old plant exactly; sdh2's parameters everywhere a run is described."""

import math
from pathlib import Path

import numpy as np
import pytest

from tactile_cli.run.config import RunConfig, parse_protocol
from tactile_cli.errors import GridError, ParameterError
from tactile_cli.model.objects import make_object
from tactile_cli.run.options import flatten, load_toml, run_config
from tactile_cli.plant.sdh2.dsa import DSAModel
from tactile_cli.plant.ideal.params import PlantParams
from tactile_cli.plant.profiles import PROFILES, markdown_table, spec_union
from tactile_cli.plant.sdh2.params import SDH2Params
from tactile_cli.plant.ideal.sensor import SensorModel
from tactile_cli.run.metadata import encode_run, run_metadata, sensor_metadata
from tactile_cli.run.runner import NullSink, run
from tactile_cli.sweep.grid import expand, make_grid

class Keep(NullSink):
    def __init__(self):
        self.m, self.f = [], []

    def write_measurement(self, m):
        self.m.append(m)

    def write_step(self, s):
        self.f.append(s.force_n)


def test_run_config_profiles():
    spec = make_object("circle")
    assert RunConfig(spec).profile == "sdh2" and isinstance(RunConfig(spec).plant, SDH2Params)
    ideal = RunConfig(spec, plant=PlantParams())
    assert ideal.profile == "ideal" and isinstance(ideal.sensor, SensorModel)
    assert isinstance(RunConfig(spec, profile="ideal").plant, PlantParams)
    assert RunConfig(spec, profile="sdh2").grasp.close_torque_share < 1 == RunConfig(spec, profile="ideal").grasp.close_torque_share
    with pytest.raises(ParameterError):
        RunConfig(spec, plant=PlantParams(), sensor=DSAModel())
    with pytest.raises(ParameterError):
        RunConfig(spec, profile="sdh2", plant=PlantParams())


def test_every_parameter_has_a_unit_or_kind_and_a_source():
    for profile in PROFILES.values():
        for spec in (*profile.plant_specs, *profile.sensor_specs):
            assert spec.source and spec.help, spec.key
        table = markdown_table(profile, "plant")
        assert all(f"`{s.key}`" in table for s in profile.plant_specs)
        # the dataclass fields the tables name exist
        plant, sensor = profile.defaults()
        for spec in profile.plant_specs:
            getattr(plant, spec.field)
        for spec in profile.sensor_specs:
            getattr(sensor, spec.field)
    assert {s.key for s in spec_union("plant")} >= {"accel_deg_s2", "motion_time_ms"}


def test_config_files_choose_the_profile_and_its_tables(tmp_path):
    f = tmp_path / "a.toml"
    f.write_text('plant = "ideal"\nseed = 2\n', encoding="utf-8")
    assert run_config(load_toml(f)).profile == "ideal"
    f.write_text('[plant]\nprofile = "ideal"\nmotion_time_ms = 80\n[sensor]\nnoise_counts = 1.0\n', encoding="utf-8")
    cfg = run_config(load_toml(f))
    assert cfg.profile == "ideal" and cfg.plant.motion_time_s == pytest.approx(0.08) and cfg.sensor.noise_counts == 1
    f.write_text('[plant]\naccel_deg_s2 = 50\nrestart_delay_ms = 10\n[sensor]\nthreshold_counts = 80\n',
                 encoding="utf-8")
    cfg = run_config(load_toml(f))
    assert cfg.profile == "sdh2" and cfg.plant.accel_rad_s2 == pytest.approx(math.radians(50))
    assert cfg.plant.restart_delay_s == pytest.approx(0.010) and cfg.sensor.threshold_counts == 80
    with pytest.raises(ParameterError) as info:
        run_config({"plant": "ideal", "plant.accel_deg_s2": 50.0})
    assert info.value.field == "plant.accel_deg_s2" and "sdh2" in str(info.value)
    with pytest.raises(ParameterError) as info:
        run_config({"plant.motion_time_ms": 80.0})
    assert info.value.field == "plant.motion_time_ms"
    with pytest.raises(ParameterError) as info:
        run_config({"plant.restart_delay_ms": 100.0})
    assert info.value.field == "plant.restart_delay_ms"
    assert flatten({"plant": {"profile": "sdh2", "accel_deg_s2": 60}}, "x") == {"plant": "sdh2",
                                                                               "plant.accel_deg_s2": 60.0}


def test_grids_sweep_plant_parameters_and_profiles():
    g = make_grid({"parameters": {"plant": {"accel_deg_s2": [50, 100]}}}, objects=("circle",))
    runs = expand(g)
    assert [r.config.plant.accel_rad_s2 for r in runs] == pytest.approx([math.radians(50), math.radians(100)])
    assert "plant.accel_deg_s2=50" in runs[0].name
    g = make_grid({"parameters": {"plant": ["ideal", "sdh2"]}}, objects=("circle",))
    assert [r.config.profile for r in expand(g)] == ["ideal", "sdh2"]
    g = make_grid({"parameters": {"plant": {"profile": ["ideal"], "motion_time_ms": [80]}}}, objects=("circle",))
    assert expand(g)[0].config.plant.motion_time_s == pytest.approx(0.08)
    with pytest.raises(GridError):
        expand(make_grid({"parameters": {"plant": {"profile": ["ideal"], "accel_deg_s2": [80]}}},
                         objects=("circle",)))


def test_the_run_metadata_holds_every_plant_and_sensor_parameter():
    for name, profile in PROFILES.items():
        cfg = RunConfig(make_object("circle"), profile=name)
        meta = encode_run(cfg)
        assert meta["plant"] == name
        plant, _ = profile.defaults()
        for spec in profile.plant_specs:
            assert f"plant.{spec.field}" in meta
        for spec in profile.sensor_specs:
            assert f"sensor.{spec.key}" in meta
            assert spec.key in sensor_metadata(cfg.sensor)
    ideal = encode_run(RunConfig(make_object("circle"), profile="ideal"))
    assert (ideal["sensor.spread_mm"], ideal["sensor.noise_counts"], ideal["sensor.floor_counts"]) == ("2.0", "3.0", "12")


def test_sdh2_frames_come_on_their_own_clock_and_one_seed_gives_one_result():
    cfg = RunConfig(make_object("circle"), protocol=parse_protocol("+1"), seed=5, max_iterations_per_segment=15)
    a, b = Keep(), Keep()
    run(cfg, a)
    run(cfg, b)
    assert len(a.m) > 5
    for x, y in zip(a.m, b.m):
        assert x.stamp_ns == y.stamp_ns and x.tactile_stamp_ns == y.tactile_stamp_ns
        assert np.array_equal(x.joints_rad, y.joints_rad) and np.array_equal(x.texels1, y.texels1)
    period_ns = cfg.sensor.frame_period_s * 1e9
    ages = [m.stamp_ns - m.tactile_stamp_ns for m in a.m]
    assert all(0 <= age < period_ns + 1 for age in ages) and len(set(ages)) > 1
    assert all(m.tactile_stamp_ns != m.stamp_ns for m in a.m)
    c = Keep()
    run(RunConfig(make_object("circle"), protocol=parse_protocol("+1"), seed=6, max_iterations_per_segment=15), c)
    assert any(not np.array_equal(x.texels1, y.texels1) for x, y in zip(a.m, c.m))


def test_the_model_page_tables_are_the_code_tables():
    """docs/model.md holds ``python -m tactile_cli.plant.profiles`` (cog blocks): regenerate it
    (``cog -r -I docs docs/model.md``) when a default, a source or a range changes."""
    page = (Path(__file__).parents[2] / "docs" / "model.md").read_text(encoding="utf-8")
    for profile in PROFILES.values():
        for kind in ("plant", "sensor"):
            assert markdown_table(profile, kind) in page, (profile.name, kind)


def test_a_profile_is_found_by_asking_each_profile_about_the_parameter_objects():
    from tactile_cli.plant.profiles import profile_for, sensor_metadata

    sdh2, ideal = PROFILES["sdh2"], PROFILES["ideal"]
    assert profile_for(SDH2Params(), DSAModel()) is sdh2 and profile_for(PlantParams(), SensorModel()) is ideal
    assert profile_for(sensor=SensorModel()) is ideal and profile_for(SDH2Params()) is sdh2
    assert profile_for(PlantParams(), DSAModel()) is None and profile_for(object(), object()) is None
    assert sdh2.rubber and not ideal.rubber and [p.name for p in PROFILES.values()] == list(PROFILES)
    for profile in PROFILES.values():
        plant, sensor = profile.defaults()
        assert profile.owns(plant, sensor) and profile_for(plant, sensor) is profile
        meta = run_metadata(RunConfig(make_object("circle"), profile=profile.name))["tactile.sensor"]
        written = sensor_metadata(sensor)
        assert written == profile.sensor_metadata(sensor) == {k: meta[k] for k in written}
    with pytest.raises(ValueError):
        sensor_metadata(object())


def test_a_plant_of_two_profiles_parameters_is_refused():
    from tactile_cli.plant.world import Plant
    from tactile_cli.run.grasp import grasp_pose

    cfg = RunConfig(make_object("circle"), profile="ideal")
    q_open, pose, _ = grasp_pose(cfg, np.random.default_rng(0))
    with pytest.raises(ValueError, match="not one profile"):
        Plant(cfg.hand, cfg.plant, cfg.layout, DSAModel(), cfg.spec, q_open, pose, np.random.default_rng(0))


def test_the_blind_grasp_comes_from_the_profile():
    from tactile_cli.run.config import GraspParams

    spec = make_object("circle")
    assert RunConfig(spec, profile="ideal").grasp == GraspParams() == PROFILES["ideal"].grasp(GraspParams())
    sdh2 = RunConfig(spec).grasp
    assert sdh2 == PROFILES["sdh2"].grasp(GraspParams())
    assert (sdh2.close_speed_rad_s, sdh2.squeeze_gain_rad_per_n, sdh2.max_squeeze_steps, sdh2.settle_s,
            sdh2.max_close_s, sdh2.balanced, sdh2.settled_steps, sdh2.squeeze_tolerance_n,
            sdh2.close_torque_share) == (math.radians(5.0), 0.0003, 300, 0.5, 5.0, True, 5, 0.25, 0.2)
    given = GraspParams(squeeze_force_n=3.0)
    assert RunConfig(spec, grasp=given).grasp is given  # a grasp given is kept


def test_the_profile_checks_what_relates_its_plant_and_sensor():
    with pytest.raises(ParameterError) as info:
        RunConfig(make_object("circle"), sensor=DSAModel(frame_period_s=0.0001))
    step_ms = PROFILES["sdh2"].plant_class().dt_s * 1e3
    assert info.value.field == "sensor.frame_period_ms" and f"at least one physics step ({step_ms:g} ms)" in str(info.value)


def test_no_module_of_the_plant_is_longer_than_450_lines():
    package = Path(__file__).parents[2] / "tactile_cli" / "plant"
    long = {str(p.relative_to(package)): n for p in package.rglob("*.py")
            if (n := len(p.read_text(encoding="utf-8").splitlines())) > 450}
    assert not long, long
