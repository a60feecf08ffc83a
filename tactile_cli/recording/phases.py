"""Phases of a run: which spans of a recording used local curvatures and which did not.

A real hand's recording has no controller record of its own (no ``/manipulation/step``), so
the spans of Table I's two modes are given in one of two ways:

* **time ranges** (:func:`parse_phases`): ``"0-31.5:with,31.5-:without"``, seconds from the
  recording's first message (over every topic, as ``tactile info`` counts its duration); an
  open end runs to the last message; ``with`` / ``without`` local curvatures. Ranges are in
  order and do not overlap; samples outside every range are left out (and counted).
* **a marker topic** the user's controller publishes: ``std_msgs/Bool`` (``true`` = with
  local curvatures) or ``std_msgs/String`` (``with`` / ``without``; ``true`` / ``false``;
  any other text, e.g. ``idle``, ends the phase: the samples after it are left out). A
  marker takes effect at its log time and holds until the next marker of another value
  (a mode republished at a rate is one phase); the last phase runs to the end.

:func:`timeline_of` turns either into a :class:`Timeline` of absolute spans (integer ns, on
the samples' clock: their stamps as paired, see :mod:`tactile_cli.recording.reader`), which
says the phase of a sample's stamp (:meth:`Timeline.at`).
"""

from __future__ import annotations

import bisect
import math
import os
import re
from dataclasses import dataclass

from ..errors import RecordingError, SelectionError
from .containers import open_source
from .rosmsgs import structure
from .schema import NS

#: the words of a mode in a range and in a String marker
WITH, WITHOUT = "with", "without"
_TRUE = {"with", "with curvatures", "with local curvatures", "true", "1", "on", "yes"}
_FALSE = {"without", "without curvatures", "without local curvatures", "false", "0", "off", "no"}
#: the shapes of the marker messages read (std_msgs/Bool, std_msgs/String, or any type of the same fields)
MARKER_SHAPES = {(("data", "bool"),): "Bool", (("data", "string"),): "String"}
_RANGE = re.compile(r"^\s*(?P<start>[0-9]*\.?[0-9]+(?:[eE][+-]?[0-9]+)?)\s*-\s*"
                    r"(?P<end>[0-9]*\.?[0-9]+(?:[eE][+-]?[0-9]+)?)?\s*:\s*(?P<mode>[A-Za-z]+)\s*$")


@dataclass(frozen=True)
class PhaseSpan:
    """One given range: seconds from the first message (``end_s`` None: to the last one)."""

    start_s: float
    end_s: float | None
    use_curvatures: bool

    @property
    def text(self) -> str:
        end = "" if self.end_s is None else f"{self.end_s:g}"
        return f"{self.start_s:g}-{end}:{WITH if self.use_curvatures else WITHOUT}"


@dataclass(frozen=True)
class PhaseRanges:
    """Phases given as time ranges (:func:`parse_phases`)."""

    spans: tuple[PhaseSpan, ...]

    @property
    def text(self) -> str:
        return ",".join(s.text for s in self.spans)


@dataclass(frozen=True)
class PhaseTopic:
    """Phases from a marker topic the user's controller publishes."""

    topic: str


def parse_phases(value) -> PhaseRanges:
    """``"0-31.5:with,31.5-:without"`` (or a list of such items) -> :class:`PhaseRanges`;
    ValueError with a sentence if not (ranges in order, not overlapping, ``with`` or
    ``without``; only the last may be open)."""
    if isinstance(value, PhaseRanges):
        return value
    if isinstance(value, str):
        items = [v for v in value.split(",")]
    elif isinstance(value, (list, tuple)) and all(isinstance(v, str) for v in value):
        items = [p for v in value for p in v.split(",")]
    else:
        raise ValueError(f"expected ranges START-END:with|without, comma-separated, got {value!r}")
    spans = []
    for item in items:
        m = _RANGE.match(item)
        mode = m.group("mode").lower() if m else None
        if m is None or mode not in (WITH, WITHOUT):
            raise ValueError(f"{item.strip()!r}: expected START-END:with or START-END:without (seconds from the "
                             "first message; END may be left out: to the last message), e.g. 0-31.5:with,31.5-:without")
        start, end = float(m.group("start")), None if m.group("end") is None else float(m.group("end"))
        if not math.isfinite(start) or (end is not None and not (math.isfinite(end) and end > start)):
            raise ValueError(f"{item.strip()!r}: the end must come after the start")
        spans.append(PhaseSpan(start, end, mode == WITH))
    for a, b in zip(spans, spans[1:]):
        if a.end_s is None or b.start_s < a.end_s:
            raise ValueError(f"{a.text} and {b.text} overlap: give the ranges in order, each after the one before")
    if not spans:
        raise ValueError("no range given")
    return PhaseRanges(tuple(spans))


