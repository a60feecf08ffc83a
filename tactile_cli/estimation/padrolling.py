"""The ``pad`` curvature estimate: the normal's rate of turn per rolled arc, with a model of what the pads do.

The rolling estimate (:mod:`tactile_cli.estimation.rolling`: ``kappa = sign d(psi - gamma)/ds``)
reads the contact's pad coordinate s from the raw texel barycenter. A slow pad with creep
reports where the contact was a while ago, and a few texel rows above a dead zone pull the
barycenter towards their centres: on the ``sdh2`` twin the raw s moves by about 0.7 of the true
motion and trails it, which tilts ``d phi / ds`` by tens of percent. This estimate

1. undoes the pads' response and static map (:mod:`tactile_cli.estimation.padresponse`, hand
   calibration :class:`~tactile_cli.estimation.calibration.HandCalibration`): the row loads at
   the joints' stamp, their barycenter, the contact coordinate and the true normal force;
2. compensates the joints' compliance with that force (the calibration's joint stiffness);
3. integrates the orientation from the rolling contacts with the corrected s and forms the
   pad normal's angle relative to the object, ``phi = psi - gamma``;
4. fits ``d phi / ds``:

   * online (:func:`pad_update`, :func:`pad_estimates`, the controller; causal): the slope over
     the last ``window`` iterations of the current contact, s and phi each averaged over the
     last :data:`SMOOTH` readings (the same filter on both: the slope keeps its meaning), the
     response undone by the Kalman filter;
   * offline (:func:`offline_curvatures`, ``tactile fit``; past and future frames): the
     response undone by the RTS smoother (fixed-lag, :data:`SMOOTHER_LAG` frames ahead), then
     at each iteration a local regression of phi on
     s over every reading of the contact (a Gaussian kernel of half-width ``kernel_m`` in s:
     the contact rolls over the same arc several times), with two nuisance terms, the
     direction of rolling (what the pads' hysteresis and the rest of their lag leave: a shift
     of s that flips with the motion) and a drift of phi in time (the orientation integrated
     from increments drifts).

Uncertainty (both): the slope's standard error from the residuals, inflated by
``(1 + rho) / (1 - rho)`` for their lag-1 correlation rho (the errors of s are slow), and a stated
systematic share :data:`SYSTEMATIC_REL` of the curvature (the per-row gains of a pad, which no
hand calibration gives: 10 % per texel is about 4 % per row of six, a local scale error of s
of that order); the 95 % interval is the curvature +- 1.96 of it.

A contact gap (no contact on a pad, or readings further apart than the controller's
``max_gap_s``) restarts the curvature (its window, the orientation and phi:
:mod:`tactile_cli.controller.perception` says so); the pads' response model runs on through it
(their creep remembers the load before the gap).
Pure functions of measurements and calibration; SI units.
"""

from __future__ import annotations

import functools
import math
from array import array
from collections import deque
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ..model.geometry import NAN2
from ..model.hand import FINGER_SIGN, HandGeometry, _jacobian_at, contact_w_at, profile_point
from ..model.pad import PadLayout
from .calibration import HandCalibration
from .circle import CircleFit
from .padresponse import FilterState, RowModel, filter_start, load_at, static_map, stationary_step
from .rolling import rolling_increment_floats

#: readings averaged online (s and phi alike): the filter's estimate alternates with the two or
#: three frames between readings
SMOOTH = 3
#: the stated systematic relative uncertainty of a curvature (see the module docstring)
SYSTEMATIC_REL = 0.05
#: a window rolls at least this far before its slope is a curvature (m)
MIN_SPAN_M = 0.5e-3
#: the offline kernel's points: those within this many half-widths (weights above 0.1 %)
KERNEL_REACH = 3.7
#: the offline regression's readings lie within this time of its centre (s): its drift term is
#: linear in time, which holds over a minute of an integrated orientation, not over an hour
TIME_REACH_S = 60.0
#: the offline regression's slope is refused where its variance inflation factor (how far the
#: drift and direction terms explain the pad coordinate) exceeds this
MAX_INFLATION = 1e4
#: z of a two-sided 95 % interval
Z95 = 1.959963984540054


