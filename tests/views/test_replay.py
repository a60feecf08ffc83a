"""Tests of tactile_cli.replay and the ``tactile replay`` command (no display, no network).

The .rrd files are read back with rerun's own reader (``rerun.chunk.RrdReader``).
"""

from __future__ import annotations

import os
import pathlib
import subprocess
import sys

import numpy as np
import pytest
from click.testing import CliRunner

os.environ.setdefault("CI", "true")  # rerun writes no analytics files under CI

rr = pytest.importorskip("rerun")
from tests.helpers.rrd import Rrd  # noqa: E402

from tests.helpers.cli import calibration  # noqa: E402
from tactile_cli.offline.fit import fit_recording  # noqa: E402
from tactile_cli.cli.replay import replay as replay_command  # noqa: E402
from tactile_cli.recording import RecordingWriter, read_recording  # noqa: E402
from tactile_cli.model.records import Ending, RunStatus  # noqa: E402
from tactile_cli.views import replay_viewer as replay  # noqa: E402

SAMPLE = pathlib.Path(__file__).resolve().parents[2] / "recordings" / "ellipse.mcap"

PER_ITERATION = (
    "world/hand/f1/links", "world/hand/f1/pad", "world/hand/f2/links", "world/hand/f2/pad",
    "world/object/outline", "world/contacts/current", "world/contacts/trace",
    "world/targets/p_star", "world/targets/p_next", "world/forces", "world/circles",
    "object/mapped/f1", "object/mapped/f2", "object/mapped/current", "object/circles",
    "pads/f1", "pads/f2",
    "series/force/F_k", "series/force/F_d", "series/force/f1", "series/force/f2",
    "series/gamma/estimated", "series/gamma/target", "series/gamma/true", "series/gamma/paper",
    "series/radius/f1", "series/radius/f2",
    "series/mode/segment", "series/mode/use_curvatures", "series/mode/stage",
)
STATIC = ("world", "world/axes", "object", "object/axes", "object/truth_outline", "info")
TRUTH_ONLY = ("world/object/outline", "object/truth_outline", "series/gamma/true",
              "series/radius/true_f1", "series/radius/true_f2")


@pytest.fixture(scope="module")
def recording():
    return read_recording(SAMPLE)


@pytest.fixture(scope="module")
def rrd(recording, tmp_path_factory):
    path = replay.save_rrd(recording, tmp_path_factory.mktemp("rrd") / "ellipse.rrd")
    return Rrd(path)


def test_save_rrd_writes_the_expected_entities_and_timelines(rrd):
    missing = [p for p in PER_ITERATION + STATIC if p not in rrd.paths]
    assert not missing
    assert {"iteration", "sim_time"} <= rrd.timelines()
    assert rrd.rows("events/segments") > 0


def test_per_iteration_entities_have_one_row_per_iteration(rrd, recording):
    n = len(recording.steps)
    assert n == len(recording.measurements) > 100
    counts = {p: rrd.rows(p) for p in PER_ITERATION}
    assert counts == {p: n for p in PER_ITERATION}


def test_iteration_timeline_follows_the_steps(rrd, recording):
    iterations = rrd.column("series/force/F_k", "iteration")
    assert sorted(iterations) == [s.iteration for s in recording.steps]
    values = rrd.column("series/force/F_k", "Scalars:scalars")
    np.testing.assert_allclose(np.ravel(values), [s.force_n for s in recording.steps])


def test_pad_images_are_13_by_6_texel_forces(rrd, recording):
    tensors = rrd.column("pads/f1", "Tensor:data")
    assert len(tensors) == len(recording.measurements)
    force_per_count = float(recording.metadata["tactile.sensor"]["force_per_count_n"])
    for row in (tensors[0], tensors[-1]):
        (tensor,) = row
        assert tensor["shape"] == [13, 6]
        assert tensor["names"] == ["y (0 = tip)", "x"]
    (last,) = tensors[-1]
    values = np.asarray(last["buffer"][1] if isinstance(last["buffer"], tuple) else last["buffer"])
    expected = recording.measurements[-1].texels1.ravel() * force_per_count
    np.testing.assert_allclose(np.ravel(values).astype(float), expected, rtol=1e-6)


