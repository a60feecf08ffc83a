"""The pairing rule at unequal rates, this tool's own pairing, and files that try to fool the reader."""

from __future__ import annotations

import dataclasses
import os
import pathlib
import subprocess
import sys

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap.writer import Writer as McapWriter

from tests.helpers import rosbags as fx
from tests.helpers.cli import invoke, strict_json
from tactile_cli.recording import RecordingWriter, read_recording
from tactile_cli.recording.cdr import encode_tactile
from tactile_cli.recording.fast import encode_joint_state
from tactile_cli.recording.schema import DRIVER_JOINT_ORDER, MSGDEFS, TYPE_JOINT_STATE, TYPE_TACTILE

SAMPLE = pathlib.Path(__file__).resolve().parents[2] / "recordings" / "ellipse.mcap"
MS = 1_000_000


@pytest.fixture(scope="module")
def sample():
    return read_recording(SAMPLE)


def _frames_and_joints(rng, n_joints, joint_period, frame_period, jitter):
    t0 = 10_000 * MS
    joints = t0 + np.arange(n_joints) * joint_period + rng.integers(-MS, MS, n_joints)
    n_frames = int((joints[-1] - t0) / frame_period) + 3
    frames = t0 - 7 * MS + np.arange(n_frames) * frame_period + rng.integers(-jitter, jitter, n_frames)
    return joints, frames


def _expected(joints, frames):
    """The documented rule, brute force: nearest frame within half the median period, each frame once."""
    period = np.median(np.diff(frames))
    best = {}
    for j, t in enumerate(joints):
        k = int(np.argmin(np.abs(frames - t)))
        d = abs(frames[k] - t)
        if d <= period / 2 and (k not in best or d < best[k][0]):
            best[k] = (d, j)
    return sorted((j, k) for k, (d, j) in best.items())


def _driver_file(tmp_path, sample, joints, frames, name):
    """Joint states at ``joints`` (sample j's joints) and frames at ``frames`` (sample k's texels)."""
    ms = sample.measurements
    ts = fx.typestore(False)
    msgs = []
    for j, t in enumerate(joints.tolist()):
        main, mimic = fx._joint_states(ts, False, t, ms[j % len(ms)].joints_rad, np.zeros(4), j)
        msgs += [("/joint_states", t, fx.JOINTS_TYPE, main), ("/joint_states", t, fx.JOINTS_TYPE, mimic)]
    for k, t in enumerate(frames.tolist()):
        m = ms[k % len(ms)]
        msgs.append((fx.TACTILE_TOPIC, t, fx.TACTILE_TYPE, fx._tactile(ts, False, t, m.texels1, m.texels2, k)))
    return fx.write(None, tmp_path / name, "mcap-cdr", messages=sorted(msgs, key=lambda x: x[1]))


