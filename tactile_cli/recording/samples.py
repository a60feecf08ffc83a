"""From joint states and tactile frames to samples: merging by name, the pads, the pairing rule.

Streaming: each stage takes and gives iterators in time order and holds a few messages.

* :class:`JointMerger`: JointState messages with equal stamps are one message (the driver
  publishes the mimic joint alone at the stamp of the full message); a message may hold any
  subset of the joints, matched by name in any order. A joint sample is complete when each
  of the four finger joints (:data:`~tactile_cli.model.records.JOINT_NAMES`) has a value newer than
  the previous sample's; it takes the stamp of the message that completed it. Messages
  without finger joints (the mimic joint, the thumb alone) only update the knuckle;
  messages without any of the hand's joints (another publisher on the topic) and messages
  with names but no positions (efforts only) are skipped and counted; a finger joint that
  is not finite or beyond one turn (:data:`JOINT_LIMIT_RAD`) is an error naming the stamp.
* :class:`PadReader`: the two distal pads of a tactile frame, by matrix id; the counts of
  every matrix are checked where they are decoded, whatever their type
  (:func:`checked_counts`: an ``int16`` array as the driver's, or ``float32`` as another
  writer's schema may have): a frame whose pads hold counts outside ``0 ... max_count`` or
  not finite (NaN, infinite) is dropped and counted, counts that are not whole numbers are
  rounded and counted; the load of every matrix with good counts is counted, so that pads
  chosen wrongly can be named.
* :func:`pair_exact` and :func:`pair_nearest`: the pairing rule (the reader's docstring).
"""

from __future__ import annotations

import heapq
import math
import statistics
from collections import deque
from dataclasses import dataclass, field
from typing import Callable, Iterable, Iterator, NamedTuple

import numpy as np

from ..errors import RecordingError, SelectionError
from ..model.records import JOINT_NAMES, KNUCKLE_JOINT
from .fast import decode_tactile, peek_stamp
from .schema import DISTAL_CELLS, MIMIC_JOINT, THUMB_JOINTS

#: the joints that make a JointState the hand's (fingers, thumb, the knuckle and its mimic)
HAND_JOINTS = frozenset((*JOINT_NAMES, *THUMB_JOINTS, KNUCKLE_JOINT, MIMIC_JOINT))
_HAND_JOINTS = HAND_JOINTS
#: tactile frames held to put slightly out-of-order frames back in order
REORDER_FRAMES = 32
#: messages of a topic that decide whether it is stamped at all (:class:`ZeroStamps`)
ZERO_PROBE = 50
#: messages of each topic whose delay (log time - header stamp) is compared (:class:`Lag`)
LAG_MESSAGES = 200
#: frame periods over which the median period (the nearest rule's tolerance) is taken
PERIOD_WINDOW = 31
#: a finger joint position beyond this (one turn either way) is no reading of the hand
JOINT_LIMIT_RAD = 2 * math.pi


class Advice(str):
    """A warning that names a setting which would read the recording better (``setting``,
    ``value``: e.g. ``"pads"``, ``"1,5"``; ``also``: other (setting, value) that would do);
    the command line names their options."""

    setting: str
    value: str
    also: tuple = ()

    def __new__(cls, text: str, setting: str, value: str, also: tuple = ()) -> "Advice":
        obj = super().__new__(cls, text)
        obj.setting, obj.value, obj.also = setting, value, tuple(also)
        return obj

    def prefixed(self, prefix: str) -> "Advice":
        """The same advice after ``prefix`` (e.g. the file's name)."""
        return Advice(prefix + self, self.setting, self.value, self.also)


class JointSample(NamedTuple):
    stamp_ns: int
    q: np.ndarray  # (4,) JOINT_NAMES order, rad


class Frame(NamedTuple):
    key_ns: int  # what pairs it: the header stamp, or this tool's log time
    stamp_ns: int  # header stamp
    data: bytes


