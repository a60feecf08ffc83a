"""The DSA 9205 pad model of the sdh2 profile: threshold, response, creep, hysteresis, frames."""

import math
from dataclasses import replace

import numpy as np
import pytest

from tactile_cli.errors import ParameterError
from tactile_cli.model.pad import PadLayout
from tactile_cli.plant.sdh2.dsa import DSA_MASK, DSAModel, DSAPads, texel_pressures

LAYOUT = PadLayout()
QUIET = DSAModel(noise_counts=0.0, gain_mismatch=0.0, creep_rate_per_s=0.0, hysteresis=0.0, response_scale=0.0)


def uniform(pressure_pa):
    """The same pressure on every sensitive texel of both pads."""
    return np.where(DSA_MASK, pressure_pa, 0.0)[None].repeat(2, axis=0)


def hold(pads, pressure_pa, seconds, t0=0.0):
    """Frames at the model's rate for ``seconds`` at a constant pressure; (times, mean counts)."""
    period = pads.model.frame_period_s
    out = []
    for k in range(1, int(round(seconds / period)) + 1):
        counts = pads.update(t0 + k * period, uniform(pressure_pa), None)
        out.append((t0 + k * period, counts[0][DSA_MASK].mean()))
    return out


def test_the_threshold_zeroes_light_loads_and_the_offsets():
    pads = DSAPads(QUIET, LAYOUT)
    assert not pads.update(0.0, uniform(0.0), None).any()  # offsets (at most ~56 counts) are below 100
    light = QUIET.dead_zone_pa + 30 / QUIET.gain_counts_per_pa  # 30 counts over offsets below 56
    assert not DSAPads(QUIET, LAYOUT).update(0.0, uniform(light), None).any()
    heavy = QUIET.dead_zone_pa + 300 / QUIET.gain_counts_per_pa
    counts = DSAPads(QUIET, LAYOUT).update(0.0, uniform(heavy), None)
    assert (counts[:, DSA_MASK] >= 300).all() and not counts[:, ~DSA_MASK].any()
    # saturation at 12 bits
    assert DSAPads(QUIET, LAYOUT).update(0.0, uniform(1e7), None).max() == 4095


def test_the_step_response_follows_the_public_fit():
    model = replace(QUIET, response_scale=1.0, offset_max_counts=0.0, offset_drift_counts_per_c=0.0,
                    threshold_counts=0, dead_zone_pa=0.0)
    pads = DSAPads(model, LAYOUT)
    p = 2000 / model.gain_counts_per_pa
    trace = dict((round(t, 4), c) for t, c in hold(pads, p, 2.1))
    t1, t2 = model.response_slow_s, model.response_fast_s
    for t in (0.5, 1.0, 2.0):
        k = min(trace, key=lambda x: abs(x - t))
        expect = 1 - (t1 * math.exp(-k / t1) - t2 * math.exp(-k / t2)) / (t1 - t2)
        assert trace[k] / 2000 == pytest.approx(expect, abs=0.002)
    k = min(trace, key=lambda x: abs(x - 0.48))
    assert 0.45 < trace[k] / 2000 < 0.55  # the public figure: 50 % at about 0.48 s


def test_creep_drifts_over_a_hold_as_parameterised():
    model = replace(QUIET, creep_rate_per_s=0.025, creep_time_s=30.0, offset_max_counts=0.0,
                    offset_drift_counts_per_c=0.0, threshold_counts=0, dead_zone_pa=0.0)
    trace = hold(DSAPads(model, LAYOUT), 1000 / model.gain_counts_per_pa, 10.0)
    (ta, ca), (tb, cb) = trace[29], trace[-1]  # 1 s and 10 s
    rate = (cb - ca) / (tb - ta) / 1000
    expected = 0.025 * math.exp(-5.5 / 30.0)  # the mean slope over 1-10 s of A (1 - exp(-t / tau))
    assert rate == pytest.approx(expected, rel=0.05)
    assert DSAPads(model, LAYOUT).update(0.0, uniform(0.0), None).sum() == 0