class PadModel:
    """The constants of one hand calibration on one hand and pad layout (made once:
    :func:`pad_model`): the response model (None when the pads report at once), the static
    map, the joints' stiffness, the rows' pad coordinates."""

    def __init__(self, calibration: HandCalibration, hand: HandGeometry, layout: PadLayout):
        self.calibration, self.hand, self.layout = calibration, hand, layout
        self.rows = None if calibration.response.instant else RowModel(calibration.response)
        self.map = static_map(calibration.statics, layout)
        self.stiffness = tuple(float(k) for k in calibration.joint_stiffness_nm_per_rad)
        self.row_s = np.asarray(layout.row_s_m, dtype=float)
        self._moments = np.stack((self.row_s, np.ones_like(self.row_s)), axis=1)  # (13, 2): s-weighted and plain sums
        self.force_per_count = float(layout.force_per_count_n)

    def readings(self, texels1, texels2) -> np.ndarray:
        """Both pads' row loads (N), (26,): f1's 13 rows, then f2's."""
        counts = np.add.reduce(np.concatenate((texels1, texels2)), axis=1, dtype=float)
        counts *= self.force_per_count
        return counts

    def contacts(self, loads: np.ndarray) -> tuple[float, float, float, float]:
        """(s1, f1, s2, f2) of both pads' row loads (26,): barycenter and static map; s nan
        without load."""
        (m1, t1), (m2, t2) = np.maximum(loads, 0.0).reshape(2, 13).dot(self._moments).tolist()
        f1, s1 = self.map(t1, m1 / t1) if t1 > 0 else (0.0, math.nan)
        f2, s2 = self.map(t2, m2 / t2) if t2 > 0 else (0.0, math.nan)
        return s1, f1, s2, f2

    def normal_angles(self, q, s1: float, f1: float, s2: float, f2: float):
        """(link joints after the compliance compensation, world angles of both pad normals).

        The links deflect by ``K^-1 J^T f`` with ``f = -F n`` (as
        :func:`tactile_cli.model.hand.deflected_joints`, on floats)."""
        hand = self.hand
        k1, k2 = self.stiffness
        out = list(q)
        psi = []
        for i, (s, f) in enumerate(((s1, f1), (s2, f2))):
            local = profile_point(hand, s)
            b, c = q[2 * i], q[2 * i + 1]
            _, _, nx, ny = contact_w_at(hand, i, b, c, local)
            (j00, j01), (j10, j11) = _jacobian_at(hand, i, b, c, local)
            fx, fy = -f * nx, -f * ny
            b += (j00 * fx + j10 * fy) / k1
            c += (j01 * fx + j11 * fy) / k2
            out[2 * i], out[2 * i + 1] = b, c
            _, _, mx, my = contact_w_at(hand, i, b, c, local)
            psi.append(math.atan2(my, mx))
        return tuple(out), (psi[0], psi[1])


_LAST: list = [None, None, None, None]  # the last (calibration, hand, layout, model): the controller's, every step


def pad_model(calibration: HandCalibration, hand: HandGeometry, layout: PadLayout) -> PadModel:
    """The :class:`PadModel` of a calibration on a hand and layout, made once per process."""
    last = _LAST
    if last[0] is calibration and last[1] is hand and last[2] is layout:
        return last[3]
    model = _pad_model(calibration, hand, layout)
    last[:] = calibration, hand, layout, model
    return model


@functools.lru_cache(maxsize=16)
def _pad_model(calibration: HandCalibration, hand: HandGeometry, layout: PadLayout) -> PadModel:
    return PadModel(calibration, hand, layout)


def _wrap(a: float) -> float:
    return (a + math.pi) % (2 * math.pi) - math.pi


# ------------------------------------------------------------------------------ online


class PadState(NamedTuple):
    """The online estimate's memory (the controller keeps it in its state; never modified; a
    named tuple: one is made per iteration).

    ``rows`` are the last (smoothed) readings ``(s1, s2, phi1, phi2)``, oldest first, relative
    to the contact's first (``ref``), and ``xs`` their s per finger; ``recent`` the last raw
    readings (for the smoothing); ``sums`` per finger the window's running sums of x = s,
    y = phi and their products, with those of consecutive readings (for the residuals'
    correlation), redone from ``rows`` every ``window`` readings (``since``)."""

    filter: FilterState | None
    frame_stamp_ns: int
    q_link: tuple
    s: tuple[float, float]
    gamma_rad: float
    psi0: tuple[float, float]
    recent: tuple
    ref: tuple
    rows: tuple
    xs: tuple
    sums: tuple
    since: int
    force_n: tuple[float, float]


