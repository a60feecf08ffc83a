"""Bad input and faults of `tactile simulate`: one clear line, the right exit status, nothing lost."""

import json
import os
import signal
import subprocess
import sys
import time

import pytest
from click.testing import CliRunner

from tactile_cli.cli import cli
from tactile_cli.recording import read_recording


def invoke(*args):
    return CliRunner().invoke(cli, ["simulate", "--quiet", *args])


def one_error_line(result):
    lines = [line for line in result.output.splitlines() if line.strip()]
    assert "Traceback" not in result.output
    return lines[-1]


@pytest.mark.parametrize("points, text", [
    ([[0, 0], [10, 0]], "at least 3 points"),
    ([[0, 0], [10, 10], [10, 0], [0, 10]], "self-intersecting"),
    ([[0, 0], [20, 0], [5, 5], [0, 20]], "not convex"),
    ("nonsense", "list of [x, y]"),
])
def test_bad_object_files_are_bad_data(tmp_path, points, text):
    f = tmp_path / "shape.json"
    f.write_text(json.dumps({"points": points}))
    result = invoke("--object", str(f), "-o", str(tmp_path / "x.mcap"))
    assert result.exit_code == 1, result.output
    assert text in one_error_line(result) and "shape.json" in result.output
    assert not (tmp_path / "x.mcap").exists()


def test_object_file_that_is_not_json(tmp_path):
    f = tmp_path / "shape.json"
    f.write_text("{{{")
    result = invoke("--object", str(f), "-o", str(tmp_path / "x.mcap"))
    assert result.exit_code == 1 and "not a JSON object file" in result.output


@pytest.mark.parametrize("args, text", [
    (["--force-n", "-1"], "force_target_n"),
    (["--mu", "0"], "mu"),
    (["--lambda-mm-per-n", "0"], "lambda"),
    (["--window", "1"], "window"),
    (["--dgamma-deg", "0"], "dgamma"),
    (["--protocol", "+5c,-95"], "beyond"),
    (["--protocol", "left"], "protocol"),
    (["--object", "missing.json"], "does not exist"),
    (["--config", "missing.toml"], "no such file"),
])
def test_bad_parameters_are_usage_errors(tmp_path, args, text):
    result = invoke(*args, "-o", str(tmp_path / "x.mcap"))
    assert result.exit_code == 2, result.output
    assert text in result.output and "Traceback" not in result.output
    assert not (tmp_path / "x.mcap").exists()


def test_config_file_sets_parameters(tmp_path):
    cfg = tmp_path / "run.toml"
    cfg.write_text('object = "circle"\nprotocol = "+1c,0"\nforce_n = 3.5\nseed = 2\n')
    out = tmp_path / "c.mcap"
    result = CliRunner().invoke(cli, ["simulate", "-q", "--config", str(cfg), "-o", str(out)])
    assert result.exit_code == 0, result.output
    run = read_recording(out).metadata["tactile.run"]
    assert run["object"] == "circle" and run["seed"] == "2" and float(run["controller.force_target_n"]) == 3.5


def test_unwritable_output_folder(tmp_path):
    if os.geteuid() == 0:
        pytest.skip("root can write anywhere")
    d = tmp_path / "ro"
    d.mkdir()
    d.chmod(0o500)
    result = invoke("-o", str(d / "x.mcap"))
    assert result.exit_code == 2 and "not writable" in result.output


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM, signal.SIGHUP])
def test_a_stop_signal_finishes_the_recording_and_exits_128_plus_n(tmp_path, sig):
    """Ctrl-C, and what timeout, batch schedulers and docker stop send."""
    out = tmp_path / "long.mcap"
    # a slow turn: thousands of iterations, so the run is still going when interrupted
    cmd = [sys.executable, "-m", "tactile_cli", "simulate", "--object", "circle", "--dgamma-deg", "0.01", "--patience", "100000",
           "--protocol", "+5c,-5c,+5,0", "--max-iterations", "2000", "--plant", "ideal", "-o", str(out)]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 60
    while time.time() < deadline and not list(tmp_path.glob(".long.mcap.*.part")):
        time.sleep(0.05)
    time.sleep(2.0)  # the blind grasp, then iterations (the ideal plant: the cheaper steps)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 128 + sig, err
    assert "interrupted" in err and "Traceback" not in err
    rec = read_recording(out)
    assert rec.metadata["tactile.status"]["complete"] == "false"
    assert rec.metadata["tactile.status"]["reason"] == "interrupted"
    assert len(rec.steps) > 10 and len(rec.measurements) >= len(rec.steps) - 1


def test_an_interrupted_run_does_not_replace_the_recording_it_was_forced_over(tmp_path):
    """--force over a recording, then Ctrl-C: the old file stays, the run so far beside it."""
    out = tmp_path / "long.mcap"
    out.write_bytes(b"a complete recording")
    cmd = [sys.executable, "-m", "tactile_cli", "simulate", "--object", "circle", "--dgamma-deg", "0.01", "--patience",
           "100000", "--protocol", "+5c,-5c,+5,0", "--max-iterations", "2000", "--plant", "ideal", "--force", "-o", str(out)]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 60
    while time.time() < deadline and not list(tmp_path.glob(".long.mcap.*.part")):
        time.sleep(0.05)
    time.sleep(2.0)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 128 + signal.SIGINT, err
    assert out.read_bytes() == b"a complete recording"
    (part,) = tmp_path.glob(".long.mcap.*.part")
    assert str(part) in err and f"{out} is left as it was" in err and "Traceback" not in err
    rec = read_recording(part)
    assert rec.metadata["tactile.status"]["reason"] == "interrupted" and len(rec.steps) > 10


def test_diverged_physics_ends_the_run_with_that_reason(tmp_path, monkeypatch):
    from tactile_cli.plant import world as plant_module
    from tactile_cli.model.objects import make_object
    from tactile_cli.run.config import RunConfig, parse_protocol
    from tactile_cli.model.outcomes import Termination
    from tactile_cli.run.runner import simulate

    from tactile_cli.run import runner as runner_module

    calls = {"n": 0, "grasped": False}
    grasp = runner_module.blind_grasp

    def blind_grasp(*args, **kwargs):  # the manipulation starts when it returns
        out = grasp(*args, **kwargs)
        calls["grasped"] = True
        return out

    def finite(self):  # the physics diverges at the 5th check of the manipulation
        calls["n"] += calls["grasped"]
        return calls["n"] < 5

    monkeypatch.setattr(runner_module, "blind_grasp", blind_grasp)
    monkeypatch.setattr(plant_module.Plant, "finite", finite)
    summary = simulate(RunConfig(make_object("circle"), protocol=parse_protocol("+5c"), profile="ideal"),
                       tmp_path / "d.mcap")
    assert summary.ended.termination is Termination.DIVERGED and not summary.complete
    rec = read_recording(tmp_path / "d.mcap")
    assert rec.complete and rec.metadata["tactile.status"]["reason"] == Termination.DIVERGED.text
    assert 1 <= len(rec.steps) <= 5  # one check per iteration: the steps before the fault are kept