@pytest.mark.parametrize("joint_hz, frame_hz", [(5, 30), (200, 30), (30, 30)])
def test_nearest_rule_at_unequal_rates(tmp_path, sample, joint_hz, frame_hz):
    rng = np.random.default_rng(joint_hz)
    joints, frames = _frames_and_joints(rng, 60 if joint_hz < 100 else 400, 1000 * MS // joint_hz,
                                        1000 * MS // frame_hz, 3 * MS)
    path = _driver_file(tmp_path, sample, joints, frames, f"r{joint_hz}")
    rec = read_recording(path, topics="measurements")
    expected = _expected(joints, frames)
    assert [(m.stamp_ns, m.tactile_stamp_ns) for m in rec.measurements] == \
        [(int(joints[j]), int(frames[k])) for j, k in expected]
    n = len(sample.measurements)
    for m, (j, k) in zip(rec.measurements, expected):
        np.testing.assert_array_equal(m.texels1, sample.measurements[k % n].texels1)
        np.testing.assert_array_equal(m.joints_rad, sample.measurements[j % n].joints_rad)
    dropped = len(joints) - len(expected)
    assert any(f"{dropped} of {len(joints)} joint states have no tactile frame" in w for w in rec.warnings) \
        == (dropped > 0)


def replay(sample, measurements):
    """The controller's step records of ``measurements`` with the sample's parameters and targets."""
    from tactile_cli.controller.step import ControllerState, Target, step
    from tactile_cli.recording import decode

    info = decode(sample.metadata)
    limit = int(info.run["max_iterations_per_segment"])
    state, out = ControllerState(), []
    for meas, recorded in zip(measurements, sample.steps):
        target = Target(recorded.gamma_target_rad, recorded.use_curvatures, recorded.segment, limit)
        state, cmd = step(state, meas, target, info.controller, info.hand, info.layout)
        out.append(cmd.record)
    return out


def _own_frames(sample, rng):
    """The sample's measurements as if each frame had been taken up to 30 ms before its joints."""
    return [dataclasses.replace(m, tactile_stamp_ns=m.stamp_ns - int(rng.integers(0, 30 * MS)))
            for m in sample.measurements]


def test_own_recording_pairs_as_the_controller_did(tmp_path, sample):
    """Frames on the sensor's clock (up to half a loop period old): read back as they were used,
    so fit's online check still agrees (a nearest rule would pair the wrong frames)."""
    ms = _own_frames(sample, np.random.default_rng(1))
    path = tmp_path / "own.mcap"
    with RecordingWriter(path, metadata=sample.metadata) as w:  # the steps of these frames: the pad
        for m, s, t in zip(ms, replay(sample, ms), sample.truth):  # model reads the frames' stamps
            w.write_measurement(m)
            w.write_step(s)
            w.write_truth(t)
    back = read_recording(path)
    assert [(m.stamp_ns, m.tactile_stamp_ns) for m in back.measurements] == [(m.stamp_ns, m.tactile_stamp_ns)
                                                                              for m in ms]
    check = strict_json(invoke("fit", path, "--format", "json").stdout)["online_check"]
    assert check["compared"] > 0 and check["agree"]


def test_a_frame_used_by_two_samples_is_read_for_both(tmp_path, sample):
    m0, m1 = sample.measurements[:2]
    twice = [dataclasses.replace(m0, tactile_stamp_ns=m0.stamp_ns - 5 * MS),
             dataclasses.replace(m1, texels1=m0.texels1, texels2=m0.texels2, tactile_stamp_ns=m0.stamp_ns - 5 * MS)]
    path = tmp_path / "twice.mcap"
    with RecordingWriter(path, metadata={}) as w:
        for m in twice:
            w.write_measurement(m)
    back = read_recording(path).measurements
    assert len(back) == 2 and back[1].tactile_stamp_ns == back[0].tactile_stamp_ns
    np.testing.assert_array_equal(back[1].texels1, m0.texels1)


def _copy_messages(src: pathlib.Path, dst: pathlib.Path, times: int = 2, edit=None) -> None:
    with open(src, "rb") as f, open(dst, "wb") as g:
        reader = make_reader(f)
        summary = reader.get_summary()
        w = McapWriter(g)
        w.start(profile="ros2", library="test")
        for m in reader.iter_metadata():
            w.add_metadata(m.name, m.metadata)
        schema_ids = {sid: w.register_schema(s.name, s.encoding, s.data) for sid, s in summary.schemas.items()}
        channels = {cid: w.register_channel(c.topic, c.message_encoding, schema_ids[c.schema_id])
                    for cid, c in summary.channels.items()}
        for schema, channel, message in reader.iter_messages(log_time_order=True):
            data = edit(channel.topic, message.data) if edit else message.data
            for _ in range(times):
                w.add_message(channels[channel.id], log_time=message.log_time, publish_time=message.log_time,
                              data=data)
        w.finish()


def test_every_message_twice_does_not_double_the_iterations(tmp_path, sample):
    path = tmp_path / "twice.mcap"
    _copy_messages(SAMPLE, path, times=2)
    rec = read_recording(path)
    assert len(rec.measurements) == len(rec.steps) == len(rec.truth) == len(sample.steps)
    report = strict_json(invoke("report", path, "--format", "json").stdout)
    assert sum(r["iterations"] for r in report) == len(sample.steps)
    assert any("repeated" in w for w in rec.warnings)


def test_counts_outside_twelve_bits_are_dropped_with_a_warning(tmp_path):
    """The writer refuses such counts, so the file is written by hand (as another tool might)."""
    stamps = [1_000_000_000 + k * 60 * MS for k in range(5)]
    bad = {1: np.full(78, 5000, "<i2"), 3: np.full(78, -3, "<i2")}
    path = tmp_path / "bad.mcap"
    with open(path, "wb") as f:
        w = McapWriter(f)
        w.start(profile="ros2", library="test")
        ids = {t: w.register_channel(topic, "cdr", w.register_schema(t, "ros2msg", MSGDEFS[t].encode()))
               for topic, t in (("/joint_states", TYPE_JOINT_STATE), ("/tactile_data", TYPE_TACTILE))}
        for k, t in enumerate(stamps):
            q = [1.5, 0.0, 0.0, *np.full(4, 0.1 * k)]
            w.add_message(ids[TYPE_JOINT_STATE], t, encode_joint_state(t, DRIVER_JOINT_ORDER, q, [0.0] * 7), t)
            pads = {3: bad.get(k, np.full(78, 100, "<i2")), 5: np.full(78, 100, "<i2")}
            w.add_message(ids[TYPE_TACTILE], t, encode_tactile(t, pads), t)
        w.finish()
    rec = read_recording(path)
    assert [m.stamp_ns for m in rec.measurements] == [stamps[k] for k in (0, 2, 4)]
    assert "2 tactile frames hold counts outside 0 ... 4095 (not a 12-bit DSA reading) and were dropped" in rec.warnings
    rows = strict_json(invoke("report", path, "--format", "json").stdout)
    assert rows[0]["iterations"] == 3


def test_concatenated_files_are_refused(tmp_path):
    cat = tmp_path / "c.mcap"
    cat.write_bytes(SAMPLE.read_bytes() * 2)
    result = invoke("fit", cat)
    assert result.exit_code == 1
    assert "holds more than one MCAP file" in result.stderr and "cat" in result.stderr
    assert "\n" not in result.stderr.strip()


def test_a_fifo_does_not_hang(tmp_path):
    fifo = tmp_path / "x.mcap"
    os.mkfifo(fifo)
    code = f"from tactile_cli.cli import main; import sys; sys.argv = ['tactile', 'fit', {str(fifo)!r}]; main()"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=30)
    assert out.returncode == 1 and "not a regular file (a FIFO)" in out.stderr and "Traceback" not in out.stderr


