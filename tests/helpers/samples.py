"""Figures of the sample recordings, read without the project's reader, so that a test states
what a recording holds whatever run ``recordings/make.sh`` last made.

MCAP files: the ``mcap`` library (message counts and log times) and ``mcap_ros2``'s decoder
(the ``/manipulation/step`` fields). The sample bag: ``rosbags`` (log times, the joint
readings' header stamps). A test then builds the text it expects from these numbers, or
compares a figure of the project with one computed here with numpy.
"""

from __future__ import annotations

import pathlib
from dataclasses import dataclass

import numpy as np
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

STEP = "/manipulation/step"


def log_times(path: pathlib.Path, topic: str | None = None) -> list[int]:
    """The log times of the messages of ``topic`` (None: every topic) of an MCAP file, sorted."""
    with open(path, "rb") as f:
        return sorted(m.log_time for _, c, m in make_reader(f).iter_messages(log_time_order=False)
                      if topic is None or c.topic == topic)


def count(path: pathlib.Path, topic: str) -> int:
    """How many messages of ``topic`` an MCAP file holds."""
    return len(log_times(path, topic))


@dataclass(frozen=True)
class Step:
    log_time: int
    iteration: int
    segment: int
    use_curvatures: bool
    force_n: float
    d_m: float


def steps(path: pathlib.Path) -> list[Step]:
    """The ``/manipulation/step`` messages of an MCAP file, decoded by ``mcap_ros2``, in log-time order."""
    out = []
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for _, channel, message, m in reader.iter_decoded_messages(topics=[STEP], log_time_order=True):
            out.append(Step(message.log_time, int(m.iteration), int(m.segment), bool(m.use_curvatures),
                            float(m.force_n), float(m.d_m)))
    return out


def mode_iterations(run: list[Step]) -> dict[bool, int]:
    """Iterations (steps) per mode."""
    return {mode: sum(s.use_curvatures is mode for s in run) for mode in (True, False)}


def mode_variance(run: list[Step]) -> dict[bool, float]:
    """Per mode, the population variance of F_k over the steps that measured their contact line
    (``d_m`` finite): Table I's sigma^2, computed with numpy."""
    return {mode: float(np.var([s.force_n for s in run if s.use_curvatures is mode and np.isfinite(s.d_m)]))
            for mode in (True, False)}


def mode_ms_per_iteration(run: list[Step]) -> dict[bool, float]:
    """Per mode, the time of its steps over its iterations: each step lasts until the next one
    (the last one as long as its predecessor)."""
    t = np.array([s.log_time for s in run], dtype=float)
    dt = np.append(np.diff(t), t[-1] - t[-2])
    return {mode: float(np.mean([d for d, s in zip(dt, run) if s.use_curvatures is mode]) * 1e-6)
            for mode in (True, False)}


# ------------------------------------------------------------------------------- the bag


@dataclass(frozen=True)
class Bag:
    first_ns: int  # the first message's log time (any topic)
    last_ns: int
    samples_ns: tuple  # the joint readings' header stamps (the JointState messages of all joints)
    frames: int  # tactile frames


def bag(path: pathlib.Path, joint_topic: str = "/sdh_controller/sdh_node/joint_states",
        tactile_topic: str = "/sdh_controller/sdh_node/tactile_data") -> Bag:
    """What the sample bag holds, read with ``rosbags``."""
    from rosbags.highlevel import AnyReader

    times, samples, frames = [], [], 0
    with AnyReader([pathlib.Path(path)]) as reader:
        for conn, t, raw in reader.messages():
            times.append(t)
            if conn.topic == tactile_topic:
                frames += 1
            elif conn.topic == joint_topic:
                msg = reader.deserialize(raw, conn.msgtype)
                if len(msg.name) > 1:  # not the mimic joint's message
                    samples.append(msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec)
    return Bag(min(times), max(times), tuple(samples), frames)


def switch_s(run: list[Step], start_ns: int) -> float:
    """Seconds from ``start_ns`` to halfway between the last step with curvatures and the first
    without: a phase boundary that puts every step in its own mode (2 decimals)."""
    last_with = max(s.log_time for s in run if s.use_curvatures)
    first_without = min(s.log_time for s in run if not s.use_curvatures)
    assert last_with < first_without, "the sample's modes do not split its run in two"
    at = round(((last_with + first_without) / 2 - start_ns) / 1e9, 2)
    assert last_with < start_ns + at * 1e9 < first_without
    return at
