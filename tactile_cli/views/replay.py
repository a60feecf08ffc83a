"""Rerun views of a recording: the hand, the object, the contacts, the fits, the pads.

With :mod:`~tactile_cli.views.replay_layout` and :mod:`~tactile_cli.views.replay_viewer`, the
only modules of the project that import ``rerun`` (rerun-sdk 0.41). Everything shown
comes from a recording, never from the simulator. :class:`ReplayLog` is the one logging
code, fed by streams: it takes the samples, steps and truth :data:`BLOCK` iterations at a
time (``send_columns`` per block), so its memory does not grow with the recording's
length; :func:`log_stream` feeds it from an open recording
(:func:`~tactile_cli.recording.open_recording`, an offline fit computed on the way),
:func:`log_recording` from one read whole (:class:`tactile_cli.recording.Recording`). What
is known only at the end is logged then: the static ``info`` (counts, warnings), the
segment events, the pads' value range (static), and the layout's bounds
(:func:`~tactile_cli.views.replay_layout.blueprint`).

Timelines: ``iteration`` (sequence: the controller's iteration k of ``/manipulation/step``,
or the sample index when a recording has no steps) and ``sim_time`` (duration: the sample
stamp). Every per-iteration entity gets one row per sample on both (empty rows clear
what is not there, e.g. circles); the text logs and the true radius are sparse.

Entity paths (units m, N, mm for radii, degrees for angles in the plots):

=============================  ===============================================================
``world``                      static ``Transform3D`` mirroring y: rerun's 2D views draw y down
                               (rerun issue #1387), W has y up; the data below stay in W
``world/axes``                 static x_W, y_W arrows (10 mm) at the f1 proximal joint
``world/hand/f{1,2}/links``    base -> distal joint -> link tip, FK of the recorded joints
``world/hand/f{1,2}/pad``      distal pad surface, ``pad_point_w`` over s in [0, pad length]
``world/object/outline``       true outline at ``/truth/object_pose`` (absent without truth)
``world/contacts/current``     P_i,k (measured contact points)
``world/contacts/trace``       P_i,k-1 -> P_i,k per finger; shown from the start up to the
                               time cursor (:data:`HISTORY`), so the whole path is drawn
``world/targets/p_star``       P_i*
``world/targets/p_next``       P_i,k+1
``world/forces``               pad force on the object, along the inward normal, 2 mm per N
``world/circles``              fitted circles mapped into W (centre_w, radius)
``object``                     static mirror of y, as ``world``
``object/axes``                static x_O, y_O arrows at P_1,0
``object/truth_outline``       static true outline in O (aligned at the true first contact)
``object/mapped/f{1,2}``       P_i,k^o, shown from the start up to the cursor (history);
                               ``object/mapped/current``: P_i,k^o
``object/circles``             C_i^o: fitted circles in O (grey when the fit was rejected)
``pads/f{1,2}``                13 x 6 tensor of texel forces, N (``[y, x]``, row 0 at the tip);
                               one ``rr.log`` per frame (a Tensor column cannot be batched);
                               the value range (0 to the largest texel force) static
``series/force/*``             ``F_k``, ``F_d``, ``f1``, ``f2`` (N)
``series/gamma/*``             ``estimated`` gamma_k, ``target`` gamma_d, ``true`` (truth theta
                               minus its first value), ``paper`` Eq. (2) (hidden), degrees
``series/radius/*``            ``f1``, ``f2`` fitted radius used (mm, NaN = none);
                               ``true_f1``, ``true_f2`` true local radius (points, mm)
``series/curvature/*``         ``f1``, ``f2`` curvature used (1/m) with its 95 % interval
                               ``f1_low`` ... ``f2_high``; ``true_f1``, ``true_f2`` (points)
``series/mode/*``              ``segment``, ``use_curvatures``, ``stage``
``events/segments``            a text log entry at each segment start and end
``events/notes``               the controller's notes (fallbacks), DEBUG level
``info``                       static markdown summary of the run
=============================  ===============================================================

Circles: with ``fit_result`` None they are those the controller recorded online
(``StepRecord.fits``: ``center_w_m`` for used fits, ``center_o_m`` for every successful fit);
with an offline :class:`tactile_cli.offline.fit.FitResult` they are the offline fits, on the
same paths (``world/circles``, ``object/circles``, ``series/radius/f1|f2``), labelled with
the method, and ``info`` says which. A recording without steps (a real hand) shows the hand
and the pads, and with a ``fit_result`` also the offline contacts, mapped points and gamma.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, replace
from typing import Iterable, Iterator

import numpy as np
import rerun as rr

from ..model.geometry import rotation
from ..model.hand import link_points_w, pad_point_w
from ..model.outcomes import Kind
from ..recording import decode
from .replay_data import closed, fit_intervals, nan_array, step_intervals

APPLICATION_ID = "tactile"
#: f1 orange, f2 blue, in every view (and in the README)
FINGER_COLORS = np.array([[230, 120, 30], [40, 120, 230]], dtype=np.uint8)
#: entities whose rows add up to a history: the layout shows each from the start up to the cursor
HISTORY = ("world/contacts/trace", "object/mapped/f1", "object/mapped/f2")
GREY = np.array([150, 150, 150], dtype=np.uint8)
MAIN = [240, 200, 40]  # the estimate of each plot (visible on the dark and the light theme)
OBJECT_COLOR = np.array([110, 110, 110], dtype=np.uint8)
P_STAR_COLOR = np.array([200, 40, 200], dtype=np.uint8)
P_NEXT_COLOR = np.array([30, 170, 60], dtype=np.uint8)
FORCE_SCALE_M_PER_N = 0.002
PAD_SAMPLES = 24
#: iterations (steps, samples, truth samples) logged per ``send_columns`` call
BLOCK = 256
_MIRROR_Y = rr.Transform3D(scale=[1.0, -1.0, 1.0])


@dataclass(frozen=True)
class OfflineFit:
    """An offline fit to show instead of the controller's circles, computed while the replay
    streams (as ``tactile fit`` computes it): None = the recording's own setting."""

    method: str | None = None
    window: int | None = None
    joint_stiffness_nm_per_rad: tuple[float, float] | None = None
    calibration: dict | None = None  # the pads' calibration (SI fields of ControllerParams)


