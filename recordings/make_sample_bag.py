"""Writes ``driver-layout/ellipse.bag``: the ellipse sample run as a real SDH2 setup records it (ROS 1 bag).

What a researcher's own recording looks like, made from ``ellipse.mcap`` (the simulated run's
joint readings and tactile frames, nothing else), so that ``fit``, ``report`` and ``replay``
can be tried on a bag in one line:

* the layout of the public Schunk SDH ROS driver (``schunk_sdh``, ROS 1): the node's private
  topics ``/sdh_controller/sdh_node/joint_states`` (``sensor_msgs/JointState``, the seven SDH2
  joints in the driver's order with velocities, then a second message at the same stamp
  holding only the mimic joint ``sdh_finger_21_joint``) and
  ``/sdh_controller/sdh_node/tactile_data`` (``schunk_sdh/TactileSensor``, the six DSA
  matrices reordered as the driver publishes them: the distal pads of f1 and f2 are
  matrices 3 and 5, the others read 0 here); each message stamped when it was measured
  (a tactile frame on the pads' own clock, before the joint reading it was paired with)
  and logged 0.3 ms later, as ``rosbag record`` receives it;
* the phases as the user's controller would publish them: ``/controller/use_curvatures``
  (``std_msgs/Bool``, ``true`` with local curvatures), one message at the start of each
  protocol segment (segments 1-2 with, 3-4 without: Table I's protocol);
* no metadata (a bag has none): calibration and geometry are the SDH2 defaults, which are
  those the simulated run used.

Run from ``recordings/make.sh`` after ``ellipse.mcap`` (``python make_sample_bag.py [OUT.bag]``);
the bag is written with rosbags (LZ4 chunks) and holds two JointState messages and one
tactile frame per sample of the run, and one marker per protocol segment (the figures follow
the run: the tests read them from the bag). It lives in a folder of its own, so that
``tactile report recordings/`` reports the simulated samples only.
"""

from __future__ import annotations

import math
import pathlib
import sys

import numpy as np
from rosbags.rosbag1 import Writer

from tactile_cli.recording import read_recording
from tactile_cli.recording.rosmsgs import TYPE_MATRIX, TYPE_TACTILE, typestore
from tactile_cli.recording.schema import DISTAL_CELLS, DRIVER_JOINT_ORDER, DRIVER_PADS, MIMIC_JOINT, PROXIMAL_CELLS

HERE = pathlib.Path(__file__).resolve().parent
SOURCE = HERE / "ellipse.mcap"
TARGET = HERE / "driver-layout" / "ellipse.bag"
JOINT_TOPIC = "/sdh_controller/sdh_node/joint_states"
TACTILE_TOPIC = "/sdh_controller/sdh_node/tactile_data"
PHASE_TOPIC = "/controller/use_curvatures"
#: how long after its stamp a message is logged (``rosbag record``'s receipt)
LOG_DELAY_NS = 300_000


def _header(T, t_ns: int, seq: int):
    return T["std_msgs/msg/Header"](seq=seq, stamp=T["builtin_interfaces/msg/Time"](sec=t_ns // 10**9,
                                                                                    nanosec=t_ns % 10**9),
                                    frame_id="")


def messages(source: pathlib.Path = SOURCE):
    """``(topic, log_time_ns, type, message)`` of the sample bag, in log-time order."""
    ts = typestore(True)
    T = ts.types
    rec = read_recording(source)
    out = []
    prev = None
    f1, f2 = DRIVER_PADS
    for k, m in enumerate(rec.measurements):
        q = np.asarray(m.joints_rad, dtype=float)
        v = np.zeros(4) if prev is None else (q - prev[1]) / ((m.stamp_ns - prev[0]) * 1e-9)
        joints = T["sensor_msgs/msg/JointState"](
            header=_header(T, m.stamp_ns, k), name=list(DRIVER_JOINT_ORDER),
            position=np.array([math.pi / 2, 0.0, 0.0, *q]), velocity=np.array([0.0, 0.0, 0.0, *v]),
            effort=np.zeros(7))
        mimic = T["sensor_msgs/msg/JointState"](header=_header(T, m.stamp_ns, k), name=[MIMIC_JOINT],
                                               position=np.array([math.pi / 2]), velocity=np.array([0.0]),
                                               effort=np.array([], dtype=np.float64))
        out += [(JOINT_TOPIC, m.stamp_ns + LOG_DELAY_NS, "sensor_msgs/msg/JointState", joints),
                (JOINT_TOPIC, m.stamp_ns + LOG_DELAY_NS + 1000, "sensor_msgs/msg/JointState", mimic)]
        matrices = []
        for mid in range(6):
            cx, cy = DISTAL_CELLS if mid % 2 else PROXIMAL_CELLS
            data = m.texels1 if mid == f1 else m.texels2 if mid == f2 else np.zeros(cx * cy)
            matrices.append(T[TYPE_MATRIX](matrix_id=mid, cells_x=cx, cells_y=cy,
                                           tactile_array=np.asarray(data, dtype=np.int16).ravel()))
        t_frame = m.frame_stamp_ns
        out.append((TACTILE_TOPIC, t_frame + LOG_DELAY_NS, TYPE_TACTILE,
                    T[TYPE_TACTILE](header=_header(T, t_frame, k), tactile_matrix=matrices)))
        prev = (m.stamp_ns, q)
    starts = {}
    for s in rec.steps:  # the first step of each protocol segment, and its mode
        starts.setdefault(s.segment, (s.stamp_ns, bool(s.use_curvatures)))
    for stamp, mode in starts.values():
        out.append((PHASE_TOPIC, stamp, "std_msgs/msg/Bool", T["std_msgs/msg/Bool"](data=mode)))
    return sorted(out, key=lambda x: x[1])


def write(target: pathlib.Path = TARGET, source: pathlib.Path = SOURCE) -> pathlib.Path:
    """The sample bag at ``target`` (replaced), from the run recorded in ``source``."""
    ts = typestore(True)
    target.parent.mkdir(parents=True, exist_ok=True)
    target.unlink(missing_ok=True)
    w = Writer(target)
    w.set_compression(Writer.CompressionFormat.LZ4)
    with w:
        conns = {}
        for topic, t, typ, msg in messages(source):
            if topic not in conns:
                conns[topic] = w.add_connection(topic, typ, typestore=ts)
            w.write(conns[topic], t, ts.serialize_ros1(msg, typ))
    return target


if __name__ == "__main__":
    out = write(pathlib.Path(sys.argv[1]) if len(sys.argv) > 1 else TARGET)
    print(f"wrote {out} ({out.stat().st_size // 1024} kB)")