def test_world_and_object_frames_are_static_and_mirrored(rrd):
    for root in ("world", "object"):
        scales = rrd.column(root, "Transform3D:scale", static=True)
        assert scales == [[[1.0, -1.0, 1.0]]]
    assert "world" not in rrd.temporal and "object" not in rrd.temporal


def test_segment_boundaries_are_logged(rrd, recording):
    texts = [t for row in rrd.column("events/segments", "TextLog:text") for t in row]
    segments = {s.segment for s in recording.steps}
    assert len(texts) == 2 * len(segments)
    assert sum("starts" in t for t in texts) == len(segments)
    assert any("with local curvatures" in t for t in texts)
    assert any("without local curvatures" in t for t in texts)


def test_online_circles_follow_the_controller_record(rrd, recording):
    centers = rrd.column("world/circles", "Ellipses2D:centers")
    used = [sum(np.isfinite(f.center_w_m).all() for f in s.fits) for s in recording.steps]
    assert [len(c or ()) for c in centers] == used
    assert sum(used) > 0  # the curvature segments use circles


def test_save_rrd_with_an_offline_fit(recording, tmp_path):
    meta = recording.metadata
    result = fit_recording(recording.measurements, *calibration(meta), method="rolling")
    out = replay.save_rrd(recording, tmp_path / "fit.rrd", fit_result=result)
    assert out == tmp_path / "fit.rrd"
    rrd = Rrd(out)
    assert rrd.rows("object/circles") == len(result.iterations)
    labels = [lab for row in rrd.column("object/circles", "Ellipses2D:labels") for lab in (row or ())]
    assert labels and all("offline rolling" in lab for lab in labels)
    (info,) = rrd.column("info", "TextDocument:text", static=True)
    assert "offline rolling" in info[0]


def test_save_is_complete_or_absent(recording, tmp_path, monkeypatch):
    out = tmp_path / "run.rrd"
    replay.save_rrd(recording, out)
    assert out.stat().st_size > 0 and sorted(os.listdir(tmp_path)) == ["run.rrd"]

    def boom(*args, **kwargs):
        raise RuntimeError("interrupted")

    monkeypatch.setattr(replay, "log_recording", boom)
    with pytest.raises(RuntimeError):
        replay.save_rrd(recording, tmp_path / "broken.rrd")
    assert sorted(os.listdir(tmp_path)) == ["run.rrd"]


def _write_without_truth(recording, path: pathlib.Path, n: int, steps: bool = True) -> pathlib.Path:
    meta = recording.metadata
    with RecordingWriter(path, metadata={k: meta[k] for k in ("tactile.run", "tactile.sensor", "tactile.hand")}) \
            as writer:
        for k in range(n):
            writer.write_measurement(recording.measurements[k])
            if steps:
                writer.write_step(recording.steps[k])
        writer.close(RunStatus(True, Ending.COMPLETE, n))
    return path


def test_recording_without_truth_replays_without_the_object(recording, tmp_path):
    source = read_recording(_write_without_truth(recording, tmp_path / "notruth.mcap", 40))
    assert not source.truth and len(source.steps) == 40
    rrd = Rrd(replay.save_rrd(source, tmp_path / "notruth.rrd"))
    assert not [p for p in TRUTH_ONLY if p in rrd.paths]
    for path in ("world/hand/f1/links", "world/contacts/current", "object/mapped/f1", "pads/f2",
                 "series/gamma/estimated"):
        assert rrd.rows(path) == 40


def test_measurements_only_with_an_offline_fit_shows_the_offline_contacts(recording, tmp_path):
    source = read_recording(_write_without_truth(recording, tmp_path / "hand.mcap", 40, steps=False))
    assert not source.steps
    meta = source.metadata
    result = fit_recording(source.measurements, *calibration(meta))
    rrd = Rrd(replay.save_rrd(source, tmp_path / "hand.rrd", fit_result=result))
    assert rrd.rows("world/hand/f1/links") == rrd.rows("pads/f1") == 40
    assert rrd.rows("world/contacts/current") == sum(it.obs is not None for it in result.iterations) > 0
    assert "world/targets/p_star" not in rrd.paths  # targets come from the controller only
    assert sorted(rrd.column("pads/f1", "iteration")) == list(range(40))


