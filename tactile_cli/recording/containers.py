"""Opening what a recording comes in: MCAP files, ROS 1 bags, rosbag2 folders (mcap or sqlite3).

:func:`open_source` recognises the container by its content (magic bytes, ``metadata.yaml``),
not its name, and returns a :class:`Source`: the topics with their types, message encodings
and counts, the MCAP metadata, whether the file is complete, and :meth:`Source.messages`,
a stream of raw messages in log-time order, one chunk at a time (memory does not grow with
the recording's length).

* MCAP files (this tool's recordings, standalone MCAP with ``cdr`` or ``ros1`` encoding, the
  ``.mcap`` of a rosbag2 folder) are read with the ``mcap`` library: a finished file through
  its index, a file a killed writer left front to back up to its last complete chunk (the
  ``rosbags`` reader refuses those), messages decoded by a ``rosbags`` typestore built from
  the definitions the file embeds. A file holding two MCAP files one after the other
  (``cat a.mcap b.mcap``) is refused.
* ROS 1 bags and rosbag2 folders (and a ``.db3`` file) are read with ``rosbags``'
  ``AnyReader``; a rosbag2 bag without embedded definitions uses the ROS 2 standard types and
  the driver's (:mod:`~tactile_cli.recording.rosmsgs`). The ROS 1 reader loads the bag's
  index when it opens (about 170 bytes per message).

Every failure is a :class:`~tactile_cli.errors.RecordingError`: one line naming the file.
"""

from __future__ import annotations

import io
import os
import pathlib
import stat
import struct
from dataclasses import dataclass, field
from typing import Callable, Iterable, Iterator

from mcap.exceptions import EndOfFile
from mcap.opcode import Opcode
from mcap.reader import make_reader
from mcap.records import Channel, Footer, Message, Metadata, Schema
from mcap.stream_reader import StreamReader

from ..errors import RecordingError
from ..files import part_glob
from .rosmsgs import msg_name, store_of_schema, typestore
from .schema import MCAP_MAGIC

ROSBAG1_MAGIC = b"#ROSBAG V2.0\n"
SQLITE_MAGIC = b"SQLite format 3\x00"
_RECORD_LIMIT = 1 << 30


def one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split())[:200] or type(exc).__name__


@dataclass
class Topic:
    """One topic of a container: its message type (``pkg/msg/Name``), encoding and count."""

    name: str
    msgtype: str
    encoding: str  # "cdr", "ros1", or what an MCAP channel says
    count: int | None = None  # None when the container does not say (a truncated MCAP)
    schema: tuple[str, str, str] | None = field(default=None, repr=False)  # MCAP: (schema name, text, encoding)


class Source:
    """A container opened for reading (see the module docstring)."""

    path: pathlib.Path
    kind: str  # "MCAP", "ROS 1 bag", "rosbag2 (mcap)", "rosbag2 (sqlite3)"
    metadata: dict[str, dict[str, str]]
    complete: bool
    topics: dict[str, Topic]
    #: where an incomplete file (``complete`` False) turns to zeros where a record should start
    zeros_at: int | None = None
    notes: list[str] | tuple = ()  # warnings about the container (bytes after its end, files it does not list)

    def messages(self, topics: Iterable[str]) -> Iterator[tuple[str, int, bytes]]:
        """``(topic, log_time_ns, raw bytes)`` of the given topics, in log-time order."""
        raise NotImplementedError

    def decoder(self, topic: str) -> tuple[Callable[[bytes], object], object, str]:
        """``(decode, typestore, typename)`` of a topic: decode turns raw bytes into a message."""
        raise NotImplementedError

    def time_range(self) -> tuple[int, int] | None:
        """The log times of the container's first and last messages, over every topic (None:
        no message); from an MCAP file's statistics, else from one pass over the messages."""
        first = last = None
        for _, t, _ in self.messages(list(self.topics)):
            first = t if first is None else min(first, t)
            last = t if last is None else max(last, t)
        return None if first is None else (first, last)

    def start_ns(self) -> int | None:
        """The log time of the container's first message, over every topic (None: no message).

        From the container's index where it has one (MCAP statistics, a bag's chunk
        records, rosbag2's metadata), else from one pass over the messages' log times."""
        first = None
        for _, t, _ in self.messages(list(self.topics)):
            first = t if first is None else min(first, t)
        return first

    def close(self) -> None:
        """Release the file."""

    def __enter__(self) -> Source:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _error(p: pathlib.Path, text: str) -> RecordingError:
    return RecordingError(f"{p}: {text}", path=str(p))


