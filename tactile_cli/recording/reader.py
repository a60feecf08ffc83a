"""Reading a recording in any container: :func:`open_recording` (streaming), :func:`read_recording`.

What is read (:class:`Selection`): the JointState and TactileSensor topics are found by
their message type, not their name (a driver's tactile topic is its node's private
``tactile_data``); when a container has several of one type, ``joint_topic`` /
``tactile_topic`` choose, and the error lists them. ``pads`` are the matrix ids of the
distal pads of f1 and f2: default the driver's published layout (3, 5), or (1, 5) in this
tool's format-1 recordings.

Pairing joint states with tactile frames into :class:`~tactile_cli.model.records.Measurement`:

* this tool's recordings (they carry ``tactile.format``): a tactile frame is logged (MCAP log
  time) at the stamp of the joint state it was paired with online, so each joint state takes
  the frame logged at its stamp, as the controller did (the frame's own header stamp, when
  it differs, becomes ``tactile_stamp_ns``);
* other recordings (a real driver stamps every message with its own ``ros::Time::now()``):
  a joint sample and a frame with equal header stamps belong together; otherwise each joint
  sample takes the nearest frame within half the median frame period (over the last 31
  periods), each frame is used by one sample only (the nearest; the earlier on a tie), and
  the frame's stamp becomes ``tactile_stamp_ns``. Joint samples left without a frame are
  dropped and counted in a warning. At a driver's 5 Hz joint states and 30 frames/s this
  uses the frame nearest each joint reading. With ``stamps = "log"`` the log times stand
  for the header stamps (stamps from two clocks), and a topic whose publisher never stamps
  (header stamps of 0) is read by its log times
  (:class:`~tactile_cli.recording.samples.ZeroStamps`).

Joint samples are merged by name from the JointState messages
(:class:`~tactile_cli.recording.samples.JointMerger`). Everything streams: memory does not
grow with the recording's length.
"""

from __future__ import annotations

import math
import os
from collections import Counter, deque
from dataclasses import dataclass
from typing import Iterator

from ..errors import MissingTopicError, RecordingError, SelectionError  # (defined in errors; importable from here)
from ..model.records import Ending, Measurement
from .account import Account
from .containers import Source, open_source
from .fast import peek_step_iteration
from .metadata import META_FORMAT, META_STATUS, Calibration, decode
from .rosmsgs import has_driver_shape, is_driver_type
from .samples import Advice, JointMerger, Lag, Pairing, PadReader, ZeroStamps, frames_of, pair_exact, pair_nearest
from .schema import (DRIVER_PADS, NS, READABLE_VERSIONS, TOPIC_CONTACTS, TOPIC_POSE, TOPIC_STEP, TOPIC_TIMING, TOPIC_TYPES, TYPE_JOINT_STATE, TYPE_TACTILE, V1_PADS)
from .topics import Recording, record_streams, stamp_of
from .wording import number


@dataclass(frozen=True)
class Selection:
    """What to read from a recording and how (see the module docstring); None = the default."""

    joint_topic: str | None = None
    tactile_topic: str | None = None
    pads: tuple[int, int] | None = None
    calibration: Calibration = Calibration()
    stamps: str | None = None  # "log": pair by the log times instead of the header stamps
    #: (this tool's joint name, the recording's) for a hand that names its joints its own way
    joint_names: tuple[tuple[str, str], ...] = ()


#: joint and tactile delays (log time - header stamp) further apart than this are warned about
LAG_WARNING_NS = 100_000_000
_TOPIC_SETS = {"all": frozenset({"steps", "truth", "timing"}), "measurements": frozenset()}
_KIND_TOPICS = {"steps": (TOPIC_STEP,), "truth": (TOPIC_POSE, TOPIC_CONTACTS), "timing": (TOPIC_TIMING,)}