# ---------------------------------------------------------------------------- helpers


class _Clock:
    """Stamps to the ``iteration`` timeline: the iteration of the last step at or before a
    stamp (the first step's before it), one block of steps at a time; without steps the
    sample's index (:meth:`count`)."""

    def __init__(self):
        self._stamps = np.zeros(0, dtype=np.int64)
        self._iters = np.zeros(0, dtype=np.int64)
        self._carry: tuple[int, int] | None = None
        self._n = 0

    def steps(self, stamps, iterations) -> None:
        """The next block of steps (in stamp order)."""
        stamps, iterations = list(stamps), list(iterations)
        if self._carry is not None:
            stamps.insert(0, self._carry[0])
            iterations.insert(0, self._carry[1])
        self._stamps = np.array(stamps, dtype=np.int64)
        self._iters = np.array(iterations, dtype=np.int64)
        if len(stamps):
            self._carry = (stamps[-1], iterations[-1])

    def count(self, stamps) -> None:
        """The next block of samples of a recording without steps: their indices."""
        n = len(stamps)
        self.steps(stamps, range(self._n, self._n + n))
        self._n += n

    def iteration(self, stamps_ns) -> np.ndarray:
        pos = np.searchsorted(self._stamps, np.asarray(stamps_ns, dtype=np.int64), side="right") - 1
        return self._iters[np.clip(pos, 0, None)] if len(self._iters) else np.zeros(len(pos), dtype=np.int64)

    def columns(self, stamps_ns) -> list:
        stamps = np.asarray(stamps_ns, dtype=np.int64)
        return [rr.TimeColumn("iteration", sequence=self.iteration(stamps)),
                rr.TimeColumn("sim_time", duration=stamps.astype("timedelta64[ns]"))]


class Extent:
    """The smallest box holding the finite points added (2D, m)."""

    def __init__(self):
        self.lo = np.full(2, np.inf)
        self.hi = np.full(2, -np.inf)

    def add(self, points) -> None:
        pts = np.asarray(points, dtype=float).reshape(-1, 2)
        pts = pts[np.all(np.isfinite(pts), axis=1)]
        if len(pts):
            self.lo = np.minimum(self.lo, pts.min(axis=0))
            self.hi = np.maximum(self.hi, pts.max(axis=0))

    def points(self) -> np.ndarray:
        """Its corners (no point: an empty (0, 2) array)."""
        return np.stack([self.lo, self.hi]) if np.all(np.isfinite(self.lo)) else np.zeros((0, 2))


class _Peek:
    """An iterator that can look at its next item and hand out items while they qualify."""

    _END = object()

    def __init__(self, it: Iterable):
        self._it = iter(it)
        self._next = next(self._it, self._END)

    def __bool__(self) -> bool:
        return self._next is not self._END

    def take(self, n: int, until_ns: int | None = None, stamp=lambda x: x.stamp_ns) -> list:
        """Up to ``n`` items (those stamped at or before ``until_ns``, when given)."""
        out = []
        while self._next is not self._END and len(out) < n and (until_ns is None or stamp(self._next) <= until_ns):
            out.append(self._next)
            self._next = next(self._it, self._END)
        return out