def test_the_hysteresis_loop_has_the_parameterised_area():
    h = 0.05
    model = replace(QUIET, hysteresis=h, offset_max_counts=0.0, offset_drift_counts_per_c=0.0, threshold_counts=0,
                    dead_zone_pa=0.0)
    pads = DSAPads(model, LAYOUT)
    peak = 2000 / model.gain_counts_per_pa
    ramp = np.concatenate([np.linspace(0, peak, 200), np.linspace(peak, 0, 200)])
    out = [pads.update(0.01 * k, uniform(p), None)[0][DSA_MASK].mean() for k, p in enumerate(ramp)]
    up, down = np.array(out[:200]), np.array(out[200:][::-1])
    x = ramp[:200] * model.gain_counts_per_pa
    area = np.trapezoid(down - up, x)
    ideal = np.trapezoid(x, x)
    assert area > 0
    assert area / ideal == pytest.approx(2 * h, rel=0.15)


def test_gain_mismatch_is_fixed_per_hand_and_the_frames_are_seeded():
    a, b = DSAPads(DSAModel(), LAYOUT), DSAPads(DSAModel(), LAYOUT)
    assert np.array_equal(a.gain, b.gain)
    assert np.std(a.gain[:, DSA_MASK]) / np.mean(a.gain[:, DSA_MASK]) == pytest.approx(0.1, rel=0.25)
    p = uniform(30e3)
    x = a.update(0.0, p, np.random.default_rng(1))
    y = b.update(0.0, p, np.random.default_rng(1))
    assert np.array_equal(x, y)


def test_texel_pressures_conserve_the_force_on_the_pad():
    p = texel_pressures(DSAModel(), LAYOUT, [(0.02, 2.0), (0.021, 1.0)])
    assert p.sum() * LAYOUT.pitch_m ** 2 == pytest.approx(3.0, rel=1e-6)
    assert not p[~DSA_MASK].any()


@pytest.mark.parametrize("kwargs, key", [({"frame_period_s": 0}, "sensor.frame_period_ms"),
                                         ({"threshold_counts": 5000}, "sensor.threshold_counts"),
                                         ({"hysteresis": 1.0}, "sensor.hysteresis"),
                                         ({"noise_counts": -1}, "sensor.noise_counts")])
def test_parameters_are_validated_with_their_key(kwargs, key):
    with pytest.raises(ParameterError) as info:
        DSAModel(**kwargs)
    assert info.value.field == key


def _random_contacts(rng, n):
    return [(float(s), float(f)) for s, f in zip(rng.uniform(-0.005, 0.05, n), rng.choice([0.0, 0.3, 2.0, 5.0], n)
                                               * rng.uniform(0.5, 1.5, n))]


@pytest.mark.parametrize("layout", [LAYOUT, PadLayout(pitch_m=0.0035), PadLayout(pitch_m=0.003)])
def test_both_pads_pressures_in_one_pass_are_each_pads_own(layout):
    from tactile_cli.plant.sdh2.dsa import PressureModel

    rng = np.random.default_rng(2)
    model = DSAModel()
    pair = PressureModel(model, layout).pair
    for n1 in range(7):
        for n2 in range(7):
            for _ in range(4):
                c1, c2 = _random_contacts(rng, n1), _random_contacts(rng, n2)
                one = np.stack([texel_pressures(model, layout, c1), texel_pressures(model, layout, c2)])
                assert pair(c1, c2).tobytes() == one.tobytes()


