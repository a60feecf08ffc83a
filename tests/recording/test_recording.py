"""Tests of tactile_cli.recording: round trips, crash safety, determinism."""

from __future__ import annotations

import dataclasses
import math
import os
import pathlib
import shutil
import subprocess
import sys
import textwrap

import numpy as np
import pytest
from mcap.reader import make_reader
from tactile_cli.recording.private import generic_encoder
from mcap_ros2.decoder import DecoderFactory
from mcap_ros2.writer import Writer as Ros2Writer

from tactile_cli import recording as rec
from tactile_cli.model.outcomes import Stop
from tactile_cli.recording import schema
from tactile_cli.model.records import (JOINT_NAMES, FingerFit, Measurement, Ending, RunStatus, StepRecord, TimingRecord, TruthRecord)


from tests.helpers.records import *  # noqa: F401,F403 - the shared records and writers


# ----------------------------------------------------------------------------- round trip


def test_round_trip_of_every_record_and_metadata(tmp_path):
    path = write_run(tmp_path / "run.mcap", 5)
    r = rec.read_recording(path)
    assert r.complete and r.warnings == () and r.path == path
    assert len(r.measurements) == len(r.steps) == len(r.truth) == len(r.timing) == 5
    for k in range(5):
        assert_same(make_measurement(k), r.measurements[k])
        assert_same(make_step(k), r.steps[k])
        assert_same(make_truth(k), r.truth[k])
        assert_same(make_timing(k), r.timing[k])
    assert r.measurements[0].texels1.shape == (13, 6)
    assert r.measurements[0].texels1.dtype.kind == "i"
    assert r.steps[0].fits[0].radius_m == math.inf
    assert r.metadata[rec.META_RUN] == RUN_META
    assert r.metadata[rec.META_SENSOR] == SENSOR_META
    assert r.metadata[rec.META_HAND] == HAND_META
    assert r.metadata[rec.META_FORMAT] == {"format_version": rec.FORMAT_VERSION}
    assert r.metadata[rec.META_STATUS] == {"complete": "true", "reason": "complete",
                                           "iterations": "5", "sim_time_s": "1.5",
                                           "segments": "", "segments_reached": "", "friction_needed": ""}
    assert rec.read_metadata(path) == r.metadata
    only = rec.read_recording(path, topics="measurements")
    assert len(only.measurements) == 5 and only.steps == only.truth == only.timing == ()
    assert layout_of(r.metadata) == {"force_per_count_n": 3.0 / 4095,
                                                    "texel_pitch_m": 3.5e-3}


def test_file_layout_matches_the_public_contract(tmp_path):
    """Decode with plain mcap + mcap_ros2 (no project code), as an outside tool would."""
    path = write_run(tmp_path / "run.mcap", 2)
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        assert summary.chunk_indexes[0].compression == "zstd"
        types = {c.topic: summary.schemas[c.schema_id].name for c in summary.channels.values()}
        assert types == {schema.TOPIC_JOINTS: "sensor_msgs/msg/JointState",
                         schema.TOPIC_TACTILE: "schunk_sdh/msg/TactileSensor",
                         schema.TOPIC_STEP: "tactile_msgs/msg/ManipulationStep",
                         schema.TOPIC_POSE: "geometry_msgs/msg/Pose2D",
                         schema.TOPIC_CONTACTS: "tactile_msgs/msg/TruthContacts",
                         schema.TOPIC_TIMING: "tactile_msgs/msg/IterationTiming"}
        first = {}
        for _, channel, message, decoded in reader.iter_decoded_messages(log_time_order=False):
            first.setdefault(channel.topic, (message, decoded))
    m0, m1 = make_measurement(0), make_measurement(1)
    joints = [(m, d) for _, c, m, d in decoded_messages(path) if c.topic == schema.TOPIC_JOINTS]
    assert len(joints) == 4  # the driver's layout: each joint state, then the mimic joint alone
    (message, js), (mimic_message, mimic), (_, js1) = joints[0], joints[1], joints[2]
    assert js.name == ["sdh_knuckle_joint", "sdh_thumb_2_joint", "sdh_thumb_3_joint", *JOINT_NAMES]
    assert js.position == [math.pi / 2, 0.0, 0.0, *m0.joints_rad.tolist()]
    assert js.velocity == [0.0] * 7 and js.effort == []
    assert js1.velocity[3:] == pytest.approx(((m1.joints_rad - m0.joints_rad) / (PERIOD_NS * 1e-9)).tolist())
    assert (mimic.name, mimic.position, mimic.velocity) == (["sdh_finger_21_joint"], [math.pi / 2], [0.0])
    assert mimic.header == js.header and mimic_message.log_time == message.log_time
    assert js.header.stamp.sec * 10**9 + js.header.stamp.nanosec == message.log_time
    message, tactile = first[schema.TOPIC_TACTILE]
    sizes = [(m.matrix_id, m.cells_x, m.cells_y, len(m.tactile_array))
             for m in tactile.tactile_matrix]
    assert sizes == [(0, 6, 14, 84), (1, 6, 13, 78), (2, 6, 14, 84), (3, 6, 13, 78),
                     (4, 6, 14, 84), (5, 6, 13, 78)]
    assert tactile.tactile_matrix[3].tactile_array == m0.texels1.ravel().tolist()
    assert tactile.tactile_matrix[5].tactile_array == m0.texels2.ravel().tolist()
    assert not any(any(tactile.tactile_matrix[i].tactile_array) for i in (0, 1, 2, 4))
    # The numpy fast path writes exactly what mcap_ros2's own encoder writes.
    encode = generic_encoder(schema.TYPE_TACTILE, schema.MSGDEFS[schema.TYPE_TACTILE])
    assert encode({"header": {"stamp": {"sec": 1, "nanosec": 0}, "frame_id": ""},
                   "tactile_matrix": [{k: getattr(m, k) for k in m.__slots__}
                                      for m in tactile.tactile_matrix]}) == message.data
    _, step = first[schema.TOPIC_STEP]
    assert (step.iteration, step.use_curvatures, step.stage) == (0, False, 0)
    assert (step.force_n, step.gamma_target_rad) == (2.0, 0.3)
    assert step.fit_radius_m[0] == math.inf and step.fit_ok == [True, True]
    message, pose = first[schema.TOPIC_POSE]
    assert (pose.x, pose.y, pose.theta) == (0.033, 0.12, 0.0)
    assert message.log_time == 1_000_000_000