def _sums(rows, i: int) -> tuple:
    """(Sx, Sy, Sxx, Sxy, Syy, Pxx, Pyy, Pxy, Pyx) of finger ``i``'s readings (P: of consecutive
    ones, ``Pxy = sum x_t y_t-1``, ``Pyx = sum y_t x_t-1``)."""
    xs = [r[i] for r in rows]
    ys = [r[2 + i] for r in rows]
    out = [sum(xs), sum(ys), sum(x * x for x in xs), sum(x * y for x, y in zip(xs, ys)), sum(y * y for y in ys),
           0.0, 0.0, 0.0, 0.0]
    for t in range(1, len(xs)):
        out[5] += xs[t] * xs[t - 1]
        out[6] += ys[t] * ys[t - 1]
        out[7] += xs[t] * ys[t - 1]
        out[8] += ys[t] * xs[t - 1]
    return tuple(out)


def _pushed(sums: tuple, i: int, new, last, old, after) -> tuple:
    """The running sums of finger ``i`` with reading ``new`` appended after ``last`` (None: the
    first) and ``old`` (with its successor ``after``) dropped (None: none dropped)."""
    sx, sy, sxx, sxy, syy, pxx, pyy, pxy, pyx = sums
    x, y = new[i], new[2 + i]
    sx += x
    sy += y
    sxx += x * x
    sxy += x * y
    syy += y * y
    if last is not None:
        xp, yp = last[i], last[2 + i]
        pxx += x * xp
        pyy += y * yp
        pxy += x * yp
        pyx += y * xp
    if old is not None:
        xo, yo, xa, ya = old[i], old[2 + i], after[i], after[2 + i]
        sx -= xo
        sy -= yo
        sxx -= xo * xo
        sxy -= xo * yo
        syy -= yo * yo
        pxx -= xa * xo
        pyy -= ya * yo
        pxy -= xa * yo
        pyx -= ya * xo
    return sx, sy, sxx, sxy, syy, pxx, pyy, pxy, pyx


def restarted(state: PadState | None) -> PadState | None:
    """The memory after a contact gap: the pads' filter goes on, the curvature starts afresh
    (:func:`pad_update` takes it as a contact's first reading)."""
    if state is None or state.filter is None:
        return None
    return PadState(state.filter, state.frame_stamp_ns, (), (math.nan, math.nan), 0.0, (), (), (), (), ((), ()), (),
                    0, state.force_n)


def pad_update(model: PadModel, state: PadState | None, stamp_ns: int, frame_stamp_ns: int, joints,
               texels1, texels2, window: int) -> PadState | None:
    """The online memory after one measurement in contact (``state`` None or
    :func:`restarted`: the contact's first).

    Returns None when the corrected contact coordinate of a pad is not finite (no load left
    after the filter): the caller restarts."""
    t_joint = stamp_ns * 1e-9
    loads = model.readings(texels1, texels2)
    filt = None
    if model.rows is not None:
        t_frame = frame_stamp_ns * 1e-9
        if state is None or state.filter is None:
            filt = filter_start(model.rows, t_frame, loads)
        elif frame_stamp_ns > state.frame_stamp_ns:
            filt = stationary_step(model.rows, state.filter, t_frame, loads)
        else:  # the same frame again (joints read twice before a new frame)
            filt = state.filter
        loads = load_at(filt, t_joint)
    s1, f1, s2, f2 = model.contacts(loads)
    if not (math.isfinite(s1) and math.isfinite(s2)):
        return None
    q = tuple(np.asarray(joints, dtype=float).tolist())
    ql, (psi1, psi2) = model.normal_angles(q, s1, f1, s2, f2)
    if state is not None and not state.rows:  # the first reading after a gap: the filter went on
        state = None
    if state is None:
        gamma, psi0 = 0.0, (psi1, psi2)
    else:
        gamma = state.gamma_rad + rolling_increment_floats(model.hand, state.q_link, ql, state.s, (s1, s2))
        psi0 = state.psi0
    raw = (s1, s2, _wrap(psi1 - psi0[0]) - gamma, _wrap(psi2 - psi0[1]) - gamma)
    recent = (raw,) if state is None else (*state.recent[1 - SMOOTH:], raw)
    n_recent = len(recent)
    a, b, c, d = (sum(col) / n_recent for col in zip(*recent))
    ref = (a, b, c, d) if state is None else state.ref
    row = (a - ref[0], b - ref[1], c - ref[2], d - ref[3])
    if state is None:
        rows, xs, since = (row,), ((row[0],), (row[1],)), 1
        sums = (_sums(rows, 0), _sums(rows, 1))
    else:
        old_rows = state.rows
        drop = len(old_rows) >= window
        (x1, x2) = state.xs
        if drop:
            rows, xs = (*old_rows[1:], row), ((*x1[1:], row[0]), (*x2[1:], row[1]))
        else:
            rows, xs = (*old_rows, row), ((*x1, row[0]), (*x2, row[1]))
        since = state.since + 1
        if since >= window:  # redo the sums now and then: no rounding drift
            sums, since = (_sums(rows, 0), _sums(rows, 1)), 0
        else:
            last = old_rows[-1]
            old, after = (old_rows[0], old_rows[1] if len(old_rows) > 1 else row) if drop else (None, None)
            sums = (_pushed(state.sums[0], 0, row, last, old, after), _pushed(state.sums[1], 1, row, last, old, after))
    return PadState(filt, frame_stamp_ns, ql, (s1, s2), gamma, psi0, recent, ref, rows, xs, sums, since, (f1, f2))


