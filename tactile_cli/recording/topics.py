"""The records of this tool's own topics (steps, truth, timing) and :class:`Recording`.

:func:`record_streams` turns the raw messages of ``/manipulation/step``, ``/truth/*`` and
``/manipulation/timing`` into :class:`~tactile_cli.model.records.StepRecord`,
:class:`~tactile_cli.model.records.TruthRecord` and :class:`~tactile_cli.model.records.TimingRecord`
iterators, in stamp order; a message repeated at the stamp of the previous one (a file in
which every message was written twice) is read once, and counted in a warning.
"""

from __future__ import annotations

import math
import pathlib
from dataclasses import dataclass
from typing import Any, Callable, Iterator

import numpy as np

from ..errors import RecordingError
from ..model.outcomes import Stop
from ..model.records import FingerFit, Measurement, StepRecord, TimingRecord, TruthRecord
from .containers import one_line
from .schema import (FIT_ARRAYS, FIT_SCALARS, NS, STEP_ARRAYS, STEP_SCALARS, TOPIC_CONTACTS, TOPIC_POSE, TOPIC_STEP, TOPIC_TIMING)


@dataclass(frozen=True)
class Recording:
    """A recording read back into records (:func:`~tactile_cli.recording.read_recording`).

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


def stamp_of(msg: Any) -> int:
    return int(msg.header.stamp.sec) * NS + int(msg.header.stamp.nanosec)


_INT = {"segment", "iteration", "stage"}
_BOOL = {"use_curvatures", "reachable", "mapping_flagged"}
_STR = {"termination", "note"}
_FIT_TYPES = {"ok": bool, "used": bool, "reason": str, "n_points": int, "oracle": bool}


def _arr(values: Any, shape: tuple[int, ...]) -> np.ndarray:
    return np.asarray(values, dtype=np.float64).reshape(shape)


def _scalar(name: str, value: Any):
    if name in _INT:
        return int(value)
    if name in _BOOL:
        return bool(value)
    if name in _STR:
        return str(value)
    return float(value)


#: fields a ManipulationStep of format 3 written before they existed lacks: their value then
_FIT_ADDED = {"curvature_low_per_m": (math.nan, math.nan), "curvature_high_per_m": (math.nan, math.nan),
              "oracle": (False, False)}


def step_of(msg: Any) -> StepRecord:
    """A StepRecord of a decoded ``ManipulationStep``."""
    centres = {name: _arr(getattr(msg, f"fit_{name}"), (2, 2)) for name in FIT_ARRAYS}
    values = {name: getattr(msg, f"fit_{name}") if name not in _FIT_ADDED else
              getattr(msg, f"fit_{name}", _FIT_ADDED[name]) for name in FIT_SCALARS}
    fits = tuple(
        FingerFit(**{name: _FIT_TYPES.get(name, float)(values[name][i]) for name in FIT_SCALARS},
                  **{name: centres[name][i].copy() for name in FIT_ARRAYS})
        for i in range(2))
    scalars = {name: _scalar(name, getattr(msg, name)) for name in STEP_SCALARS}
    scalars["termination"] = Stop.from_text(scalars["termination"])
    return StepRecord(stamp_ns=stamp_of(msg), fits=fits, **scalars,
                      **{name: _arr(getattr(msg, name), shape) for name, shape in STEP_ARRAYS.items()})


def timing_of(msg: Any) -> TimingRecord:
    return TimingRecord(stamp_ns=stamp_of(msg), iteration=int(msg.iteration), controller_s=float(msg.controller_s),
                        physics_s=float(msg.physics_s), sensor_s=float(msg.sensor_s), logging_s=float(msg.logging_s))


class _Counts:
    def __init__(self):
        self.repeated = 0
        self.late = 0


def _converted(path, topic: str, raw, decode: Callable, fn: Callable, stamp: Callable, counts: _Counts):
    """``(stamp, record)`` in stamp order; repeats of the previous stamp and stragglers skipped."""
    last = None
    for log_time, data in raw:
        try:
            msg = decode(data)
            value = fn(log_time, msg)
            key = stamp(log_time, msg)
        except (AttributeError, IndexError, TypeError, ValueError, KeyError) as exc:
            raise RecordingError(f"{path}: bad {topic} message at {log_time} ns: {one_line(exc)}",
                                 path=str(path)) from None
        except Exception as exc:  # the generic deserialiser on damaged bytes
            raise RecordingError(f"{path}: cannot decode a {topic} message: {one_line(exc)}", path=str(path)) from None
        if last is not None and key <= last:
            if key == last:
                counts.repeated += 1
            else:
                counts.late += 1
            continue
        last = key
        yield key, value


def _truth(path, poses, contacts, warnings: list[str]) -> Iterator[TruthRecord]:
    """Poses (by log time) joined with contacts (by header stamp)."""
    pose = next(poses, None)
    unpaired = 0
    for stamp, m in contacts:
        while pose is not None and pose[0] < stamp:
            unpaired += 1
            pose = next(poses, None)
        if pose is None or pose[0] != stamp:
            unpaired += 1
            continue
        try:
            yield TruthRecord(stamp_ns=stamp, object_pose=pose[1], contact_w_m=_arr(m.contact_w_m, (2, 2)),
                              contact_radius_m=_arr(m.contact_radius_m, (2,)),
                              contact_force_n=_arr(m.contact_force_n, (2,)))
        except ValueError as exc:
            raise RecordingError(f"{path}: bad {TOPIC_CONTACTS} message at {stamp} ns: {exc}", path=str(path)) from None
        pose = next(poses, None)
    unpaired += (pose is not None) + sum(1 for _ in poses)
    if unpaired:
        warnings.append(f"{unpaired} /truth messages without their pose/contacts partner were dropped")


def record_streams(path, present: dict[str, tuple], warnings: list[str]) -> dict[str, Iterator]:
    """``{"steps", "truth", "timing"}`` iterators of the topics ``present`` ({topic: (raw, decode)})."""
    counts = _Counts()
    header = lambda t, m: stamp_of(m)  # noqa: E731
    out: dict[str, Iterator] = {}

    def records(topic, fn, stamp=header):
        raw, decode = present[topic]
        return _converted(path, topic, raw, decode, fn, stamp, counts)

    def values(pairs):
        for _, value in pairs:
            yield value

    def noted(it):
        yield from it
        if counts.repeated or counts.late:
            warnings.append(f"{counts.repeated} repeated and {counts.late} out-of-order messages of this tool's "
                            "topics were read once or skipped")
            counts.repeated = counts.late = 0

    if TOPIC_STEP in present:
        out["steps"] = noted(values(records(TOPIC_STEP, lambda t, m: step_of(m))))
    if TOPIC_TIMING in present:
        out["timing"] = noted(values(records(TOPIC_TIMING, lambda t, m: timing_of(m))))
    if TOPIC_POSE in present and TOPIC_CONTACTS in present:
        poses = records(TOPIC_POSE, lambda t, m: np.array([m.x, m.y, m.theta], dtype=np.float64),
                        stamp=lambda t, m: t)
        out["truth"] = noted(_truth(path, poses, records(TOPIC_CONTACTS, lambda t, m: m), warnings))
    return out
