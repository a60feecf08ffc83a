"""Run options (options.py): one schema for the command line, TOML files and grids."""

import math

import pytest

from tactile_cli.errors import ConfigError, ObjectError, ParameterError
from tactile_cli.run.options import SPECS, load_toml, merge, normalise, run_config
from tactile_cli.plant.profiles import PROFILES


def toml(tmp_path, text, name="run.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_a_file_with_tables_and_the_command_line_on_top(tmp_path):
    path = toml(tmp_path, 'object = "circle"\nforce_n = 3\nprotocol = "+2c,0"\nseed = 4\n'
                          "[plant]\nprofile = \"ideal\"\nmotion_time_ms = 80\njoint_stiffness_nm_per_rad = [20, 4]\n"
                          "[sensor]\nnoise_counts = 5\n")
    values = merge(load_toml(path), {"force_n": 3.5, "window": None, "seed": None})
    assert values["force_n"] == 3.5 and values["seed"] == 4 and "window" not in values
    config = run_config(values)
    assert config.spec.kind == "circle" and config.controller.force_target_n == 3.5 and config.seed == 4
    assert config.plant.motion_time_s == pytest.approx(0.080)
    assert config.plant.joint_stiffness_nm_per_rad == (20.0, 4.0)
    assert config.sensor.noise_counts == 5.0
    assert [math.degrees(s.gamma_rad) for s in config.protocol] == pytest.approx([2.0, 0.0])


def test_keys_grids_accept_are_accepted_by_config_files(tmp_path):
    config = run_config(load_toml(toml(tmp_path, "roller_radius_mm = 50\ncontact_threshold_n = 0.3\n")))
    assert config.controller.roller_radius_m == pytest.approx(0.05)
    assert config.controller.contact_threshold_n == pytest.approx(0.3)


@pytest.mark.parametrize("text, key, words", [
    ("force = 3\n", "force", "unknown key; did you mean force_n"),
    ('output = "x.mcap"\n', "output", r"\(output is an option of the command line only\)"),
    ("forse_n = 3\n", "forse_n", "did you mean force_n"),
    ("[plant]\ndt = 1\n", "plant.dt", "did you mean plant.dt_ms"),
    ("force-n = 3\n", "force-n", "did you mean force_n"),
    ("[other]\nx = 1\n", "other", "unknown key"),
    ("[plant]\nwarp_factor = 9\n", "plant.warp_factor", "unknown key"),
    ('gravity = "no"\n', "gravity", "true or false"),
    ("seed = 1.5\n", "seed", "an integer"),
    ("force_n = true\n", "force_n", "a number"),
    ("protocol = 5\n", "protocol", "a text"),
    ('mass_g = "heavy"\n', "mass_g", "a number"),
    ("object = 3\n", "object", "a text"),
    ('fit_method = "kasa"\n', "fit_method", "one of"),
    ("plant = 3\n", "plant", "a text"),
    ('plant = "real"\n', "plant", "one of"),
    ("[plant]\njoint_stiffness_nm_per_rad = 40\n", "plant.joint_stiffness_nm_per_rad", "two numbers"),
])
def test_every_config_error_names_the_file_and_the_key(tmp_path, text, key, words):
    path = toml(tmp_path, text)
    with pytest.raises(ConfigError, match=words) as info:
        load_toml(path)
    assert info.value.key == key and info.value.path == str(path)
    assert str(info.value).startswith(f"{path}: {key}: ")
    assert "--" not in str(info.value).replace(str(path), "")  # a library message never names a flag


def test_a_missing_or_broken_file(tmp_path):
    with pytest.raises(ConfigError, match="no such file"):
        load_toml(tmp_path / "none.toml")
    with pytest.raises(ConfigError, match="not a valid TOML file"):
        load_toml(toml(tmp_path, "force_n = = 3"))


def test_values_out_of_range_are_parameter_errors_with_their_key():
    for values, field in (({"force_n": 0.0}, "force_n"), ({"window": 2}, "window"), ({"seed": -1}, "seed"),
                          ({"max_iterations": 0}, "max_iterations"), ({"protocol": ""}, "protocol"),
                          ({"protocol": "+5c,,0"}, "protocol"), ({"plant.motion_time_ms": 0.5}, "plant.motion_time_ms"),
                          ({"sensor.spread_mm": 0.0}, "sensor.spread_mm"), ({"size": "2x2"}, "size"),
                          ({"plant.dt_ms": 0.0}, "plant.dt_ms"), ({"object": "banana"}, "object")):
        with pytest.raises(ParameterError) as info:
            run_config(values)
        assert info.value.field == field, values
        assert "--" not in str(info.value)  # a library message never names a flag
    assert issubclass(ObjectError, ParameterError)


def test_normalise_is_strict_and_typed():
    assert normalise("window", 30.0) == 30 and isinstance(normalise("window", 30.0), int)
    assert normalise("force_n", 4) == 4.0 and isinstance(normalise("force_n", 4), float)
    assert normalise("plant.joint_stiffness_nm_per_rad", [40, 8]) == (40.0, 8.0)
    for key, bad in (("window", 3.5), ("window", True), ("force_n", "4"), ("gravity", 1), ("force_n", math.nan)):
        with pytest.raises(ValueError):
            normalise(key, bad)
    assert {"object", "seed", "force_n", "plant.dt_ms", "sensor.noise_counts"} <= set(SPECS)


#: the default profile's physics step (ms), as its messages name it
SDH2_STEP_MS = PROFILES["sdh2"].plant_class().dt_s * 1e3


@pytest.mark.parametrize("text, cli, expected", [
    ("[plant]\ndt_ms = inf\n", [], "{path}: [plant] dt_ms: dt_ms must be 0.01 ... 100 ms, got inf ms"),
    ("[sensor]\nframe_period_ms = 1e-6\n", [], "{path}: [sensor] frame_period_ms: the tactile frame period must be "
                                               f"at least one physics step ({SDH2_STEP_MS:g} ms)"),
    ("[plant]\nsolver_iterations = 2147483648\n", [], "{path}: [plant] solver_iterations: solver_iterations must be "
                                                      "an integer 1 ... 1000, got 2147483648"),
    ("[plant]\nperiod_ms = 1e6\n", [], "{path}: [plant] period_ms: period_ms must be in (0, 10000] ms, "
                                       "got 1000000 ms"),
    ("force_n = -1\n", [], "{path}: force_n: force_target_n (F_d) must be a finite number > 0"),
    ('object = ""\n', [], "{path}: object: the object name is empty"),
    ("force_n = -1\n", ["--force-n", "-2"], "--force-n: force_target_n (F_d) must be a finite number > 0, got -2.0"),
])
def test_a_value_out_of_range_names_where_it_came_from(tmp_path, text, cli, expected):
    from click.testing import CliRunner

    from tactile_cli.cli import cli as command

    path = toml(tmp_path, text)
    result = CliRunner().invoke(command, ["simulate", "--quiet", "--config", str(path), *cli,
                                          "-o", str(tmp_path / "x.mcap")])
    assert result.exit_code == 2
    assert result.output.strip().startswith("Error: " + expected.format(path=path)), result.output
    assert not (tmp_path / "x.mcap").exists()


@pytest.mark.parametrize("args, expected", [
    (["--roller-radius-mm", "-5"], "got -5 mm"),
    (["--config", "{toml}"], "[plant] accel_deg_s2: accel_deg_s2 must be a finite number > 0, got -1 deg/s^2"),
])
def test_a_value_out_of_range_is_quoted_in_the_unit_it_was_given_in(tmp_path, args, expected):
    from click.testing import CliRunner

    from tactile_cli.cli import cli as command

    path = toml(tmp_path, "[plant]\naccel_deg_s2 = -1\n")
    result = CliRunner().invoke(command, ["simulate", "--quiet", *[a.format(toml=path) for a in args],
                                          "-o", str(tmp_path / "x.mcap")])
    assert result.exit_code == 2 and expected in result.output, result.output


def test_a_plant_table_for_the_other_profile_is_refused(tmp_path):
    from click.testing import CliRunner

    from tactile_cli.cli import cli as command

    path = toml(tmp_path, '[plant]\nprofile = "ideal"\nfriction = 0.5\n')
    result = CliRunner().invoke(command, ["simulate", "--quiet", "--plant", "sdh2", "--config", str(path),
                                          "-o", str(tmp_path / "x.mcap")])
    assert result.exit_code == 2
    assert f"Error: --plant: sdh2 conflicts with {path}, whose [plant] / [sensor] values are for the ideal profile " \
           "(drop one of the two)" in result.output


def test_help_gives_each_unit_once():
    from click.testing import CliRunner

    from tactile_cli.cli import cli as command

    text = CliRunner().invoke(command, ["simulate", "--help"]).output
    assert "[g]  [default: 30]" in text and "[g] [g]" not in " ".join(text.split())
    assert "[mm] [mm]" not in " ".join(text.split())


def test_the_command_line_over_the_file_over_the_defaults(tmp_path):
    from tactile_cli.run.options import RUN, configured_run

    path = toml(tmp_path, "force_n = 3\nwindow = 20\n")
    layers = RUN.layers(path, {"force_n": 3.5, "mu": None})
    assert layers.values == {"force_n": 3.5, "window": 20}
    assert not layers.from_file("force_n") and layers.from_file("window") and not layers.from_file("mu")
    config = configured_run(path, {"force_n": 3.5})
    assert config.controller.force_target_n == 3.5 and config.controller.window == 20
    assert config.controller.mu == 0.4 and configured_run(None, {}).controller.force_target_n == 4.0
    with pytest.raises(ConfigError, match="window: window"):  # the file's value, blamed on the file
        configured_run(toml(tmp_path, "window = 2\n", "bad.toml"), {})
    with pytest.raises(ParameterError) as info:  # the command line's, on its key
        configured_run(path, {"window": 2})
    assert info.value.field == "window"
    with pytest.raises(ParameterError) as info:
        configured_run("", {})
    assert info.value.field == "config"


def test_one_loader_and_one_hint_for_run_and_reading_files(tmp_path):
    from tactile_cli.options.reading import READING, reading

    assert reading(None, {"pads": (3, 5)}).settings == {"pads": (3, 5)}
    path = toml(tmp_path, 'pads = [1, 5]\nstamps = "log"\njoint_topic = "/a"\n', "hand.toml")
    settings = reading(path, {"joint_topic": "/b", "stamps": None}).settings
    assert settings == {"pads": (1, 5), "stamps": "log", "joint_topic": "/b"}
    with pytest.raises(ConfigError, match="did you mean pads") as info:
        READING.load(toml(tmp_path, "pad = [3, 5]\n", "typo.toml"))
    assert info.value.key == "pad"
    with pytest.raises(ConfigError, match="expected two different matrix ids"):
        READING.load(toml(tmp_path, "pads = 3\n", "one.toml"))
    with pytest.raises(ConfigError, match="no such file"):
        READING.load(tmp_path / "none.toml")
    with pytest.raises(ParameterError) as info:
        reading(None, {"force_per_count_mn": -1.0})
    assert info.value.field == "force_per_count_mn" and "--" not in str(info.value)