#: a zero run this long at the end of a record's body says the record was cut by the zeros
ZERO_CUT = 4096
_HEAD = struct.Struct("<BQ")  # every MCAP record: opcode, body length
_FOOTER = Opcode.FOOTER


class _Window:
    """The first ``end`` bytes of an open file, as a read-only seekable stream (what the mcap
    readers are given: nothing past the end of the recording's records is read)."""

    def __init__(self, f, end: int):
        self._f, self.end, self.pos = f, end, 0

    def read(self, n: int = -1) -> bytes:
        n = self.end - self.pos if n is None or n < 0 else min(n, self.end - self.pos)
        if n <= 0:
            return b""
        self._f.seek(self.pos)
        data = self._f.read(n)
        self.pos += len(data)
        return data

    def seek(self, offset: int, whence: int = io.SEEK_SET) -> int:
        base = {io.SEEK_SET: 0, io.SEEK_CUR: self.pos, io.SEEK_END: self.end}[whence]
        self.pos = max(0, base + offset)
        return self.pos

    def tell(self) -> int:
        return self.pos

    def seekable(self) -> bool:
        return True

    def readable(self) -> bool:
        return True


class McapSource(Source):
    """An MCAP file, finished or truncated.

    Opening walks the file's top-level records (9 bytes each: opcode and length; the
    bodies are skipped) up to the footer, so that the cost of a damaged file follows its
    content: the walk ends at a zero byte where a record should start (a preallocated or
    zero-filled file: a record cut by such zeros is left out too), at a record that runs
    past the end of the file, or at a second file's magic after the footer (``cat a.mcap
    b.mcap``, refused). Nothing past that point is read.
    """

    def __init__(self, p: pathlib.Path):
        self.path, self.kind = p, "MCAP"
        self._start_ns: int | None = None  # the first log time, when the index or the scan gave it
        self._range: tuple[int, int] | None = None  # the first and last, when the index gave them
        self._f = open(p, "rb")
        self.notes: list[str] = []
        try:
            self._size = os.fstat(self._f.fileno()).st_size
            self.complete = self._walk()
            self.metadata, self.topics = {}, {}
            self._schemas: dict[int, Schema] = {}
            if not (self.complete and self._read_summary()):
                self._scan()
        except BaseException:
            self._f.close()
            raise

    def close(self) -> None:
        self._f.close()

    def start_ns(self) -> int | None:
        return self._start_ns if self._start_ns is not None else super().start_ns()

    def time_range(self) -> tuple[int, int] | None:
        return self._range if self._range is not None else super().time_range()

    def _head(self, pos: int) -> tuple[int, int] | None:
        self._f.seek(pos)
        data = self._f.read(_HEAD.size)
        return _HEAD.unpack(data) if len(data) == _HEAD.size else None

    def _walk(self) -> bool:
        """Where the records end (``self._end``); True when the footer and the end magic are there."""
        pos, prev = len(MCAP_MAGIC), None
        while True:
            head = self._head(pos)
            if head is None:  # the file ends inside a record header (or at a record's end: truncated)
                self._end = pos
                return False
            opcode, length = head
            if opcode == 0:
                self._zeros_at(pos, prev)
                return False
            if length > self._size - pos - _HEAD.size:  # a record cut by the end of the file
                self._end = pos
                return False
            if opcode == _FOOTER:
                return self._after_footer(pos + _HEAD.size + length)
            prev = (pos, length)
            pos += _HEAD.size + length

    def _zeros_at(self, pos: int, prev: tuple[int, int] | None) -> None:
        """A zero byte where the record at ``pos`` should start: the read ends there, or at the
        start of ``prev`` (the record before) when its body ends in a run of zeros (cut by them)."""
        start = pos
        if prev is not None:
            body = prev[0] + _HEAD.size
            start = _zero_run_start(self._f, body, pos)
            if pos - start < min(ZERO_CUT, pos - body) or pos == body:
                start = pos  # the record before ends as it may (a few zero bytes): it is whole
        self._end = prev[0] if start < pos else pos
        self.zeros_at = start

    def _after_footer(self, end: int) -> bool:
        self._f.seek(end)
        if self._f.read(len(MCAP_MAGIC)) != MCAP_MAGIC:
            self._end = end
            return False
        self._end = end + len(MCAP_MAGIC)
        rest = self._size - self._end
        if rest <= 0:
            return True
        self._f.seek(self._end)
        head = self._f.read(65536)
        if head.startswith(MCAP_MAGIC):
            raise _error(self.path, f"holds more than one MCAP file (the first ends near byte {self._end}: files "
                                    "joined with cat?); split it or give the files one by one")
        zeros = not head.strip(b"\0")
        what = "zeros" if zeros and rest <= len(head) else "they start with zeros" if zeros else "not a recording"
        self.notes.append(f"{rest} bytes after the end of the recording (byte {self._end}) ignored ({what})")
        return True

    def _window(self) -> _Window:
        return _Window(self._f, self._end)

    def _read_summary(self) -> bool:
        """Topics, counts and metadata from the file's index; False when it has none."""
        try:
            reader = make_reader(self._window())
            summary = reader.get_summary()
            if summary is None:
                return False
            metadata = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
        except Exception:  # a damaged index: read the file front to back instead
            return False
        counts = summary.statistics.channel_message_counts if summary.statistics else {}
        if summary.statistics is not None and summary.statistics.message_count:
            self._start_ns = summary.statistics.message_start_time
            self._range = (summary.statistics.message_start_time, summary.statistics.message_end_time)
        self._schemas = dict(summary.schemas)
        for channel in summary.channels.values():
            self._add_topic(channel, counts.get(channel.id))
        self.metadata = metadata
        return True

    def _add_topic(self, channel: Channel, count: int | None) -> None:
        schema = self._schemas.get(channel.schema_id)
        msgtype = msg_name(schema.name) if schema is not None else ""
        topic = self.topics.get(channel.topic)
        if topic is None:
            self.topics[channel.topic] = Topic(channel.topic, msgtype, channel.message_encoding, count,
                                               (schema.name, _text(schema), schema.encoding)
                                               if schema is not None else None)
        elif count is not None:
            topic.count = (topic.count or 0) + count

    def _scan(self) -> None:
        """Front to back (a file without an index): metadata, topics and message counts."""
        counts: dict[int, int] = {}
        channels: dict[int, Channel] = {}
        for record in self._records():
            kind = type(record)
            if kind is Message:
                counts[record.channel_id] = counts.get(record.channel_id, 0) + 1
                if self._start_ns is None or record.log_time < self._start_ns:
                    self._start_ns = record.log_time
            elif kind is Channel:
                channels[record.id] = record
            elif kind is Schema:
                self._schemas[record.id] = record
            elif kind is Metadata:
                self.metadata[record.name] = dict(record.metadata)
        for channel in channels.values():
            self._add_topic(channel, counts.get(channel.id, 0))

    def _records(self):
        """Every record front to back up to where the walk ended; a truncated end stops cleanly,
        corruption before it raises."""
        window = self._window()
        try:
            for record in StreamReader(window, validate_crcs=True, record_size_limit=_RECORD_LIMIT).records:
                yield record
                if type(record) is Footer:
                    return
        except RecordingError:
            raise
        except Exception as exc:
            if window.pos < window.end or not isinstance(exc, EndOfFile):
                raise _error(self.path, f"corrupt MCAP data near byte {window.pos}: {one_line(exc)}") from None

    def messages(self, topics):
        wanted = set(topics)
        channels: dict[int, str | None] = {}
        for record in self._records():
            kind = type(record)
            if kind is Message:
                topic = channels.get(record.channel_id, "")
                if topic is None:
                    continue
                if topic == "":
                    raise _error(self.path, f"message on unknown channel {record.channel_id}")
                yield topic, record.log_time, record.data
            elif kind is Channel:
                channels[record.id] = record.topic if record.topic in wanted else None
                self._schemas.setdefault(record.schema_id, None)
            elif kind is Schema:
                self._schemas[record.id] = record

    def decoder(self, topic: str):
        t = self.topics[topic]
        if t.schema is None:
            raise _error(self.path, f"{topic} has no schema")
        if t.encoding not in ("cdr", "ros1"):
            raise _error(self.path, f"{topic} is encoded as {t.encoding!r}, not cdr or ros1")
        name, text, schema_encoding = t.schema
        try:
            typename, ts = store_of_schema(name, text, t.encoding == "ros1", schema_encoding)
        except ValueError as exc:
            raise _error(self.path, f"cannot parse the {name} schema: {exc}") from None
        fn = ts.deserialize_ros1 if t.encoding == "ros1" else ts.deserialize_cdr
        return (lambda data: fn(data, typename)), ts, typename