@dataclass
class JointMerger:
    """Joint samples from JointState messages (see the module docstring)."""

    path: object
    topic: str
    decode: Callable[[bytes], object]
    messages: int = 0
    samples: int = 0
    knuckle_off_rad: float = 0.0
    names_seen: set = field(default_factory=set)
    conflicts: int = 0
    zero: "ZeroStamps" = field(default_factory=lambda: ZeroStamps())  # header stamps left at 0
    lag: "Lag" = field(default_factory=lambda: Lag())  # log time - header stamp, the first messages
    foreign: int = 0  # messages without any of the hand's joints (skipped)
    without_positions: int = 0  # hand messages with names but no positions (skipped)
    first_ns: int | None = None
    last_ns: int | None = None
    #: (this tool's joint name, the recording's) for a hand named its own way (a prefix, a mapping)
    joint_names: tuple = ()

    def __post_init__(self):
        self._rename = {recorded: name for name, recorded in self.joint_names}
        # this tool's names that the recording spells otherwise: under their own name, another hand's
        self._others = frozenset(name for name, _ in self.joint_names) - frozenset(self._rename)

    def _renamed(self, names: list) -> list:
        if not self._rename:
            return names
        return [self._rename.get(n, "" if n in self._others else n) for n in names]

    @property
    def span_ns(self) -> int:
        return 0 if self.first_ns is None else self.last_ns - self.first_ns

    def _hand_messages(self, raw: Iterable[tuple[int, bytes]]) -> Iterator[tuple[int, int, tuple]]:
        """``(log time, header stamp, (names, positions))`` of the hand's messages with positions."""
        for log_time, data in raw:
            msg = self._decode(data)
            recorded = list(msg.name)
            names, pos = self._renamed(recorded), msg.position
            self.messages += 1
            if _HAND_JOINTS.isdisjoint(names):  # another publisher on the topic (an arm, a base), another hand
                self.names_seen.update(recorded)
                self.foreign += 1
                continue
            self.names_seen.update(recorded)
            if not len(pos):  # legal: a message of efforts (or velocities) only
                self.without_positions += 1
                continue
            if len(pos) != len(names):
                raise self._error(f"message has {len(pos)} positions for {len(names)} joint names")
            yield log_time, msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec, (names, pos)

    def samples_of(self, raw: Iterable[tuple[int, bytes]]) -> Iterator[JointSample]:
        latest: dict[str, float] = {}
        fresh: set[str] = set()
        group_stamp, group = None, {}
        for log_time, stamp, (names, pos) in self.zero.apply(self._hand_messages(raw)):
            self.lag.add(log_time, stamp)
            if group_stamp is not None and stamp != group_stamp:
                if stamp < group_stamp:
                    raise self._error(f"stamps go backwards ({stamp} ns after {group_stamp} ns)")
                sample = self._close(group_stamp, group, latest, fresh)
                if sample is not None:
                    yield sample
                group = {}
            group_stamp = stamp
            for name, value in zip(names, pos):
                if not name:  # another hand's joint, under this tool's name
                    continue
                value = float(value)
                if name in group and group[name] != value and not (math.isnan(value) and math.isnan(group[name])):
                    self.conflicts += 1
                group.setdefault(name, value)
        if group_stamp is not None:
            sample = self._close(group_stamp, group, latest, fresh)
            if sample is not None:
                yield sample
        if not self.samples:
            spelled = {name: recorded for name, recorded in self.joint_names}
            missing = [spelled.get(n, n) for n in JOINT_NAMES if spelled.get(n, n) not in self.names_seen]
            if self.messages and missing:
                raise self._missing_joints(missing)

    def _missing_joints(self, missing: list[str]) -> RecordingError:
        """The error of a topic without the hand's joints: every name found, and the prefix
        of the names that end in the hand's (a namespaced hand), if there is one."""
        found = ", ".join(sorted(self.names_seen)) or "none"
        text = f"lacks the joints {', '.join(missing)} (names found: {found})"
        prefixes = sorted({n[:-len(j)] for n in self.names_seen for j in JOINT_NAMES
                           if n.endswith(j) and len(n) > len(j)})
        prefixes = [p for p in prefixes if all(p + j in self.names_seen for j in JOINT_NAMES)]
        if len(prefixes) == 1:
            return SelectionError(f"{self.path}: {self.topic} {text}: the hand's joints carry the prefix "
                                  f"{prefixes[0]!r}; read them so", path=str(self.path), field="joint_prefix",
                                  value=prefixes[0])
        if prefixes:
            return SelectionError(f"{self.path}: {self.topic} {text}: the joints of {len(prefixes)} hands, with the "
                                  f"prefixes {', '.join(map(repr, prefixes))}; choose one as the joint prefix",
                                  path=str(self.path), field="joint_prefix")
        return self._error(text)

    def _decode(self, data: bytes):
        try:
            return self.decode(data)
        except Exception as exc:
            raise self._error(f"cannot decode a message: {' '.join(str(exc).split())[:120]}") from None

    def _close(self, stamp: int, group: dict, latest: dict, fresh: set) -> JointSample | None:
        knuckle = group.get(KNUCKLE_JOINT, group.get(MIMIC_JOINT))
        if knuckle is not None and math.isfinite(knuckle):
            self.knuckle_off_rad = max(self.knuckle_off_rad, abs(knuckle - math.pi / 2))
        mine = [n for n in JOINT_NAMES if n in group]
        if not mine:
            return None
        for n in mine:
            if not math.isfinite(group[n]) or abs(group[n]) > JOINT_LIMIT_RAD:
                q = [group.get(j, latest.get(j, math.nan)) for j in JOINT_NAMES]
                what = "non-finite" if not math.isfinite(group[n]) else \
                    f"beyond {JOINT_LIMIT_RAD:.3g} rad (one turn: no reading of the hand's joints)"
                raise self._error(f"{what} joint position {q} at stamp {stamp} ns")
            latest[n] = group[n]
        fresh.update(mine)
        if len(fresh) < len(JOINT_NAMES):
            return None
        fresh.clear()
        self.samples += 1
        self.first_ns = stamp if self.first_ns is None else self.first_ns
        self.last_ns = stamp
        return JointSample(stamp, np.array([latest[n] for n in JOINT_NAMES], dtype=np.float64))

    def _error(self, text: str) -> RecordingError:
        return RecordingError(f"{self.path}: {self.topic} {text}", path=str(self.path))