# ----------------------------------------------------------------------------- crash safety


def test_final_path_appears_only_at_close(tmp_path):
    path = tmp_path / "run.mcap"
    w = rec.RecordingWriter(path, metadata=METADATA)
    write_iteration(w, 0)
    assert not path.exists() and w.part_path.parent == tmp_path
    assert w.part_path.name.startswith(".run.mcap.") and w.part_path.name.endswith(".part")
    assert w.part_path.exists()
    assert w.close(RunStatus(True, Ending.COMPLETE, 1)) == path
    assert path.exists() and not w.part_path.exists()
    with pytest.raises(RuntimeError):
        write_iteration(w, 1)


@pytest.mark.parametrize("exc, reason", [(ValueError("boom\nsecond line"),
                                          "error: ValueError: boom second line"),
                                         (KeyboardInterrupt(), "interrupted")])
@pytest.mark.parametrize("existing", [False, True])
def test_exception_in_with_block_finishes_the_file(tmp_path, exc, reason, existing):
    """An interrupt lands at the target (marked) unless a file was there already; an error
    stays in the temporary file; a file already at the target is replaced by neither."""
    path = tmp_path / "run.mcap"
    if existing:
        path.write_bytes(b"a good recording")
    with pytest.raises(type(exc)) as info:
        with rec.RecordingWriter(path, metadata=METADATA, force=True) as w:
            for k in range(3):
                write_iteration(w, k)
            raise exc
    if isinstance(exc, KeyboardInterrupt) and not existing:
        assert not w.part_path.exists() and info.value.recording == path
    else:
        assert w.part_path.exists()
        assert path.read_bytes() == b"a good recording" if existing else not path.exists()
        if isinstance(exc, KeyboardInterrupt):
            assert info.value.recording == w.part_path
        else:
            assert str(w.part_path) in " ".join(getattr(info.value, "__notes__", []))
        path = w.part_path
    r = rec.read_recording(path)
    assert r.complete and len(r.measurements) == len(r.steps) == 3
    assert r.metadata[rec.META_STATUS] == {"complete": "false", "reason": reason, "iterations": "3",
                                           "sim_time_s": "", "segments": "", "segments_reached": "",
                                           "friction_needed": ""}
    assert r.warnings == (f"tactile.status says {reason}",)


def check_prefix(r: rec.Recording, n_written: int) -> None:
    """A truncated read holds the first records, each equal to what was written."""
    assert not r.complete
    assert any("truncated" in w for w in r.warnings)
    n = len(r.measurements)
    assert 0 < n <= n_written
    assert n + len(r.steps) + len(r.truth) + len(r.timing) < 4 * n_written  # the tail is lost
    for k, m in enumerate(r.measurements):
        assert_same(make_measurement(k), m)
    for k, s in enumerate(r.steps):
        assert_same(make_step(k), s)
    for k, t in enumerate(r.truth):
        assert_same(make_truth(k), t)
    assert abs(len(r.steps) - n) <= 1 and abs(len(r.timing) - n) <= 1
    assert r.metadata[rec.META_RUN] == RUN_META and rec.META_STATUS not in r.metadata


