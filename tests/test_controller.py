"""Algorithm 1 driven by hand-built measurements (no simulator)."""

import math
from dataclasses import replace

import numpy as np
import pytest

from tactile_cli.controller import (
    CONTACT_LOST, FRICTION, NO_IMPROVEMENT, REACHED, WORKSPACE, ControllerState, Target, distance_step,
    next_gamma, step,
)
from tactile_cli.hand import HandGeometry, finger_ik, hand_contacts_w
from tactile_cli.pad import PadLayout, SensorModel
from tactile_cli.params import ControllerParams
from tactile_cli.records import Measurement
from tactile_cli.rolling import gamma_rolling_increment

HAND = HandGeometry()
PAD = PadLayout()
SENSOR = SensorModel(noise_counts=0.0, floor_counts=0)
S0 = 0.020
# no compliance compensation: the hand-built contacts are exactly where FK puts them
RIGID = ControllerParams(joint_stiffness_nm_per_rad=(math.inf, math.inf))


def symmetric_joints(half_width=0.013, height=0.122):
    q1 = finger_ik(HAND, 0, [0.033 - half_width, height], S0).q_rad
    q2 = finger_ik(HAND, 1, [0.033 + half_width, height], S0).q_rad
    return np.concatenate([q1, q2])


def measurement(q, force=4.0, s=(S0, S0), stamp=0, force2=None):
    t1 = SENSOR.counts(PAD, [(s[0], force)], None)
    t2 = SENSOR.counts(PAD, [(s[1], force if force2 is None else force2)], None)
    return Measurement(stamp, np.asarray(q, dtype=float), t1, t2)


def run_step(meas, target=Target(math.radians(5), True), params=RIGID, state=None):
    return step(state or ControllerState(), meas, target, params, HAND, PAD)


def test_symmetric_grasp_gives_eq_4_to_7_targets():
    q = symmetric_joints()
    state, cmd = run_step(measurement(q, force=4.0))
    rec = cmd.record
    p, _ = hand_contacts_w(HAND, q, rec.s_m)
    np.testing.assert_allclose(rec.p_contact_w, p, atol=1e-12)
    assert rec.iteration == 0 and rec.stage == 0 and not cmd.terminated
    assert abs(rec.s_m[0] - S0) < 0.05e-3
    d = math.hypot(*(p[1] - p[0]))
    assert rec.d_m == pytest.approx(d)
    gamma_next = math.tanh(5.0) * math.radians(0.25)  # E4: eps_o in degrees
    assert rec.gamma_next_rad == pytest.approx(gamma_next)
    u = np.array([math.cos(rec.theta_rad + gamma_next), math.sin(rec.theta_rad + gamma_next)])
    mid = p.mean(axis=0)
    np.testing.assert_allclose(rec.p_star_w[0], mid - d / 2 * u, atol=1e-12)
    np.testing.assert_allclose(rec.p_star_w[1], mid + d / 2 * u, atol=1e-12)
    # Eq. (15): the targets are d_{k+1} apart on the same line, around the same midpoint
    t = rec.p_target_w
    assert math.hypot(*(t[1] - t[0])) == pytest.approx(rec.d_next_m)
    np.testing.assert_allclose(t.mean(axis=0), mid, atol=1e-12)
    # the commanded joints put the contact pad points on the targets
    p_next, _ = hand_contacts_w(HAND, cmd.q_target_rad, rec.s_m)
    np.testing.assert_allclose(p_next, t, atol=1e-9)


@pytest.mark.parametrize("force, direction", [(6.0, 1), (2.0, -1), (4.0, 0)])
def test_force_error_moves_contacts_apart_or_together(force, direction):
    _, cmd = run_step(measurement(symmetric_joints(), force=force))
    change = cmd.record.d_next_m - cmd.record.d_m
    if direction == 0:  # F_k = F_d up to the 12-bit quantisation
        assert abs(change) < 2e-6
    else:
        assert np.sign(change) == direction and abs(change) > 1e-4


def test_distance_step_e5_never_opens_on_a_force_deficit():
    params = ControllerParams()
    for eps in (-0.1, -1.0, -2.0, -4.0):
        assert distance_step(params, eps) < 0
    assert distance_step(params, -2.0) < distance_step(params, -1.0)  # stronger for larger deficits
    assert distance_step(params, 2.0) == pytest.approx(0.25e-3 * 2.0)
    # the printed Eq. (14) (eps + eps^2) would open the fingers at eps = -2 N
    assert 2 * 0.25e-3 * (-2.0 + 4.0) > 0