def test_view_bounds_hold_the_hand_and_mirror_y(recording):
    from tactile_cli.views.replay_layout import _bounds

    pts = np.array([[0.0, 0.0], [0.066, 0.0], [0.02, 0.15]])
    (x0, x1), (y0, y1) = _bounds(pts, 0.01)
    assert (x0, x1) == pytest.approx((-0.01, 0.076))
    assert (y0, y1) == pytest.approx((-0.16, 0.01))  # the 2D view is y-down: W's y is mirrored
    assert _bounds(np.full((2, 2), np.nan), 0.01) == ([-0.01, 0.01], [-0.01, 0.01])


# ----------------------------------------------------------------------------- command


def test_command_saves_and_refuses_to_overwrite(tmp_path):
    out = tmp_path / "out.rrd"
    runner = CliRunner()
    result = runner.invoke(replay_command, [str(SAMPLE), "--save", str(out)], catch_exceptions=False)
    assert result.exit_code == 0, result.output
    assert out.exists() and str(out) in result.stdout
    assert Rrd(out).rows("pads/f1") == len(read_recording(SAMPLE).measurements)
    again = runner.invoke(replay_command, [str(SAMPLE), "--save", str(out)])
    assert again.exit_code == 2 and "exists" in again.stderr and "--save" in again.stderr
    forced = runner.invoke(replay_command, [str(SAMPLE), "--save", str(out), "--force"])
    assert forced.exit_code == 0
    missing_dir = runner.invoke(replay_command, [str(SAMPLE), "--save", str(tmp_path / "no" / "x.rrd")])
    assert missing_dir.exit_code == 2 and "does not exist" in missing_dir.stderr


