"""Recordings: MCAP files of ROS 2 (CDR) messages, written and read back as records.

This is the only module that imports ``mcap``. It fixes the public recording format
(design note ``recording-format.md``): topic names, ROS 2 message definitions, metadata.

Topics and types (one message per sample or iteration, header stamp = MCAP log time):

=========================  ================================  ==========================
topic                      type                              record
=========================  ================================  ==========================
``/joint_states``          ``sensor_msgs/msg/JointState``    :class:`Measurement`
``/tactile_data``          ``schunk_sdh/msg/TactileSensor``  :class:`Measurement`
``/manipulation/step``     ``tactile_msgs/msg/ManipulationStep``  :class:`StepRecord`
``/truth/object_pose``     ``geometry_msgs/msg/Pose2D``      :class:`TruthRecord`
``/truth/contacts``        ``tactile_msgs/msg/TruthContacts``     :class:`TruthRecord`
``/manipulation/timing``   ``tactile_msgs/msg/IterationTiming``   :class:`TimingRecord`
=========================  ================================  ==========================

``/joint_states`` carries all 7 SDH2 joints (knuckle at pi/2, the opposed pose; thumb at 0).
``/tactile_data`` carries the 6 DSA matrices, id ``2 * finger + part`` (SDH finger 0 = f1,
1 = thumb, 2 = f2; part 0 proximal 6 x 14, part 1 distal 6 x 13), raw counts, index
``y * 6 + x``; only matrices 1 and 5 (the distal pads of f1 and f2) hold data.
``Pose2D`` has no header: its stamp is the MCAP log time. Arrays of the step and truth
messages are flattened row-major; per-finger fields are arrays of 2 (f1, f2). Times are
integer nanoseconds.

Metadata records (string to string): ``tactile.format`` (``format_version``),
``tactile.run``, ``tactile.sensor``, ``tactile.hand`` (optional), written when the file
is opened, and ``tactile.status`` (``complete``, ``reason``, ``iterations``), written when
it is closed.
"""

from __future__ import annotations

import math
import operator
import os
import pathlib
import struct
from dataclasses import dataclass
from types import SimpleNamespace
from typing import Any, Iterable

import mcap_ros2
import numpy as np
from mcap.records import Channel, Footer, Message, Metadata, Schema
from mcap.stream_reader import StreamReader
from mcap.writer import LIBRARY_IDENTIFIER, CompressionType
from mcap.writer import Writer as McapWriter
from mcap_ros2._dynamic import serialize_dynamic  # the encoder mcap_ros2.writer uses
from mcap_ros2.decoder import DecoderFactory

from tactile_cli.records import (
    JOINT_NAMES,
    KNUCKLE_JOINT,
    THUMB_JOINTS,
    FingerFit,
    Measurement,
    RunStatus,
    StepRecord,
    TimingRecord,
    TruthRecord,
)

FORMAT_VERSION = "1"

TOPIC_JOINTS = "/joint_states"
TOPIC_TACTILE = "/tactile_data"
TOPIC_STEP = "/manipulation/step"
TOPIC_POSE = "/truth/object_pose"
TOPIC_CONTACTS = "/truth/contacts"
TOPIC_TIMING = "/manipulation/timing"

META_RUN = "tactile.run"
META_SENSOR = "tactile.sensor"
META_HAND = "tactile.hand"
META_STATUS = "tactile.status"
META_FORMAT = "tactile.format"

#: SDH2 defaults used when a recording has no ``tactile.sensor`` values (sdh2.md).
DEFAULT_FORCE_PER_COUNT_N = 2.9 / 4095
DEFAULT_TEXEL_PITCH_MM = 3.4

#: Order of the joints in the ``/joint_states`` messages this module writes.
ALL_JOINT_NAMES = (KNUCKLE_JOINT, *JOINT_NAMES, *THUMB_JOINTS)
KNUCKLE_OPPOSED_RAD = math.pi / 2

#: Tactile matrix ids of the distal pads of f1 and f2; their size (cells_x, cells_y).
MATRIX_F1_DISTAL = 1
MATRIX_F2_DISTAL = 5
DISTAL_CELLS = (6, 13)
PROXIMAL_CELLS = (6, 14)

# --- ROS 2 message definitions (concatenated with their dependencies, as ROS 2 does) ---

_SEP = "\n" + "=" * 80 + "\n"
_TIME = "MSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n"
_HEADER = "MSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id\n"

TYPE_JOINT_STATE = "sensor_msgs/msg/JointState"
TYPE_TACTILE = "schunk_sdh/msg/TactileSensor"
TYPE_POSE2D = "geometry_msgs/msg/Pose2D"
TYPE_STEP = "tactile_msgs/msg/ManipulationStep"
TYPE_CONTACTS = "tactile_msgs/msg/TruthContacts"
TYPE_TIMING = "tactile_msgs/msg/IterationTiming"