class ZeroStamps:
    """Header stamps left at 0 (ROS time 0: not set) on one topic, decided on its first
    :data:`ZERO_PROBE` messages: when every one of them is stamped 0 while logged later, the
    publisher never stamps, and every message of the topic takes its log time (``by_log_time``);
    otherwise a message stamped 0 (one published before a simulated clock ran, say) is dropped.
    ``zero`` counts the messages stamped 0, ``dropped`` those dropped."""

    def __init__(self, by_log_time: bool | None = None):
        self.by_log_time = by_log_time  # True from the start: the user chose the log times
        self.chosen = by_log_time is not None
        self.zero = self.dropped = 0

    def apply(self, items: Iterable[tuple[int, int, object]]) -> Iterator[tuple[int, int, object]]:
        """``(log time, stamp, payload)`` with the stamps the rule gives, in the same order."""
        held: list = []
        for log_time, stamp, payload in items:
            unset = stamp == 0 and log_time != 0
            self.zero += unset
            if self.by_log_time is None:
                if unset:
                    held.append((log_time, payload))
                    if len(held) < ZERO_PROBE:
                        continue
                    self.by_log_time = True
                    yield from ((t, t, p) for t, p in held)
                    held = []
                    continue
                self.by_log_time, self.dropped = False, len(held)  # those before the first stamp
                held = []
            if self.by_log_time:
                yield log_time, log_time, payload
            elif unset:
                self.dropped += 1
            else:
                yield log_time, stamp, payload
        if held:  # fewer than ZERO_PROBE messages, all stamped 0
            self.by_log_time = True
            yield from ((t, t, p) for t, p in held)

    def note(self, what: str, total: int) -> str | None:
        """The warning for ``total`` messages of ``what`` (None when every stamp was set)."""
        if self.chosen:
            return None
        if self.by_log_time and self.zero:
            return f"{self.zero} of {total} {what} have no header stamp (0): the topic is read by its log times"
        if self.dropped:
            return f"{self.dropped} of {total} {what} are stamped 0 among stamped ones and were dropped"
        return None