def test_command_without_display_points_at_save(monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    monkeypatch.setattr(sys, "platform", "linux")
    monkeypatch.setattr(rr, "spawn", lambda *a, **k: pytest.fail("viewer spawned"))
    result = CliRunner().invoke(replay_command, [str(SAMPLE)])
    assert result.exit_code == 1
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "no display" in lines[0] and "--save OUT.rrd" in lines[0]
    assert "Traceback" not in result.output


def test_spawn_failure_is_a_replay_error(recording, monkeypatch):
    monkeypatch.setenv("DISPLAY", ":99")
    monkeypatch.setattr(replay, "display_problem", lambda: None)

    def fail(*args, **kwargs):
        raise RuntimeError("rerun viewer not found")

    monkeypatch.setattr(replay, "launch_viewer", fail)
    with pytest.raises(replay.ReplayError, match="did not start") as err:
        replay.spawn(recording)
    assert err.value.field == "save_path"  # the command line names its --save as the way out


def test_a_dead_x_server_is_one_line_at_once(monkeypatch, tmp_path):
    """DISPLAY names a server that is not there: no viewer, no wait, no traceback."""
    import time

    monkeypatch.setenv("DISPLAY", ":93")
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    monkeypatch.setattr(sys, "platform", "linux")
    monkeypatch.setattr(replay, "launch_viewer", lambda *a, **k: pytest.fail("viewer spawned"))
    t = time.monotonic()
    result = CliRunner().invoke(replay_command, [str(SAMPLE)])
    assert time.monotonic() - t < 10
    assert result.exit_code == 1 and "Traceback" not in result.output
    (line,) = result.stderr.strip().splitlines()
    assert "$DISPLAY=:93 does not answer" in line and "--save OUT.rrd" in line


def test_a_live_x_server_is_recognised(monkeypatch, tmp_path):
    import socket

    sock_path = tmp_path / "X7"
    server = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    server.bind(str(sock_path))
    server.listen(1)
    try:
        monkeypatch.setattr(sys, "platform", "linux")
        monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
        monkeypatch.setenv("DISPLAY", f"{sock_path}:7")
        assert replay.display_problem() is None
    finally:
        server.close()


def test_the_viewer_listens_on_localhost_only(monkeypatch):
    import rerun_bindings

    calls = []
    monkeypatch.setattr(rerun_bindings, "spawn", lambda **kw: calls.append(kw))
    replay.launch_viewer(9999)
    (kw,) = calls
    assert kw["port"] == 9999 and kw["extra_args"] == ["--bind", "127.0.0.1"]


def test_finger_colours_are_f1_orange_and_f2_blue_everywhere(rrd):
    from tactile_cli.views.replay import FINGER_COLORS

    orange, blue = FINGER_COLORS.tolist()
    assert orange[0] > orange[2] and blue[2] > blue[0]
    for i, colour in ((1, orange), (2, blue)):
        (links,) = rrd.column(f"world/hand/f{i}/links", "LineStrips2D:colors", static=True)
        (mapped,) = rrd.column(f"object/mapped/f{i}", "Points2D:colors", static=True)
        assert _rgb(links[0]) == _rgb(mapped[0]) == tuple(colour)
    current = rrd.column("world/contacts/current", "Points2D:colors")
    assert any(row and [_rgb(c) for c in row] == [tuple(orange), tuple(blue)] for row in current)


def _rgb(packed: int) -> tuple[int, int, int]:
    return (packed >> 24) & 255, (packed >> 16) & 255, (packed >> 8) & 255


def test_history_is_linear_in_the_run_length(rrd, recording):
    """One segment / one point per row (the views accumulate them), not the whole history again."""
    n = len(recording.steps)
    strips = rrd.column("world/contacts/trace", "LineStrips2D:strips")
    assert len(strips) == n and all(len(s) <= 2 for row in strips for s in (row or []))
    points = rrd.column("object/mapped/f1", "Points2D:positions")
    assert sum(len(row or []) for row in points) <= n


@pytest.mark.parametrize("kind", ["missing", "not mcap", "directory"])
def test_command_bad_input_is_one_line_naming_the_file(tmp_path, kind):
    path = tmp_path / "run.mcap"
    if kind == "not mcap":
        path.write_text("hello")
    elif kind == "directory":
        path.mkdir()
    result = CliRunner().invoke(replay_command, [str(path), "--save", str(tmp_path / "x.rrd")])
    assert result.exit_code == 1
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and str(path) in lines[0]
    assert not (tmp_path / "x.rrd").exists()


def test_command_help_has_an_example():
    result = CliRunner().invoke(replay_command, ["--help"])
    assert result.exit_code == 0
    assert "tactile replay ellipse.mcap --save ellipse.rrd" in result.output


def test_only_replay_imports_rerun():
    code = ("import sys, tactile_cli.cli, tactile_cli.cli.replay, tactile_cli.offline.fit, "
            "tactile_cli.recording, tactile_cli.views.table1, tactile_cli.views.fit; print('rerun' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


# ----------------------------------------------------------------------------- streamed from the file


def _same_rrd(a: Rrd, b: Rrd) -> None:
    assert a.paths == b.paths
    assert {p: a.rows(p) for p in a.temporal} == {p: b.rows(p) for p in b.temporal}
    for path, name in (("series/force/F_k", "Scalars:scalars"), ("series/gamma/true", "Scalars:scalars"),
                       ("world/circles", "Ellipses2D:centers"), ("object/circles", "Ellipses2D:labels"),
                       ("pads/f2", "iteration"), ("events/segments", "TextLog:text")):
        assert a.column(path, name) == b.column(path, name), path
    assert a.column("info", "TextDocument:text", static=True) == b.column("info", "TextDocument:text", static=True)


def test_a_replay_streamed_from_the_file_holds_what_the_whole_one_holds(rrd, tmp_path):
    done = replay.save_replay(SAMPLE, tmp_path / "streamed.rrd")
    assert done.target == tmp_path / "streamed.rrd" and not done.warnings
    _same_rrd(Rrd(done.target), rrd)


def test_a_streamed_replay_with_an_offline_fit_computes_it_on_the_way(recording, tmp_path):
    result = fit_recording(recording.measurements, *calibration(recording.metadata), method="tangent", window=20)
    whole = Rrd(replay.save_rrd(recording, tmp_path / "whole.rrd", fit_result=result))
    streamed = Rrd(replay.save_replay(SAMPLE, tmp_path / "streamed.rrd",
                                      fit=replay.OfflineFit("tangent", 20)).target)
    _same_rrd(streamed, whole)
    assert all("offline tangent" in lab for row in streamed.column("object/circles", "Ellipses2D:labels")
               for lab in (row or ()))


def test_a_streamed_replay_of_a_recording_without_steps(recording, tmp_path):
    path = _write_without_truth(recording, tmp_path / "hand.mcap", 40, steps=False)
    whole = Rrd(replay.save_rrd(read_recording(path), tmp_path / "whole.rrd"))
    streamed = Rrd(replay.save_replay(path, tmp_path / "streamed.rrd").target)
    _same_rrd(streamed, whole)
    assert sorted(streamed.column("pads/f1", "iteration")) == list(range(40))


def test_a_streamed_replay_names_what_the_recording_misses(tmp_path):
    from tests.helpers import samples as S
    from tests.helpers.mutate import rewrite

    # cut at the stamp of the step a third of the way (a simulated run logs an iteration's
    # messages at its step's stamp): the iterations before it are what the copy holds
    steps = S.log_times(SAMPLE, S.STEP)
    n, kept = len(steps), len(steps) // 3
    cut = rewrite(SAMPLE, tmp_path / "cut.mcap", lambda topic, t, data: data if t < steps[kept] else None)
    assert S.count(cut, S.STEP) == kept
    done = replay.save_replay(cut, tmp_path / "cut.rrd")
    text = f"holds {kept} of the {n} iterations its tactile.status names: iterations {kept}-{n - 1} missing"
    assert text in done.warnings
    ((info,),) = Rrd(done.target).column("info", "TextDocument:text", static=True)
    assert f"- warning: {text}" in info


def test_a_streamed_replay_that_fails_leaves_no_file(tmp_path, monkeypatch):
    def boom(*args, **kwargs):
        raise RuntimeError("interrupted")

    monkeypatch.setattr(replay, "log_stream", boom)
    with pytest.raises(RuntimeError):
        replay.save_replay(SAMPLE, tmp_path / "broken.rrd")
    assert os.listdir(tmp_path) == []


_PEAK = """
import os, resource, sys
os.environ["CI"] = "true"
from tactile_cli.views.replay_viewer import save_replay
save_replay(sys.argv[1], sys.argv[2], force=True)
print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)
"""


def _peak_mib(recording_path, out) -> float:
    done = subprocess.run([sys.executable, "-c", _PEAK, str(recording_path), str(out)], capture_output=True,
                          text=True, check=True)
    return int(done.stdout.split()[-1]) / 1024


def _flat(tmp_path, n: int, within: float) -> None:
    from benchmarks.longrec import tiled_run

    short = tiled_run(SAMPLE, tmp_path / "short.mcap", 505)
    long = tiled_run(SAMPLE, tmp_path / "long.mcap", n)
    a, b = _peak_mib(short, tmp_path / "a.rrd"), _peak_mib(long, tmp_path / "b.rrd")
    assert b < within * a, (a, b)
    assert Rrd(tmp_path / "b.rrd").rows("pads/f1") == n


def test_a_streamed_replay_holds_no_more_for_a_run_four_times_as_long(tmp_path):
    _flat(tmp_path, 2020, 1.15)  # (read whole: about 29 MB more per 1,000 iterations)


@pytest.mark.slow
def test_a_streamed_replay_holds_no_more_for_a_run_thirty_times_as_long(tmp_path):
    _flat(tmp_path, 15_000, 1.5)


@pytest.mark.parametrize("command", ["replay", "fit"])
def test_replay_save_and_fit_rerun_hold_no_more_for_a_run_four_times_as_long(tmp_path, command):
    from benchmarks.long import run_tactile
    from benchmarks.longrec import tiled_run

    option = "--save" if command == "replay" else "--rerun"
    peaks = []
    for n in (505, 2020):
        run = tiled_run(SAMPLE, tmp_path / f"run{n}.mcap", n)
        _, mib, code = run_tactile(command, run, option, tmp_path / f"{n}.rrd")
        assert code == 0
        peaks.append(mib)
    assert peaks[1] < 1.15 * peaks[0], peaks
    assert Rrd(tmp_path / "2020.rrd").rows("object/circles") == 2020
