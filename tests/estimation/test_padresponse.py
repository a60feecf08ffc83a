"""Undoing the pads' response: the static map's inverse, the Kalman filter and RTS smoother on the
row loads, against the simulated DSA pads fed a known contact."""

import math
from dataclasses import replace

import numpy as np
import pytest

from tactile_cli.estimation import padresponse as P
from tactile_cli.estimation.calibration import PadResponse, PadStatics
from tactile_cli.model.pad import PadLayout
from tactile_cli.plant.profiles import PROFILES
from tactile_cli.plant.sdh2.dsa import DSAModel, DSAPads, PressureModel

from .synthetic_arc import PAD

LAYOUT = PadLayout()
CAL, _ = PROFILES["sdh2"].hand_calibration(PROFILES["sdh2"].defaults()[0], PAD, LAYOUT)


def _forward(statics: PadStatics, force, s0):
    """The settled reading (read force, barycenter) of a contact, as the static map models it."""
    cells = LAYOUT.mask.sum(axis=1)
    lo, hi = LAYOUT.row_s_m - LAYOUT.pitch_m / 2, LAYOUT.row_s_m + LAYOUT.pitch_m / 2
    cdf = np.vectorize(lambda v: 0.5 * math.erfc(-v / math.sqrt(2)))
    share = cdf((hi - s0) / statics.spread_m) - cdf((lo - s0) / statics.spread_m)
    p = force * share / cells / LAYOUT.pitch_m ** 2
    c = statics.gain_counts_per_pa * np.maximum(p - statics.dead_zone_pa, 0) + statics.offset_counts
    loads = np.where(c >= statics.threshold_counts, c, 0) * cells * LAYOUT.force_per_count_n
    return loads.sum(), float(loads @ LAYOUT.row_s_m / loads.sum())


def test_static_map_inverts_the_settled_reading():
    smap = P.StaticMap(CAL.statics, LAYOUT)
    rng = np.random.default_rng(0)
    errors = []
    for _ in range(300):
        force, s0 = rng.uniform(4.0, 8.0), rng.uniform(0.008, 0.036)
        f_read, s_read = _forward(CAL.statics, force, s0)
        f, s = smap(f_read, s_read)
        errors.append((f - force, s - s0))
        assert f_read < 0.8 * force  # the dead zone and the threshold eat a share of the force
    e = np.array(errors)
    assert np.sqrt(np.mean(e[:, 1] ** 2)) < 0.1e-3 and np.sqrt(np.mean(e[:, 0] ** 2)) < 0.05
    ident = P.StaticMap(PadStatics(), LAYOUT)
    assert ident(3.0, 0.02) == (3.0, 0.02) and smap(0.0, math.nan)[1] != smap(0.0, math.nan)[1]


def test_expm_and_the_stationary_riccati_solution():
    rng = np.random.default_rng(1)
    a = rng.normal(size=(6, 6)) * 2.0
    ref = np.eye(6)  # exp(a) from its eigendecomposition
    w, v = np.linalg.eig(a)
    ref = (v @ np.diag(np.exp(w)) @ np.linalg.inv(v)).real
    assert np.allclose(P.expm(a), ref, rtol=1e-10, atol=1e-10)
    model = P.RowModel(CAL.response)
    f, q = model.discrete(0.0667)
    _, out, c = model.system
    h = np.zeros(model.size)
    h[out], h[c] = 1.0, 1.0
    p = P.stationary_covariance(f, h, q, model.reading_noise)
    ph = p @ h
    again = f @ (p - np.outer(ph, ph) / (h @ ph + model.reading_noise)) @ f.T + q  # one more filter cycle
    assert np.allclose(again, p, rtol=1e-9, atol=1e-18)


@pytest.mark.parametrize("gap_s", [0.6, 2.0, 9.4])
def test_a_gap_of_seconds_between_frames_is_discretised_and_filtered(gap_s):
    """A recording with a hole (frames seconds apart): (F, Q) over the gap are those of 1 ms
    steps chained (F^k, sum F^i Q F^iT), and the stationary filter at that interval exists."""
    model = P.RowModel(CAL.response)
    f, q = model.discrete(gap_s)
    k = round(gap_s / 1e-3)
    f1, q1 = model.discrete(1e-3)
    fk, qk = np.eye(model.size), np.zeros((model.size, model.size))
    for _ in range(k):
        fk, qk = f1 @ fk, f1 @ qk @ f1.T + q1
    assert np.allclose(f, fk, rtol=1e-9, atol=1e-12) and np.allclose(q, qk, rtol=1e-8, atol=1e-9 * np.abs(qk).max())
    a, gain = model.stationary(gap_s)
    assert np.all(np.isfinite(a)) and np.all(np.isfinite(gain))