class Lag:
    """The delay of a topic's messages, log time - header stamp (ns), over its first
    :data:`LAG_MESSAGES` messages: two topics whose delays differ by far more than a frame
    period have their stamps on different clocks."""

    def __init__(self):
        self.values: list[int] = []

    def add(self, log_time_ns: int, stamp_ns: int) -> None:
        if len(self.values) < LAG_MESSAGES:
            self.values.append(log_time_ns - stamp_ns)

    @property
    def median_ns(self) -> float | None:
        return statistics.median(self.values) if self.values else None


def _peeked(raw: Iterable[tuple[int, bytes]], encoding: str, counter: dict) -> Iterator[tuple[int, int, bytes]]:
    """``(log time, header stamp, data)`` of the frames whose stamp can be read (the others counted)."""
    for log_time, data in raw:
        try:
            stamp = peek_stamp(data, encoding)
        except Exception:
            counter["broken"] += 1
            continue
        counter["frames"] += 1
        yield log_time, stamp, data


def frames_of(raw: Iterable[tuple[int, bytes]], encoding: str, by_log_time: bool, counter: dict,
              lag: Lag | None = None, zero: ZeroStamps | None = None) -> Iterator[Frame]:
    """Tactile frames in key order (a small reorder buffer; later stragglers and repeats
    counted); header stamps left at 0 as :class:`ZeroStamps` says."""
    heap: list = []
    last = None
    n = 0

    def emit(item):
        nonlocal last
        key, _, frame = item
        if last is not None and key <= last:
            counter["repeated" if key == last else "late"] += 1
            return None
        last = key
        return frame

    zero = zero if zero is not None else ZeroStamps()
    for log_time, stamp, data in zero.apply(_peeked(raw, encoding, counter)):
        if lag is not None:
            lag.add(log_time, stamp)
        key = log_time if by_log_time else stamp
        heapq.heappush(heap, (key, n, Frame(key, stamp, data)))
        n += 1
        if len(heap) > REORDER_FRAMES:
            frame = emit(heapq.heappop(heap))
            if frame is not None:
                yield frame
    while heap:
        frame = emit(heapq.heappop(heap))
        if frame is not None:
            yield frame


class Pairing:
    """Counts of a pairing, for the warnings."""

    def __init__(self, rule: str):
        self.rule = rule
        self.pairs = self.joints = self.exact = 0


def pair_exact(samples: Iterator[JointSample], frames: Iterator[Frame], stats: Pairing):
    """Each joint sample with the frame whose key equals its stamp (this tool's recordings)."""
    frame = next(frames, None)
    for s in samples:
        stats.joints += 1
        while frame is not None and frame.key_ns < s.stamp_ns:
            frame = next(frames, None)
        if frame is not None and frame.key_ns == s.stamp_ns:
            stats.pairs += 1
            stats.exact += 1
            yield s, frame
            frame = next(frames, None)
    for _ in frames:
        pass