def _window_fit(state: PadState, i: int, contact_o, normal_o) -> CircleFit:
    """Finger ``i``'s slope over the window from the running sums."""
    rows = state.rows
    n = len(rows)
    if n < 5:
        return pad_failure("too few points", n)
    xs = state.xs[i]
    span = max(xs) - min(xs)
    if span < MIN_SPAN_M:
        return pad_failure(f"rolled span {span * 1e3:.2f} mm too short", n)
    sx, sy, sxx, sxy, syy, pxx, pyy, pxy, pyx = state.sums[i]
    mx, my = sx / n, sy / n
    cxx = sxx - sx * mx
    cxy = sxy - sx * my
    cyy = syy - sy * my
    if not cxx > 0:
        return pad_failure(f"rolled span {span * 1e3:.2f} mm too short", n)
    slope = cxy / cxx
    rr = max(cyy - slope * cxy, 0.0)
    first, last = rows[0], rows[-1]
    x0, y0, x1, y1 = first[i], first[2 + i], last[i], last[2 + i]
    m1 = n - 1
    lag_xx = pxx - mx * (2.0 * sx - x0 - x1) + m1 * mx * mx
    lag_yy = pyy - my * (2.0 * sy - y0 - y1) + m1 * my * my
    lag_xy = pxy - my * (sx - x0) - mx * (sy - y1) + m1 * mx * my  # x_t with y_t-1
    lag_yx = pyx - mx * (sy - y0) - my * (sx - x1) + m1 * mx * my  # y_t with x_t-1
    lag = lag_yy - slope * (lag_xy + lag_yx) + slope * slope * lag_xx
    rho = lag / rr if rr > 0 else 0.0
    return rate_fit(i, n, span, slope, cxx, math.sqrt(rr / max(n - 2, 1)), rho, contact_o, normal_o)


def rate_fit(finger: int, n: int, span: float, slope: float, sxx: float, sigma: float, rho: float, contact_o,
             normal_o) -> CircleFit:
    """The :class:`CircleFit` (method ``pad``) of a fitted slope d(phi)/ds: curvature
    ``-sign * slope``, its standard deviation from the residuals (``sigma``, lag-1 correlation
    ``rho``) and :data:`SYSTEMATIC_REL`."""
    kappa = -FINGER_SIGN[finger] * slope
    rho = min(max(rho, 0.0), 0.95)
    var = sigma * sigma / sxx * (1.0 + rho) / (1.0 - rho)
    std = math.sqrt(var + (SYSTEMATIC_REL * kappa) ** 2)
    return CircleFit(True, "", "pad", kappa, _float_array(contact_o), _unit(normal_o), sigma * span / 2, std,
                     abs(kappa) * span, n)


def _float_array(v) -> np.ndarray:
    """``v`` as a float (2,) array (itself when it is one: the observation's arrays are not modified)."""
    return v if type(v) is np.ndarray and v.dtype == np.float64 else np.array(v, dtype=float)


def _unit(v) -> np.ndarray:
    """``v`` (2,) scaled to length 1 (itself when it has it)."""
    v = _float_array(v)
    nx, ny = v.tolist()
    norm = math.hypot(nx, ny)
    return v if norm == 1.0 else np.array((nx / norm, ny / norm))


def pad_failure(reason: str, n: int) -> CircleFit:
    return CircleFit(False, reason, "pad", math.nan, NAN2, NAN2, math.nan, math.nan, math.nan, n)


