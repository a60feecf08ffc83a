"""What the pads did to a contact, undone: the row loads as they were, and where the contact was.

A pad reports each texel's load through a slow response (:class:`~tactile_cli.estimation.calibration.PadResponse`:
two lags in series and creep) and a static map (:class:`~tactile_cli.estimation.calibration.PadStatics`:
spread, dead zone, threshold). On a rolling contact the raw barycenter moves by about 0.7 of the
true motion and trails it by a few iterations, which biases a curvature read from it by tens of
percent. Two steps undo it, both from the frames and the hand calibration only:

1. :class:`RowModel` is the response as a linear state-space model of one row's load (the load
   and its rate, modelled as a smooth motion: an integrated random walk; the two lags; the
   creep), the same for every row and both pads, so one covariance recursion serves all 26
   rows. :func:`filter_step` is its Kalman filter (online, causal: the load at the joints'
   stamp from the frames seen so far); :func:`smooth_rows` is the filter followed by the
   Rauch-Tung-Striebel smoother (offline: every frame, past and future). Unlike inverting the
   response frame by frame, neither assumes the load held between the frames it sees (a
   controller reads every second or third frame of a moving contact).
2. :class:`StaticMap` inverts the static map: (force read, barycenter) -> (true force,
   contact coordinate), a table of the nominal settled reading made once per calibration
   and read by bilinear interpolation.

The texels' per-cell gains, offsets and hysteresis are not modelled (a hand calibration does not
know them); what they leave is measurement noise to the curvature estimate. SI units: loads in
newtons (counts times the force per count), times in seconds.
"""

from __future__ import annotations

import functools
import math
from array import array
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from .calibration import PadResponse, PadStatics

#: the row load's process noise: spectral density of its second derivative (N^2/s^3); a
#: contact rolling at about 1 mm/s under 4 N changes a row's load at a few N/s, with the
#: hand's stop-go motion every iteration (the estimate barely depends on it: 1-100 measured alike)
LOAD_NOISE = 10.0
#: a row's reading noise (N^2): the texels' noise, mismatch and threshold, about 0.01 N per row
READING_NOISE = 1e-4
#: how long the pads are taken to have carried the load at the first frame (s): a grasp settles
#: for a few seconds before its first reading (the twin's blind grasp: 3-4 s); the stamps' own
#: origin is no guide (a driver's clock counts from 1970)
SETTLED_S = 3.0