MSGDEFS: dict[str, str] = {
    TYPE_JOINT_STATE: _SEP.join([
        "std_msgs/Header header\nstring[] name\nfloat64[] position\n"
        "float64[] velocity\nfloat64[] effort\n",
        _HEADER,
        _TIME,
    ]),
    TYPE_TACTILE: _SEP.join([
        "std_msgs/Header header\nschunk_sdh/TactileMatrix[] tactile_matrix\n",
        _HEADER,
        _TIME,
        "MSG: schunk_sdh/TactileMatrix\n"
        "uint32 matrix_id  # 2 * finger + part (part 0 proximal, 1 distal)\n"
        "int16 cells_x\nint16 cells_y\n"
        "int16[] tactile_array  # raw counts, index y * cells_x + x\n",
    ]),
    TYPE_POSE2D: "float64 x\nfloat64 y\nfloat64 theta\n",
    TYPE_STEP: _SEP.join([
        """\
# The controller's record of iteration k. SI units, rad; frames W (world), O (object).
# Per-finger arrays hold [f1, f2]; (2, 2) quantities are flattened row-major.
std_msgs/Header header
uint32 segment            # protocol segment
uint32 iteration          # k
bool use_curvatures       # the protocol segment's mode
uint8 stage               # 0 virtual circumference, 1 local curvatures
float64 force_n           # F_k, mean of both pads
float64[] finger_force_n  # (2,)
float64 gamma_rad         # estimated gamma_k
float64 gamma_paper_rad   # Eq. (2) value
float64 gamma_target_rad  # gamma_d
float64 gamma_next_rad    # gamma_k+1
float64 eps_o_rad
float64 d_m
float64 d_next_m
float64 theta_rad         # direction of P1_k -> P2_k in W
float64[] s_m             # (2,) pad coordinate of each contact
float64[] p_contact_w     # (2, 2) P_i,k
float64[] normal_w        # (2, 2) inward pad normals
float64[] p_star_w        # (2, 2) P_i*
float64[] p_target_w      # (2, 2) P_i,k+1
float64[] q_target_rad    # (4,) Q_k+1
bool reachable
float64[] p_mapped_o      # (2, 2) P_i,k^o
bool mapping_flagged
bool[] fit_ok
bool[] fit_used
string[] fit_reason
float64[] fit_radius_m    # inf = flat
float64[] fit_curvature_per_m
float64[] fit_center_o_m  # (2, 2), nan when there is none
float64[] fit_center_w_m  # (2, 2), nan when there is none
float64[] fit_rms_m
float64[] fit_curvature_std_per_m
float64[] fit_arc_span_rad
uint32[] fit_n_points
string termination        # empty while running
string note               # events of this iteration, ';'-separated
""",
        _HEADER,
        _TIME,
    ]),
    TYPE_CONTACTS: _SEP.join([
        "# Simulation ground truth; never read by the controller.\n"
        "std_msgs/Header header\n"
        "float64[] contact_w_m       # (2, 2) true contact points in W, nan if none\n"
        "float64[] contact_radius_m  # (2,) true local radius of curvature, inf = flat\n"
        "float64[] contact_force_n   # (2,) true normal force on each pad\n",
        _HEADER,
        _TIME,
    ]),
    TYPE_TIMING: _SEP.join([
        "# Wall-clock cost of one iteration, s (the only non-deterministic topic).\n"
        "std_msgs/Header header\nuint32 iteration\nfloat64 controller_s\n"
        "float64 physics_s\nfloat64 sensor_s\nfloat64 logging_s\n",
        _HEADER,
        _TIME,
    ]),
}

# StepRecord / FingerFit attributes and their ManipulationStep fields (same names; the
# FingerFit ones as per-finger arrays ``fit_<name>``; arrays flattened row-major).
_STEP_SCALARS = ("segment", "iteration", "use_curvatures", "stage", "force_n", "gamma_rad",
                 "gamma_paper_rad", "gamma_target_rad", "gamma_next_rad", "eps_o_rad", "d_m",
                 "d_next_m", "theta_rad", "reachable", "mapping_flagged", "termination", "note")
_STEP_ARRAYS = {"finger_force_n": (2,), "s_m": (2,), "p_contact_w": (2, 2), "normal_w": (2, 2),
                "p_star_w": (2, 2), "p_target_w": (2, 2), "q_target_rad": (4,),
                "p_mapped_o": (2, 2)}
_FIT_SCALARS = ("ok", "used", "reason", "radius_m", "curvature_per_m", "rms_m",
                "curvature_std_per_m", "arc_span_rad", "n_points")
_FIT_ARRAYS = ("center_o_m", "center_w_m")

_TOPIC_TYPES = {
    TOPIC_JOINTS: TYPE_JOINT_STATE,
    TOPIC_TACTILE: TYPE_TACTILE,
    TOPIC_STEP: TYPE_STEP,
    TOPIC_POSE: TYPE_POSE2D,
    TOPIC_CONTACTS: TYPE_CONTACTS,
    TOPIC_TIMING: TYPE_TIMING,
}
_COMPRESSION = {"zstd": CompressionType.ZSTD, "lz4": CompressionType.LZ4,
                "none": CompressionType.NONE}
_MCAP_MAGIC = b"\x89MCAP0\r\n"
_NS = 1_000_000_000
_LIBRARY = f"tactile_cli {LIBRARY_IDENTIFIER} mcap-ros2-support/{mcap_ros2.__version__}"
_ENCODERS = {t: serialize_dynamic(t, text)[t] for t, text in MSGDEFS.items()}


class RecordingError(Exception):
    """A recording is missing, unreadable or holds bad data (one line: file and problem)."""