def test_joint_states_with_partial_name_sets_merge_by_name(tmp_path, sample):
    """f1's joints and f2's joints in messages of their own, 1 ms apart; the mimic alone; a
    thumb-only message: one sample per complete set, at the stamp that completed it."""
    ts = fx.typestore(True)
    JS = ts.types[fx.JOINTS_TYPE]
    names = ("sdh_finger_12_joint", "sdh_finger_13_joint", "sdh_finger_22_joint", "sdh_finger_23_joint")
    msgs = []
    ms = sample.measurements[:10]
    for k, m in enumerate(ms):
        t = m.stamp_ns
        for dt, idx in ((0, (0, 1)), (MS, (2, 3))):
            msgs.append(("/joint_states", t + dt, fx.JOINTS_TYPE,
                         JS(header=fx._header(ts, t + dt, True, k), name=[names[i] for i in idx][::-1],
                            position=np.array([m.joints_rad[i] for i in idx][::-1]), velocity=np.zeros(2),
                            effort=np.zeros(0))))
        msgs.append(("/joint_states", t + 2 * MS, fx.JOINTS_TYPE,
                     JS(header=fx._header(ts, t + 2 * MS, True, k), name=["sdh_thumb_2_joint"],
                        position=np.zeros(1), velocity=np.zeros(1), effort=np.zeros(0))))
        msgs.append((fx.TACTILE_TOPIC, t + MS, fx.TACTILE_TYPE, fx._tactile(ts, True, t + MS, m.texels1, m.texels2, k)))
    path = fx.write(None, tmp_path / "split", "bag", messages=sorted(msgs, key=lambda x: x[1]))
    rec = read_recording(path, topics="measurements")
    assert [r.stamp_ns for r in rec.measurements] == [m.stamp_ns + MS for m in ms]
    for r, m in zip(rec.measurements, ms):
        np.testing.assert_array_equal(r.joints_rad, m.joints_rad)
        np.testing.assert_array_equal(r.texels1, m.texels1)
