"""The controller's curvature windows across contact gaps, the oracle hook, and the hand's calibration."""

import math
from dataclasses import replace

import numpy as np
import pytest

from tactile_cli.controller.params import ControllerParams
from tactile_cli.controller.step import ControllerState, Target, observe, step
from tactile_cli.model.outcomes import Stop, Termination

from .test_controller import HAND, PAD, RIGID, measurement, symmetric_joints


def _run(measurements, params=RIGID, target=Target(math.radians(5), True), oracle=None):
    state, records = ControllerState(), []
    for m in measurements:
        state, cmd = step(state, m, target, params, HAND, PAD, oracle)
        records.append(cmd.record)
    return state, records


def test_the_oracle_curvature_replaces_the_estimate_and_is_recorded_as_such():
    q = symmetric_joints()
    ms = [replace(measurement(q), stamp_ns=k * 72_000_000) for k in range(RIGID.window + 2)]
    _, records = _run(ms, oracle=(1 / 0.02, None))
    rec = records[-1]
    f1, f2 = rec.fits
    assert rec.stage == 1 and f1.used and f1.oracle and f1.reason == "oracle"
    assert f1.radius_m == pytest.approx(0.02, rel=1e-12) and f1.curvature_per_m == pytest.approx(50.0, rel=1e-12)
    assert f1.curvature_low_per_m == f1.curvature_high_per_m == pytest.approx(50.0)  # given, not estimated
    centre = np.asarray(f1.center_w_m)
    assert np.linalg.norm(centre - rec.p_contact_w[0]) == pytest.approx(0.02, rel=1e-9)  # the circle stage 2 used
    assert not f2.oracle  # a finger without a given curvature: its own estimate (here none: the hand did not roll)
    _, plain = _run(ms)
    assert not plain[-1].fits[0].oracle and plain[-1].p_star_w[0].tolist() != rec.p_star_w[0].tolist()
    _, flat = _run(ms, oracle=(0.0, None))  # a flat face: no finite radius, the virtual circumference
    assert not flat[-1].fits[0].used and flat[-1].fits[0].oracle and "oracle curvature unusable" in flat[-1].note


def test_windows_restart_after_a_lost_contact_and_say_so():
    q = symmetric_joints()
    params = RIGID
    state = ControllerState()
    for k in range(5):
        state, obs = observe(state, replace(measurement(q), stamp_ns=k * 72_000_000), params, HAND, PAD)
    assert len(obs.windows[0]) == 5 and obs.restart == "" and obs.contact == 0
    lost = replace(measurement(q), stamp_ns=5 * 72_000_000, texels2=np.zeros((13, 6), dtype=np.int16))
    state, stop = observe(state, lost, params, HAND, PAD)
    assert isinstance(stop, Stop) and stop.termination is Termination.CONTACT_LOST and state.lost
    state, obs = observe(state, replace(measurement(q), stamp_ns=6 * 72_000_000), params, HAND, PAD)
    assert obs.restart == "contact regained after 0.14 s: curvature windows restarted"
    assert len(obs.windows[0]) == len(obs.normal_windows[1]) == 1 and obs.contact == 1 and not state.lost
    state, obs = observe(state, replace(measurement(q), stamp_ns=7 * 72_000_000), params, HAND, PAD)
    assert obs.restart == "" and len(obs.windows[0]) == 2
    state, obs = observe(state, replace(measurement(q), stamp_ns=7 * 72_000_000 + 10**9), params, HAND, PAD)
    assert obs.restart == "readings 1.00 s apart: curvature windows restarted" and obs.contact == 2
    # in the step record too
    ms = [replace(measurement(q), stamp_ns=k * 72_000_000) for k in range(3)]
    ms.append(replace(measurement(q), stamp_ns=3 * 72_000_000 + 10**9))
    _, records = _run(ms)
    assert "readings 1.07 s apart: curvature windows restarted" in records[-1].note


def test_the_pad_estimate_keeps_its_memory_in_the_state():
    """The pad method's memory is in the controller's state (the same state, the same step)."""
    params = replace(RIGID, fit_method="pad")
    q = symmetric_joints()
    ms = [replace(measurement(q, s=(0.019 + 1e-5 * k, 0.019)), stamp_ns=k * 72_000_000) for k in range(8)]
    state, records = _run(ms, params)
    assert state.pad is not None and len(state.pad.rows) == 8
    again, cmd = step(state, replace(ms[-1], stamp_ns=8 * 72_000_000), Target(math.radians(5), True), params, HAND,
                      PAD)
    twice, cmd2 = step(state, replace(ms[-1], stamp_ns=8 * 72_000_000), Target(math.radians(5), True), params, HAND,
                       PAD)
    assert again.pad.rows == twice.pad.rows and cmd.record.gamma_rad == cmd2.record.gamma_rad  # pure
    assert ControllerParams().method == "rolling" and params.method == "pad"