# --- TactileSensor fast path -----------------------------------------------------------
# The generic mcap_ros2 codec packs the 486 int16 counts of a frame one by one (about 60 %
# of all writing and reading time). These two functions do the same CDR (little endian,
# alignment counted after the 4-byte encapsulation header) with numpy; tests check that
# they agree byte for byte with mcap_ros2. Files with another TactileSensor definition
# (a real driver) take the generic decoder.

_TACTILE_HEAD = struct.Struct("<4siII4xI")  # encapsulation, sec, nanosec, len(""), NUL + pad, n
_MATRIX_HEAD = struct.Struct("<IhhI")  # matrix_id, cells_x, cells_y, len(tactile_array)
_ZERO_FRAMES = {size: np.zeros(size[0] * size[1], "<i2") for size in (PROXIMAL_CELLS, DISTAL_CELLS)}


def _encode_tactile(stamp_ns: int, pads: dict[int, np.ndarray]) -> bytes:
    """CDR of a TactileSensor with the 6 SDH matrices; ``pads`` maps matrix id to counts."""
    sec, nanosec = divmod(stamp_ns, _NS)
    parts = [_TACTILE_HEAD.pack(b"\x00\x01\x00\x00", sec, nanosec, 1, 6)]
    for matrix_id in range(6):
        cx, cy = DISTAL_CELLS if matrix_id % 2 else PROXIMAL_CELLS
        counts = pads.get(matrix_id, _ZERO_FRAMES[(cx, cy)])
        parts.append(_MATRIX_HEAD.pack(matrix_id, cx, cy, len(counts)))
        parts.append(counts.tobytes())  # len is even and 2 * 78, 2 * 84 keep 4-byte alignment
    return b"".join(parts)


def _decode_tactile(data: bytes) -> SimpleNamespace:
    """Decode our own TactileSensor CDR (see :func:`_encode_tactile`); arrays as int16."""
    if data[1] != 1:  # not little-endian CDR
        raise ValueError("big-endian CDR is not handled by the fast path")
    sec, nanosec, n_frame = struct.unpack_from("<iII", data, 4)
    offset = 16 + n_frame
    frame_id = data[16:offset - 1].decode()
    offset += -(offset - 4) % 4
    (n_matrices,) = struct.unpack_from("<I", data, offset)
    offset += 4
    matrices = []
    for _ in range(n_matrices):
        offset += -(offset - 4) % 4
        matrix_id, cx, cy, n = _MATRIX_HEAD.unpack_from(data, offset)
        offset += _MATRIX_HEAD.size
        array = np.frombuffer(data, "<i2", n, offset)
        offset += 2 * n
        matrices.append(SimpleNamespace(matrix_id=matrix_id, cells_x=cx, cells_y=cy,
                                        tactile_array=array))
    header = SimpleNamespace(stamp=SimpleNamespace(sec=sec, nanosec=nanosec), frame_id=frame_id)
    return SimpleNamespace(header=header, tactile_matrix=matrices)


# ------------------------------------------------------------------------------ writing


