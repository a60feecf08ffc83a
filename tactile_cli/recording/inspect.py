"""What a recording holds (``tactile info``, as ``ros2 bag info`` for bags): :func:`describe`.

One streaming pass over every message: the container and its encoding, the duration, each
topic's type, count and rate (from the log times), the joint samples and the tactile frames
(their own rate and jitter, from the header stamps), the pairing, which matrices carry
load in how many frames, the pads read, the calibration (recorded, given or assumed),
truth, status and the run's parameters. Returns plain data (SI units; the view formats it).
"""

from __future__ import annotations

import math

import numpy as np

from .fast import peek_stamp
from .metadata import META_HAND, META_RUN, META_SENSOR, status_data
from .containers import open_source
from .metadata import decode
from ..errors import RecordingError
from ..model.pad import ContactRuns, pad_reading
from .reader import Selection, open_recording
from .schema import DRIVER_PADS, MATRIX_NAMES, NS, TOPIC_CONTACTS, TOPIC_POSE, V1_MATRIX_NAMES, V1_PADS


class _Times:
    """Count, first and last of a series of times, and its periods' mean, spread and extremes."""

    def __init__(self):
        self.n, self.first, self.last = 0, None, None
        self._sum = self._sq = 0.0
        self.min_dt = self.max_dt = None

    def add(self, t: int) -> None:
        if self.last is not None:
            dt = float(t - self.last)
            self._sum += dt
            self._sq += dt * dt
            self.min_dt = dt if self.min_dt is None else min(self.min_dt, dt)
            self.max_dt = dt if self.max_dt is None else max(self.max_dt, dt)
        self.first = t if self.first is None else self.first
        self.last = t
        self.n += 1

    def rate_hz(self) -> float | None:
        span = (self.last - self.first) if self.n > 1 else 0
        return (self.n - 1) * NS / span if span > 0 else None

    def period_ms(self) -> dict | None:
        if self.n < 2:
            return None
        k = self.n - 1
        mean = self._sum / k
        std = math.sqrt(max(self._sq / k - mean * mean, 0.0))
        return {"mean": mean / 1e6, "std": std / 1e6, "min": self.min_dt / 1e6, "max": self.max_dt / 1e6}


class _Tap:
    """Sees every message the reader reads (:func:`~tactile_cli.recording.open_recording`'s tap)."""

    def __init__(self):
        self.log = {}
        self.frames = _Times()
        self.loads: dict[int, list] = {}  # matrix id -> [frames with load, max count, cells]
        self.frames_seen = 0

    def bind(self, rec) -> None:
        """The recording being read (before its first message)."""
        self.rec = rec
        self._encoding = rec.source.topics[rec.tactile_topic].encoding
        self._pads = rec.pad_reader()  # the reader's own decoding and checks of the counts
        self._load_counts = self._pads.load_counts

    def __call__(self, topic: str, log_time: int, data: bytes) -> None:
        times = self.log.get(topic)
        if times is None:
            times = self.log[topic] = _Times()
        times.add(log_time)
        if topic == self.rec.tactile_topic:
            self._frame(data)

    def _frame(self, data: bytes) -> None:
        try:
            stamp = peek_stamp(data, self._encoding)
            matrices = self._pads.matrices(data)
        except Exception:  # the reader's own pass reports damaged frames
            return
        self.frames.add(stamp)
        self.frames_seen += 1
        for mid, cx, cy, counts, _, _ in matrices:
            entry = self.loads.setdefault(mid, [0, 0, f"{cx} x {cy}"])
            if counts is not None and len(counts):  # (refused counts are the reader's warning)
                entry[0] += int(counts.sum()) >= self._load_counts
                entry[1] = max(entry[1], int(counts.max()))


def _pads_source(rec) -> str:
    if rec.pads_chosen:
        return "given"
    return "format 1, the raw DSA numbering" if tuple(rec.pads) == V1_PADS else "the driver's layout"


def describe(path, selection: Selection | None = None) -> dict:
    """Everything ``tactile info`` shows of one recording, as plain data (see the module docstring).

    A recording whose samples cannot be read (no joint states or tactile frames, several
    candidate topics, messages the samples cannot be made of) is still described, its topics
    and metadata, with ``"problem"`` saying what is wrong (``"problem_setting"``: the setting
    that would resolve it, if any). Raises RecordingError (one line naming the file) when it
    cannot be read at all.
    """
    try:
        return _describe(path, selection)
    except RecordingError as exc:  # the container itself is read again: its own error if it cannot be
        return _topics_only(path, selection, exc)


def _calibration(meta: dict, info, selection) -> dict:
    given = selection.calibration.force_per_count_n is not None if selection else False
    return {"sensor": "given" if given else "recorded" if META_SENSOR in meta else "assumed",
            "hand": "recorded" if META_HAND in meta else "assumed",
            "joint_stiffness": "recorded" if META_RUN in meta else "assumed",
            "force_per_count_n": info.layout.force_per_count_n, "texel_pitch_m": info.layout.pitch_m,
            "joint_stiffness_nm_per_rad": list(info.controller.joint_stiffness_nm_per_rad)}