def _text(schema: Schema) -> str:
    return schema.data.decode("utf-8", errors="replace")


class RosbagsSource(Source):
    """A ROS 1 bag, a rosbag2 folder or a ``.db3`` file, through ``rosbags``' AnyReader."""

    def __init__(self, p: pathlib.Path, kind: str):
        from rosbags.highlevel import AnyReader  # rosbags only for bags

        self.path, self.kind, self.metadata, self.complete = p, kind, {}, True
        try:
            self._reader = AnyReader([p], default_typestore=typestore(False))
            self._reader.open()
        except Exception as exc:
            raise _error(p, _rosbags_problem(exc)) from None
        self._ros1 = not self._reader.is2
        self.topics = {}
        self._connections: dict[str, list] = {}
        for c in self._reader.connections:
            self._connections.setdefault(c.topic, []).append(c)
            topic = self.topics.get(c.topic)
            if topic is None:
                self.topics[c.topic] = Topic(c.topic, c.msgtype, "ros1" if self._ros1 else "cdr", c.msgcount)
            else:
                topic.count = (topic.count or 0) + c.msgcount
        self.notes = []
        if kind != "ROS 1 bag":
            files = [p] if p.is_file() else list(p.iterdir())
            # (a file-compressed bag's storage files end in .mcap.zstd / .db3.zstd)
            suffixes = {pathlib.Path(f.name.removesuffix(".zstd")).suffix for f in files}
            storage = sorted({{".mcap": "mcap", ".db3": "sqlite3"}.get(x) for x in suffixes} - {None})
            self.kind = f"rosbag2 ({', '.join(storage) or 'unknown storage'})"
            if p.is_dir():
                self.notes += _unlisted(p, files)

    def close(self) -> None:
        try:
            self._reader.close()
        except Exception:
            pass

    def start_ns(self) -> int | None:
        try:
            return int(self._reader.start_time) if self._reader.message_count else None
        except Exception:  # an index that does not say: the messages do
            return super().start_ns()

    def messages(self, topics):
        conns = [c for t in topics for c in self._connections.get(t, ())]
        if not conns:
            return
        try:
            for conn, t, raw in self._reader.messages(connections=conns):
                yield conn.topic, t, bytes(raw)
        except RecordingError:
            raise
        except Exception as exc:
            raise _error(self.path, f"cannot read the bag: {one_line(exc)}") from None

    def decoder(self, topic: str):
        ts = self._reader.typestore
        typename = self.topics[topic].msgtype
        if typename not in ts.fielddefs:
            raise _error(self.path, f"{topic}: no definition of {typename} in the bag")
        fn = ts.deserialize_ros1 if self._ros1 else ts.deserialize_cdr
        return (lambda data: fn(data, typename)), ts, typename