def _header(stamp_ns: int) -> dict[str, Any]:
    return {"stamp": {"sec": stamp_ns // _NS, "nanosec": stamp_ns % _NS}, "frame_id": ""}


def _flat(value: Any, shape: tuple[int, ...], name: str) -> list[float]:
    arr = np.asarray(value, dtype=np.float64)
    if arr.shape != shape:
        raise ValueError(f"{name} must have shape {shape}, got {arr.shape}")
    return arr.ravel().tolist()


def _counts(texels: Any, name: str) -> np.ndarray:
    """Validated raw counts of one distal pad as little-endian int16, flattened row-major."""
    arr = np.asarray(texels)
    if arr.shape != (DISTAL_CELLS[1], DISTAL_CELLS[0]):
        raise ValueError(f"{name} must have shape (13, 6), got {arr.shape}")
    if arr.dtype.kind not in "iub" and not np.array_equal(arr, np.rint(arr)):
        raise ValueError(f"{name} must hold integer counts")
    if arr.size and (arr.min() < 0 or arr.max() > 4095):
        raise ValueError(f"{name} counts must be within 0 ... 4095")
    return arr.astype("<i2").ravel()


def _check_metadata(name: str, data: dict[str, str]) -> dict[str, str]:
    for key, value in data.items():
        if not isinstance(key, str) or not isinstance(value, str):
            raise TypeError(f"metadata {name}: {key!r} -> {value!r} is not str -> str")
    return dict(data)


class _DirectFile:
    """Unbuffered binary file for the MCAP writer.

    Each write (a finished chunk and its indexes, a metadata record) reaches the OS at
    once, so a killed process leaves every complete chunk on disk. A plain ``FileIO``
    would be wrapped in a ``BufferedWriter`` by mcap.
    """

    def __init__(self, path: pathlib.Path):
        self._raw = open(path, "wb", buffering=0)

    def write(self, data: bytes) -> int:
        view = memoryview(data)
        done = 0
        while done < len(view):
            done += self._raw.write(view[done:])
        return done

    def tell(self) -> int:
        return self._raw.tell()

    def flush(self) -> None:
        """Nothing to do: nothing is buffered."""

    def close(self, sync: bool = False) -> None:
        if not self._raw.closed:
            if sync:
                os.fsync(self._raw.fileno())
            self._raw.close()


class RecordingWriter:
    """Writes one recording; a context manager.

    Messages go to ``.<name>.part`` beside ``path``; :meth:`close` finishes the MCAP
    (summary and footer), writes ``tactile.status`` and renames the file to ``path``
    atomically, so ``path`` never holds a half-written recording. Leaving the ``with``
    block by an exception closes with ``complete=false`` (reason ``interrupted`` for
    KeyboardInterrupt, else ``error: <type>: <text>``) and re-raises; leaving it normally
    without :meth:`close` closes as complete. A killed process leaves the ``.part``
    file, readable up to its last complete chunk.

    Message data are a pure function of the records written (no wall clock), so equal
    records give byte-identical messages.
    """

    def __init__(
        self,
        path: str | os.PathLike,
        *,
        run_metadata: dict[str, str],
        sensor_metadata: dict[str, str],
        hand_metadata: dict[str, str] | None = None,
        compression: str = "zstd",
        chunk_size: int = 256 * 1024,
    ):
        if compression not in _COMPRESSION:
            raise ValueError(f"compression must be one of {sorted(_COMPRESSION)}, "
                             f"got {compression!r}")
        metadata = [(META_FORMAT, {"format_version": FORMAT_VERSION}),
                    (META_RUN, _check_metadata(META_RUN, run_metadata)),
                    (META_SENSOR, _check_metadata(META_SENSOR, sensor_metadata))]
        if hand_metadata is not None:
            metadata.append((META_HAND, _check_metadata(META_HAND, hand_metadata)))
        self.path = pathlib.Path(path)
        self.part_path = self.path.with_name(f".{self.path.name}.part")
        self._file = _DirectFile(self.part_path)
        self._closed = False
        self._n_steps = 0
        self._last_measurement_ns = 0
        self._channels: dict[str, int] = {}
        try:
            self._mcap = McapWriter(self._file, chunk_size=chunk_size,
                                    compression=_COMPRESSION[compression])
            self._mcap.start(profile="ros2", library=_LIBRARY)
            for name, data in metadata:
                self._mcap.add_metadata(name, data)
            self._schema_ids = {t: self._mcap.register_schema(t, "ros2msg", text.encode())
                                for t, text in MSGDEFS.items()}
        except BaseException:
            self._file.close()
            raise

    def __enter__(self) -> RecordingWriter:
        return self

    def __exit__(self, exc_type, exc, tb) -> bool:
        if self._closed:
            return False
        if exc is None:
            self.close(RunStatus(complete=True, reason="complete", iterations=self._n_steps))
            return False
        if isinstance(exc, KeyboardInterrupt):
            reason = "interrupted"
        else:
            reason = " ".join(f"error: {type(exc).__name__}: {exc}".split())
        try:
            self.close(RunStatus(complete=False, reason=reason, iterations=self._n_steps))
        except Exception as close_exc:  # keep the original exception; note the second one
            if hasattr(exc, "add_note"):  # Python >= 3.11
                exc.add_note(f"closing the recording {self.path} failed too: {close_exc}")
        return False

    def _write(self, topic: str, message: dict[str, Any] | bytes, stamp_ns: int) -> None:
        """Encode (unless ``message`` is CDR bytes already) and add one message."""
        if self._closed:
            raise RuntimeError(f"recording {self.path} is closed")
        if stamp_ns < 0:
            raise ValueError(f"stamps must be >= 0 ns, got {stamp_ns}")
        channel = self._channels.get(topic)
        if channel is None:
            channel = self._channels[topic] = self._mcap.register_channel(
                topic, "cdr", self._schema_ids[_TOPIC_TYPES[topic]])
        data = message if isinstance(message, bytes) else _ENCODERS[_TOPIC_TYPES[topic]](message)
        self._mcap.add_message(channel, log_time=stamp_ns, data=data, publish_time=stamp_ns)

    def write_measurement(self, m: Measurement) -> None:
        """``/joint_states`` (7 joints) and ``/tactile_data`` (6 matrices) at ``m.stamp_ns``."""
        stamp = int(m.stamp_ns)
        q = _flat(m.joints_rad, (4,), "joints_rad")
        if not all(math.isfinite(v) for v in q):
            raise ValueError(f"joints_rad must be finite, got {q}")
        if stamp < self._last_measurement_ns:
            raise ValueError(f"measurement stamps must not go backwards: {stamp} ns after "
                             f"{self._last_measurement_ns} ns")
        pads = {MATRIX_F1_DISTAL: _counts(m.texels1, "texels1"),
                MATRIX_F2_DISTAL: _counts(m.texels2, "texels2")}
        self._write(TOPIC_JOINTS, {
            "header": _header(stamp), "name": ALL_JOINT_NAMES,
            "position": [KNUCKLE_OPPOSED_RAD, *q, 0.0, 0.0], "velocity": [], "effort": [],
        }, stamp)
        self._write(TOPIC_TACTILE, _encode_tactile(stamp, pads), stamp)
        self._last_measurement_ns = stamp

    def write_step(self, s: StepRecord) -> None:
        """``/manipulation/step``."""
        stamp = int(s.stamp_ns)
        if len(s.fits) != 2:
            raise ValueError(f"fits must hold 2 FingerFit, got {len(s.fits)}")
        message: dict[str, Any] = {"header": _header(stamp)}
        message.update((name, getattr(s, name)) for name in _STEP_SCALARS)
        message.update((name, _flat(getattr(s, name), shape, name))
                       for name, shape in _STEP_ARRAYS.items())
        message.update((f"fit_{name}", [getattr(f, name) for f in s.fits]) for name in _FIT_SCALARS)
        message.update((f"fit_{name}", _flat([getattr(f, name) for f in s.fits], (2, 2), name))
                       for name in _FIT_ARRAYS)
        self._write(TOPIC_STEP, message, stamp)
        self._n_steps += 1

    def write_truth(self, t: TruthRecord) -> None:
        """``/truth/object_pose`` (stamp = log time) and ``/truth/contacts``."""
        stamp = int(t.stamp_ns)
        x, y, theta = _flat(t.object_pose, (3,), "object_pose")
        self._write(TOPIC_POSE, {"x": x, "y": y, "theta": theta}, stamp)
        self._write(TOPIC_CONTACTS, {
            "header": _header(stamp),
            "contact_w_m": _flat(t.contact_w_m, (2, 2), "contact_w_m"),
            "contact_radius_m": _flat(t.contact_radius_m, (2,), "contact_radius_m"),
            "contact_force_n": _flat(t.contact_force_n, (2,), "contact_force_n"),
        }, stamp)

    def write_timing(self, t: TimingRecord) -> None:
        """``/manipulation/timing``."""
        stamp = int(t.stamp_ns)
        self._write(TOPIC_TIMING, {
            "header": _header(stamp), "iteration": t.iteration,
            "controller_s": t.controller_s, "physics_s": t.physics_s,
            "sensor_s": t.sensor_s, "logging_s": t.logging_s,
        }, stamp)

    def close(self, status: RunStatus) -> pathlib.Path:
        """Write ``tactile.status``, finish the MCAP, rename it to :attr:`path`; return it.

        ``tactile.status`` holds ``status.extra`` (as strings) and then ``complete``,
        ``reason`` and ``iterations`` from the RunStatus fields, which win over extra keys
        of the same name.
        """
        if self._closed:
            raise RuntimeError(f"recording {self.path} is already closed")
        self._closed = True
        data = {str(k): str(v) for k, v in status.extra.items()}
        data.update(complete="true" if status.complete else "false",
                    reason=status.reason, iterations=str(status.iterations))
        try:
            self._mcap.add_metadata(META_STATUS, data)
            self._mcap.finish()
            self._file.close(sync=True)
        finally:
            self._file.close()  # on failure the .part file stays, readable up to its last chunk
        os.replace(self.part_path, self.path)
        return self.path


# ------------------------------------------------------------------------------ reading


@dataclass(frozen=True)
class Recording:
    """A recording read back into records.

    ``complete`` is False when the file has no footer (the writer did not finish); the
    records are then those of its complete chunks. ``warnings`` are one-line notes for
    the user (truncation, a run that did not complete, dropped samples).
    """

    path: pathlib.Path
    metadata: dict[str, dict[str, str]]
    complete: bool
    warnings: tuple[str, ...]
    measurements: tuple[Measurement, ...]
    steps: tuple[StepRecord, ...]
    truth: tuple[TruthRecord, ...]
    timing: tuple[TimingRecord, ...]


@dataclass
class _Scan:
    metadata: dict[str, dict[str, str]]
    messages: dict[str, list[tuple[Channel, Schema | None, Message]]]
    complete: bool


def _check_file(path: str | os.PathLike) -> pathlib.Path:
    p = pathlib.Path(path)
    if not p.exists():
        part = p.with_name(f".{p.name}.part")
        hint = f" (an unfinished recording is at {part.name})" if part.exists() else ""
        raise RecordingError(f"{p}: no such file{hint}")
    if p.is_dir():
        raise RecordingError(f"{p}: is a directory, not an MCAP recording")
    with open(p, "rb") as f:
        head = f.read(len(_MCAP_MAGIC))
    if not head:
        raise RecordingError(f"{p}: empty file, not an MCAP recording")
    if head != _MCAP_MAGIC:
        raise RecordingError(f"{p}: not an MCAP file (bad magic bytes)")
    return p


def _scan(p: pathlib.Path, topics: Iterable[str], decompress: bool = True) -> _Scan:
    """Read the file front to back in one pass, stopping cleanly at a truncated end.

    The linear pass serves finished and unfinished files alike: a file without a footer
    ends in a partial record, which raises in mcap's stream reader once the end of the
    file is reached; everything before it (all complete chunks) is kept. An error before
    the end of the file is corruption and raises :class:`RecordingError`.
    """
    wanted = set(topics)
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    messages: dict[str, list] = {t: [] for t in wanted}
    metadata: dict[str, dict[str, str]] = {}
    complete = False
    size = p.stat().st_size
    with open(p, "rb") as f:
        try:
            for record in StreamReader(f, emit_chunks=not decompress, validate_crcs=True).records:
                kind = type(record)
                if kind is Message:
                    channel = channels.get(record.channel_id)
                    if channel is None:
                        raise RecordingError(f"{p}: message on unknown channel {record.channel_id}")
                    if channel.topic in wanted:
                        messages[channel.topic].append(
                            (channel, schemas.get(channel.schema_id), record))
                elif kind is Channel:
                    channels[record.id] = record
                elif kind is Schema:
                    schemas[record.id] = record
                elif kind is Metadata:
                    metadata[record.name] = dict(record.metadata)
                elif kind is Footer:
                    complete = True
        except RecordingError:
            raise
        except Exception as exc:
            if f.tell() < size:
                raise RecordingError(
                    f"{p}: corrupt MCAP data near byte {f.tell()}: {_one_line(exc)}") from exc
            complete = False
    return _Scan(metadata, messages, complete)


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split()) or type(exc).__name__


def _type_name(name: str) -> str:
    """``pkg/msg/Name`` and ``pkg/Name`` are the same ROS 2 type."""
    return name.replace("/msg/", "/")


def _decoded(p: pathlib.Path, scan: _Scan, topic: str, factory: DecoderFactory):
    """Yield ``(log_time, decoded message)`` for one topic, checking its type."""
    expected = _type_name(_TOPIC_TYPES[topic])
    decoders: dict[int, Any] = {}
    for channel, schema, message in scan.messages[topic]:
        decoder = decoders.get(channel.id)
        if decoder is None:
            found = "no schema" if schema is None else f"type {schema.name}"
            if schema is None or _type_name(schema.name) != expected:
                raise RecordingError(f"{p}: {topic} has {found}, expected {_TOPIC_TYPES[topic]}")
            try:
                if (channel.message_encoding == "cdr" and schema.encoding == "ros2msg"
                        and schema.data == _TACTILE_SCHEMA):
                    decoder = _decode_tactile_or_generic(factory, schema)
                else:
                    decoder = factory.decoder_for(channel.message_encoding, schema)
            except Exception as exc:
                raise RecordingError(
                    f"{p}: cannot parse the {schema.name} schema: {_one_line(exc)}") from exc
            if decoder is None:
                raise RecordingError(f"{p}: {topic} is encoded as {channel.message_encoding!r}, "
                                     "expected cdr with a ros2msg schema")
            decoders[channel.id] = decoder
        try:
            yield message.log_time, decoder(message.data)
        except Exception as exc:
            raise RecordingError(f"{p}: cannot decode a {topic} message: {_one_line(exc)}")


_TACTILE_SCHEMA = MSGDEFS[TYPE_TACTILE].encode()


def _decode_tactile_or_generic(factory: DecoderFactory, schema: Schema):
    generic = factory.decoder_for("cdr", schema)

    def decode(data: bytes) -> Any:
        return _decode_tactile(data) if data[1] == 1 else generic(data)

    return decode


def _stamp(msg: Any) -> int:
    return msg.header.stamp.sec * _NS + msg.header.stamp.nanosec


def _joints(p: pathlib.Path, scan: _Scan, factory: DecoderFactory, warnings: list[str]):
    stamps: list[int] = []
    rows: list[list[float]] = []
    knuckle: list[float] = []
    layouts: dict[tuple[str, ...], tuple[int, ...]] = {}
    for _, msg in _decoded(p, scan, TOPIC_JOINTS, factory):
        names = tuple(msg.name)
        idx = layouts.get(names)
        if idx is None:
            missing = [n for n in JOINT_NAMES if n not in names]
            if missing:
                raise RecordingError(f"{p}: {TOPIC_JOINTS} lacks the joints {', '.join(missing)}")
            idx = layouts[names] = tuple(names.index(n) for n in (*JOINT_NAMES, KNUCKLE_JOINT)
                                         if n in names)
        pos = msg.position
        if len(pos) != len(names):
            raise RecordingError(f"{p}: {TOPIC_JOINTS} message has {len(pos)} positions "
                                 f"for {len(names)} joint names")
        stamp = _stamp(msg)
        if stamps and stamp < stamps[-1]:
            raise RecordingError(f"{p}: {TOPIC_JOINTS} stamps go backwards "
                                 f"({stamp} ns after {stamps[-1]} ns)")
        q = [pos[i] for i in idx[:4]]
        if not all(math.isfinite(v) for v in q):
            raise RecordingError(f"{p}: non-finite joint position {q} in {TOPIC_JOINTS} "
                                 f"at stamp {stamp} ns")
        if len(idx) == 5:
            knuckle.append(pos[idx[4]])
        stamps.append(stamp)
        rows.append(q)
    if not stamps:
        raise RecordingError(f"{p}: no {TOPIC_JOINTS} messages" + _truncation_hint(scan))
    off = [abs(k - KNUCKLE_OPPOSED_RAD) for k in knuckle if math.isfinite(k)]
    if off and max(off) > math.radians(2.0):
        warnings.append(f"{KNUCKLE_JOINT} is up to {math.degrees(max(off)):.1f} deg away from "
                        "90 deg (the opposed pose the planar model assumes)")
    return np.array(stamps, dtype=np.int64), np.array(rows, dtype=np.float64)


def _tactile(p: pathlib.Path, scan: _Scan, factory: DecoderFactory):
    frames: dict[int, tuple[np.ndarray, np.ndarray]] = {}
    cx, cy = DISTAL_CELLS
    for _, msg in _decoded(p, scan, TOPIC_TACTILE, factory):
        stamp = _stamp(msg)
        by_id = {m.matrix_id: m for m in msg.tactile_matrix}
        pads = []
        for mid in (MATRIX_F1_DISTAL, MATRIX_F2_DISTAL):
            m = by_id.get(mid)
            if m is None:
                raise RecordingError(
                    f"{p}: {TOPIC_TACTILE} frame at {stamp} ns has no matrix {mid}")
            if (m.cells_x, m.cells_y) != (cx, cy) or len(m.tactile_array) != cx * cy:
                raise RecordingError(
                    f"{p}: {TOPIC_TACTILE} matrix {mid} is {m.cells_x} x {m.cells_y} with "
                    f"{len(m.tactile_array)} values, expected {cx} x {cy} with {cx * cy}")
            pads.append(np.array(m.tactile_array, dtype=np.int64).reshape(cy, cx))
        frames.setdefault(stamp, (pads[0], pads[1]))
    if not frames:
        raise RecordingError(f"{p}: no {TOPIC_TACTILE} messages" + _truncation_hint(scan))
    return frames


def _truncation_hint(scan: _Scan) -> str:
    return "" if scan.complete else " (the file is truncated before its first complete chunk)"


def _pair(stamps: np.ndarray, frames: dict[int, Any]) -> tuple[np.ndarray, np.ndarray, str]:
    """Indices (into the joint states, into the sorted tactile stamps) of paired samples."""
    t = np.array(sorted(frames), dtype=np.int64)
    pos = np.searchsorted(t, stamps)
    exact = (pos < len(t)) & (t[np.minimum(pos, len(t) - 1)] == stamps)
    if exact.any():
        ji = np.flatnonzero(exact)
        return ji, pos[ji], "equal stamps"
    if len(t) < 2:
        return np.array([], dtype=np.int64), np.array([], dtype=np.int64), "nearest"
    tol = np.median(np.diff(t)) / 2
    lo = np.clip(pos - 1, 0, len(t) - 1)
    hi = np.clip(pos, 0, len(t) - 1)
    use_hi = np.abs(t[hi] - stamps) < np.abs(stamps - t[lo])
    ti = np.where(use_hi, hi, lo)
    dist = np.abs(t[ti] - stamps)
    ok = dist <= tol
    # One joint state per tactile frame: keep the nearest (the earlier on a tie).
    best: dict[int, int] = {}
    for j in np.flatnonzero(ok):
        k = int(ti[j])
        if k not in best or dist[j] < dist[best[k]]:
            best[k] = int(j)
    ji = np.array(sorted(best.values()), dtype=np.int64)
    return ji, ti[ji], "nearest"


def _measurements(p, scan, factory, warnings) -> tuple[Measurement, ...]:
    stamps, q = _joints(p, scan, factory, warnings)
    frames = _tactile(p, scan, factory)
    ji, ti, rule = _pair(stamps, frames)
    t_sorted = sorted(frames)
    if len(ji) < len(stamps):
        warnings.append(f"{len(stamps) - len(ji)} of {len(stamps)} joint states have no "
                        f"tactile frame ({rule}) and were dropped")
    if len(set(ti.tolist())) < len(frames):
        warnings.append(f"{len(frames) - len(set(ti.tolist()))} of {len(frames)} tactile "
                        f"frames have no joint state ({rule}) and were dropped")
    if not len(ji):
        raise RecordingError(f"{p}: no joint state matches a tactile frame in time")
    out = []
    for j, k in zip(ji.tolist(), ti.tolist()):
        t1, t2 = frames[t_sorted[k]]
        out.append(Measurement(stamp_ns=int(stamps[j]), joints_rad=q[j], texels1=t1, texels2=t2))
    return tuple(out)


def _arr(values: Any, shape: tuple[int, ...]) -> np.ndarray:
    return np.asarray(values, dtype=np.float64).reshape(shape)


def _step(msg: Any) -> StepRecord:
    centres = {name: _arr(getattr(msg, f"fit_{name}"), (2, 2)) for name in _FIT_ARRAYS}
    fits = tuple(
        FingerFit(**{name: getattr(msg, f"fit_{name}")[i] for name in _FIT_SCALARS},
                  **{name: centres[name][i].copy() for name in _FIT_ARRAYS})
        for i in range(2))
    return StepRecord(stamp_ns=_stamp(msg), fits=fits,
                      **{name: getattr(msg, name) for name in _STEP_SCALARS},
                      **{name: _arr(getattr(msg, name), shape)
                         for name, shape in _STEP_ARRAYS.items()})


def _timing(msg: Any) -> TimingRecord:
    return TimingRecord(stamp_ns=_stamp(msg), iteration=msg.iteration,
                        controller_s=msg.controller_s, physics_s=msg.physics_s,
                        sensor_s=msg.sensor_s, logging_s=msg.logging_s)


def _convert(p, scan, factory, topic, fn) -> list:
    out = []
    for log_time, msg in _decoded(p, scan, topic, factory):
        try:
            out.append(fn(log_time, msg))
        except (AttributeError, IndexError, TypeError, ValueError) as exc:
            raise RecordingError(f"{p}: bad {topic} message at {log_time} ns: {_one_line(exc)}")
    return out


def _truth(p, scan, factory, warnings) -> list[TruthRecord]:
    poses = dict(_convert(p, scan, factory, TOPIC_POSE,
                          lambda t, m: (t, np.array([m.x, m.y, m.theta], dtype=np.float64))))
    contacts = _convert(p, scan, factory, TOPIC_CONTACTS, lambda t, m: (_stamp(m), m))
    out = []
    for stamp, m in sorted(contacts, key=lambda c: c[0]):
        pose = poses.get(stamp)
        if pose is None:
            continue
        try:
            out.append(TruthRecord(stamp_ns=stamp, object_pose=pose,
                                   contact_w_m=_arr(m.contact_w_m, (2, 2)),
                                   contact_radius_m=_arr(m.contact_radius_m, (2,)),
                                   contact_force_n=_arr(m.contact_force_n, (2,))))
        except ValueError as exc:
            raise RecordingError(f"{p}: bad {TOPIC_CONTACTS} message at {stamp} ns: {exc}")
    unpaired = len(poses) + len(contacts) - 2 * len(out)
    if unpaired:
        warnings.append(f"{unpaired} /truth messages without their pose/contacts partner "
                        "were dropped")
    return out


_TOPIC_SETS = {
    "measurements": (TOPIC_JOINTS, TOPIC_TACTILE),
    "all": tuple(_TOPIC_TYPES),
}


def read_recording(path: str | os.PathLike, *, topics: str = "all") -> Recording:
    """Read a recording (finished, or truncated by a killed writer) into records.

    Parameters
    ----------
    path : path of an MCAP file (a ``.part`` file of an unfinished run reads too).
    topics : ``"all"``, or ``"measurements"`` to read only ``/joint_states`` and
        ``/tactile_data`` (steps, truth and timing are then empty).

    Pairing of joint states and tactile frames into :class:`Measurement`: they belong to
    the same sample when their header stamps are equal. When no stamps are equal (a real
    driver publishes them apart), each joint state is paired with the nearest tactile
    frame within half the median tactile frame period, and a tactile frame is used by one
    joint state only (the nearest; the earlier on a tie); the sample takes the joint
    state's stamp. Joint states the rule leaves unpaired are dropped and counted in a
    warning. Joints are selected by name (``records.JOINT_NAMES``), in any order.
    Measurements, steps, truth and timing come in stamp order.

    Raises
    ------
    RecordingError
        The file is missing, a directory, empty, not MCAP or corrupt; ``/joint_states`` or
        ``/tactile_data`` is absent or of another type; joint names are missing; matrix 1
        or 5 is missing or not 6 x 13; a joint value is not finite; ``/joint_states``
        stamps go backwards. The message is one line naming the file.
    """
    if topics not in _TOPIC_SETS:
        raise ValueError(f"topics must be one of {sorted(_TOPIC_SETS)}, got {topics!r}")
    p = _check_file(path)
    scan = _scan(p, _TOPIC_SETS[topics])
    warnings: list[str] = []
    if not scan.complete:
        warnings.append("recording is truncated (writer did not finish): read up to the last "
                        "complete chunk")
    warnings.extend(_metadata_warnings(scan.metadata))
    factory = DecoderFactory()
    measurements = _measurements(p, scan, factory, warnings)
    steps, truth, timing = [], [], []
    if topics == "all":
        by_stamp = operator.attrgetter("stamp_ns")
        steps = sorted(_convert(p, scan, factory, TOPIC_STEP, lambda t, m: _step(m)), key=by_stamp)
        truth = _truth(p, scan, factory, warnings)
        timing = sorted(_convert(p, scan, factory, TOPIC_TIMING, lambda t, m: _timing(m)),
                        key=by_stamp)
    return Recording(path=p, metadata=scan.metadata, complete=scan.complete,
                     warnings=tuple(warnings), measurements=measurements, steps=tuple(steps),
                     truth=tuple(truth), timing=tuple(timing))


def _metadata_warnings(metadata: dict[str, dict[str, str]]) -> list[str]:
    out = []
    status = metadata.get(META_STATUS)
    if status is not None and status.get("complete") != "true":
        out.append(f"{META_STATUS} says {status.get('reason', 'the run did not complete')}")
    version = metadata.get(META_FORMAT, {}).get("format_version")
    if version is not None and version != FORMAT_VERSION:
        out.append(f"format version {version}; this reader knows version {FORMAT_VERSION}")
    return out


def read_metadata(path: str | os.PathLike) -> dict[str, dict[str, str]]:
    """All metadata records of a recording, ``{name: {key: value}}`` (no messages decoded)."""
    p = _check_file(path)
    return _scan(p, (), decompress=False).metadata


def sensor_from_metadata(metadata: dict[str, dict[str, str]]) -> dict[str, float]:
    """Pad calibration from ``tactile.sensor``: ``force_per_count_n``, ``texel_pitch_m``.

    Absent values take the SDH2 defaults (2.9 N / 4095 per count, 3.4 mm pitch).
    """
    sensor = metadata.get(META_SENSOR, {})
    out = {}
    for key, out_key, default, per_unit in (
        ("force_per_count_n", "force_per_count_n", DEFAULT_FORCE_PER_COUNT_N, 1.0),
        ("texel_pitch_mm", "texel_pitch_m", DEFAULT_TEXEL_PITCH_MM, 1000.0),
    ):
        text = sensor.get(key)
        try:
            value = default if text is None else float(text)
        except ValueError:
            value = math.nan
        if not (math.isfinite(value) and value > 0):
            raise RecordingError(f"{META_SENSOR}: {key} must be a positive number, got {text!r}")
        out[out_key] = value / per_unit
    return out
