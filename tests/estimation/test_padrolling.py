"""The pad-model curvature: on a synthetic rolling arc with the DSA pads' lag and a known
compression, its uncertainty, and its memory across contact gaps."""

import math

import numpy as np
import pytest

from tactile_cli.estimation import padrolling as PR
from tactile_cli.estimation.calibration import HandCalibration
from tactile_cli.plant.profiles import PROFILES

from .synthetic_arc import HAND, LAYOUT, PAD, rolling_arc

RADIUS = 0.015
KAPPA = 1.0 / RADIUS
RIGID = (math.inf, math.inf)  # the synthetic joints do not deflect


def _calibrations():
    cal, _ = PROFILES["sdh2"].hand_calibration(PROFILES["sdh2"].defaults()[0], PAD, LAYOUT)
    return HandCalibration(RIGID, cal.response, cal.statics), HandCalibration(RIGID)


def _online(model, measurements):
    state, out = None, []
    contacts, normals = (np.zeros(2), np.zeros(2)), (np.array((1.0, 0.0)), np.array((-1.0, 0.0)))
    for m in measurements:
        state = PR.pad_update(model, state, m.stamp_ns, m.frame_stamp_ns, m.joints_rad, m.texels1, m.texels2, 60)
        out.append(PR.pad_estimates(state, contacts, normals))
    kappa = np.array([[f.curvature_per_m if f.ok else math.nan for f in fits] for fits in out])
    std = np.array([[f.curvature_std_per_m if f.ok else math.nan for f in fits] for fits in out])
    return kappa, std


def _offline(model, measurements):
    inputs = PR.OfflineInputs.empty()
    for m in measurements:
        inputs.add(model, m, 0)
    oc = PR.offline_curvatures(model, inputs, 0.7e-3)
    return oc.kappa, oc.std


@pytest.fixture(scope="module")
def arc():
    return rolling_arc(RADIUS)


def test_the_pads_lag_undone_on_a_synthetic_arc(arc):
    """The raw barycenter trails the rolling contact (the DSA lag and creep): its curvature is
    tens of percent off; with the pads' response and static map undone it is within 10 %
    offline and 15 % online, and the 95 % intervals hold the truth."""
    measurements, s_true = arc
    pad, raw = (PR.pad_model(c, HAND, LAYOUT) for c in _calibrations())
    kappa, std = _offline(pad, measurements)
    err = np.abs(kappa[30:] - KAPPA) / KAPPA
    assert np.nanmedian(err, axis=0).max() < 0.10
    assert np.nanmean(np.abs(kappa[30:] - KAPPA) <= PR.Z95 * std[30:], axis=0).min() >= 0.85
    online, online_std = _online(pad, measurements)
    assert np.nanmedian(np.abs(online[60:] - KAPPA) / KAPPA, axis=0).max() < 0.15
    assert np.nanmean(np.abs(online[60:] - KAPPA) <= PR.Z95 * online_std[60:], axis=0).min() >= 0.80
    raw_online, _ = _online(raw, measurements)
    assert np.nanmedian(np.abs(raw_online[60:] - KAPPA) / KAPPA, axis=0).min() > 0.2  # what the lag does unmodelled


def test_a_known_compression_biases_by_its_share_of_the_radius():
    """A pad pressed 0.25 mm into the object rolls on the inner parallel circle: the estimate is
    that circle's curvature (1.7 % more; the compression is not modelled), still within 10 %."""
    measurements, _ = rolling_arc(RADIUS, compression_m=0.25e-3, seed=1)
    pad = PR.pad_model(_calibrations()[0], HAND, LAYOUT)
    kappa, _ = _offline(pad, measurements)
    med = np.nanmedian(kappa[30:], axis=0)
    assert np.all(np.abs(med - KAPPA) / KAPPA < 0.10)