def pad_estimates(state: PadState | None, contacts_o, normals_o) -> tuple[CircleFit, CircleFit]:
    """Both fingers' online curvature over the state's window (f1, f2)."""
    if state is None:
        return pad_failure("no contact coordinate", 0), pad_failure("no contact coordinate", 0)
    return _window_fit(state, 0, contacts_o[0], normals_o[0]), _window_fit(state, 1, contacts_o[1], normals_o[1])


def interval(fit: CircleFit) -> tuple[float, float]:
    """The 95 % interval (low, high) of a fit's curvature (nan when it has none)."""
    k, sd = float(fit.curvature_per_m), float(fit.curvature_std_per_m)
    if not (fit.ok and math.isfinite(k) and math.isfinite(sd)):
        return math.nan, math.nan
    return k - Z95 * sd, k + Z95 * sd


# ------------------------------------------------------------------------------ offline


#: frames the offline smoother looks ahead (fixed-lag): past every lag of the pads' response
#: (tens of ms, a frame per iteration of the SDH2: about 3 s), so that its memory stays bounded
SMOOTHER_LAG = 40


class OfflineInputs:
    """What :func:`offline_curvatures` needs of a recording, gathered one iteration at a time
    (:meth:`add`, with its contact: -1 not usable, else the number of the contact it belongs
    to), in bounded memory but for a few numbers per iteration.

    The frames go through the stationary Kalman filter and, :data:`SMOOTHER_LAG` frames later,
    the stationary RTS smoother (fixed lag); each iteration's row loads at its joints' stamp
    come from its frame's smoothed state. Its contact coordinates and the normal angles of its
    contact (the orientation integrated over the contact) are kept, as float32 with the time
    since the first iteration: 24 bytes an iteration. :meth:`finish` gives the curvatures.
    """

    def __init__(self):
        self.model: PadModel | None = None
        self.n = 0
        self._s = (array("f"), array("f"))
        self._phi = (array("f"), array("f"))
        self._t = array("f")
        self._contact = array("i")
        self._t0_ns: int | None = None
        self._frames: deque = deque()  # (t_s, filtered state, interval to the previous frame)
        self._pending: deque = deque()  # (index, frame number, stamp s, joints, contact) awaiting their frame
        self._frame_no = -1
        self._last_frame_ns: int | None = None
        self._filter: FilterState | None = None
        self._angles = None  # (contact, q_link, s, gamma, psi0) of the contact being integrated

    @classmethod
    def empty(cls) -> "OfflineInputs":
        return cls()

    def add(self, model: PadModel, meas, contact: int) -> None:
        self.model = model
        if self._t0_ns is None:
            self._t0_ns = int(meas.stamp_ns)
        index = self.n
        self.n += 1
        for arr in (*self._s, *self._phi):
            arr.append(math.nan)
        self._t.append((int(meas.stamp_ns) - self._t0_ns) * 1e-9)
        self._contact.append(int(contact))
        loads = model.readings(meas.texels1, meas.texels2)
        joints = tuple(np.asarray(meas.joints_rad, dtype=float).tolist())
        if model.rows is None:  # nothing to undo: the reading is the load
            self._angle(index, loads, joints, int(contact))
            return
        frame_ns = int(meas.frame_stamp_ns)
        if self._last_frame_ns is None or frame_ns > self._last_frame_ns:
            t_frame = frame_ns * 1e-9
            if self._filter is None:
                self._filter, h = filter_start(model.rows, t_frame, loads), 0.0
            else:
                h = t_frame - self._filter.t_s
                self._filter = stationary_step(model.rows, self._filter, t_frame, loads)
            self._frame_no += 1
            self._last_frame_ns = frame_ns
            self._frames.append((t_frame, self._filter.x, h))
        self._pending.append((index, self._frame_no, max(meas.stamp_ns, self._last_frame_ns) * 1e-9, joints,
                              int(contact)))
        if len(self._frames) >= 2 * SMOOTHER_LAG:
            self._emit(len(self._frames) - SMOOTHER_LAG)

    def _emit(self, count: int) -> None:
        """The smoothed states of the oldest ``count`` frames held (one backward pass over all
        held: each has at least :data:`SMOOTHER_LAG` frames after it, but the last ones), and the
        pending iterations that read them."""
        frames = self._frames
        held = len(frames)
        x = frames[-1][1]
        smoothed = [None] * count
        for j in range(held - 2, -1, -1):
            f, c = self.model.rows.smoother(frames[j + 1][2])
            x = frames[j][1] + c @ (x - f @ frames[j][1])
            if j < count:
                smoothed[j] = x
        if count == held:  # the newest frame: its filtered state is its smoothed one
            smoothed[-1] = frames[-1][1]
        first = self._frame_no - held + 1  # the number of the oldest frame held
        for j in range(count):
            t_frame = frames[0][0]
            frames.popleft()
            x = smoothed[j]
            while self._pending and self._pending[0][1] <= first + j:
                index, _, t_joint, joints, contact = self._pending.popleft()
                self._angle(index, x[0] + (t_joint - t_frame) * x[1], joints, contact)

    def _angle(self, index: int, loads, joints, contact: int) -> None:
        """s and phi of one iteration (the orientation integrated over its contact)."""
        if contact < 0:
            return
        model = self.model
        s1, f1, s2, f2 = model.contacts(loads)
        if not (math.isfinite(s1) and math.isfinite(s2)):
            return
        ql, psi = model.normal_angles(joints, s1, f1, s2, f2)
        state = self._angles
        if state is None or state[0] != contact:
            gamma, psi0 = 0.0, psi
        else:
            gamma = state[3] + rolling_increment_floats(model.hand, state[1], ql, state[2], (s1, s2))
            psi0 = state[4]
        self._angles = (contact, ql, (s1, s2), gamma, psi0)
        self._s[0][index], self._s[1][index] = s1, s2
        self._phi[0][index] = _wrap(psi[0] - psi0[0]) - gamma
        self._phi[1][index] = _wrap(psi[1] - psi0[1]) - gamma

    def finish(self, kernel_m: float) -> "OfflineCurvatures":
        """The curvatures of every iteration added (the smoother flushed)."""
        if self._frames:
            self._emit(len(self._frames))
        if not self.n or self.model is None:
            return OfflineCurvatures.none(self.n)
        s = np.stack([np.frombuffer(a, dtype=np.float32) for a in self._s], axis=1)
        phi = np.stack([np.frombuffer(a, dtype=np.float32) for a in self._phi], axis=1)
        t = np.frombuffer(self._t, dtype=np.float32)
        contact = np.frombuffer(self._contact, dtype=np.int32)
        kappa, std, points, span = kernel_curvatures(s, phi, t, contact, kernel_m, np.float32)
        return OfflineCurvatures(kappa, std, points, span, contact.copy())