@dataclass(frozen=True)
class RowModel:
    """The pads' response as a state-space model of one row (see the module docstring).

    States: the load ``u`` and its rate, then one state per lag (``t1``, ``t2``) and the creep,
    those that the calibration has; the reading is the last lag's output plus the creep.
    """

    response: PadResponse
    load_noise: float = LOAD_NOISE
    reading_noise: float = READING_NOISE

    @functools.cached_property
    def system(self) -> tuple[np.ndarray, int, int | None]:
        """(continuous system matrix, index of the lagged output, index of the creep or None)."""
        r = self.response
        lags = [t for t in (r.t1_s, r.t2_s) if t > 0]
        creep = r.creep_rate_per_s > 0
        n = 2 + len(lags) + creep
        m = np.zeros((n, n))
        m[0, 1] = 1.0
        prev = 0
        for j, t in enumerate(lags):
            i = 2 + j
            m[i, prev], m[i, i] = 1.0 / t, -1.0 / t
            prev = i
        c = None
        if creep:
            c = n - 1
            m[c, prev], m[c, c] = r.creep_rate_per_s, -1.0 / r.creep_time_s  # A / T_c with A = rate T_c
        return m, prev, c

    @property
    def size(self) -> int:
        return self.system[0].shape[0]

    def settled(self, reading: np.ndarray, t_s: float) -> np.ndarray:
        """The state of a load held for :data:`SETTLED_S` that reads ``reading`` (the first
        frame, at ``t_s``: the grasp settled before it), (n, rows)."""
        m, out, c = self.system
        r = self.response
        share = 0.0 if c is None else r.creep_rate_per_s * r.creep_time_s * (1.0 - math.exp(-SETTLED_S /
                                                                                             r.creep_time_s))
        u = np.asarray(reading, dtype=float) / (1.0 + share)
        x = np.empty((self.size, u.size))
        x[:] = u
        x[1] = 0.0
        if c is not None:
            x[c] = u * share
        return x

    def initial_covariance(self) -> np.ndarray:
        """A loose prior about :meth:`settled` (N^2): the load and the lags within 0.1 N, its
        rate within 1 N/s, the creep within 0.3 N."""
        p = np.full(self.size, 0.01)
        p[1] = 1.0
        c = self.system[2]
        if c is not None:
            p[c] = 0.09
        return np.diag(p)

    def discrete(self, h: float) -> tuple[np.ndarray, np.ndarray]:
        """(F, Q) over an interval of ``h`` seconds (exact for the model: Van Loan), cached per
        0.1 ms of ``h`` (the lags are tens of milliseconds: the rounding is far below the noise)."""
        key = round(max(h, 0.0), 4)
        cache = self._cache
        out = cache.get(key)
        if out is None:
            if len(cache) >= 4096:
                cache.clear()
            out = cache[key] = _discrete(self.system[0], self.load_noise, key)
        return out

    @functools.cached_property
    def _cache(self) -> dict:
        return {}

    def stationary(self, h: float) -> tuple[np.ndarray, np.ndarray]:
        """(A, K) of the stationary filter at frame interval ``h`` (s): the state after a frame is
        ``A x + K z`` (``A = (I - K H) F``, K the gain of the Riccati equation's stationary
        solution at this interval, :func:`stationary_covariance`), cached per 0.1 ms of ``h``."""
        return _cached(self._stationary, h, self._make_stationary)

    def _make_stationary(self, h: float) -> tuple[np.ndarray, np.ndarray]:
        f, q = self.discrete(h)
        hrow = self._reading_row
        p = stationary_covariance(f, hrow, q, self.reading_noise)  # the prior (predicted) covariance
        ph = p @ hrow
        gain = ph / (float(hrow @ ph) + self.reading_noise)
        a = f - np.outer(gain, hrow @ f)
        a.setflags(write=False)
        gain.setflags(write=False)
        return a, gain

    @functools.cached_property
    def _stationary(self) -> dict:
        return {}

    @functools.cached_property
    def _reading_row(self) -> np.ndarray:
        """The reading as a row over the state: the output and, with creep, the creep state."""
        _, o, c = self.system
        row = np.zeros(self.size)
        row[o] = 1.0
        if c is not None:
            row[c] = 1.0
        row.setflags(write=False)
        return row

    def smoother(self, h: float) -> tuple[np.ndarray, np.ndarray]:
        """(F, C) of the stationary RTS smoother over a frame interval ``h`` (s): the smoothed
        state of a frame is ``x_f + C (x_s' - F x_f)`` from its filtered state and the next
        frame's smoothed one, ``C = P_f F^T P_p^-1`` with the stationary covariances after and
        before a frame at this interval; cached per 0.1 ms of ``h``."""
        return _cached(self._smoothers, h, self._make_smoother)

    def _make_smoother(self, h: float) -> tuple[np.ndarray, np.ndarray]:
        f, q = self.discrete(h)
        hrow = self._reading_row
        prior = stationary_covariance(f, hrow, q, self.reading_noise)
        ph = prior @ hrow
        posterior = prior - np.outer(ph, ph) / (float(hrow @ ph) + self.reading_noise)
        predicted = f @ posterior @ f.T + q  # the next frame's prior
        gain = np.linalg.solve(predicted.T, (posterior @ f.T).T).T
        f.setflags(write=False)
        gain.setflags(write=False)
        return f, gain

    @functools.cached_property
    def _smoothers(self) -> dict:
        return {}


def _cached(cache: dict, h: float, make):
    """``make(h)`` for a frame interval ``h`` (s), rounded to 0.1 ms and kept in ``cache`` (at
    most 4096 intervals: a recording's frame intervals take a handful)."""
    key = round(max(h, 0.0), 4)
    out = cache.get(key)
    if out is None:
        if len(cache) >= 4096:
            cache.clear()
        out = cache[key] = make(key)
    return out


def expm(a: np.ndarray) -> np.ndarray:
    """The matrix exponential of a small square matrix: scaling and squaring of its Taylor
    series (24 terms at a norm <= 0.5: to rounding error)."""
    norm = float(np.abs(a).sum(axis=0).max())
    squarings = max(0, int(math.ceil(math.log2(norm))) + 1) if norm > 0.5 else 0
    b = a / 2.0 ** squarings
    out = np.eye(len(a))
    term = np.eye(len(a))
    for j in range(1, 25):
        term = term @ b / j
        out = out + term
    for _ in range(squarings):
        out = out @ out
    return out