class _Demux:
    """One pass over the container's messages, handed out per topic (small per-topic queues).

    ``peek`` ({topic: fn(log_time, data)}) sees every message of its topics, handed out or
    not; ``on_end`` is called once the container has no more messages."""

    def __init__(self, source: Source, topics, tap=None, peek=None, on_end=None):
        self._queues = {t: deque() for t in topics}
        self._peek = peek or {}
        read = list(source.topics) if tap is not None else [*topics, *(t for t in self._peek if t not in topics)]
        self._it = source.messages(read)  # a tap sees every topic
        self._tap = tap
        self._on_end = on_end

    def stream(self, topic: str) -> Iterator[tuple[int, bytes]]:
        queue = self._queues[topic]
        while True:
            if queue:
                yield queue.popleft()
            elif self._it is None:
                return
            else:
                item = next(self._it, None)
                if item is None:
                    self._it = None
                    if self._on_end is not None:
                        self._on_end()
                    continue
                if self._tap is not None:
                    self._tap(*item)
                peek = self._peek.get(item[0])
                if peek is not None:
                    peek(item[1], item[2])
                queue_of = self._queues.get(item[0])
                if queue_of is not None:
                    queue_of.append(item[1:])


class RecordingStream:
    """A recording opened for streaming; a context manager (see the module docstring).

    ``warnings`` grow while the streams are read (dropped samples and the like are known at
    their end). After the measurements: ``loaded`` counts the frames read in which each
    matrix carried load, ``used`` the frames read, ``stats`` the joint messages and samples
    and the pairing. ``account`` (:class:`~tactile_cli.recording.account.Account`) checks
    what is read against the iterations the recording states (its status, its steps'
    numbers), whatever streams are read; its warnings join ``warnings`` at the end.
    """

    def __init__(self, path: str | os.PathLike, selection: Selection | None = None, topics="all", tap=None):
        if isinstance(topics, str):
            if topics not in _TOPIC_SETS:
                raise ValueError(f"topics must be one of {sorted(_TOPIC_SETS)} or a set of them, got {topics!r}")
            topics = _TOPIC_SETS[topics]
        selection = selection or Selection()
        self.selection = selection  # what was asked to be read (another pass can read the same)
        self.source = open_source(path)
        try:
            self._setup(selection, topics, tap)
        except BaseException:
            self.source.close()
            raise

    def _setup(self, selection: Selection, topics, tap) -> None:
        src = self.source
        self.path, self.metadata, self.complete = src.path, src.metadata, src.complete
        self.info = decode(self.metadata, self.path, selection.calibration)
        version = self.info.format_version
        # this tool's own layout (pairs by log time) only in a version this reader knows
        self.own = META_FORMAT in self.metadata and version in READABLE_VERSIONS
        self.warnings: list[str] = []
        if not self.complete:
            self.warnings.append("recording is truncated (writer did not finish): read up to the last complete chunk"
                                 if src.zeros_at is None else
                                 f"recording is truncated at byte {src.zeros_at}: zeros where a record should start "
                                 "(a preallocated or zero-filled file?); read up to the last complete chunk before it")
        self.warnings += src.notes
        status = self.info.status
        if status is not None and not status.complete:
            self.warnings.append(f"{META_STATUS} says {status.reason}")
        self._format_note = None if version is None or version in READABLE_VERSIONS else (
            f"format version {version!r}; this reader knows versions {', '.join(READABLE_VERSIONS)}: read as a "
            "driver's recording")
        if self._format_note:
            self.warnings.append(self._format_note)
        self.joint_topic = self._choose(TYPE_JOINT_STATE, selection.joint_topic, "joint_topic")
        self.tactile_topic = self._choose(TYPE_TACTILE, selection.tactile_topic, "tactile_topic")
        default_pads = V1_PADS if version == "1" else DRIVER_PADS
        self.pads = selection.pads or default_pads
        if selection.stamps not in (None, "header", "log"):
            raise ValueError(f"stamps must be 'header' or 'log', got {selection.stamps!r}")  # the CLI offers these
        self.stamps = selection.stamps or "header"
        self.joint_names = tuple(selection.joint_names)
        self.pads_chosen = selection.pads is not None
        #: the pads and calibration the recording's own controller read (what its steps came from)
        self.as_recorded = tuple(self.pads) == tuple(default_pads) and selection.calibration.force_per_count_n is None
        wanted = []
        have = set(src.topics)
        if "steps" in topics and TOPIC_STEP in have:
            wanted.append(TOPIC_STEP)
        if "truth" in topics and {TOPIC_POSE, TOPIC_CONTACTS} <= have:
            wanted += [TOPIC_POSE, TOPIC_CONTACTS]
        if "timing" in topics and TOPIC_TIMING in have:
            wanted.append(TOPIC_TIMING)
        self._measured = [self.joint_topic, self.tactile_topic]
        self._topics = wanted
        self._tap = tap
        self._demux_ = None
        step = src.topics.get(TOPIC_STEP)
        has_steps = step is not None and step.msgtype == TOPIC_TYPES[TOPIC_STEP]
        self.account = Account(status.iterations if status is not None else None, has_steps)
        self._peek = {TOPIC_STEP: self._step_peeker()} if has_steps else {}
        self.loaded: dict[int, int] = {}
        self.used = 0
        self.stats: dict = {}

    @property
    def _demux(self) -> _Demux:
        if self._demux_ is None:  # one pass, over the topics wanted when the first stream is read
            self._demux_ = _Demux(self.source, [*self._measured, *self._topics], self._tap, self._peek,
                                  None if self._measured else self._account_done)
        return self._demux_

    def _step_peeker(self):
        """``fn(log_time, data)`` giving the account each step's stamp and iteration number."""
        account = self.account
        try:
            decode, ts, typename = self.source.decoder(TOPIC_STEP)
        except RecordingError:  # (the steps stream says what is wrong, if it is read)
            return lambda log_time, data: account.step(None, None)
        try:  # this tool's layout: header, uint32 segment, uint32 iteration (read in place)
            head = ts.fielddefs[typename][1][:3]
            fast = (self.source.topics[TOPIC_STEP].encoding == "cdr"
                    and [name for name, _ in head] == ["header", "segment", "iteration"]
                    and head[0][1][1] == "std_msgs/msg/Header"
                    and all(kind[1][0] == "uint32" for _, kind in head[1:]))
        except (KeyError, IndexError, TypeError):
            fast = False

        def peek(log_time: int, data: bytes) -> None:
            try:
                if fast:
                    stamp, k = peek_step_iteration(data)
                else:
                    msg = decode(data)
                    stamp, k = stamp_of(msg), int(msg.iteration)
            except Exception:  # a damaged message: counted
                account.step(None, None)
                return
            account.step(stamp, k)

        return peek

    def _account_done(self) -> None:
        """The reading is over: the account's findings join the warnings."""
        self.warnings += self.account.finish()

    def _hint(self) -> str:
        if self.complete:
            return ""
        if self.source.zeros_at is not None:
            return (f" (the file is truncated at byte {self.source.zeros_at}, zeros where a record should start: a "
                    "preallocated or zero-filled file?)")
        return " (the file is truncated before its first complete chunk)"

    def _choose(self, msgtype: str, given: str | None, field: str) -> str:
        topics = self.source.topics
        found = [t for t in topics.values() if t.msgtype == msgtype]
        listing = ", ".join(f"{t.name} ({t.msgtype}{'' if t.count is None else f', {t.count} messages'})"
                            for t in topics.values()) or "no topics"
        if given is not None:
            if given not in topics:
                raise SelectionError(f"{self.path}: no topic {given}; found: {listing}",
                                     path=str(self.path), field=field)
            if topics[given].msgtype != msgtype and not self._same_fields(given, msgtype):
                raise SelectionError(f"{self.path}: {given} has type {topics[given].msgtype}, expected {msgtype}",
                                     path=str(self.path), field=field)
            return given
        if not found:
            alike = [t for t in topics.values() if self._has_shape(t.name, msgtype)]
            if alike:  # the driver's message under another package's name (a fork of the driver)
                names = ", ".join(f"{t.name} ({t.msgtype})" for t in alike)
                what = "the tactile frames" if msgtype == TYPE_TACTILE else "the joint states"
                one = len(alike) == 1
                raise SelectionError(f"{self.path}: no {msgtype} topic; {names} {'has' if one else 'have'} the same "
                                     f"fields under another name: read {'it' if one else 'one'} as {what}",
                                     path=str(self.path), field=field, value=alike[0].name if one else None)
            status = self.info.status
            why = f" (its {META_STATUS}: {status.reason})" if status is not None and status.ending is not Ending.COMPLETE \
                else ""
            raise MissingTopicError(f"{self.path}: no {msgtype} topic{self._hint()}; found: {listing}{why}",
                                    path=str(self.path), msgtype=msgtype)
        if len(found) > 1:
            names = ", ".join(f"{t.name} ({t.count if t.count is not None else '?'} messages)" for t in found)
            raise SelectionError(f"{self.path}: several {msgtype} topics: {names}; choose one",
                                 path=str(self.path), field=field)
        return found[0].name

    def _has_shape(self, topic: str, msgtype: str) -> bool:
        """Whether ``topic``'s type has the fields of ``msgtype`` (whatever its name)."""
        try:
            _, ts, typename = self.source.decoder(topic)
        except RecordingError:
            return False
        return has_driver_shape(ts, typename, msgtype, self.source.topics[topic].encoding == "ros1")

    def _same_fields(self, topic: str, msgtype: str) -> bool:
        """Whether the chosen ``topic``'s type is ``msgtype`` under another name (noted)."""
        try:
            _, ts, typename = self.source.decoder(topic)
        except RecordingError:
            return False
        same = has_driver_shape(ts, typename, msgtype, self.source.topics[topic].encoding == "ros1")
        if same:
            self.warnings.append(f"{topic} has type {self.source.topics[topic].msgtype}, read as {msgtype} "
                                 "(the same fields)")
        return same

    # ------------------------------------------------------------------ measurements

    def pad_reader(self) -> PadReader:
        """The decoder of the tactile frames' pads (and of every matrix's counts, checked)."""
        topic = self.source.topics[self.tactile_topic]
        decode_fn, ts, typename = self.source.decoder(self.tactile_topic)
        fast = is_driver_type(ts, typename, topic.encoding == "ros1")
        layout, threshold = self.info.layout, self.info.controller.contact_threshold_n
        return PadReader(self.path, self.tactile_topic, topic.encoding, tuple(self.pads),
                         None if fast else decode_fn, decode_fn, self.info.max_count,
                         threshold / layout.force_per_count_n)

    def measurements(self) -> Iterator[Measurement]:
        """The paired samples, in stamp order (see the module docstring)."""
        if not self._measured:
            raise RuntimeError("the measurements were left out (records(measurements=False))")
        by_log = True if self.stamps == "log" else None
        merger = JointMerger(self.path, self.joint_topic, self.source.decoder(self.joint_topic)[0],
                             zero=ZeroStamps(by_log), joint_names=self.joint_names)
        pads = self.pad_reader()
        counter: Counter = Counter()
        encoding = self.source.topics[self.tactile_topic].encoding
        frame_lag, frame_zero = Lag(), ZeroStamps(by_log)
        frames = frames_of(self._demux.stream(self.tactile_topic), encoding, self.own, counter, frame_lag, frame_zero)
        stats = Pairing("as recorded" if self.own else "nearest")
        pairing = pair_exact if self.own else pair_nearest
        samples = merger.samples_of(self._demux.stream(self.joint_topic))
        account = self.account if self.own else None
        if account is not None:
            account.sampling()
        for sample, frame in pairing(samples, frames, stats):
            if account is not None:
                account.sample(sample.stamp_ns)
            texels = pads.pads_of(frame)
            if texels is None:
                continue
            yield Measurement(sample.stamp_ns, sample.q, texels[0], texels[1],
                              None if frame.stamp_ns == sample.stamp_ns else frame.stamp_ns)
        self.loaded, self.used = pads.loaded, pads.frames
        self.stats = {"joint_messages": merger.messages, "joint_samples": merger.samples,
                      "joint_foreign": merger.foreign,
                      "joint_span_ns": merger.span_ns, "frames": counter["frames"], "pairs": stats.pairs,
                      "rule": stats.rule}
        self._measurement_warnings(merger, pads, counter, stats, frame_lag, frame_zero)
        self._account_done()

    def _measurement_warnings(self, merger: JointMerger, pads: PadReader, counter: Counter, stats: Pairing,
                              frame_lag: Lag, frame_zero: ZeroStamps) -> None:
        if not merger.messages:
            raise RecordingError(f"{self.path}: no {self.joint_topic} messages{self._hint()}", path=str(self.path))
        if not counter["frames"]:
            raise RecordingError(f"{self.path}: no {self.tactile_topic} messages{self._hint()}", path=str(self.path))
        hand = merger.messages - merger.foreign
        stamps = [n for n in (merger.zero.note(f"{self.joint_topic} messages of the hand", hand),
                              frame_zero.note("tactile frames", counter["frames"])) if n]
        joint_lag, tactile_lag = merger.lag.median_ns, frame_lag.median_ns
        if not self.own and self.stamps != "log" and joint_lag is not None and tactile_lag is not None \
                and abs(tactile_lag - joint_lag) > LAG_WARNING_NS:
            ahead = "behind" if tactile_lag > joint_lag else "ahead of"
            stamps.append(Advice(f"the tactile frames' header stamps run {number(abs(tactile_lag - joint_lag) / NS, 3)} s "
                                 f"{ahead} the joint states', relative to when each was logged (two clocks, or a late "
                                 "topic?): the pairing uses the header stamps; the log times pair them on one clock",
                                 "stamps", "log"))
        if not stats.pairs:
            text = (f"{self.path}: no joint state matches a tactile frame in time ({merger.samples} joint samples, "
                    f"{counter['frames']} frames)" + "".join(f"; {w}" for w in [*stamps, self._format_note] if w))
            advice = next((w for w in stamps if isinstance(w, Advice)), None)
            if advice is not None:  # the stamps of two clocks: the log times would pair them
                raise SelectionError(text + ": pair them so",
                                     path=str(self.path), field=advice.setting, value=advice.value)
            raise RecordingError(text, path=str(self.path))
        out = self.warnings
        out += stamps
        if merger.knuckle_off_rad > math.radians(2.0):
            out.append(f"sdh_knuckle_joint is up to {number(math.degrees(merger.knuckle_off_rad))} deg away from 90 deg "
                       "(the opposed pose the planar model assumes)")
        rule = "equal stamps" if stats.exact == stats.pairs and not self.own else stats.rule
        if stats.joints > stats.pairs:
            out.append(f"{stats.joints - stats.pairs} of {stats.joints} joint states have no tactile frame ({rule}) "
                       "and were dropped")
        unused = counter["frames"] - frame_zero.dropped - counter["late"] - counter["repeated"] - stats.pairs
        if unused > 0 and (self.own or counter["frames"] <= stats.joints):
            out.append(f"{unused} of {counter['frames']} tactile frames have no joint state ({rule}) and were dropped")
        if counter["late"] or counter["broken"]:
            out.append(f"{counter['late'] + counter['broken']} tactile frames out of order or unreadable were dropped")
        if merger.without_positions:
            out.append(f"{merger.without_positions} {self.joint_topic} messages of the hand's joints hold no "
                       "positions and were skipped")
        if merger.conflicts:
            out.append(f"{merger.conflicts} joint values given twice at one stamp with different values: "
                       "the first was used")
        if pads.out_of_range == pads.frames:
            raise RecordingError(f"{self.path}: every tactile frame holds counts outside 0 ... {pads.max_count}"
                                 f"{' or not finite' if pads.not_finite else ''}", path=str(self.path))
        out += pads.problems()
        dropped = pads.dropped_counts()
        if dropped:
            out.append(dropped)
        unloaded = [m for m in self.pads if not pads.loaded.get(m)]
        others = sorted(m for m, n in pads.loaded.items() if n and m not in self.pads)
        if unloaded and others:
            spare = iter(others)
            suggestion = [m if pads.loaded.get(m) else next(spare, m) for m in self.pads]
            which = " and ".join(map(str, unloaded))
            loaded = f"matrix {others[0]} does" if len(others) == 1 else f"matrices {', '.join(map(str, others))} do"
            out.append(Advice(f"the pads read are matrices {self.pads[0]} and {self.pads[1]}; matrix {which} never "
                              f"carries load, {loaded} (which matrices are the distal pads of f1 and f2, in that order?)",
                              "pads", ",".join(map(str, suggestion))))

    # ------------------------------------------------------------------ the other topics

    def records(self, kinds=None, measurements: bool = True) -> dict[str, Iterator]:
        """Iterators of ``"steps"``, ``"truth"`` and ``"timing"`` (those the recording has).

        ``kinds`` narrows the topics read, and ``measurements=False`` leaves out the joint
        states and tactile frames (before any stream is read: a topic read but never consumed
        would be held in memory).
        """
        if kinds is not None or not measurements:
            if self._demux_ is not None:
                raise RuntimeError("records(kinds) must come before the first stream is read")
            keep = {t for kind in (kinds if kinds is not None else _TOPIC_SETS["all"]) for t in _KIND_TOPICS[kind]}
            self._topics = [t for t in self._topics if t in keep]
            if not measurements:
                self._measured = []
        present = {t: (self._demux.stream(t), self.source.decoder(t)[0]) for t in self._topics}
        for topic in present:
            expected = TOPIC_TYPES[topic]
            if self.source.topics[topic].msgtype != expected:
                raise RecordingError(f"{self.path}: {topic} has type {self.source.topics[topic].msgtype}, "
                                     f"expected {expected}", path=str(self.path))
        return record_streams(self.path, present, self.warnings)

    def close(self) -> None:
        self.source.close()

    def __enter__(self) -> RecordingStream:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def open_recording(path: str | os.PathLike, selection: Selection | None = None, topics="all",
                   tap=None) -> RecordingStream:
    """Open a recording for streaming (a context manager); RecordingError naming the file if it
    cannot be read. ``topics``: ``"all"``, ``"measurements"`` or a set of ``"steps"``,
    ``"truth"``, ``"timing"`` (besides the measurements); ``tap(topic, log_time, data)``
    sees every message read. See the module docstring for what is read and how samples
    are paired."""
    return RecordingStream(path, selection, topics, tap)


def read_recording(path: str | os.PathLike, *, topics: str = "all", selection: Selection | None = None) -> Recording:
    """Read a whole recording (finished, or truncated by a killed writer) into records.

    ``topics``: ``"all"``, or ``"measurements"`` for the joint states and tactile frames only
    (steps, truth and timing are then empty). Holds everything in memory; the streaming
    commands use :func:`open_recording`. Raises RecordingError (one line naming the file).
    """
    with open_recording(path, selection, topics) as rec:
        measurements = tuple(rec.measurements())
        streams = rec.records() if topics == "all" else {}
        steps = tuple(streams.get("steps", ()))
        truth = tuple(streams.get("truth", ()))
        timing = tuple(streams.get("timing", ()))
        return Recording(path=rec.path, metadata=rec.metadata, complete=rec.complete, warnings=tuple(rec.warnings),
                         measurements=measurements, steps=steps, truth=truth, timing=timing)


def read_metadata(path: str | os.PathLike) -> dict[str, dict[str, str]]:
    """All metadata records of a recording, ``{name: {key: value}}`` (no messages decoded)."""
    with open_source(path) as src:
        return src.metadata