@dataclass(frozen=True)
class OfflineCurvatures:
    """Per iteration and finger: curvature, its standard deviation, the points its fit used
    and their span in s (m), float32 (nan / 0 where there is none), and each iteration's contact."""

    kappa: np.ndarray  # (n, 2)
    std: np.ndarray
    points: np.ndarray
    span: np.ndarray
    contact: np.ndarray  # (n,)

    @classmethod
    def none(cls, n: int) -> "OfflineCurvatures":
        return cls(np.full((n, 2), np.nan, np.float32), np.full((n, 2), np.nan, np.float32),
                   np.zeros((n, 2), np.int32), np.zeros((n, 2), np.float32), np.full(n, -1, np.int32))

    def reason(self, k: int, finger: int) -> str:
        """Why iteration ``k``'s finger has no curvature ("" when it has one)."""
        if math.isfinite(float(self.kappa[k, finger])):
            return ""
        if self.contact[k] < 0:
            return "no contact"
        return "too few points" if self.points[k, finger] < 8 else "rolled span too short"

    def fit(self, k: int, finger: int, contact_o, normal_o) -> CircleFit:
        """The :class:`CircleFit` (method ``pad``) of iteration ``k``'s finger."""
        kappa = float(self.kappa[k, finger])
        n = int(self.points[k, finger])
        if not math.isfinite(kappa):
            return pad_failure(self.reason(k, finger), n)
        span = float(self.span[k, finger])
        return CircleFit(True, "", "pad", kappa, _float_array(contact_o), _unit(normal_o), math.nan,
                         float(self.std[k, finger]), abs(kappa) * span, n)


def offline_curvatures(model: PadModel | None, inputs: OfflineInputs, kernel_m: float) -> OfflineCurvatures:
    """The offline ``pad`` curvature of every iteration gathered in ``inputs`` (see the module
    docstring; ``model``: the one they were gathered with)."""
    if model is not None and inputs.model is not None and model is not inputs.model:
        raise ValueError("the inputs were gathered with another pad model")
    return inputs.finish(kernel_m)


