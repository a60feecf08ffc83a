"""Records and recordings shared by the recording tests: metadata, one iteration of every record."""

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

PERIOD_NS = 33_000_000
RUN_META = {"protocol": "rotate", "seed": "7", "tool_version": "0.0.test"}
SENSOR_META = {"force_per_count_n": repr(3.0 / 4095), "texel_pitch_mm": "3.5"}
HAND_META = {"l1_mm": "86.5", "l2_mm": "68.5"}
METADATA = {rec.META_FORMAT: {"format_version": rec.FORMAT_VERSION}, rec.META_RUN: RUN_META,
            rec.META_SENSOR: SENSOR_META, rec.META_HAND: HAND_META}


def layout_of(metadata):
    layout = rec.decode(metadata).layout
    return {"force_per_count_n": layout.force_per_count_n, "texel_pitch_m": layout.pitch_m}


# ----------------------------------------------------------------------------- records


def make_measurement(k: int) -> Measurement:
    rng = np.random.default_rng(k)
    return Measurement(
        stamp_ns=1_000_000_000 + k * PERIOD_NS,
        joints_rad=rng.uniform(-1.5, 1.5, 4),
        texels1=rng.integers(0, 4096, (13, 6)),
        texels2=rng.integers(0, 4096, (13, 6)),
    )


def make_fit(k: int, finger: int) -> FingerFit:
    if finger == 0:  # a flat pad: infinite radius, no centre
        return FingerFit(ok=True, used=False, reason="flat", radius_m=math.inf,
                         curvature_per_m=0.0, center_o_m=np.full(2, np.nan),
                         center_w_m=np.full(2, np.nan), rms_m=1e-5,
                         curvature_std_per_m=0.5, arc_span_rad=0.2, n_points=k + 3)
    return FingerFit(ok=k % 2 == 0, used=True, reason="ok", radius_m=0.03 + k * 1e-3,
                     curvature_per_m=1 / (0.03 + k * 1e-3), center_o_m=np.array([0.01, -k]),
                     center_w_m=np.array([0.033, 0.1 * k]), rms_m=math.nan,
                     curvature_std_per_m=2.5, arc_span_rad=0.4, n_points=12,
                     curvature_low_per_m=1 / (0.03 + k * 1e-3) - 4.9, curvature_high_per_m=1 / (0.03 + k * 1e-3) + 4.9,
                     oracle=k % 3 == 0)


def make_step(k: int) -> StepRecord:
    rng = np.random.default_rng(1000 + k)

    def a(*shape):
        return rng.normal(size=shape)

    return StepRecord(
        stamp_ns=1_000_000_000 + k * PERIOD_NS, segment=k // 3, iteration=k,
        use_curvatures=k % 2 == 1, stage=k % 2, force_n=2.0 + k, finger_force_n=a(2),
        gamma_rad=0.01 * k, gamma_paper_rad=0.011 * k, gamma_target_rad=0.3,
        gamma_next_rad=0.01 * (k + 1), eps_o_rad=-0.002, d_m=0.05, d_next_m=0.0501,
        theta_rad=0.1, s_m=a(2), p_contact_w=a(2, 2), normal_w=a(2, 2), p_star_w=a(2, 2),
        p_target_w=a(2, 2), q_target_rad=a(4), reachable=k != 2, p_mapped_o=a(2, 2),
        mapping_flagged=k == 1, fits=(make_fit(k, 0), make_fit(k, 1)),
        termination=Stop.from_text("target reached" if k == 4 else ""), note="fallback;x" if k == 3 else "",
    )


def make_truth(k: int) -> TruthRecord:
    return TruthRecord(
        stamp_ns=1_000_000_000 + k * PERIOD_NS,
        object_pose=np.array([0.033, 0.12, 0.01 * k]),
        contact_w_m=np.array([[0.01, 0.12], [np.nan, np.nan]]),
        contact_radius_m=np.array([math.inf, 0.025]),
        contact_force_n=np.array([2.0 + k, 0.0]),
    )


def make_timing(k: int) -> TimingRecord:
    return TimingRecord(stamp_ns=1_000_000_000 + k * PERIOD_NS, iteration=k,
                        controller_s=1e-3 * k, physics_s=2e-3, sensor_s=3e-4, logging_s=1e-5)


def write_iteration(w: rec.RecordingWriter, k: int) -> None:
    w.write_measurement(make_measurement(k))
    w.write_step(make_step(k))
    w.write_truth(make_truth(k))
    w.write_timing(make_timing(k))


def write_run(path: pathlib.Path, n: int, **kwargs) -> pathlib.Path:
    with rec.RecordingWriter(path, metadata=METADATA, **kwargs) as w:
        for k in range(n):
            write_iteration(w, k)
        return w.close(RunStatus(True, Ending.COMPLETE, n, sim_time_s=1.5))


def assert_same(a, b) -> None:
    """Field-by-field equality of records (NaN equals NaN, dtype of ints free)."""
    assert type(a) is type(b)
    for f in dataclasses.fields(a):
        x, y = getattr(a, f.name), getattr(b, f.name)
        if dataclasses.is_dataclass(x):
            assert_same(x, y)
        elif isinstance(x, tuple):
            assert len(x) == len(y)
            for u, v in zip(x, y):
                assert_same(u, v)
        elif isinstance(x, (np.ndarray, float)):
            np.testing.assert_array_equal(np.asarray(y), np.asarray(x), err_msg=f.name)
            assert np.shape(y) == np.shape(x), f.name
        else:
            assert x == y and type(x) is type(y), (f.name, x, y)


def decoded_messages(path: pathlib.Path) -> list:
    with open(path, "rb") as f:
        return list(make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages(log_time_order=False))


def raw_messages(path: pathlib.Path) -> list[tuple[str, int, bytes]]:
    with open(path, "rb") as f:
        return [(c.topic, m.log_time, m.data)
                for _, c, m in make_reader(f).iter_messages(log_time_order=False)]