def _topics_only(path, selection, problem: Exception) -> dict:
    with open_source(path) as src:
        log: dict[str, _Times] = {}
        for topic, t, _ in src.messages(list(src.topics)):
            log.setdefault(topic, _Times()).add(t)
        meta = src.metadata
        info = decode(meta, src.path, selection.calibration if selection else None)
        starts = [t.first for t in log.values()]
        ends = [t.last for t in log.values()]
        encodings = sorted({t.encoding for t in src.topics.values()})
        return {
            "file": str(src.path), "container": src.kind, "encoding": "/".join(encodings) or "-",
            "complete": src.complete, "format_version": info.format_version,
            "start_ns": min(starts, default=None),
            "duration_s": (max(ends) - min(starts)) / NS if starts else None,
            "topics": [{"topic": t.name, "type": t.msgtype, "encoding": t.encoding,
                        "count": log[t.name].n if t.name in log else 0,
                        "rate_hz": log[t.name].rate_hz() if t.name in log else None} for t in src.topics.values()],
            "joint_states": None, "tactile": None, "samples": None, "contact": None, "loaded_matrices": {},
            "pads": None,
            "default_pads": list(DRIVER_PADS), "calibration": _calibration(meta, info, selection),
            "assumptions": [str(a) for a in info.assumptions],
            "truth": TOPIC_POSE in src.topics and TOPIC_CONTACTS in src.topics,
            "status": status_data(info.status), "run": meta.get(META_RUN, {}), "curvatures": info.curvatures,
            "warnings": [],
            "problem": str(problem), "problem_setting": getattr(problem, "field", None),
        }


def _describe(path, selection: Selection | None) -> dict:
    tap = _Tap()
    with open_recording(path, selection, topics="measurements", tap=tap) as rec:
        tap.bind(rec)
        samples = _Times()
        contact = ContactRuns()
        layout, threshold = rec.info.layout, rec.info.controller.contact_threshold_n
        for m in rec.measurements():
            samples.add(m.stamp_ns)
            contact.add(pad_reading(m.texels1, layout, threshold)[0], pad_reading(m.texels2, layout, threshold)[0])
        src = rec.source
        all_log = [t for t in tap.log.values() if t.n]
        start = min((t.first for t in all_log), default=None)
        end = max((t.last for t in all_log), default=None)
        topics = [{"topic": t.name, "type": t.msgtype, "encoding": t.encoding,
                   "count": tap.log[t.name].n if t.name in tap.log else 0,
                   "rate_hz": tap.log[t.name].rate_hz() if t.name in tap.log else None}
                  for t in src.topics.values()]
        stats = rec.stats
        frames = tap.frames_seen or 1
        names = V1_MATRIX_NAMES if rec.info.format_version == "1" else MATRIX_NAMES
        loads = {str(mid): {"name": names[mid] if mid < len(names) else "?", "cells": e[2],
                            "frames_with_load": e[0], "share": e[0] / frames, "max_count": e[1]}
                 for mid, e in sorted(tap.loads.items())}
        meta = rec.metadata
        calibration = _calibration(meta, rec.info, selection)
        joint_rate = (stats["joint_samples"] - 1) * NS / stats["joint_span_ns"] if stats["joint_span_ns"] else None
        return {
            "file": str(rec.path), "container": src.kind,
            "encoding": src.topics[rec.tactile_topic].encoding, "complete": rec.complete,
            "format_version": rec.info.format_version,
            "start_ns": start, "duration_s": (end - start) / NS if start is not None else None,
            "topics": topics,
            "joint_states": {"topic": rec.joint_topic, "messages": stats["joint_messages"],
                             "other_publishers": stats["joint_foreign"],
                             "samples": stats["joint_samples"], "rate_hz": joint_rate},
            "tactile": {"topic": rec.tactile_topic, "frames": tap.frames.n, "rate_hz": tap.frames.rate_hz(),
                        "period_ms": tap.frames.period_ms()},
            "samples": {"paired": samples.n, "rule": stats["rule"], "rate_hz": samples.rate_hz()},
            "contact": {"lost_samples": list(contact.lost), "liftoffs": list(contact.liftoffs),
                        "text": contact.text()},
            "loaded_matrices": loads,
            "pads": {"matrices": list(rec.pads), "source": _pads_source(rec)},
            "default_pads": list(DRIVER_PADS),
            "calibration": calibration,
            "assumptions": [str(a) for a in rec.info.assumptions],
            "truth": TOPIC_POSE in src.topics and TOPIC_CONTACTS in src.topics,
            "status": status_data(rec.info.status),
            "run": meta.get(META_RUN, {}),
            "curvatures": rec.info.curvatures,
            "warnings": list(rec.warnings),
            "problem": None, "problem_setting": None,
        }
