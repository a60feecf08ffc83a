"""The command layer (cli/): help, the one error mapping, what each command imports."""

import ast
import os
import pathlib
import pickle
import re
import subprocess
import sys

import click
import pytest
from click.testing import CliRunner

import tactile_cli
from tactile_cli import errors
from tactile_cli.cli import COMMANDS, cli
from tactile_cli.cli.common import DataError, UsageFailure, flag_of, to_click
from tactile_cli.errors import (ConfigError, GridError, MissingTopicError, ObjectError, ObjectFileError, OutputError,
                                ParameterError, RecordingError, ReplayError, SelectionError, SweepError, TactileError)

PACKAGE = pathlib.Path(tactile_cli.__file__).parent


def tactile(*args, **kwargs):
    return subprocess.run([sys.executable, "-m", "tactile_cli", *map(str, args)], capture_output=True, text=True,
                          **kwargs)


# ----------------------------------------------------------------------------- help


@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_every_command_has_help_with_an_example(command):
    result = CliRunner().invoke(cli, [command, "--help"])
    assert result.exit_code == 0 and "Example" in result.output and f"tactile {command}" in result.output


def test_version():
    assert CliRunner().invoke(cli, ["--version"]).output.startswith("tactile, version ")


def test_the_command_list_reads_whole():
    text = CliRunner().invoke(cli, ["--help"]).output
    listed = text.split("Commands:")[1]
    assert "..." not in listed
    for name, (_, _, short_help) in COMMANDS.items():
        assert re.search(rf"^  {name} +{re.escape(short_help)}$", listed, re.M), (name, listed)
    listed = CliRunner().invoke(cli, ["experiment", "--help"]).output.split("Commands:")[1]
    assert "..." not in listed and len(listed.strip().splitlines()) == len(cli.get_command(None, "experiment").commands)


def _options(command):
    """(option, help text) of every option of a command and of each subcommand of a group."""
    if isinstance(command, click.Group):
        for name in command.list_commands(None):
            yield from _options(command.get_command(None, name))
        return
    ctx = click.Context(command)
    for param in command.get_params(ctx):
        if isinstance(param, click.Option) and "--help" not in param.opts:
            yield param, (param.get_help_record(ctx) or ("", ""))[1]


@pytest.mark.parametrize("name", sorted(COMMANDS))
def test_help_shows_every_default(name):
    """Every option that takes a value says what it is when not given (flags are off)."""
    command = cli.get_command(None, name)
    missing = [p.opts[0] for p, text in _options(command) if not (p.is_flag and not p.secondary_opts)
               and "[default:" not in text]
    assert not missing, missing


def test_parameter_defaults_are_the_papers_in_its_units():
    text = " ".join(CliRunner().invoke(cli, ["simulate", "--help"]).output.split())
    for option, default in (("--force-n FLOAT F_d, desired grasp force [N]", "4"), ("--mu FLOAT", "0.4"),
                            ("--lambda-mm-per-n FLOAT", "0.25"), ("--dgamma-deg FLOAT", "0.25"),
                            ("--window INTEGER", "30"), ("--seed INTEGER", "0"), ("--plant [sdh2|ideal]", "sdh2")):
        assert re.search(re.escape(option) + r"(?:(?! --).)*?\[default: " + re.escape(default) + r"\]", text), option


# ----------------------------------------------------------------- near misses, hints


@pytest.mark.parametrize("args, hint", [
    (["simulate", "--force", "4"], "Did you mean --force-n 4?"),
    (["simulate", "--force=4"], "Did you mean --force-n 4?"),
    (["simulate", "-o", "x.mcap", "--force", "3.5"], "Did you mean --force-n 3.5?"),
    (["fit", "run.mcap", "--force", "0.7"], "Did you mean --force-per-count-mn 0.7?"),
    (["simulate", "--lamda-mm-per-n", "1"], "'--lambda-mm-per-n'"),
    (["simulate", "--lambda", "1"], "'--lambda-mm-per-n'"),
    (["simulate", "--windw", "20"], "'--window'"),
    (["sweep", "--dgamma", "1"], "'--dgamma-deg'"),
    (["report", "--pad", "3,5"], "'--pads'"),
    (["simulat"], "Did you mean 'simulate'?"),
])
def test_near_misses_say_what_was_meant(args, hint):
    result = CliRunner().invoke(cli, args)
    assert result.exit_code == 2 and hint in result.output, result.output


@pytest.mark.parametrize("args", [
    ["simulate", "--object", "elipse"],
    ["sweep", "--object", "elipse"],
    ["experiment", "claim", "--objects", "circle,elipse"],
])
def test_an_unknown_object_suggests_the_closest(tmp_path, args):
    result = CliRunner().invoke(cli, [*args, "-o", str(tmp_path / "out")])
    assert result.exit_code == 2 and "unknown object 'elipse' (did you mean ellipse?)" in result.output, result.output