def test_window_fit_from_running_sums_is_the_least_squares_slope():
    """The online window's slope and residual correlation from its running sums equal a direct
    fit of the same (smoothed) readings, after many pushes (the sums are redone every window)."""
    rng = np.random.default_rng(3)
    state = None
    rows = []
    for k in range(200):
        s1, s2 = 0.02 + 1e-3 * math.sin(k / 9), 0.021 - 1e-3 * math.sin(k / 7)
        row = (s1, s2, -60.0 * (s1 - 0.02) + 1e-4 * rng.normal(), 55.0 * (s2 - 0.021) + 1e-4 * rng.normal())
        rows.append(row)
        recent = rows[-PR.SMOOTH:]
        smooth = [sum(c) / len(recent) for c in zip(*recent)]
        ref = state.ref if state is not None else smooth
        rel = (smooth[0] - ref[0], smooth[1] - ref[1], smooth[2] - ref[2], smooth[3] - ref[3])
        if state is None:
            state = PR.PadState(None, 0, (), (s1, s2), 0.0, (0.0, 0.0), (row,), tuple(smooth), (rel,),
                                ((rel[0],), (rel[1],)), (PR._sums((rel,), 0), PR._sums((rel,), 1)), 1, (4.0, 4.0))
            continue
        window = 40
        drop = len(state.rows) >= window
        new_rows = (*state.rows[1:], rel) if drop else (*state.rows, rel)
        since = state.since + 1
        if since >= window:
            sums, since = (PR._sums(new_rows, 0), PR._sums(new_rows, 1)), 0
        else:
            old, after = (state.rows[0], state.rows[1]) if drop else (None, None)
            sums = tuple(PR._pushed(state.sums[i], i, rel, state.rows[-1], old, after) for i in range(2))
        state = state._replace(recent=tuple(rows[-PR.SMOOTH:]), rows=new_rows, sums=sums, since=since,
                               xs=(tuple(r[0] for r in new_rows), tuple(r[1] for r in new_rows)))
    fits = PR.pad_estimates(state, (np.zeros(2), np.zeros(2)), (np.array((1.0, 0.0)), np.array((-1.0, 0.0))))
    w = np.array(state.rows)
    for i, sign in ((0, 1.0), (1, -1.0)):
        x, y = w[:, i], w[:, 2 + i]
        slope = np.polyfit(x, y, 1)[0]
        assert fits[i].curvature_per_m == pytest.approx(-sign * slope, rel=1e-9)


def test_interval_is_the_curvature_plus_minus_196_sigma():
    fit = PR.rate_fit(0, 60, 2e-3, -50.0, 1e-5, 1e-4, 0.3, np.zeros(2), np.array((1.0, 0.0)))
    low, high = PR.interval(fit)
    assert fit.curvature_per_m == pytest.approx(50.0)
    assert high - fit.curvature_per_m == pytest.approx(fit.curvature_per_m - low)
    assert high - low == pytest.approx(2 * PR.Z95 * fit.curvature_std_per_m)
    assert fit.curvature_std_per_m >= PR.SYSTEMATIC_REL * 50.0  # the stated systematic share at least
    assert PR.interval(PR.pad_failure("too few points", 3)) == (pytest.approx(math.nan, nan_ok=True),) * 2


def test_a_gap_restarts_the_curvature_but_not_the_pads_filter(arc):
    measurements, _ = arc
    pad = PR.pad_model(_calibrations()[0], HAND, LAYOUT)
    state = None
    for m in measurements[:80]:
        state = PR.pad_update(pad, state, m.stamp_ns, m.frame_stamp_ns, m.joints_rad, m.texels1, m.texels2, 60)
    assert len(state.rows) == 60
    again = PR.restarted(state)
    assert again.filter is state.filter and again.rows == ()
    m = measurements[80]
    after = PR.pad_update(pad, again, m.stamp_ns, m.frame_stamp_ns, m.joints_rad, m.texels1, m.texels2, 60)
    assert len(after.rows) == 1 and after.gamma_rad == 0.0 and after.filter.t_s > state.filter.t_s