_STORAGE_SUFFIXES = (".mcap", ".db3", ".mcap.zstd", ".db3.zstd")


def _unlisted(folder: pathlib.Path, files: list[pathlib.Path]) -> list[str]:
    """The warning about storage files of a rosbag2 folder that its ``metadata.yaml`` does not
    list (``rosbags`` reads only the listed ones: the rest of a run would be left out unsaid)."""
    try:
        from ruamel.yaml import YAML  # rosbags' own YAML reader

        info = YAML(typ="safe").load((folder / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
        listed = {pathlib.PurePath(str(x)).name for x in info["relative_file_paths"]}
    except Exception:  # (rosbags has opened the bag: its metadata are readable; any doubt is no warning)
        return []
    extra = sorted(f.name for f in files if f.is_file() and f.name.endswith(_STORAGE_SUFFIXES) and f.name not in listed)
    if not extra:
        return []
    names = ", ".join(extra[:4]) + (", ..." if len(extra) > 4 else "")
    return [f"{len(extra)} storage file{'s' if len(extra) > 1 else ''} in the folder {'are' if len(extra) > 1 else 'is'} "
            f"not listed in its metadata.yaml and not read: {names} (a recorder that did not finish its "
            "metadata? the run may hold more than is read)"]


def _rosbags_problem(exc: BaseException) -> str:
    text = one_line(exc)
    if "not indexed" in text:
        return "the bag is not indexed (was rosbag record killed?): run rosbag reindex on it"
    if "File end magic is invalid" in text:
        return "the bag's MCAP file is truncated (its writer did not finish)"
    return f"cannot open the bag: {text}"


def _folder_problem(p: pathlib.Path) -> RecordingError:
    try:
        names = sorted(x.name + ("/" if x.is_dir() else "") for x in p.iterdir())
    except OSError as exc:
        return _error(p, f"cannot list the folder: {exc.strerror or exc}")
    found = "it is empty" if not names else "it holds " + ", ".join(names[:6]) + (", ..." if len(names) > 6 else "")
    return _error(p, f"a folder but not a rosbag2 bag (no metadata.yaml); {found}")


def _zero_run_start(f, lo: int, hi: int, block: int = 1 << 16) -> int:
    """Where the run of zero bytes that ends at ``hi`` starts (not before ``lo``)."""
    pos = hi
    while pos > lo:
        n = min(block, pos - lo)
        f.seek(pos - n)
        data = f.read(n)
        kept = data.rstrip(b"\0")
        if kept:
            return pos - n + len(kept)
        pos -= n
    return lo


def check_path(path: str | os.PathLike) -> pathlib.Path:
    """``path`` exists and is a regular file or a folder (a FIFO or a device would block or lie)."""
    p = pathlib.Path(path)
    try:
        st = p.stat()
    except FileNotFoundError:
        parts = sorted(p.parent.glob(part_glob(p))) if p.parent.is_dir() else []
        hint = f" (an unfinished recording is at {parts[-1].name})" if parts else ""
        raise _error(p, f"no such file{hint}") from None
    except OSError as exc:
        raise _error(p, exc.strerror or one_line(exc)) from None
    if not (stat.S_ISREG(st.st_mode) or stat.S_ISDIR(st.st_mode)):
        what = "a FIFO" if stat.S_ISFIFO(st.st_mode) else "a socket" if stat.S_ISSOCK(st.st_mode) else "a device"
        raise _error(p, f"not a regular file ({what}): give a recording file")
    return p


def open_source(path: str | os.PathLike) -> Source:
    """Open a recording in any container (see the module docstring); RecordingError if not."""
    p = check_path(path)
    if p.is_dir():
        if not (p / "metadata.yaml").is_file():
            raise _folder_problem(p)
        return RosbagsSource(p, "rosbag2")
    try:
        with open(p, "rb") as f:
            head = f.read(16)
    except OSError as exc:
        raise _error(p, exc.strerror or one_line(exc)) from None
    if not head:
        raise _error(p, "empty file, not a recording")
    if head.startswith(MCAP_MAGIC):
        return McapSource(p)
    if head.startswith(ROSBAG1_MAGIC):
        if p.suffix != ".bag":
            raise _error(p, "a ROS 1 bag must be named *.bag to be read")
        return RosbagsSource(p, "ROS 1 bag")
    if head.startswith(SQLITE_MAGIC):
        if p.suffix != ".db3":
            raise _error(p, "an SQLite file: a rosbag2 storage file must be named *.db3 to be read (or give "
                            "its folder)")
        return RosbagsSource(p, "rosbag2")
    raise _error(p, "not a recording: neither an MCAP file nor a ROS 1 bag (bad magic bytes)")