def test_file_cut_at_60_percent_reads_its_complete_chunks(tmp_path):
    full = write_run(tmp_path / "run.mcap", 40, chunk_size=4096)
    data = full.read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: int(len(data) * 0.6)])
    r = rec.read_recording(cut)
    check_prefix(r, 40)
    assert rec.read_metadata(cut)[rec.META_SENSOR] == SENSOR_META


def test_part_file_of_a_killed_writer_is_readable(tmp_path):
    """A writer process that dies without close() leaves a readable .part file."""
    path = tmp_path / "run.mcap"
    script = textwrap.dedent(f"""
        import os, sys
        from tests.helpers.records import METADATA, write_iteration
        from tactile_cli.recording import RecordingWriter
        w = RecordingWriter({str(path)!r}, metadata=METADATA, chunk_size=4096)
        for k in range(30):
            write_iteration(w, k)
        os._exit(0)  # no close, no flush, no atexit: as if killed
    """)
    root = pathlib.Path(__file__).resolve().parents[2]
    env = {**os.environ,
           "PYTHONPATH": os.pathsep.join([str(root), os.environ.get("PYTHONPATH", "")])}
    subprocess.run([sys.executable, "-c", script], check=True, cwd=root, env=env, timeout=60)
    (part,) = tmp_path.glob(".run.mcap.*.part")
    assert part.exists() and not path.exists()
    with pytest.raises(rec.RecordingError, match=r"unfinished recording is at \.run\.mcap\..*\.part"):
        rec.read_recording(path)
    check_prefix(rec.read_recording(part), 30)


def test_file_without_any_complete_chunk_names_the_truncation(tmp_path):
    full = write_run(tmp_path / "run.mcap", 3)  # one chunk only
    with open(full, "rb") as f:
        (chunk,) = make_reader(f).get_summary().chunk_indexes
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(full.read_bytes()[: chunk.chunk_start_offset + chunk.chunk_length // 2])
    assert rec.read_metadata(cut)[rec.META_RUN] == RUN_META
    with pytest.raises(rec.RecordingError, match="truncated before its first complete chunk"):
        rec.read_recording(cut)


def test_corrupt_chunk_in_the_middle_is_an_error(tmp_path):
    full = write_run(tmp_path / "run.mcap", 40, chunk_size=4096)
    data = bytearray(full.read_bytes())
    middle = len(data) // 2
    data[middle : middle + 64] = b"\xff" * 64
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(bytes(data))
    with pytest.raises(rec.RecordingError, match="bad.mcap"):
        rec.read_recording(bad)


# ----------------------------------------------------------------------------- determinism


def test_same_records_give_identical_messages(tmp_path):
    a = write_run(tmp_path / "a.mcap", 6, chunk_size=4096)
    b = write_run(tmp_path / "b.mcap", 6, chunk_size=4096)
    assert raw_messages(a) == raw_messages(b)
    assert len(raw_messages(a)) == 6 * 7
    ra, rb = rec.read_recording(a), rec.read_recording(b)
    for name in ("measurements", "steps", "truth", "timing"):
        for x, y in zip(getattr(ra, name), getattr(rb, name), strict=True):
            assert_same(x, y)
    assert a.read_bytes() == b.read_bytes()


def test_a_step_message_without_the_interval_and_oracle_fields_reads_them_unknown():
    """A ManipulationStep of format 3 written before the curvature interval and the oracle flag
    existed: nan and False."""
    import types

    from tactile_cli.recording import schema
    from tactile_cli.recording.topics import step_of

    step = make_step(2)
    fields = {name: getattr(step, name) for name in schema.STEP_SCALARS}
    fields["termination"] = ""
    fields.update({name: np.asarray(getattr(step, name)).ravel().tolist() for name in schema.STEP_ARRAYS})
    fields.update({f"fit_{name}": [getattr(f, name) for f in step.fits] for name in schema.FIT_SCALARS
                   if name not in ("curvature_low_per_m", "curvature_high_per_m", "oracle")})
    fields.update({f"fit_{name}": np.concatenate([getattr(f, name) for f in step.fits]).tolist()
                   for name in schema.FIT_ARRAYS})
    stamp = types.SimpleNamespace(sec=step.stamp_ns // 10**9, nanosec=step.stamp_ns % 10**9)
    old = types.SimpleNamespace(header=types.SimpleNamespace(stamp=stamp), **fields)
    back = step_of(old)
    assert all(math.isnan(f.curvature_low_per_m) and math.isnan(f.curvature_high_per_m) and not f.oracle
               for f in back.fits)
    assert back.fits[1].radius_m == step.fits[1].radius_m