def pair_nearest(samples: Iterator[JointSample], frames: Iterator[Frame], stats: Pairing):
    """Each joint sample with the frame of equal stamp, else the nearest within half the median
    frame period (of the last :data:`PERIOD_WINDOW` periods); each frame used once, by the
    nearest sample (the earlier on a tie)."""
    ahead: deque = deque()
    periods: deque = deque(maxlen=PERIOD_WINDOW)
    last_key = [None]

    def pull() -> bool:
        f = next(frames, None)
        if f is None:
            return False
        if last_key[0] is not None:
            periods.append(f.key_ns - last_key[0])
        last_key[0] = f.key_ns
        ahead.append(f)
        return True

    prev = None
    pending = None  # (frame, distance, sample)
    for s in samples:
        stats.joints += 1
        while (ahead or pull()) and ahead[0].key_ns <= s.stamp_ns:
            prev = ahead.popleft()
        if not periods:
            pull()
        nxt = ahead[0] if ahead else None
        candidates = [(abs(s.stamp_ns - f.key_ns), i, f) for i, f in enumerate((prev, nxt)) if f is not None]
        if not candidates:
            continue
        dist, _, frame = min(candidates)
        if dist != 0 and (not periods or dist > statistics.median(periods) / 2):
            continue
        if pending is not None and pending[0] is not frame:
            yield _emit(pending, stats)
            pending = None
        if pending is None or dist < pending[1]:
            pending = (frame, dist, s)
    if pending is not None:
        yield _emit(pending, stats)
    while pull():
        ahead.popleft()


def _emit(pending, stats: Pairing):
    frame, dist, sample = pending
    stats.pairs += 1
    stats.exact += dist == 0
    return sample, frame


#: why a matrix's counts were refused (:func:`checked_counts`)
NOT_FINITE, OUT_OF_RANGE, NOT_NUMBERS = "not finite", "out of range", "not numbers"


def checked_counts(array, max_count: int) -> tuple[np.ndarray | None, str | None, bool]:
    """The counts of one tactile matrix as int64, whatever the array's type, or None and why
    (:data:`NOT_FINITE`, :data:`OUT_OF_RANGE`, :data:`NOT_NUMBERS`); the flag says that
    floats that were not whole numbers were rounded. Never warns (no NaN is cast)."""
    a = np.asarray(array)
    kind = a.dtype.kind
    if kind == "b":
        a, kind = a.astype(np.int64), "i"
    if kind in "iu":
        if a.size and (a.min() < 0 or a.max() > max_count):
            return None, OUT_OF_RANGE, False
        return a.astype(np.int64, copy=False), None, False
    if kind != "f":
        return None, NOT_NUMBERS, False
    if not np.isfinite(a).all():
        return None, NOT_FINITE, False
    if a.size and (a.min() < 0 or a.max() > max_count):
        return None, OUT_OF_RANGE, False
    whole = np.rint(a)
    return whole.astype(np.int64), None, bool(np.any(whole != a))