def test_a_frame_read_later_is_the_frame_read_at_once():
    """advance + noise now, read later (the plant's lazy frames) = update, state and generator alike."""
    a, b = DSAPads(DSAModel(), LAYOUT), DSAPads(DSAModel(), LAYOUT)
    ra, rb = np.random.default_rng(9), np.random.default_rng(9)
    rng = np.random.default_rng(1)
    for k in range(60):
        p = uniform(float(rng.uniform(0, 80e3)))
        t = 0.0333 * k + float(rng.uniform(0, 1e-3))
        counts = a.update(t, p, ra)
        pending = (t, b.advance(t, p), b.noise(rb))
        if k % 3 == 0:
            assert b.read(*pending).tobytes() == counts.tobytes()
    assert ra.random() == rb.random()
    for name in ("x1", "x2", "creep", "z", "last"):
        assert getattr(a, name).tobytes() == getattr(b, name).tobytes()


def _reference_update(pads, t_s, pressures, rng):
    """DSAPads.update as first written (allocating numpy expressions, np.clip): the reference."""
    m = pads.model
    h = m.frame_period_s if pads.t_s is None else max(t_s - pads.t_s, 0.0)
    pads.t_s = t_s
    u = np.maximum(pressures - m.dead_zone_pa, 0.0)
    t1, t2 = m.response_slow_s * m.response_scale, m.response_fast_s * m.response_scale
    a1 = math.exp(-h / t1) if t1 > 0 else 0.0
    a2 = math.exp(-h / t2) if t2 > 0 else 0.0
    if t1 > 0 and t2 > 0 and abs(t1 - t2) > 1e-12:
        amp = (pads.x1 - u) * (t1 / (t1 - t2))
        pads.x2 = u + amp * a1 + (pads.x2 - u - amp) * a2
    elif t1 > 0 and t2 > 0:
        pads.x2 = u + ((pads.x2 - u) + (pads.x1 - u) * h / t1) * a1
    else:
        pads.x2 = u + (pads.x2 - u) * (a1 if t1 > 0 else a2)
    pads.x1 = u + (pads.x1 - u) * a1
    y = pads.x2
    if m.creep_rate_per_s > 0:
        pads.creep += (m.creep_rate_per_s * m.creep_time_s * y - pads.creep) * (1.0 - math.exp(-h / m.creep_time_s))
    signal = y + pads.creep
    if m.hysteresis > 0:
        pads.z = np.clip(pads.z - (signal - pads.last) / m.hysteresis_width_pa, -1.0, 1.0)
        pads.last = signal
        signal = signal * (1.0 + m.hysteresis * pads.z)
    counts = pads.gain * signal + pads.offset_unit * m.offset_max(t_s)
    if rng is not None and m.noise_counts > 0:
        counts = counts + rng.normal(0.0, m.noise_counts, size=counts.shape)
    counts = np.clip(np.rint(counts), 0, 4095)
    counts[counts < m.threshold_counts] = 0
    counts[~pads.mask] = 0
    return counts.astype(np.int16)


@pytest.mark.parametrize("changes", [{}, {"response_fast_s": 0.55}, {"response_scale": 0.0}, {"response_slow_s": 0.0},
                                     {"hysteresis": 0.0, "creep_rate_per_s": 0.0}, {"threshold_counts": 0},
                                     {"threshold_counts": 0, "noise_counts": 60.0}])
def test_the_pads_state_and_counts_are_the_reference_formulas_bit_for_bit(changes):
    model = replace(DSAModel(), **changes)
    a, b = DSAPads(model, LAYOUT), DSAPads(model, LAYOUT)
    ra, rb = np.random.default_rng(5), np.random.default_rng(5)
    rng = np.random.default_rng(0)
    t = 0.0
    for k in range(400):
        t += model.frame_period_s + float(rng.uniform(-1e-3, 1e-3))
        pressures = np.stack([texel_pressures(model, LAYOUT, _random_contacts(rng, 4)),
                              texel_pressures(model, LAYOUT, _random_contacts(rng, k % 4))])
        assert a.update(t, pressures, ra).tobytes() == _reference_update(b, t, pressures, rb).tobytes()
        for name in ("x1", "x2", "creep", "z", "last"):
            assert getattr(a, name).tobytes() == getattr(b, name).tobytes()