def stationary_covariance(f: np.ndarray, hrow: np.ndarray, q: np.ndarray, r: float) -> np.ndarray:
    """The prior covariance P of the filter's stationary state: the solution of the discrete
    Riccati equation ``P = F P F^T - F P h^T (h P h^T + r)^-1 h P F^T + Q`` (one measurement
    ``h``), by the structure-preserving doubling algorithm (quadratic convergence: a dozen
    steps, where iterating the filter would take thousands against the creep's 30 s)."""
    a = f.T.copy()
    g = np.outer(hrow, hrow) / r
    x = q.copy()
    eye = np.eye(len(f))
    for _ in range(100):
        w = np.linalg.inv(eye + g @ x)
        a, g, new = a @ w @ a, g + a @ w @ g @ a.T, x + a.T @ x @ w @ a
        if np.allclose(new, x, rtol=1e-14, atol=0.0):
            return 0.5 * (new + new.T)
        x = new
    return 0.5 * (x + x.T)


#: the largest ``|M|_1 h`` of one Van Loan exponential: beyond it the product of its growing and
#: decaying blocks loses Q (at 30: 1e-11 relative, at 60: 40 %, at 150: overflow); a longer
#: interval (a gap of seconds in a recording) is halved until below it, then doubled back
VAN_LOAN_MAX_NORM = 16.0


def _discrete(m: np.ndarray, load_noise: float, h: float) -> tuple[np.ndarray, np.ndarray]:
    n = m.shape[0]
    norm = float(np.abs(m).sum(axis=0).max()) * h
    halvings = math.ceil(math.log2(norm / VAN_LOAN_MAX_NORM)) if norm > VAN_LOAN_MAX_NORM else 0
    h = h / 2.0 ** halvings
    g = np.zeros((n, 1))
    g[1, 0] = 1.0
    v = np.zeros((2 * n, 2 * n))
    v[:n, :n] = -m
    v[:n, n:] = load_noise * (g @ g.T)
    v[n:, n:] = m.T
    e = expm(v * h)
    f = e[n:, n:].T.copy()
    q = f @ e[:n, n:]
    q = 0.5 * (q + q.T)
    for _ in range(halvings):  # over 2h: F(2h) = F(h)^2, Q(2h) = F(h) Q(h) F(h)^T + Q(h)
        q = f @ q @ f.T + q
        q = 0.5 * (q + q.T)
        f = f @ f
    f.setflags(write=False)
    q.setflags(write=False)
    return f, q


class FilterState(NamedTuple):
    """The Kalman filter of the row loads after the frame at ``t_s``: state (n, rows), covariance
    (n, n) (None for the stationary filter)."""

    t_s: float
    x: np.ndarray
    p: np.ndarray | None


def filter_start(model: RowModel, t_s: float, reading) -> FilterState:
    """The filter at the first frame (a settled load, :meth:`RowModel.settled`)."""
    return FilterState(t_s, model.settled(reading, t_s), model.initial_covariance())


def stationary_step(model: RowModel, state: FilterState, t_s: float, reading) -> FilterState:
    """The online filter after the frame ``reading`` (rows,) taken at ``t_s``: the stationary
    Kalman filter, whose gain is that of a long run of frames at this interval
    (:meth:`RowModel.stationary`; the covariance is not carried: ``p`` None). Three array
    operations per frame, for the controller's step; :func:`filter_step` is the exact one."""
    a, k = model.stationary(t_s - state.t_s)
    x = a @ state.x
    x += np.multiply.outer(k, reading)
    return FilterState(t_s, x, None)


def filter_step(model: RowModel, state: FilterState, t_s: float, reading) -> FilterState:
    """The filter after the frame ``reading`` (rows,) taken at ``t_s`` (later than ``state.t_s``)."""
    f, q = model.discrete(t_s - state.t_s)
    x = f @ state.x
    p = f @ state.p @ f.T
    p += q
    _, out, c = model.system
    ph = p[:, out] if c is None else p[:, out] + p[:, c]
    s = float(ph[out] if c is None else ph[out] + ph[c]) + model.reading_noise
    gain = ph / s
    predicted = x[out] if c is None else x[out] + x[c]
    x += np.multiply.outer(gain, np.asarray(reading, dtype=float) - predicted)
    p -= np.multiply.outer(gain, ph)
    return FilterState(t_s, x, p)


def load_at(state: FilterState, t_s: float) -> np.ndarray:
    """The filter's row loads (rows,) extrapolated to ``t_s`` (the model's smooth load: its rate times the time)."""
    return state.x[0] + (t_s - state.t_s) * state.x[1]