def test_an_option_error_names_the_commands_own_flag(tmp_path):
    result = CliRunner().invoke(cli, ["sweep", "--object", "circle", "--scheduler", "nowhere", "-o", str(tmp_path)])
    assert result.exit_code == 2 and "Error: --scheduler: 'nowhere': not a scheduler address" in result.output
    result = CliRunner().invoke(cli, ["experiment", "claim", "--objects", ",", "-o", str(tmp_path / "c")])
    assert result.exit_code == 2 and "Error: --objects: no object named" in result.output


# ------------------------------------------------------------------ the error mapping


def test_library_errors_map_to_one_line_and_the_right_exit_status():
    cases = [(ParameterError("force_target_n (F_d) must be > 0", field="force_n"), UsageFailure,
              "--force-n: force_target_n"),
             (ParameterError("dt must be > 0", field="plant.dt_ms"), UsageFailure, "[plant] dt_ms: dt"),
             (ObjectError("'2x2': width and height", field="size"), UsageFailure, "--size: '2x2'"),
             (ObjectFileError("bow.json: outline is self-intersecting", field="object", path="bow.json"), DataError,
              "bow.json:"),
             (ConfigError("unknown key", path="run.toml", key="force"), UsageFailure, "run.toml: force: unknown key"),
             (GridError("grid cell x: bad", key="window"), UsageFailure, "grid cell"),
             (GridError("'x': not a scheduler address", field="scheduler"), UsageFailure, "--scheduler: 'x'"),
             (RecordingError("run.mcap: not an MCAP file", path="run.mcap"), DataError, "run.mcap"),
             (SelectionError("run.mcap: several topics; choose one", path="run.mcap", field="joint_topic"),
              UsageFailure, "run.mcap: several"),
             (MissingTopicError("run.mcap: no JointState topic", path="run.mcap", msgtype="x"), DataError, "run.mcap"),
             (OutputError("x exists", path="x", exists=True), DataError, "x exists"),
             (SweepError("no workers"), DataError, "no workers"),
             (ReplayError("no display"), DataError, "no display"),
             (OSError(28, "No space left on device", "out.mcap"), DataError, "out.mcap: No space left on device")]
    for exc, kind, text in cases:
        mapped = to_click(exc)
        assert type(mapped) is kind and mapped.format_message().startswith(text), (exc, mapped.format_message())
        assert mapped.exit_code == (2 if kind is UsageFailure else 1)
    assert flag_of("lambda_mm_per_n") == "--lambda-mm-per-n" and flag_of("sensor.noise_counts") == "[sensor] noise_counts"
    with pytest.raises(TypeError):
        to_click(ValueError("a programming error stays a traceback"))
    assert issubclass(UsageFailure, click.ClickException)


def test_inside_a_command_the_hints_name_its_own_options():
    @click.command()
    @click.option("--joint-topic")
    @click.option("--force", is_flag=True)
    def command(joint_topic, force):
        selection = SelectionError("r.mcap: several JointState topics: /a, /b; choose one", field="joint_topic",
                                   value="/a")
        assert to_click(selection).format_message().endswith("choose one with --joint-topic /a")
        assert to_click(OutputError("x exists", exists=True)).format_message() == "x exists (use --force to overwrite)"
        assert to_click(ParameterError("m", field="joint_stiffness_nm_per_rad")).format_message() == \
            "joint_stiffness_nm_per_rad: m"  # no such option: the field as it is
        click.echo("ok")

    assert CliRunner().invoke(command, []).output == "ok\n"


def _library_error_classes():
    """Every exception class defined in the package's source (by its syntax, without importing)."""
    for path in sorted(PACKAGE.rglob("*.py")):
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            if isinstance(node, ast.ClassDef):
                bases = [ast.unparse(b) for b in node.bases]
                if any(b.endswith(("Error", "Exception", "ClickException")) for b in bases):
                    yield path.relative_to(PACKAGE).as_posix(), node.name


#: exception classes that are not library errors, and why they live where they do
NOT_LIBRARY_ERRORS = {
    ("cli/common.py", "DataError"): "the command line's click exception of exit status 1",
    ("cli/common.py", "UsageFailure"): "the command line's click exception of exit status 2",
    ("recording/cdr_layout.py", "Unsupported"): "control flow inside the encoder compiler; never leaves it",
}


def test_every_error_class_is_in_errors_py_and_in_its_exit_table():
    found = set(_library_error_classes())
    outside = {c for c in found if c[0] != "errors.py"} - set(NOT_LIBRARY_ERRORS)
    assert not outside, f"error classes outside tactile_cli/errors.py: {sorted(outside)}"
    classes = [getattr(errors, name) for where, name in found if where == "errors.py"]
    assert {c for c in classes if issubclass(c, TactileError)} == set(errors.EXIT_STATUS)
    table = dict(re.findall(r"^:class:`(\w+)`.*?\s(\d)$", errors.__doc__, re.M))
    assert {getattr(errors, name): int(code) for name, code in table.items()} == errors.EXIT_STATUS