@dataclass(frozen=True)
class Phase:
    """One phase on the samples' clock: ``start_ns`` <= stamp < ``end_ns``."""

    start_ns: int
    end_ns: int  # exclusive (the largest int64 for "to the end")
    use_curvatures: bool


_END = 2 ** 63 - 1


@dataclass(frozen=True)
class Timeline:
    """The phases of one recording, in time order, and where they came from (``source``, in
    words) and the recording's first message (``start_ns``)."""

    phases: tuple[Phase, ...]
    source: str
    start_ns: int

    def at(self, stamp_ns: int) -> int | None:
        """The index of the phase holding ``stamp_ns`` (None: in none)."""
        i = bisect.bisect_right([p.start_ns for p in self.phases], stamp_ns) - 1
        if i >= 0 and stamp_ns < self.phases[i].end_ns:
            return i
        return None

    def mode_at(self, stamp_ns: int) -> bool | None:
        """``use_curvatures`` of the phase holding ``stamp_ns`` (None: in none)."""
        i = self.at(stamp_ns)
        return None if i is None else self.phases[i].use_curvatures

    def describe(self) -> str:
        """The phases as seconds from the first message: ``0-20.1:with, 20.1-:without``."""
        def s(ns):
            return f"{(ns - self.start_ns) / NS:.3f}".rstrip("0").rstrip(".")

        return ", ".join(f"{s(p.start_ns)}-{'' if p.end_ns == _END else s(p.end_ns)}:"
                         f"{WITH if p.use_curvatures else WITHOUT}" for p in self.phases)


def timeline_of(path: str | os.PathLike, spec: PhaseRanges | PhaseTopic) -> Timeline:
    """The :class:`Timeline` of a recording for the phases ``spec`` (see the module docstring).

    Raises RecordingError (naming the file) for a recording without messages or markers,
    SelectionError (``field`` ``phase_topic``) for a marker topic that is absent or of
    another type.
    """
    with open_source(path) as src:
        start = src.start_ns()
        if start is None:
            raise RecordingError(f"{src.path}: no messages, so no phases", path=str(src.path))
        if isinstance(spec, PhaseRanges):
            phases = tuple(Phase(start + round(s.start_s * NS), _END if s.end_s is None else start + round(s.end_s * NS),
                                 s.use_curvatures) for s in spec.spans)
            return Timeline(phases, "the phases given", start)
        return Timeline(_marker_phases(src, spec.topic), f"the markers of {spec.topic}", start)


def _marker_phases(src, topic: str) -> tuple[Phase, ...]:
    markers = [name for name in src.topics if _marker_kind(src, name) is not None]
    listing = ", ".join(f"{t} ({src.topics[t].msgtype})" for t in markers) or "none of type std_msgs/Bool or String"
    if topic not in src.topics:
        raise SelectionError(f"{src.path}: no topic {topic} (marker topics: {listing})", path=str(src.path),
                             field="phase_topic", value=markers[0] if len(markers) == 1 else None)
    kind = _marker_kind(src, topic)
    if kind is None:
        raise SelectionError(f"{src.path}: {topic} has type {src.topics[topic].msgtype}, expected std_msgs/Bool or "
                             f"std_msgs/String (a marker of the mode; marker topics: {listing})", path=str(src.path),
                             field="phase_topic", value=markers[0] if len(markers) == 1 else None)
    decode = src.decoder(topic)[0]
    phases: list[list] = []  # [start, end, mode]
    current = None
    for _, t, data in src.messages([topic]):
        try:
            value = decode(data).data
        except Exception as exc:
            raise RecordingError(f"{src.path}: cannot decode a {topic} message: {' '.join(str(exc).split())[:120]}",
                                 path=str(src.path)) from None
        mode = bool(value) if kind == "Bool" else (
            True if str(value).strip().lower() in _TRUE else False if str(value).strip().lower() in _FALSE else None)
        if mode == current and phases:
            continue
        if phases and phases[-1][1] == _END:
            phases[-1][1] = t
        if mode is not None:
            phases.append([t, _END, mode])
        current = mode
    if not phases:
        raise RecordingError(f"{src.path}: {topic} holds no marker of a mode (with or without local curvatures)",
                             path=str(src.path))
    return tuple(Phase(a, b, m) for a, b, m in phases if b > a)


def _marker_kind(src, topic: str) -> str | None:
    """``"Bool"`` or ``"String"`` for a topic of a marker's shape (``data``: a bool or a
    string, whatever the type's name), else None."""
    try:
        _, ts, typename = src.decoder(topic)
        return MARKER_SHAPES.get(structure(ts, typename))
    except Exception:  # no definition that can be read: not a marker
        return None