@dataclass
class PadReader:
    """The two distal pads of a frame, by matrix id (see the module docstring)."""

    path: object
    topic: str
    encoding: str
    pads: tuple[int, int]
    generic: Callable[[bytes], object] | None  # None: the driver's layout, fast path
    fallback: Callable[[bytes], object]  # the generic decoder (big-endian CDR on the fast path)
    max_count: int
    load_counts: float  # a matrix carries load when its counts sum to this or more
    frames: int = 0
    out_of_range: int = 0  # frames dropped for a pad's counts (any reason)
    not_finite: int = 0  # of those, frames with NaN or infinite counts (or counts that are no numbers)
    rounded: int = 0  # frames whose pads held counts that are not whole numbers (rounded)
    missing: int = 0  # frames without one of the pads (dropped)
    doubled: int = 0  # frames holding a pad's matrix id twice (dropped: which one is the pad?)
    last_ids: tuple = ()  # the matrix ids of the last frame without a pad, for the error
    loaded: dict = field(default_factory=dict)  # matrix id -> frames with load

    def raw_matrices(self, data: bytes) -> list:
        """``(matrix_id, cells_x, cells_y, values)`` of every matrix of a frame, as decoded."""
        if self.generic is None:
            fast = decode_tactile(data, self.encoding)
            if fast is not None:
                return fast
        msg = (self.generic or self.fallback)(data)
        return [(m.matrix_id, m.cells_x, m.cells_y, np.asarray(m.tactile_array)) for m in msg.tactile_matrix]

    def matrices(self, data: bytes) -> list:
        """``(matrix_id, cells_x, cells_y, counts, why)`` of every matrix of a frame: ``counts``
        int64 as :func:`checked_counts` gives them (None when refused, ``why`` says why; a
        trailing flag says they were rounded). Raises RecordingError for a message that
        cannot be decoded."""
        try:
            matrices = self.raw_matrices(data)
        except Exception as exc:
            raise RecordingError(f"{self.path}: cannot decode a {self.topic} message: "
                                 f"{' '.join(str(exc).split())[:120]}", path=str(self.path)) from None
        return [(int(mid), cx, cy, *checked_counts(array, self.max_count)) for mid, cx, cy, array in matrices]

    def pads_of(self, frame: Frame) -> tuple[np.ndarray, np.ndarray] | None:
        matrices = self.matrices(frame.data)
        self.frames += 1
        by_id, twice = {}, False
        for mid, cx, cy, counts, why, rounded in matrices:
            twice |= mid in by_id and mid in self.pads
            by_id.setdefault(mid, (cx, cy, counts, why, rounded))
            if counts is not None and int(counts.sum()) >= self.load_counts:
                self.loaded[mid] = self.loaded.get(mid, 0) + 1
        if twice:
            self.doubled += 1
            return None
        out = []
        cx, cy = DISTAL_CELLS
        refused = None
        rounded = False
        for mid in self.pads:
            m = by_id.get(mid)
            if m is None:  # dropped and counted; an error if no frame has the pads (:meth:`problems`)
                self.missing += 1
                self.last_ids = tuple(sorted(by_id))
                return None
            if m[2] is None:
                refused = refused if refused == NOT_FINITE else m[3]
                continue
            if (m[0], m[1]) != (cx, cy) or len(m[2]) != cx * cy:
                raise RecordingError(f"{self.path}: {self.topic} matrix {mid} is {m[0]} x {m[1]} with {len(m[2])} "
                                     f"values, expected {cx} x {cy} with {cx * cy} (a distal pad)",
                                     path=str(self.path))
            rounded |= m[4]
            out.append(m[2])
        if refused is not None:
            self.out_of_range += 1
            self.not_finite += refused != OUT_OF_RANGE
            return None
        self.rounded += rounded
        return tuple(a.reshape(cy, cx) for a in out)

    def dropped_counts(self) -> str | None:
        """The warning of the frames dropped for their counts (None when none was)."""
        if not self.out_of_range:
            return None
        bad, outside = self.not_finite, self.out_of_range - self.not_finite
        why = f"outside 0 ... {self.max_count}" if not bad else "that are NaN or infinite" if not outside else (
            f"that are NaN or infinite ({bad}) or outside 0 ... {self.max_count} ({outside})")
        return f"{self.out_of_range} tactile frames hold counts {why} (not a 12-bit DSA reading) and were dropped"

    def problems(self) -> list[str]:
        """The warnings of the frames dropped; raises RecordingError when every frame was."""
        a, b = self.pads
        if self.frames and self.missing == self.frames:
            raise RecordingError(f"{self.path}: no {self.topic} frame has both matrices {a} and {b} (the last "
                                 f"has {', '.join(map(str, self.last_ids)) or 'none'})", path=str(self.path))
        if self.frames and self.doubled == self.frames:
            raise RecordingError(f"{self.path}: every {self.topic} frame holds matrix {a} or {b} twice",
                                 path=str(self.path))
        if self.frames and self.missing + self.doubled + self.out_of_range == self.frames:
            raise RecordingError(f"{self.path}: every {self.topic} frame was dropped ({self.missing} lack matrix {a} "
                                 f"or {b}, {self.doubled} hold one twice, {self.out_of_range} hold counts outside "
                                 f"0 ... {self.max_count} or not finite)", path=str(self.path))
        out = []
        if self.missing:
            out.append(f"{self.missing} of {self.frames} tactile frames lack matrix {a} or {b} and were dropped")
        if self.doubled:
            out.append(f"{self.doubled} of {self.frames} tactile frames hold matrix {a} or {b} twice (which one "
                       "is the pad?) and were dropped")
        if self.rounded:
            out.append(f"{self.rounded} of {self.frames} tactile frames hold counts that are not whole numbers: "
                       "rounded to the nearest count")
        return out