def smooth_rows(model: RowModel, frame_times, readings, query_times) -> np.ndarray:
    """The row loads at ``query_times`` from every frame, past and future (RTS smoother).

    ``frame_times`` (N,) increasing, ``readings`` (N, rows); ``query_times`` (M,) (the joints'
    stamps), each at or after the first frame. Returns (M, rows). Memory: the filter's states
    at the frames and the queries, (N + M) x n x rows floats.
    """
    frame_times = np.asarray(frame_times, dtype=float)
    readings = np.asarray(readings, dtype=float)
    query_times = np.asarray(query_times, dtype=float)
    events = np.concatenate([frame_times, query_times])
    kind = np.concatenate([np.arange(len(frame_times)), -1 - np.arange(len(query_times))])
    order = np.lexsort((kind < 0, events))  # a frame before a query at the same time
    events, kind = events[order], kind[order]
    n, rows = model.size, readings.shape[1]
    _, out, c = model.system
    xf = np.empty((len(events), n, rows))
    pf = np.empty((len(events), n, n))
    xp = np.empty_like(xf)
    pp = np.empty_like(pf)
    fs = np.empty((len(events), n, n))
    x = p = None
    t_prev = None
    for e, (t, k) in enumerate(zip(events.tolist(), kind.tolist())):
        if x is None:
            if k < 0:  # a query before the first frame: the first frame's settled load
                k0 = 0
                x, p = model.settled(readings[k0], frame_times[k0]), model.initial_covariance()
            else:
                x, p = model.settled(readings[k], t), model.initial_covariance()
                xp[e], pp[e], fs[e] = x, p, np.eye(n)
                xf[e], pf[e] = x, p
                t_prev = t
                continue
            t_prev = t
            f = np.eye(n)
        else:
            f, q = model.discrete(t - t_prev)
            x = f @ x
            p = f @ p @ f.T + q
            t_prev = t
        xp[e], pp[e], fs[e] = x, p, f
        if k >= 0:
            ph = p[:, out] if c is None else p[:, out] + p[:, c]
            s = float(ph[out] if c is None else ph[out] + ph[c]) + model.reading_noise
            gain = ph / s
            predicted = x[out] if c is None else x[out] + x[c]
            x = x + np.multiply.outer(gain, readings[k] - predicted)
            p = p - np.multiply.outer(gain, ph)
        xf[e], pf[e] = x, p
    xs = xf[-1]
    result = np.empty((len(query_times), rows))
    for e in range(len(events) - 1, -1, -1):
        if e < len(events) - 1:
            g = np.linalg.solve(pp[e + 1].T, (pf[e] @ fs[e + 1].T).T).T  # P_f F^T P_p^-1
            xs = xf[e] + g @ (xs - xp[e + 1])
        k = kind[e]
        if k < 0:
            result[-1 - k] = xs[0]
    return result


def row_loads(counts, force_per_count_n: float) -> np.ndarray:
    """Row sums (N) of a (..., 13, 6) frame of counts."""
    return np.asarray(counts, dtype=float).sum(axis=-1) * force_per_count_n


def barycenter(rows, row_s_m) -> tuple[float, float]:
    """(total N, s m) of row loads, negative loads (the filter's noise) counted as 0."""
    w = np.maximum(np.asarray(rows, dtype=float), 0.0)
    total = float(w.sum())
    if not total > 0:
        return 0.0, math.nan
    return total, float(w @ row_s_m) / total