def kernel_curvatures(s, phi, t, contact, kernel_m: float, dtype=float):
    """The offline curvature of every reading from its contact's ``(s, phi)`` (the second step
    of :func:`offline_curvatures`): per reading and finger the local regression of phi on s
    (Gaussian kernel of half-width ``kernel_m`` in s) with the direction and drift terms.

    ``s``, ``phi`` (n, 2), ``t`` (n,) seconds, ``contact`` (n,) the contact of each reading
    (-1: none). Returns (kappa, std, points, span), each (n, 2) (nan / 0 where none), of
    ``dtype`` (the points int32); each contact's readings are computed on in float64.
    """
    s, phi, t = np.asarray(s), np.asarray(phi), np.asarray(t)
    contact = np.asarray(contact)
    n = len(t)
    kappa, std = np.full((n, 2), math.nan, dtype=dtype), np.full((n, 2), math.nan, dtype=dtype)
    points, span = np.zeros((n, 2), dtype=np.int32), np.zeros((n, 2), dtype=dtype)
    for c in sorted(set(contact.tolist()) - {-1}):
        idx = np.flatnonzero((contact == c) & np.isfinite(s).all(axis=1) & np.isfinite(phi).all(axis=1))
        ti = t[idx].astype(float)
        for i in range(2):
            _kernel_slopes(i, idx, s[idx, i].astype(float), phi[idx, i].astype(float), ti, kernel_m, kappa[:, i],
                           std[:, i], points[:, i], span[:, i])
    return kappa, std, points, span


def _moments(base: np.ndarray, y: np.ndarray) -> np.ndarray:
    """(c, 21): each reading's products of its regressors (1, s, t, d) with themselves and with y, and y^2."""
    c = len(base)
    return np.concatenate((np.einsum("ji,jk->jik", base, base).reshape(c, 16), base * y[:, None], (y * y)[:, None]),
                          axis=1)


def _pair_moments(base: np.ndarray, y: np.ndarray) -> np.ndarray:
    """(c - 1, 25): of consecutive readings (j - 1, j): a_j a_j-1^T, a_j y_j-1, a_j-1 y_j, y_j y_j-1."""
    cur, prev = base[1:], base[:-1]
    return np.concatenate((np.einsum("ji,jk->jik", cur, prev).reshape(len(cur), 16), cur * y[:-1, None],
                           prev * y[1:, None], (y[1:] * y[:-1])[:, None]), axis=1)