def test_filter_and_smoother_return_a_load_step_the_pads_smear():
    """A load stepping from 2 to 4 N through the pads' lags and creep (no dead zone, threshold,
    offsets or noise), the grasp settled for :data:`SETTLED_S` before the first frame read: the
    raw reading has risen by two thirds of the step 0.2 s later, where the smoother is at the
    load; the filter (every second frame, as a controller reads them; a smooth load its model,
    so it overshoots a step) settles on it within half a second."""
    sensor = replace(PAD, hysteresis=0.0, gain_mismatch=0.0, offset_max_counts=0.0, offset_drift_counts_per_c=0.0,
                      dead_zone_pa=0.0, threshold_counts=0, noise_counts=0.0)
    pads, pressure = DSAPads(sensor, LAYOUT), PressureModel(sensor, LAYOUT)
    model = P.RowModel(CAL.response)
    times, rows = [], []
    for j in range(1, int(30 * (P.SETTLED_S + 3.0))):
        t = j / 30.0
        counts = pads.update(t, pressure.pair([(0.02, 2.0 if t < P.SETTLED_S + 1.5 else 4.0)], [(0.02, 2.0)]), None)
        if t >= P.SETTLED_S:
            times.append(t)
            rows.append(P.row_loads(counts, LAYOUT.force_per_count_n).reshape(26)[:13])
    rows = np.array(rows)
    per_newton = sensor.gain_counts_per_pa * LAYOUT.force_per_count_n / LAYOUT.pitch_m ** 2  # read N per N
    k = next(i for i, t in enumerate(times) if t >= P.SETTLED_S + 1.7)  # 0.2 s after the step
    assert rows[k].sum() / per_newton < 3.5  # the raw reading lags
    state = P.filter_start(model, times[0], rows[0])
    late = next(i for i, t in enumerate(times) if t >= P.SETTLED_S + 2.0)
    for t, r in list(zip(times, rows))[2:late + 1:2]:
        state = P.stationary_step(model, state, t, r)
    assert P.load_at(state, times[late]).sum() / per_newton == pytest.approx(4.0, rel=0.05)
    assert rows[late].sum() / per_newton > 4.0  # by then the reading creeps above the load
    smooth = P.smooth_rows(model, times, rows, [times[k], times[-1]])
    assert smooth[0].sum() / per_newton == pytest.approx(4.0, rel=0.05)
    assert smooth[1].sum() / per_newton == pytest.approx(4.0, rel=0.03)


def _moving_contact(model: DSAModel, seconds=30.0, period=0.072, seed=0):
    """Frames of one pad with a contact rolling back and forth in the SDH2's stop-go motion."""
    rng = np.random.default_rng(seed)
    pads, pressure = DSAPads(model, LAYOUT), PressureModel(model, LAYOUT)
    frame_t = np.arange(3.0, 3.0 + seconds, model.frame_period_s)

    def s_of(t):
        k = np.floor((t - 3.0) / period)
        moving = k * 0.046 + np.clip((t - 3.0) - k * period, 0.0, 0.046)  # 46 of each 72 ms
        phase = np.floor(moving / 3.0)
        local = moving - 3.0 * phase
        return 0.0205 + 1e-3 * (np.where(phase % 2 == 0, local, 3.0 - local) - 1.5)

    rows = np.array([P.row_loads(pads.update(t, pressure.pair([(s_of(t), 6.0)], [(s_of(t), 6.0)]), rng),
                                 LAYOUT.force_per_count_n).reshape(26) for t in frame_t])
    joints_t = np.arange(3.2, 3.0 + seconds, period)
    seen = np.searchsorted(frame_t, joints_t, side="right") - 1
    return frame_t, rows, joints_t, seen, s_of(joints_t)


def test_the_response_undone_recovers_a_moving_contact():
    """The raw barycenter of a rolling contact trails it (about 0.7 of the motion); the
    filter (online, the frames a controller sees) and the smoother (offline) recover it."""
    frame_t, rows, joints_t, seen, s_true = _moving_contact(PAD)
    model, smap = P.RowModel(CAL.response), P.StaticMap(CAL.statics, LAYOUT)

    def contact(loads):
        total, s = P.barycenter(loads[:13], LAYOUT.row_s_m)
        return smap(total, s)[1]

    def rms(s):
        return float(np.sqrt(np.mean((np.asarray(s)[40:] - s_true[40:]) ** 2)))

    raw = [P.barycenter(rows[j][:13], LAYOUT.row_s_m)[1] for j in seen]
    state = P.filter_start(model, frame_t[seen[0]], rows[seen[0]])
    online = []
    last = seen[0]
    for t, j in zip(joints_t, seen):
        if j > last:
            state, last = P.stationary_step(model, state, frame_t[j], rows[j]), j
        online.append(contact(P.load_at(state, t)))
    frames = sorted(set(seen.tolist()))
    offline = [contact(u) for u in P.smooth_rows(model, frame_t[frames], rows[frames], joints_t)]
    raw_gain = np.polyfit(s_true[40:], np.asarray(raw)[40:], 1)[0]
    assert raw_gain < 0.85 and rms(raw) > 0.2e-3
    assert rms(online) < 0.6 * rms(raw) and rms(offline) < 0.5 * rms(raw)
    assert abs(np.polyfit(s_true[40:], np.asarray(offline)[40:], 1)[0] - 1) < 0.1