def _sample_stamp(item) -> int:
    return item[0].stamp_ns


def _finite_rows(points: np.ndarray) -> np.ndarray:
    return np.all(np.isfinite(points), axis=-1)


def _ragged_points(per_row: np.ndarray):
    """(n, m, 2) with nan rows -> (flat finite points, per-row lengths, flat instance index)."""
    ok = _finite_rows(per_row)
    return per_row[ok], ok.sum(axis=1), np.nonzero(ok)[1]


#: name and colour of each time series (styled once, statically, where it is logged)
_SERIES_STYLE = {
    "series/force/F_k": ("F_k", MAIN),
    "series/force/F_d": ("F_d", [200, 0, 0]),
    "series/force/f1": ("pad f1", FINGER_COLORS[0]),
    "series/force/f2": ("pad f2", FINGER_COLORS[1]),
    "series/gamma/estimated": ("gamma_k (estimated)", MAIN),
    "series/gamma/target": ("gamma_d", [200, 0, 0]),
    "series/gamma/true": ("gamma (truth)", [30, 170, 60]),
    "series/gamma/paper": ("gamma Eq. (2)", [120, 120, 200]),
    "series/radius/f1": ("f1 fitted", FINGER_COLORS[0]),
    "series/radius/f2": ("f2 fitted", FINGER_COLORS[1]),
    "series/radius/true_f1": ("f1 true", FINGER_COLORS[0] // 2 + 60),
    "series/radius/true_f2": ("f2 true", FINGER_COLORS[1] // 2 + 60),
    "series/curvature/f1": ("f1 curvature", FINGER_COLORS[0]),
    "series/curvature/f2": ("f2 curvature", FINGER_COLORS[1]),
    "series/curvature/f1_low": ("f1 95 % low", FINGER_COLORS[0] // 2 + 100),
    "series/curvature/f1_high": ("f1 95 % high", FINGER_COLORS[0] // 2 + 100),
    "series/curvature/f2_low": ("f2 95 % low", FINGER_COLORS[1] // 2 + 100),
    "series/curvature/f2_high": ("f2 95 % high", FINGER_COLORS[1] // 2 + 100),
    "series/curvature/true_f1": ("f1 true", FINGER_COLORS[0] // 2 + 60),
    "series/curvature/true_f2": ("f2 true", FINGER_COLORS[1] // 2 + 60),
    "series/mode/segment": ("segment", MAIN),
    "series/mode/use_curvatures": ("use_curvatures", [200, 0, 200]),
    "series/mode/stage": ("stage (1 = local curvatures)", [30, 170, 60]),
}
_HIDDEN_SERIES = {"series/gamma/paper"}
_POINT_SERIES = {"series/radius/true_f1", "series/radius/true_f2", "series/curvature/true_f1",
                 "series/curvature/true_f2"}


# ---------------------------------------------------------------------------- the logger


class ReplayLog:
    """Logs a recording to a rerun stream block by block (see the module docstring).

    ``offline``: ``(method, window)`` of the offline fit whose circles replace the
    controller's (its iterations come with the samples), None for the online circles.
    After :meth:`run` and :meth:`finish`: ``w_extent`` / ``o_extent`` bound what the W and O
    views show, and the counts of what was logged.
    """

    def __init__(self, rec: rr.RecordingStream, path, info, offline: tuple[str, int] | None = None):
        self.rec, self.path, self.info, self.offline = rec, path, info, offline
        self.geom = info.hand
        self._styled: set[str] = set()
        self.samples = self.steps = self.truth = 0
        self.w_extent, self.o_extent = Extent(), Extent()
        self.w_extent.add([[0.0, 0.0], [self.geom.base_distance_m, 0.0]])
        self._peak = 0.0
        self._last_p: np.ndarray | None = None  # P_i of the last perception row (the trace's start)
        self._pose0 = None  # the first truth sample (pose, contact of f1)
        self._events: list[tuple[int, int, str, str]] = []  # (stamp, iteration, text, level)
        self._segments: set[int] = set()
        self._prev_step = None
        self._circles_label = None if offline is None else f"offline {offline[0]}, window {offline[1]}"
        self._s = np.linspace(0.0, self.geom.pad_length_m, PAD_SAMPLES)

    # ------------------------------------------------------------------ feeding

    def run(self, measurements: Iterable, steps: Iterable, truth: Iterable, fits: Iterable | None = None) -> None:
        """Log everything, :data:`BLOCK` iterations at a time: a block of steps, then the samples
        and truth up to its last stamp. ``fits``: the offline fit's iterations
        (:class:`~tactile_cli.offline.fit.IterationFit`), one per sample, in step with
        ``measurements``."""
        paired = zip(measurements, fits) if fits is not None else ((m, None) for m in measurements)
        samples, steps, truth = _Peek(paired), _Peek(steps), _Peek(truth)
        clock = _Clock()
        if not steps:  # a recording without steps: the samples set the timeline
            while samples:
                part = samples.take(BLOCK, stamp=_sample_stamp)
                clock.count([m.stamp_ns for m, _ in part])
                self._samples(part, clock, perceive=True)
                self._truth_until(truth, part[-1][0].stamp_ns, clock)
            self._truth_until(truth, None, clock)
            return
        while steps:
            block = steps.take(BLOCK)
            clock.steps([s.stamp_ns for s in block], [s.iteration for s in block])
            self._steps(block, clock)
            until = block[-1].stamp_ns if steps else None  # the last block takes the rest
            while samples:
                part = samples.take(BLOCK, until, stamp=_sample_stamp)
                if not part:
                    break
                self._samples(part, clock, perceive=False)
            self._truth_until(truth, until, clock)

    def _truth_until(self, truth: _Peek, until: int | None, clock: _Clock) -> None:
        while truth:
            part = truth.take(BLOCK, until)
            if not part:
                return
            self._truth(part, clock)

    def _static_once(self, path: str, archetype) -> None:
        if path not in self._styled:
            self._styled.add(path)
            self.rec.log(path, archetype, static=True)

    def _series(self, path: str, index: list, values) -> None:
        """Rows of one scalar series, with its static style (lines; points for sparse truth)."""
        name, color = _SERIES_STYLE[path]
        if path in _POINT_SERIES:
            style = rr.SeriesPoints(colors=[color], names=[name], marker_sizes=[1.5])
        else:
            style = rr.SeriesLines(colors=[color], names=[name], visible_series=[path not in _HIDDEN_SERIES])
        self._static_once(path, style)
        self.rec.send_columns(path, index, rr.Scalars.columns(scalars=np.asarray(values, dtype=float)))

    # ------------------------------------------------------------------ samples: hand, pads, offline fit

    def _samples(self, part: list, clock: _Clock, perceive: bool) -> None:
        meas = [m for m, _ in part]
        self.samples += len(meas)
        stamps = np.array([m.stamp_ns for m in meas], dtype=np.int64)
        geom, rec = self.geom, self.rec
        for i in range(2):
            links = [link_points_w(geom, i, m.joints_rad[2 * i:2 * i + 2]) for m in meas]
            pads = [pad_point_w(geom, i, m.joints_rad[2 * i:2 * i + 2], self._s)[0] for m in meas]
            for a, b in zip(links, pads):
                self.w_extent.add(a)
                self.w_extent.add(b[-1])
            color = FINGER_COLORS[i]
            rec.send_columns(f"world/hand/f{i + 1}/links", clock.columns(stamps), rr.LineStrips2D.columns(strips=links))
            rec.send_columns(f"world/hand/f{i + 1}/pad", clock.columns(stamps), rr.LineStrips2D.columns(strips=pads))
            self._static_once(f"world/hand/f{i + 1}/links", rr.LineStrips2D.from_fields(
                colors=[color], radii=rr.Radius.ui_points(3.0), labels=[f"f{i + 1}"]))
            self._static_once(f"world/hand/f{i + 1}/pad", rr.LineStrips2D.from_fields(
                colors=[color // 2], radii=rr.Radius.ui_points(1.5)))
        force_per_count = self.info.layout.force_per_count_n
        for m, k, t in zip(meas, clock.iteration(stamps).tolist(), stamps.tolist()):
            rec.set_time("iteration", sequence=k)
            rec.set_time("sim_time", duration=np.timedelta64(t, "ns"))
            for i, texels in enumerate((m.texels1, m.texels2)):
                forces = np.asarray(texels, dtype=np.float32) * force_per_count
                self._peak = max(self._peak, float(forces.max(initial=0.0)))
                rec.log(f"pads/f{i + 1}", rr.Tensor(forces, dim_names=["y (0 = tip)", "x"]))
        rec.reset_time()
        its = [it for _, it in part if it is not None]
        if its:
            self._offline_circles(its, clock)
            if perceive:
                used = [it for it in its if it.obs is not None]
                if used:
                    self._perception(np.array([it.stamp_ns for it in used], dtype=np.int64),
                                     lambda name: np.array([getattr(it.obs, name) for it in used], dtype=float),
                                     "p_w", clock)

    # ------------------------------------------------------------------ truth

    def _truth(self, part: list, clock: _Clock) -> None:
        if not part:
            return
        self.truth += len(part)
        rec, spec = self.rec, self.info.object_spec
        stamps = np.array([t.stamp_ns for t in part], dtype=np.int64)
        poses = np.array([t.object_pose for t in part], dtype=float)
        if self._pose0 is None:
            self._pose0 = (poses[0].copy(), np.array(part[0].contact_w_m[0], dtype=float))
            self._truth_outline()
        if spec is not None:
            outline = closed(spec.outline(128))
            strips = [outline @ rotation(th).T + xy for xy, th in zip(poses[:, :2], poses[:, 2])]
            rec.send_columns("world/object/outline", clock.columns(stamps), rr.LineStrips2D.columns(strips=strips))
            self._static_once("world/object/outline", rr.LineStrips2D.from_fields(
                colors=[OBJECT_COLOR], radii=rr.Radius.ui_points(1.5), labels=[spec.name]))
        self._series("series/gamma/true", clock.columns(stamps), np.degrees(poses[:, 2] - self._pose0[0][2]))
        radius = np.array([t.contact_radius_m for t in part], dtype=float)
        for i in range(2):
            with np.errstate(invalid="ignore"):  # (a NaN radius is no radius)
                ok = np.isfinite(radius[:, i]) & (radius[:, i] > 0)  # a polygon vertex reads 0
            if ok.any():
                self._series(f"series/radius/true_f{i + 1}", clock.columns(stamps[ok]), radius[ok, i] * 1e3)
                self._series(f"series/curvature/true_f{i + 1}", clock.columns(stamps[ok]), 1.0 / radius[ok, i])

    def _truth_outline(self) -> None:
        """The outline in O: O is W at k = 0 moved to P1_0; the object body is fixed in O."""
        spec = self.info.object_spec
        pose, c10 = self._pose0
        if spec is None or not np.all(np.isfinite(c10)):
            return
        outline = closed(spec.outline(128))
        x0, th0 = pose[:2], pose[2]
        body_p10 = rotation(-th0) @ (c10 - x0)
        outline_o = (outline - body_p10) @ rotation(th0).T
        self.rec.log("object/truth_outline", rr.LineStrips2D([outline_o], colors=[OBJECT_COLOR],
                                                              radii=rr.Radius.ui_points(1.0),
                                                              labels=[f"{spec.name} (true)"]), static=True)

    # ------------------------------------------------------------------ steps

    def _steps(self, block: list, clock: _Clock) -> None:
        self.steps += len(block)
        stamps = np.array([s.stamp_ns for s in block], dtype=np.int64)
        stack = lambda name: np.array([getattr(s, name) for s in block], dtype=float)  # noqa: E731
        self._perception(stamps, stack, "p_contact_w", clock)
        self.o_extent.add(stack("p_mapped_o"))
        idx = clock.columns(stamps)
        rec = self.rec
        for path, name, color in (("world/targets/p_star", "p_star_w", P_STAR_COLOR),
                                  ("world/targets/p_next", "p_target_w", P_NEXT_COLOR)):
            pts, lengths, inst = _ragged_points(stack(name))
            label = "P*" if name == "p_star_w" else "P_k+1"
            rec.send_columns(path, idx, rr.Points2D.columns(
                positions=pts, labels=[f"{label}{i + 1}" for i in inst]).partition(lengths))
            self._static_once(path, rr.Points2D.from_fields(colors=[color], radii=rr.Radius.ui_points(3.5),
                                                             show_labels=False))
        f_d = float(self.info.controller.force_target_n)
        for path, values in (("series/force/F_d", np.full(len(block), f_d)),
                             ("series/gamma/target", np.degrees(stack("gamma_target_rad"))),
                             ("series/mode/segment", stack("segment")),
                             ("series/mode/use_curvatures", stack("use_curvatures")),
                             ("series/mode/stage", stack("stage"))):
            self._series(path, idx, values)
        for s in block:  # segment boundaries: sent at the end (the number of segments is known then)
            self._segments.add(s.segment)
            prev = self._prev_step
            if prev is None or prev.segment != s.segment:
                if prev is not None:
                    self._segment_end(prev)
                self._events.append((s.stamp_ns, s.iteration, f"segment {s.segment + 1}/{{n}} starts at iteration "
                                     f"{s.iteration}: gamma_d = {math.degrees(s.gamma_target_rad):+.2f} deg, "
                                     f"{'with' if s.use_curvatures else 'without'} local curvatures", "INFO"))
            self._prev_step = s
        notes = [k for k, s in enumerate(block) if s.note]
        if notes:
            rec.send_columns("events/notes", clock.columns(stamps[notes]),
                             rr.TextLog.columns(text=[block[k].note for k in notes], level=["DEBUG"] * len(notes)))
        if self.offline is None:
            self._online_circles(block, clock)

    def _segment_end(self, s) -> None:
        self._events.append((s.stamp_ns, s.iteration, f"segment {s.segment + 1} ends at iteration {s.iteration}: "
                             f"{s.termination.text if s.termination else 'no termination recorded (the recording ends)'}",
                             "INFO" if s.termination is not None and s.termination.kind is Kind.SUCCESS else "WARN"))

    # ------------------------------------------------------------------ perception and circles

    def _perception(self, stamps: np.ndarray, stack, contact: str, clock: _Clock) -> None:
        """Contacts, their trace, forces, mapped points and the series, from steps or an offline fit."""
        rec = self.rec
        p_w, normal_w = stack(contact), stack("normal_w")
        finger_force = stack("finger_force_n")
        mapped = stack("p_mapped_o")
        idx = clock.columns(stamps)
        n = len(stamps)
        pts, lengths, inst = _ragged_points(p_w)
        rec.send_columns("world/contacts/current", idx, rr.Points2D.columns(
            positions=pts, colors=FINGER_COLORS[inst], labels=[f"P{i + 1}" for i in inst]).partition(lengths))
        self._static_once("world/contacts/current", rr.Points2D.from_fields(radii=rr.Radius.ui_points(5.0),
                                                                            show_labels=False))
        # history: per row k, one strip per finger from P_i,k-1 to P_i,k; the layout shows each
        # history entity over all rows up to the time cursor (HISTORY), so the path is drawn
        # whole without logging it again at every row (linear in the run's length)
        rows = p_w if self._last_p is None else np.concatenate([self._last_p[None], p_w])
        offset = 0 if self._last_p is None else 1
        finite = _finite_rows(rows)
        strips = []
        for k in range(offset, len(rows)):
            for i in range(2):
                ends = [rows[j, i] for j in (k - 1, k) if j >= 0 and finite[j, i]]
                strips.append(np.array(ends).reshape(-1, 2))
        self._last_p = p_w[-1].copy()
        rec.send_columns("world/contacts/trace", idx, rr.LineStrips2D.columns(strips=strips).partition([2] * n))
        self._static_once("world/contacts/trace", rr.LineStrips2D.from_fields(colors=FINGER_COLORS,
                                                                              radii=rr.Radius.ui_points(1.0)))
        # forces: arrows along the inward normal, length proportional to the pad force
        vec = normal_w * (finger_force[..., None] * FORCE_SCALE_M_PER_N)
        ok = _finite_rows(vec) & _finite_rows(p_w)
        colors2 = np.tile(FINGER_COLORS, (n, 1, 1))
        rec.send_columns("world/forces", idx, rr.Arrows2D.columns(
            origins=p_w[ok], vectors=vec[ok], colors=colors2[ok],
            labels=[f"{f:.2f} N" for f in finger_force[ok]]).partition(ok.sum(axis=1)))
        self._static_once("world/forces", rr.Arrows2D.from_fields(radii=rr.Radius.ui_points(1.5), show_labels=False))
        # object frame: mapped points, history per finger (one point per row, shown up to the
        # cursor: HISTORY) and current
        for i in range(2):
            m = mapped[:, i]
            ok_i = _finite_rows(m)
            rec.send_columns(f"object/mapped/f{i + 1}", idx,
                             rr.Points2D.columns(positions=m[ok_i]).partition(ok_i.astype(np.int64)))
            self._static_once(f"object/mapped/f{i + 1}", rr.Points2D.from_fields(
                colors=[FINGER_COLORS[i]], radii=rr.Radius.ui_points(2.0)))
        pts, lengths, inst = _ragged_points(mapped)
        rec.send_columns("object/mapped/current", idx, rr.Points2D.columns(
            positions=pts, colors=FINGER_COLORS[inst] // 2, labels=[f"P{i + 1}^o" for i in inst]).partition(lengths))
        self._static_once("object/mapped/current", rr.Points2D.from_fields(radii=rr.Radius.ui_points(4.5),
                                                                           show_labels=False))
        deg = np.degrees
        for path, values in (("series/force/F_k", stack("force_n")), ("series/force/f1", finger_force[:, 0]),
                             ("series/force/f2", finger_force[:, 1]),
                             ("series/gamma/estimated", deg(stack("gamma_rad"))),
                             ("series/gamma/paper", deg(stack("gamma_paper_rad")))):
            self._series(path, idx, values)

    def _online_circles(self, block: list, clock: _Clock) -> None:
        """The circles the controller recorded (``center_w_m`` of used fits, ``center_o_m`` of every fit)."""
        n = len(block)
        self._circles_label = "online (controller)"
        cw, rw, co, ro = nan_array(n, 2, 2), nan_array(n, 2), nan_array(n, 2, 2), nan_array(n, 2)
        used = np.zeros((n, 2), dtype=bool)
        for k, s in enumerate(block):
            for i, f in enumerate(s.fits):
                r = abs(f.radius_m)
                if not math.isfinite(r):
                    continue
                if np.all(np.isfinite(f.center_w_m)):
                    cw[k, i], rw[k, i] = f.center_w_m, r
                if np.all(np.isfinite(f.center_o_m)):
                    co[k, i], ro[k, i] = f.center_o_m, r
                used[k, i] = f.used
        stamps = np.array([s.stamp_ns for s in block], dtype=np.int64)
        self._circles(stamps, cw, rw, co, ro, used, None, clock)
        self._curvatures(stamps, step_intervals(block), clock)

    def _offline_circles(self, its: list, clock: _Clock) -> None:
        n = len(its)
        cw, rw, co, ro = nan_array(n, 2, 2), nan_array(n, 2), nan_array(n, 2, 2), nan_array(n, 2)
        used = np.zeros((n, 2), dtype=bool)
        for k, it in enumerate(its):
            if it.obs is None or not it.fits:
                continue
            for i, est in enumerate(it.fits):
                fit, r = est.fit, est.radius_m
                if r is not None:
                    cw[k, i] = it.obs.p_w[i] + r * it.obs.normal_w[i]
                    rw[k, i] = abs(r)
                    used[k, i] = True
                if fit.ok and fit.curvature_per_m != 0 and math.isfinite(fit.curvature_per_m):
                    co[k, i], ro[k, i] = fit.center_m, fit.radius_m
        stamps = np.array([it.stamp_ns for it in its], dtype=np.int64)
        self._circles(stamps, cw, rw, co, ro, used, self.offline[0], clock)
        self._curvatures(stamps, fit_intervals(its), clock)

    def _curvatures(self, stamps, values, clock: _Clock) -> None:
        """The used curvature of each finger and its 95 % interval (``values`` (n, 2, 3))."""
        idx = clock.columns(stamps)
        for i in range(2):
            for j, name in enumerate(("", "_low", "_high")):
                self._series(f"series/curvature/f{i + 1}{name}", idx, values[:, i, j])

    def _circles(self, stamps, center_w, radius_w, center_o, radius_o, used, method: str | None,
                 clock: _Clock) -> None:
        idx = clock.columns(stamps)
        n = len(stamps)
        fingers = np.tile([0, 1], (n, 1))
        tag = "" if method is None else f" (offline {method})"
        for path, centers, radii, colors_of in (
            ("world/circles", center_w, radius_w, lambda i, u: FINGER_COLORS[i]),
            ("object/circles", center_o, radius_o, lambda i, u: np.where(u[:, None], FINGER_COLORS[i], GREY)),
        ):
            ok = _finite_rows(centers) & np.isfinite(radii)
            i_ok = fingers[ok]
            labels = [f"C{i + 1}: r = {r * 1e3:.1f} mm{'' if u else ' (rejected)'}{tag}"
                      for i, r, u in zip(i_ok, radii[ok], used[ok])]
            self.rec.send_columns(path, idx, rr.Ellipses2D.columns(
                centers=centers[ok], half_sizes=np.repeat(radii[ok][:, None], 2, axis=1),
                colors=colors_of(i_ok, used[ok]), labels=labels).partition(ok.sum(axis=1)))
            self._static_once(path, rr.Ellipses2D.from_fields(line_radii=rr.Radius.ui_points(1.0),
                                                              show_labels=path.startswith("object")))
        for i in range(2):
            r_mm = np.where(used[:, i], radius_w[:, i] * 1e3, np.nan)
            self._series(f"series/radius/f{i + 1}", idx, r_mm)

    # ------------------------------------------------------------------ the end

    def finish(self, warnings: Iterable[str] = ()) -> None:
        """What is known only at the end: segment events, the pads' range, the static views, ``info``."""
        rec = self.rec
        if self._prev_step is not None:
            self._segment_end(self._prev_step)
        if self._events:
            clock = _Clock()
            clock.steps(*zip(*sorted({(t, k) for t, k, _, _ in self._events})))
            n = len(self._segments)
            rec.send_columns("events/segments", clock.columns([t for t, _, _, _ in self._events]),
                             rr.TextLog.columns(text=[text.replace("{n}", str(n)) for _, _, text, _ in self._events],
                                                level=[level for _, _, _, level in self._events]))
        if self.samples:
            value_range = (0.0, self._peak if self._peak > 0 else 1.0)
            for i in range(2):
                rec.log(f"pads/f{i + 1}", rr.Tensor.from_fields(value_range=value_range), static=True)
        for root in ("world", "object"):
            rec.log(root, _MIRROR_Y, static=True)
        axes = dict(vectors=[[0.01, 0.0], [0.0, 0.01]], colors=[[220, 50, 50], [50, 180, 50]],
                    radii=rr.Radius.ui_points(1.0))
        rec.log("world/axes", rr.Arrows2D(origins=[[0.0, 0.0], [0.0, 0.0]], labels=["x_W", "y_W"], **axes),
                static=True)
        rec.log("object/axes", rr.Arrows2D(origins=[[0.0, 0.0], [0.0, 0.0]], labels=["x_O", "y_O"], **axes),
                static=True)
        run, geom = self.info.run, self.geom
        lines = [f"# {self.path.name}", "",
                 f"- object: {run.get('object', 'unknown')}, protocol {run.get('protocol', '?')}, "
                 f"F_d = {run.get('controller.force_target_n', '?')} N, seed {run.get('seed', '?')}",
                 f"- {self.samples} samples, {self.steps} steps, {self.truth} truth samples",
                 f"- circles: {self._circles_label or 'none recorded'}",
                 f"- hand: l1 = {geom.l1_m * 1e3:.1f} mm, l2 = {geom.l2_m * 1e3:.1f} mm, "
                 f"base distance {geom.base_distance_m * 1e3:.1f} mm",
                 "- views: W and O with y up (mirrored by a static transform); forces 2 mm per N"]
        lines += [f"- warning: {w}" for w in warnings]
        rec.log("info", rr.TextDocument("\n".join(lines), media_type="text/markdown"), static=True)


# ---------------------------------------------------------------------------- entry points


def log_recording(rec: rr.RecordingStream, recording, fit_result=None, calibration=None) -> ReplayLog:
    """Log a recording read whole (:class:`~tactile_cli.recording.Recording`) to ``rec`` (see
    the module docstring for the paths) and return the :class:`ReplayLog`.

    ``fit_result`` (an offline :class:`~tactile_cli.offline.fit.FitResult` of the same
    recording, one iteration per sample) replaces the controller's online circles by the
    offline ones; ``calibration`` (:class:`~tactile_cli.recording.Calibration`) overrides
    the recording's. Nothing is read but the recording; the stream's time cursor is reset
    at the end.
    """
    info = decode(recording.metadata, recording.path, calibration)
    offline = None if fit_result is None else (fit_result.method, fit_result.window)
    log = ReplayLog(rec, recording.path, info, offline)
    log.run(recording.measurements, recording.steps, recording.truth,
            None if fit_result is None else fit_result.iterations)
    log.finish(recording.warnings)
    return log


def log_stream(rec: rr.RecordingStream, stream, fit: OfflineFit | None = None) -> ReplayLog:
    """Log an open recording (:func:`~tactile_cli.recording.open_recording` with the steps and
    the truth), streaming; with ``fit`` the offline fit is computed on the way, as ``tactile
    fit`` computes it. The recording's warnings (known at its end) go into ``info``."""
    from ..offline.fit import first_pass, iter_fits, with_settings  # (the offline fit only when asked for)

    info = stream.info
    offline, fits = None, None
    measurements: Iterator = stream.measurements()
    streams = stream.records()
    if fit is not None:
        params = with_settings(info.controller, fit.window, fit.joint_stiffness_nm_per_rad, fit.calibration)
        method = fit.method or params.method
        offline = (method, params.window)
        pad = first_pass(stream.path, stream.selection, params, info) if method == "pad" else None
        measurements, copy = itertools.tee(measurements, 2)  # (the fit is at most one sample behind)
        fits = (it for it, _ in iter_fits(copy, params, info.hand, info.layout, method, (), pad))
    log = ReplayLog(rec, stream.path, info, offline)
    log.run(measurements, streams.get("steps", ()), streams.get("truth", ()), fits)
    log.finish(stream.warnings)
    return log