def _kernel_slopes(finger: int, idx, si, pi, ti, h: float, kappa, std, points, span, chunk: int = 32) -> None:
    """The local regression of phi on s at every reading ``idx`` of one contact (``si``, ``pi``,
    ``ti``: its readings' s, phi and time, in time order; the results in place, at ``idx``).

    All centres at once, a chunk of them (neighbours in time) at a time: each fit's weighted sums
    are linear combinations of the readings' raw weighted moments, one matrix product per
    chunk; the residuals' lag-1 correlation is over the consecutive readings both inside the
    kernel's reach, from the moments of consecutive pairs. Only readings within
    :data:`TIME_REACH_S` of a centre enter its fit. Values are taken about the contact's means
    (the sums then lose few digits)."""
    m = len(idx)
    if m < 8:
        points[idx] = m
        return
    s0, p0, t0 = float(si.mean()), float(pi.mean()), float(ti.mean())
    sv, pv, tv = si - s0, pi - p0, ti - t0
    dv = np.sign(np.concatenate(([0.0], np.diff(si))))
    base = np.stack((np.ones(m), sv, tv, dv), axis=1)  # (m, 4): 1, s, t, direction
    reach = KERNEL_REACH * h
    sign = -FINGER_SIGN[finger]
    for start in range(0, m, chunk):
        centres = np.arange(start, min(start + chunk, m))  # neighbours in time
        c_s = sv[centres]
        lo = int(np.searchsorted(tv, tv[centres[0]] - TIME_REACH_S, side="left"))
        hi = int(np.searchsorted(tv, tv[centres[-1]] + TIME_REACH_S, side="right"))
        cols = np.arange(lo, hi)  # the readings any of these centres can reach, in time order
        x = sv[cols][None, :] - c_s[:, None]  # (k, c)
        inside = (np.abs(x) <= reach) & (np.abs(tv[cols][None, :] - tv[centres][:, None]) <= TIME_REACH_S)
        w = np.where(inside, np.exp(-0.5 * (x / h) ** 2), 0.0)
        single = _moments(base[lo:hi], pv[lo:hi])  # (c, 21) the moments of each reading
        weighted = w @ single  # (k, 21)
        plain = inside.astype(float) @ single
        both = inside[:, 1:] & inside[:, :-1]  # consecutive readings (j - 1, j), both inside
        paired = both.astype(float) @ _pair_moments(base[lo:hi], pv[lo:hi])  # (k, 25)
        k = len(centres)
        # the regressors about each centre: (1, s - s_k, t - t_k, d) = L (1, s, t, d)
        lmat = np.zeros((k, 4, 4))
        lmat[:, 0, 0] = lmat[:, 1, 1] = lmat[:, 2, 2] = lmat[:, 3, 3] = 1.0
        lmat[:, 1, 0], lmat[:, 2, 0] = -c_s, -tv[centres]
        lmat_t = lmat.transpose(0, 2, 1)

        def quad(mom):  # sums of a a^T, a y, y y for each centre, from raw moments (..., 21)
            bb = mom[:, :16].reshape(k, 4, 4)
            return lmat @ bb @ lmat_t, (lmat @ mom[:, 16:20, None])[:, :, 0], mom[:, 20]

        normal, rhs, yy = quad(weighted)
        count = plain[:, 0]
        one_way = ~(plain[:, 3] ** 2 < count * plain[:, 15] - 1e-9)  # a single direction of rolling inside
        normal[one_way, 3, :] = 0.0
        normal[one_way, :, 3] = 0.0
        normal[one_way, 3, 3] = 1.0
        rhs[one_way, 3] = 0.0
        try:
            inv = np.linalg.inv(normal)
        except np.linalg.LinAlgError:
            inv = np.stack([np.linalg.pinv(n) for n in normal])
        coef = (inv @ rhs[:, :, None])[:, :, 0]
        coef[one_way, 3] = 0.0
        n_par = np.where(one_way, 3.0, 4.0)
        wsum = weighted[:, 0]
        s2 = np.maximum(yy - np.einsum("ki,ki->k", coef, rhs), 0.0) / np.maximum(wsum - n_par, 1.0)
        # unweighted residuals over the reach, and those of consecutive readings
        u_aa, u_ay, u_yy = quad(plain)
        rr = u_yy - 2.0 * np.einsum("ki,ki->k", coef, u_ay) + np.einsum("ki,kij,kj->k", coef, u_aa, coef)
        q_ab = paired[:, :16].reshape(k, 4, 4)
        lag_aa = lmat @ q_ab @ lmat_t  # sum a_j a_j-1^T
        lag_ay = (lmat @ paired[:, 16:20, None])[:, :, 0]  # sum a_j y_j-1
        lag_ya = (lmat @ paired[:, 20:24, None])[:, :, 0]  # sum a_j-1 y_j
        lag = (paired[:, 24] - np.einsum("ki,ki->k", coef, lag_ay) - np.einsum("ki,ki->k", coef, lag_ya)
               + np.einsum("ki,kij,kj->k", coef, lag_aa, coef))
        rho = np.clip(np.where(rr > 0, lag / np.where(rr > 0, rr, 1.0), 0.0), 0.0, 0.95)
        inflation = inv[:, 1, 1] * normal[:, 1, 1]
        spans = np.where(inside, x, np.nan)
        span_k = np.nanmax(spans, axis=1) - np.nanmin(spans, axis=1)
        good = ((count >= 8) & (span_k >= MIN_SPAN_M) & np.isfinite(inv).all(axis=(1, 2))
                & (inflation > 0) & (inflation < MAX_INFLATION))
        var = np.maximum(inv[:, 1, 1] * s2, 0.0) * (1.0 + rho) / (1.0 - rho)
        est = sign * coef[:, 1]
        at = idx[centres]
        points[at] = count.astype(int)
        span[at] = span_k
        kappa[at] = np.where(good, est, math.nan)
        std[at] = np.where(good, np.sqrt(var + (SYSTEMATIC_REL * est) ** 2), math.nan)


__all__ = ["MAX_INFLATION", "MIN_SPAN_M", "SMOOTHER_LAG", "TIME_REACH_S", "OfflineCurvatures", "OfflineInputs",
           "PadModel", "PadState", "SMOOTH", "SYSTEMATIC_REL", "Z95", "interval", "kernel_curvatures",
           "offline_curvatures", "pad_estimates", "pad_failure", "pad_model", "pad_update", "rate_fit", "restarted"]