class StaticMap:
    """The inverse of the static barycenter map: (force read N, barycenter m) -> (true force N, contact s0 m).

    The forward map is the settled reading of a contact of true force F at s0
    (:class:`PadStatics`); its inverse is tabulated once on a grid of barycenters (``step_m``)
    and read forces (``force_step_n``) and read by bilinear interpolation on floats
    (:meth:`__call__`, about two microseconds). Outside the table (a barycenter beyond the
    rows, a force above ``max_force_n``) the nearest entry answers. A reading of one row above
    the threshold (a light contact) fixes s0 only to that row; the contact is then kept within
    half a texel pitch of the barycenter. ``identity`` statics give the reading back.
    """

    def __init__(self, statics: PadStatics, layout, max_force_n: float = 20.0, step_m: float = 0.05e-3,
                 force_step_n: float = 0.05):
        self.identity = statics.identity
        if self.identity:
            return
        cells = layout.mask.sum(axis=1)
        area = layout.pitch_m ** 2
        row_s = layout.row_s_m
        fpc = layout.force_per_count_n
        lo, hi = row_s - layout.pitch_m / 2, row_s + layout.pitch_m / 2
        s0 = np.arange(row_s.min() - layout.pitch_m, row_s.max() + layout.pitch_m + step_m / 2, step_m)
        share = (_ndtr((hi[None, :] - s0[:, None]) / statics.spread_m)
                 - _ndtr((lo[None, :] - s0[:, None]) / statics.spread_m))  # (n_s0, 13)
        forces = np.geomspace(0.05, max_force_n, 100)
        p = forces[:, None, None] * share[None] / cells / area  # (n_f, n_s0, 13) pressure per sensitive cell
        c = statics.gain_counts_per_pa * np.maximum(p - statics.dead_zone_pa, 0.0) + statics.offset_counts
        c = np.where(c >= statics.threshold_counts, c, 0.0)
        loads = c * cells * fpc
        f_read = loads.sum(axis=2)  # (n_f, n_s0)
        with np.errstate(invalid="ignore", divide="ignore"):
            s_read = (loads @ row_s) / f_read
        # per true force: s0 of each barycenter (the forward map made monotone), and the force read there
        s_grid = np.arange(row_s.min(), row_s.max() + step_m / 2, step_m)
        s0_of = np.full((len(forces), len(s_grid)), np.nan)
        fr_of = np.full((len(forces), len(s_grid)), np.nan)
        for i in range(len(forces)):
            good = np.isfinite(s_read[i]) & (f_read[i] > 0)
            if good.sum() < 2:
                continue
            x, y, fr = s_read[i][good], s0[good], f_read[i][good]
            # a barycenter that many s0 read alike (one row above the threshold: its centre)
            # stands for the middle of them
            order = np.argsort(x, kind="stable")
            ux, start, count = np.unique(x[order], return_index=True, return_counts=True)
            uy = np.add.reduceat(y[order], start) / count
            if len(ux) < 2:
                continue
            s0_of[i] = np.interp(s_grid, ux, uy)
            fr_of[i] = np.interp(s0_of[i], y, fr)
        # per barycenter: the true force of each read force (increasing in the true force)
        f_grid = np.arange(0.0, max_force_n + force_step_n / 2, force_step_n)
        f_true = np.empty((len(s_grid), len(f_grid)))
        s_true = np.empty_like(f_true)
        for j in range(len(s_grid)):
            good = np.isfinite(fr_of[:, j])
            fr = np.maximum.accumulate(fr_of[good, j])
            keep = np.concatenate(([True], np.diff(fr) > 0))
            ft = forces[good][keep]
            f_true[j] = np.interp(f_grid, fr[keep], ft)
            s_true[j] = np.interp(f_true[j], ft, s0_of[good, j][keep])
        self.half_pitch = 0.5 * float(layout.pitch_m)
        self.s0, self.ds = float(s_grid[0]), step_m
        self.f0, self.df = float(f_grid[0]), force_step_n
        self.ns, self.nf = len(s_grid), len(f_grid)
        self._f = array("d", f_true.ravel().tobytes())  # floats: the lookup is plain Python
        self._s = array("d", s_true.ravel().tobytes())

    def __call__(self, f_read: float, s_bary: float) -> tuple[float, float]:
        """(true force, contact s0); the reading itself for identity statics or a non-finite one."""
        if self.identity or not (math.isfinite(f_read) and math.isfinite(s_bary) and f_read > 0):
            return f_read, s_bary
        u = (s_bary - self.s0) / self.ds
        v = (f_read - self.f0) / self.df
        i = min(max(int(u), 0), self.ns - 2)
        j = min(max(int(v), 0), self.nf - 2)
        a = min(max(u - i, 0.0), 1.0)
        b = min(max(v - j, 0.0), 1.0)
        k = i * self.nf + j
        nf = self.nf
        f, s = self._f, self._s
        w00, w01, w10, w11 = (1 - a) * (1 - b), (1 - a) * b, a * (1 - b), a * b
        s0 = w00 * s[k] + w01 * s[k + 1] + w10 * s[k + nf] + w11 * s[k + nf + 1]
        s0 = min(max(s0, s_bary - self.half_pitch), s_bary + self.half_pitch)
        return w00 * f[k] + w01 * f[k + 1] + w10 * f[k + nf] + w11 * f[k + nf + 1], s0


def _ndtr(x: np.ndarray) -> np.ndarray:
    """The standard normal CDF of each element (math.erfc: no scipy on the controller's path)."""
    flat = [0.5 * math.erfc(-v / math.sqrt(2.0)) for v in np.asarray(x, dtype=float).ravel().tolist()]
    return np.array(flat).reshape(np.shape(x))


@functools.lru_cache(maxsize=16)
def static_map(statics: PadStatics, layout) -> StaticMap:
    """:class:`StaticMap` of a calibration and a layout, made once per process."""
    return StaticMap(statics, layout)


__all__ = ["FilterState", "LOAD_NOISE", "READING_NOISE", "SETTLED_S", "RowModel", "StaticMap", "barycenter",
           "expm", "filter_start", "filter_step", "load_at", "row_loads", "smooth_rows", "static_map",
           "stationary_covariance", "stationary_step"]
