"""Rerun views of a recording: the hand, the object, the contacts, the fits, the pads.

With :mod:`~tactile_cli.views.replay_layout` and :mod:`~tactile_cli.views.replay_viewer`, the
only modules of the project that import ``rerun`` (rerun-sdk 0.41). Everything shown
comes from a recording (:class:`tactile_cli.recording.Recording`), never from the
simulator; :func:`log_recording` is the one logging function, fed by data.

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
                               one ``rr.log`` per frame (a Tensor column cannot be batched)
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

import math

import numpy as np
import rerun as rr

from ..model.geometry import rotation
from ..model.hand import link_points_w, pad_point_w
from ..model.outcomes import Kind
from ..recording import decode
from .replay_data import Circles, Perception, closed, offline_circles, online_circles, perception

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
_MIRROR_Y = rr.Transform3D(scale=[1.0, -1.0, 1.0])


# ---------------------------------------------------------------------------- logging


class _Timeline:
    """Maps sample stamps to the ``iteration`` and ``sim_time`` timelines."""

    def __init__(self, recording):
        steps = recording.steps
        if steps:
            self._stamps = np.array([s.stamp_ns for s in steps], dtype=np.int64)
            self._iters = np.array([s.iteration for s in steps], dtype=np.int64)
        else:
            self._stamps = np.array([m.stamp_ns for m in recording.measurements], dtype=np.int64)
            self._iters = np.arange(len(self._stamps), dtype=np.int64)

    def iteration(self, stamps_ns: np.ndarray) -> np.ndarray:
        """The iteration of each stamp: that of the last step at or before it (else the first)."""
        pos = np.searchsorted(self._stamps, stamps_ns, side="right") - 1
        return self._iters[np.clip(pos, 0, None)]

    def columns(self, stamps_ns) -> list:
        stamps = np.asarray(stamps_ns, dtype=np.int64)
        return [rr.TimeColumn("iteration", sequence=self.iteration(stamps)),
                rr.TimeColumn("sim_time", duration=stamps.astype("timedelta64[ns]"))]


def _finite_rows(points: np.ndarray) -> np.ndarray:
    return np.all(np.isfinite(points), axis=-1)


def _ragged_points(per_row: np.ndarray):
    """(n, m, 2) with nan rows -> (flat finite points, per-row lengths, flat instance index)."""
    ok = _finite_rows(per_row)
    return per_row[ok], ok.sum(axis=1), np.nonzero(ok)[1]


def _log_static(rec: rr.RecordingStream, recording, info, circles: Circles | None) -> None:
    geom = info.hand
    for root in ("world", "object"):
        rec.log(root, _MIRROR_Y, static=True)
    axes = dict(vectors=[[0.01, 0.0], [0.0, 0.01]], colors=[[220, 50, 50], [50, 180, 50]],
                radii=rr.Radius.ui_points(1.0))
    rec.log("world/axes", rr.Arrows2D(origins=[[0.0, 0.0], [0.0, 0.0]], labels=["x_W", "y_W"], **axes),
            static=True)
    rec.log("object/axes", rr.Arrows2D(origins=[[0.0, 0.0], [0.0, 0.0]], labels=["x_O", "y_O"], **axes),
            static=True)
    run = info.run
    lines = [f"# {recording.path.name}", "",
             f"- object: {run.get('object', 'unknown')}, protocol {run.get('protocol', '?')}, "
             f"F_d = {run.get('controller.force_target_n', '?')} N, seed {run.get('seed', '?')}",
             f"- {len(recording.measurements)} samples, {len(recording.steps)} steps, "
             f"{len(recording.truth)} truth samples",
             f"- circles: {circles.label if circles else 'none recorded'}",
             f"- hand: l1 = {geom.l1_m * 1e3:.1f} mm, l2 = {geom.l2_m * 1e3:.1f} mm, "
             f"base distance {geom.base_distance_m * 1e3:.1f} mm",
             "- views: W and O with y up (mirrored by a static transform); forces 2 mm per N"]
    lines += [f"- warning: {w}" for w in recording.warnings]
    rec.log("info", rr.TextDocument("\n".join(lines), media_type="text/markdown"), static=True)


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


def _send_series(rec, path: str, index: list, values) -> None:
    """One scalar series, whole, with its static style (lines; points for sparse truth)."""
    name, color = _SERIES_STYLE[path]
    if path in _POINT_SERIES:
        style = rr.SeriesPoints(colors=[color], names=[name], marker_sizes=[1.5])
    else:
        style = rr.SeriesLines(colors=[color], names=[name], visible_series=[path not in _HIDDEN_SERIES])
    rec.log(path, style, static=True)
    rec.send_columns(path, index, rr.Scalars.columns(scalars=np.asarray(values, dtype=float)))


def _log_hand(rec, recording, geom, tl: _Timeline) -> None:
    meas = recording.measurements
    stamps = np.array([m.stamp_ns for m in meas], dtype=np.int64)
    s = np.linspace(0.0, geom.pad_length_m, PAD_SAMPLES)
    for i in range(2):
        links = [link_points_w(geom, i, m.joints_rad[2 * i:2 * i + 2]) for m in meas]
        pads = [pad_point_w(geom, i, m.joints_rad[2 * i:2 * i + 2], s)[0] for m in meas]
        color = FINGER_COLORS[i]
        rec.send_columns(f"world/hand/f{i + 1}/links", tl.columns(stamps),
                         rr.LineStrips2D.columns(strips=links))
        rec.send_columns(f"world/hand/f{i + 1}/pad", tl.columns(stamps),
                         rr.LineStrips2D.columns(strips=pads))
        rec.log(f"world/hand/f{i + 1}/links", rr.LineStrips2D.from_fields(
            colors=[color], radii=rr.Radius.ui_points(3.0), labels=[f"f{i + 1}"]), static=True)
        rec.log(f"world/hand/f{i + 1}/pad", rr.LineStrips2D.from_fields(
            colors=[color // 2], radii=rr.Radius.ui_points(1.5)), static=True)


def _log_pads(rec, recording, info, tl: _Timeline) -> None:
    """Texel forces (N) as 13 x 6 tensors; one rr.log per frame (Tensor has no batches)."""
    force_per_count = info.layout.force_per_count_n
    meas = recording.measurements
    peak = max(float(max(m.texels1.max(), m.texels2.max())) for m in meas) * force_per_count
    value_range = (0.0, peak if peak > 0 else 1.0)
    stamps = np.array([m.stamp_ns for m in meas], dtype=np.int64)
    iters = tl.iteration(stamps)
    for m, k, t in zip(meas, iters.tolist(), stamps.tolist()):
        rec.set_time("iteration", sequence=k)
        rec.set_time("sim_time", duration=np.timedelta64(t, "ns"))
        for i, texels in enumerate((m.texels1, m.texels2)):
            rec.log(f"pads/f{i + 1}", rr.Tensor(np.asarray(texels, dtype=np.float32) * force_per_count,
                                                dim_names=["y (0 = tip)", "x"], value_range=value_range))
    rec.reset_time()


def _log_object(rec, recording, info, tl: _Timeline) -> None:
    spec = info.object_spec
    truth = recording.truth
    if spec is None or not truth:
        return
    outline = closed(spec.outline(128))
    poses = np.array([t.object_pose for t in truth])
    strips = [outline @ rotation(th).T + xy for xy, th in zip(poses[:, :2], poses[:, 2])]
    rec.send_columns("world/object/outline", tl.columns([t.stamp_ns for t in truth]),
                     rr.LineStrips2D.columns(strips=strips))
    rec.log("world/object/outline", rr.LineStrips2D.from_fields(
        colors=[OBJECT_COLOR], radii=rr.Radius.ui_points(1.5), labels=[spec.name]), static=True)
    # The outline in O: O is W at k = 0 moved to P1_0; the object body is fixed in O.
    c10 = truth[0].contact_w_m[0]
    if np.all(np.isfinite(c10)):
        x0, th0 = poses[0, :2], poses[0, 2]
        body_p10 = rotation(-th0) @ (c10 - x0)
        outline_o = (outline - body_p10) @ rotation(th0).T
        rec.log("object/truth_outline", rr.LineStrips2D([outline_o], colors=[OBJECT_COLOR],
                                                         radii=rr.Radius.ui_points(1.0),
                                                         labels=[f"{spec.name} (true)"]), static=True)


def _log_perception(rec, recording, perc: Perception, tl: _Timeline) -> None:
    idx = tl.columns(perc.stamps_ns)
    n = len(perc.stamps_ns)
    colors2 = np.tile(FINGER_COLORS, (n, 1, 1))
    pts, lengths, inst = _ragged_points(perc.p_w)
    rec.send_columns("world/contacts/current", idx, rr.Points2D.columns(
        positions=pts, colors=FINGER_COLORS[inst], labels=[f"P{i + 1}" for i in inst]).partition(lengths))
    rec.log("world/contacts/current", rr.Points2D.from_fields(radii=rr.Radius.ui_points(5.0), show_labels=False),
            static=True)
    # history: per row k, one strip per finger from P_i,k-1 to P_i,k; the layout shows each
    # history entity over all rows up to the time cursor (HISTORY), so the path is drawn
    # whole without logging it again at every row (linear in the run's length)
    finite = _finite_rows(perc.p_w)
    strips = []
    for k in range(n):
        for i in range(2):
            ends = [perc.p_w[j, i] for j in (k - 1, k) if j >= 0 and finite[j, i]]
            strips.append(np.array(ends).reshape(-1, 2))
    rec.send_columns("world/contacts/trace", idx, rr.LineStrips2D.columns(strips=strips).partition([2] * n))
    rec.log("world/contacts/trace", rr.LineStrips2D.from_fields(
        colors=FINGER_COLORS, radii=rr.Radius.ui_points(1.0)), static=True)
    # forces: arrows along the inward normal, length proportional to the pad force
    vec = perc.normal_w * (perc.finger_force_n[..., None] * FORCE_SCALE_M_PER_N)
    ok = _finite_rows(vec) & _finite_rows(perc.p_w)
    rec.send_columns("world/forces", idx, rr.Arrows2D.columns(
        origins=perc.p_w[ok], vectors=vec[ok], colors=colors2[ok],
        labels=[f"{f:.2f} N" for f in perc.finger_force_n[ok]]).partition(ok.sum(axis=1)))
    rec.log("world/forces", rr.Arrows2D.from_fields(radii=rr.Radius.ui_points(1.5), show_labels=False), static=True)
    # object frame: mapped points, history per finger (one point per row, shown up to the
    # cursor: HISTORY) and current
    for i in range(2):
        m = perc.p_mapped_o[:, i]
        ok_i = _finite_rows(m)
        rec.send_columns(f"object/mapped/f{i + 1}", idx,
                         rr.Points2D.columns(positions=m[ok_i]).partition(ok_i.astype(np.int64)))
        rec.log(f"object/mapped/f{i + 1}", rr.Points2D.from_fields(
            colors=[FINGER_COLORS[i]], radii=rr.Radius.ui_points(2.0)), static=True)
    pts, lengths, inst = _ragged_points(perc.p_mapped_o)
    rec.send_columns("object/mapped/current", idx, rr.Points2D.columns(
        positions=pts, colors=FINGER_COLORS[inst] // 2, labels=[f"P{i + 1}^o" for i in inst]).partition(lengths))
    rec.log("object/mapped/current", rr.Points2D.from_fields(radii=rr.Radius.ui_points(4.5), show_labels=False),
            static=True)
    # series
    deg = np.degrees
    for path, values in (("series/force/F_k", perc.force_n), ("series/force/f1", perc.finger_force_n[:, 0]),
                         ("series/force/f2", perc.finger_force_n[:, 1]),
                         ("series/gamma/estimated", deg(perc.gamma_rad)),
                         ("series/gamma/paper", deg(perc.gamma_paper_rad))):
        _send_series(rec, path, idx, values)


def _log_steps(rec, recording, info, tl: _Timeline) -> None:
    steps = recording.steps
    if not steps:
        return
    stamps = np.array([s.stamp_ns for s in steps], dtype=np.int64)
    idx = tl.columns(stamps)
    for path, name, color in (("world/targets/p_star", "p_star_w", P_STAR_COLOR),
                              ("world/targets/p_next", "p_target_w", P_NEXT_COLOR)):
        pts, lengths, inst = _ragged_points(np.array([getattr(s, name) for s in steps]))
        label = "P*" if name == "p_star_w" else "P_k+1"
        rec.send_columns(path, idx, rr.Points2D.columns(
            positions=pts, labels=[f"{label}{i + 1}" for i in inst]).partition(lengths))
        rec.log(path, rr.Points2D.from_fields(colors=[color], radii=rr.Radius.ui_points(3.5), show_labels=False),
                static=True)
    f_d = float(info.controller.force_target_n)
    for path, values in (("series/force/F_d", np.full(len(steps), f_d)),
                         ("series/gamma/target", np.degrees([s.gamma_target_rad for s in steps])),
                         ("series/mode/segment", np.array([s.segment for s in steps], dtype=float)),
                         ("series/mode/use_curvatures", np.array([s.use_curvatures for s in steps], dtype=float)),
                         ("series/mode/stage", np.array([s.stage for s in steps], dtype=float))):
        _send_series(rec, path, idx, values)
    # segment boundaries and notes as text log entries
    rows, texts, levels = [], [], []
    n_segments = len({s.segment for s in steps})
    for k, s in enumerate(steps):
        first = k == 0 or steps[k - 1].segment != s.segment
        last = k == len(steps) - 1 or steps[k + 1].segment != s.segment
        if first:
            rows.append(k)
            texts.append(f"segment {s.segment + 1}/{n_segments} starts at iteration {s.iteration}: gamma_d = "
                         f"{math.degrees(s.gamma_target_rad):+.2f} deg, "
                         f"{'with' if s.use_curvatures else 'without'} local curvatures")
            levels.append("INFO")
        if last:
            rows.append(k)
            texts.append(f"segment {s.segment + 1} ends at iteration {s.iteration}: "
                         f"{s.termination.text if s.termination else 'no termination recorded (the recording ends)'}")
            levels.append("INFO" if s.termination is not None and s.termination.kind is Kind.SUCCESS else "WARN")
    rec.send_columns("events/segments", tl.columns(stamps[rows]),
                     rr.TextLog.columns(text=texts, level=levels))
    notes = [k for k, s in enumerate(steps) if s.note]
    if notes:
        rec.send_columns("events/notes", tl.columns(stamps[notes]),
                         rr.TextLog.columns(text=[steps[k].note for k in notes], level=["DEBUG"] * len(notes)))


def _log_circles(rec, circles: Circles, tl: _Timeline) -> None:
    idx = tl.columns(circles.stamps_ns)
    n = len(circles.stamps_ns)
    fingers = np.tile([0, 1], (n, 1))
    tag = "" if circles.offline_method is None else f" (offline {circles.offline_method})"
    for path, centers, radii, colors_of in (
        ("world/circles", circles.center_w, circles.radius_w, lambda i, used: FINGER_COLORS[i]),
        ("object/circles", circles.center_o, circles.radius_o,
         lambda i, used: np.where(used[:, None], FINGER_COLORS[i], GREY)),
    ):
        ok = _finite_rows(centers) & np.isfinite(radii)
        i_ok = fingers[ok]
        labels = [f"C{i + 1}: r = {r * 1e3:.1f} mm{'' if u else ' (rejected)'}{tag}"
                  for i, r, u in zip(i_ok, radii[ok], circles.used[ok])]
        rec.send_columns(path, idx, rr.Ellipses2D.columns(
            centers=centers[ok], half_sizes=np.repeat(radii[ok][:, None], 2, axis=1),
            colors=colors_of(i_ok, circles.used[ok]), labels=labels).partition(ok.sum(axis=1)))
        rec.log(path, rr.Ellipses2D.from_fields(line_radii=rr.Radius.ui_points(1.0),
                                                show_labels=path.startswith("object")), static=True)
    for i in range(2):
        r_mm = np.where(circles.used[:, i], circles.radius_w[:, i] * 1e3, np.nan)
        _send_series(rec, f"series/radius/f{i + 1}", idx, r_mm)


def _log_truth_series(rec, recording, tl: _Timeline) -> None:
    truth = recording.truth
    if not truth:
        return
    stamps = np.array([t.stamp_ns for t in truth], dtype=np.int64)
    theta = np.array([t.object_pose[2] for t in truth])
    _send_series(rec, "series/gamma/true", tl.columns(stamps), np.degrees(theta - theta[0]))
    radius = np.array([t.contact_radius_m for t in truth])
    for i in range(2):
        ok = np.isfinite(radius[:, i]) & (radius[:, i] > 0)  # a polygon vertex reads 0
        if ok.any():
            _send_series(rec, f"series/radius/true_f{i + 1}", tl.columns(stamps[ok]), radius[ok, i] * 1e3)


def _log_curvature_intervals(rec, recording, fit_result, tl: _Timeline) -> None:
    """The used curvature of each finger and its 95 % interval (the offline fits' with a
    ``fit_result``, else the controller's), and the true curvature."""
    from .replay_data import curvature_intervals

    series = curvature_intervals(recording, fit_result)
    if series is not None:
        stamps, values = series
        idx = tl.columns(stamps)
        for i in range(2):
            for j, name in enumerate(("", "_low", "_high")):
                _send_series(rec, f"series/curvature/f{i + 1}{name}", idx, values[:, i, j])
    truth = recording.truth
    if truth:
        stamps = np.array([t.stamp_ns for t in truth], dtype=np.int64)
        radius = np.array([t.contact_radius_m for t in truth])
        for i in range(2):
            ok = np.isfinite(radius[:, i]) & (radius[:, i] > 0)
            if ok.any():
                _send_series(rec, f"series/curvature/true_f{i + 1}", tl.columns(stamps[ok]), 1.0 / radius[ok, i])


def log_recording(rec: rr.RecordingStream, recording, fit_result=None, calibration=None) -> None:
    """Log everything of ``recording`` to ``rec`` (see the module docstring for the paths).

    ``fit_result`` (an offline :class:`~tactile_cli.offline.fit.FitResult` of the same
    recording) replaces the controller's online circles by the offline ones; ``calibration``
    (:class:`~tactile_cli.recording.Calibration`) overrides the recording's. Nothing is read
    but the recording; the stream's time cursor is reset at the end.
    """
    info = decode(recording.metadata, recording.path, calibration)
    geom = info.hand
    tl = _Timeline(recording)
    circles = offline_circles(fit_result) if fit_result is not None else online_circles(recording.steps)
    _log_static(rec, recording, info, circles)
    if recording.measurements:
        _log_hand(rec, recording, geom, tl)
        _log_pads(rec, recording, info, tl)
    _log_object(rec, recording, info, tl)
    perc = perception(recording, fit_result)
    if perc is not None:
        _log_perception(rec, recording, perc, tl)
    _log_steps(rec, recording, info, tl)
    if circles is not None:
        _log_circles(rec, circles, tl)
    _log_truth_series(rec, recording, tl)
    _log_curvature_intervals(rec, recording, fit_result, tl)