def test_errors_take_one_constructor_order_and_pickle_with_their_fields():
    for cls in errors.EXIT_STATUS:
        exc = cls("what is wrong", field="window", path="run.toml", key="k")
        back = pickle.loads(pickle.dumps(exc))
        assert type(back) is cls and str(back) == str(exc)
        assert (back.field, back.path, back.key) == ("window", "run.toml", "k")
    assert str(ConfigError("unknown key", path="run.toml", key="x")) == "run.toml: x: unknown key"
    assert pickle.loads(pickle.dumps(SelectionError("m", field="pads", value="3,5"))).value == "3,5"
    assert OutputError("m").exists is False and OutputError("m", exists=True).exists
    with pytest.raises(TypeError):
        OutputError("m", nonsense=1)


#: scripts (``python -m ...``) whose texts name their own arguments
SCRIPTS = ("experiment/calibrate.py",)
_FLAG = re.compile(r"(?<![\w-])--[a-z][a-z-]+")


def _docstrings(tree):
    return {id(node.body[0].value) for node in ast.walk(tree)
            if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)) and node.body
            and isinstance(node.body[0], ast.Expr) and isinstance(node.body[0].value, ast.Constant)}


def test_library_messages_never_name_a_flag():
    """Texts outside the command line (errors, warnings, views) speak of option keys, never
    of ``--flags`` (a text that is a flag and nothing else declares a script's argument)."""
    found = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        where = path.relative_to(PACKAGE).as_posix()
        if where.startswith("cli/") or where in SCRIPTS:
            continue
        tree = ast.parse(path.read_text(encoding="utf-8"))
        docs = _docstrings(tree)
        parts = {id(v) for node in ast.walk(tree) if isinstance(node, ast.JoinedStr) for v in node.values}
        for node in ast.walk(tree):
            if isinstance(node, ast.JoinedStr):  # an f-string as a whole: its texts around {}
                text = "{}".join(v.value if isinstance(v, ast.Constant) else "" for v in node.values)
            elif isinstance(node, ast.Constant) and isinstance(node.value, str) and id(node) not in docs | parts:
                text = node.value
            else:
                continue
            if "python -m " in text:  # a script's command line, named as the source of a figure
                continue
            if _FLAG.search(text) and not _FLAG.fullmatch(text.strip()):
                found[where] = found.get(where, 0) + 1
    assert found == {}, found


# ------------------------------------------------------------------------ imports


def test_building_the_command_line_loads_no_heavy_package():
    """``tactile --help`` and ``--version`` load click and the light modules only."""
    code = ("import sys, tactile_cli.cli; print(sorted(m for m in ('numpy', 'scipy', 'mcap', 'rerun', 'matplotlib', "
            "'pymunk', 'tactile_cli.recording', 'tactile_cli.views') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_fit_report_and_replay_do_not_load_the_simulator_or_the_viewers():
    modules = ", ".join(f"tactile_cli.cli.{module}" for module, _, _ in COMMANDS.values())
    code = (f"import sys, {modules}; "
            "print(sorted(m for m in ('pymunk', 'rerun', 'matplotlib', 'distributed', 'scipy.stats') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


# ----------------------------------------------------------- stdout full or closed


@pytest.mark.skipif(not os.path.exists("/dev/full"), reason="needs /dev/full")
@pytest.mark.parametrize("args, what", [(["--version"], "the version"), (["--help"], "the help"),
                                        (["fit", "--help"], "the help"), (["experiment", "claim", "--help"], "the help")])
def test_help_and_version_into_a_full_stdout_say_so_in_one_line(args, what):
    with open("/dev/full", "w") as full:
        proc = subprocess.run([sys.executable, "-m", "tactile_cli", *args], stdout=full, stderr=subprocess.PIPE,
                              text=True)
    assert proc.returncode == 1
    assert proc.stderr == f"Error: cannot write {what} to stdout: No space left on device\n"


def test_help_into_a_closed_pipe_exits_quietly():
    proc = subprocess.Popen([sys.executable, "-m", "tactile_cli", "simulate", "--help"], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE)
    proc.stdout.close()
    _, err = proc.communicate(timeout=60)
    assert b"Traceback" not in err


@pytest.mark.parametrize("sig", ["SIGINT", "SIGTERM", "SIGHUP"])
def test_a_stop_signal_in_any_command_removes_its_temporary_file_and_exits_128_plus_n(tmp_path, sig):
    """What `timeout` and batch schedulers send, during `fit -o` or `replay --save`: the
    output is absent, so is the temporary file, and the exit says which signal."""
    import signal as signals

    from tactile_cli.cli.common import handle_errors
    from tactile_cli.files import AtomicFile

    number = getattr(signals, sig)

    @click.command()
    @handle_errors
    def writing():
        with AtomicFile(tmp_path / "out.json", text=True) as f:
            f.write("{")
            os.kill(os.getpid(), number)  # arrives while the file is being written
            f.write("}")

    result = CliRunner().invoke(writing, [])
    assert result.exit_code == 128 + number, result.output
    assert result.output.strip() == f"interrupted ({sig})"
    assert list(tmp_path.iterdir()) == []