def test_eq_8_step_saturates_with_eps_in_degrees():
    p = ControllerParams()
    assert next_gamma(p, 0.0, math.radians(5)) == pytest.approx(math.tanh(5.0) * p.dgamma_rad)
    assert next_gamma(p, 0.0, math.radians(0.1)) == pytest.approx(math.tanh(0.1) * p.dgamma_rad)


def test_stops_when_orientation_reached():
    _, cmd = run_step(measurement(symmetric_joints()), target=Target(0.0, True))
    assert cmd.terminated and cmd.reason == REACHED


def test_stops_after_no_improvement():
    params = replace(RIGID, no_improvement_iterations=5)
    meas = measurement(symmetric_joints())
    state = ControllerState()
    reasons = []
    for k in range(10):  # the hand does not move: gamma never changes
        state, cmd = step(state, replace(meas, stamp_ns=k), Target(math.radians(5), True), params, HAND, PAD)
        reasons.append(cmd.reason)
        if cmd.terminated:
            break
    assert reasons[-1].startswith(NO_IMPROVEMENT)
    assert len(reasons) == 6


def test_stops_at_the_friction_cone():
    params = replace(RIGID, mu=1e-4)
    _, cmd = run_step(measurement(symmetric_joints()), params=params)
    assert cmd.terminated and cmd.reason.startswith(FRICTION)


def test_stops_when_the_target_leaves_the_workspace():
    params = replace(RIGID, lambda_m_per_n=1.0)  # 1 m/N: closes the fingers by metres
    _, cmd = run_step(measurement(symmetric_joints(), force=1.0), params=params)
    assert cmd.terminated and cmd.reason.startswith(WORKSPACE)
    assert not cmd.record.reachable


def test_lost_contact_is_reported_not_raised():
    _, cmd = run_step(measurement(symmetric_joints(), force2=0.0))
    assert cmd.terminated and cmd.reason.startswith(CONTACT_LOST) and "pad 2" in cmd.reason


def test_segment_change_restarts_the_improvement_counter():
    params = replace(RIGID, no_improvement_iterations=3)
    meas = measurement(symmetric_joints())
    state = ControllerState()
    for k in range(2):
        state, cmd = step(state, meas, Target(math.radians(5), True, 0), params, HAND, PAD)
    assert state.since_best == 1
    state, cmd = step(state, meas, Target(math.radians(-5), True, 1), params, HAND, PAD)
    assert state.since_best == 0 and not cmd.terminated


def test_stage_2_falls_back_to_the_virtual_circle_when_fits_are_unusable():
    params = replace(RIGID, window=3, no_improvement_iterations=50)
    meas = measurement(symmetric_joints())
    state = ControllerState()
    for k in range(6):  # no rolling: every fit window is degenerate
        state, cmd = step(state, replace(meas, stamp_ns=k), Target(math.radians(5), True), params, HAND, PAD)
    rec = cmd.record
    assert rec.iteration == 5 and rec.stage == 0
    assert "virtual circumference" in rec.note
    assert not any(f.used for f in rec.fits)
    assert all(f.reason for f in rec.fits)


def test_controller_is_pure_same_inputs_same_outputs():
    meas = measurement(symmetric_joints(), force=3.5)
    s1, c1 = run_step(meas)
    s2, c2 = run_step(meas)
    np.testing.assert_array_equal(c1.q_target_rad, c2.q_target_rad)
    assert c1.record.note == c2.record.note and s1.k == s2.k == 1


def test_rolling_estimator_recovers_a_rigid_rotation():
    q0 = symmetric_joints()
    p0, _ = hand_contacts_w(HAND, q0, [S0, S0])
    mid = p0.mean(axis=0)
    delta = math.radians(0.3)
    c, s = math.cos(delta), math.sin(delta)
    rot = np.array([[c, -s], [s, c]])
    p1 = (p0 - mid) @ rot.T + mid
    q1 = np.concatenate([finger_ik(HAND, i, p1[i], S0, q0[2 * i:2 * i + 2]).q_rad for i in range(2)])
    est = gamma_rolling_increment(HAND, q0, q1, [S0, S0], [S0, S0])
    assert est == pytest.approx(delta, rel=1e-5)


def test_coincident_contacts_stop_with_a_reason_not_an_exception():
    from tactile_cli.controller import DEGENERATE

    q = symmetric_joints(half_width=0.0)  # both pad points on the same spot
    _, cmd = run_step(measurement(q))
    assert cmd.terminated and cmd.reason.startswith(DEGENERATE)
