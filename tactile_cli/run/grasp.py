"""The blind grasp: where the object is brought between the open fingers, and how they close.

:func:`grasp_pose` draws the object's initial pose from the seed and opens the fingers
around it (pure geometry: it fails early, as an :class:`~tactile_cli.errors.ObjectError`,
for an object the hand cannot hold). :func:`blind_grasp` closes the fingers until both pads
report contact, releases the temporary support and squeezes to F_d, using only what the
hand measures (joint encoders and tactile sums); it drives any plant with the
:class:`tactile_cli.plant.world.Plant` interface.
"""

from __future__ import annotations

import math

import numpy as np

from .config import RunConfig
from ..errors import ObjectError
from ..model.hand import finger_ik, pad_point_w, pad_profile
from ..model.outcomes import Stop, Termination
from ..model.pad import pad_reading


def grasp_pose(config: RunConfig, rng: np.random.Generator):
    """Open joints (4,), object pose (x_m, y_m, angle_rad) and the distal angle a0 of the grasp."""
    hand, g = config.hand, config.grasp
    _, n_local, _ = pad_profile(hand, g.contact_s_m)
    a0 = math.atan2(n_local[0], n_local[1])  # distal link angle that makes the pad normal horizontal
    centre_x = hand.base_distance_m / 2
    half = config.spec.width_m / 2
    # solve for the proximal angle that puts pad point s at x = centre - half (two passes)
    b = 0.0
    for _ in range(3):
        p, _ = pad_point_w(hand, 0, [b, a0 - b], g.contact_s_m)
        res = finger_ik(hand, 0, [centre_x - half, p[1]], g.contact_s_m, q_near=[b, a0 - b])
        if not res.reachable:
            raise ObjectError(f"object {config.spec.name} ({config.spec.width_m * 1e3:.0f} mm wide) "
                                      "cannot be grasped", field="size")
        b = float(res.q_rad[0])
    p, _ = pad_point_w(hand, 0, [b, a0 - b], g.contact_s_m)
    jx, jy = g.jitter_xy_m
    pose = (
        centre_x + rng.uniform(-jx, jx),
        p[1] + rng.uniform(-jy, jy),
        rng.uniform(-g.jitter_angle_rad, g.jitter_angle_rad),
    )
    b_open = b - g.open_rad
    q_open = np.array([b_open, a0 - b_open, b_open, a0 - b_open])
    return q_open, pose, a0


def blind_grasp(plant, config: RunConfig, a0: float, fault, stop_requested=None) -> Stop | None:
    """Close until both pads report contact, release the support, settle at F_d.

    ``fault(support_pose)`` is the runner's check for a dropped object or diverged
    physics (a Stop or None); ``stop_requested`` (a callable, as :func:`tactile_cli.run.runner.run`
    takes it) is polled at each command, and KeyboardInterrupt raised when it says so.
    Returns None on success, else why the grasp failed.
    """

    def poll():
        if stop_requested is not None and stop_requested():
            raise KeyboardInterrupt

    g, ctrl = config.grasp, config.controller
    layout = config.layout
    dt_close = 0.01
    q = plant.joints().copy()
    touching = [False, False]

    def pad_forces():
        m = plant.measure()
        return [pad_reading(m.texels1, layout, 0.0)[1], pad_reading(m.texels2, layout, 0.0)[1]]  # pad_contact's force_n

    limited = g.close_torque_share < 1.0
    if limited:  # close on a low motor current (a grip), so that a late contact reading cannot crush
        plant.set_torque_share(g.close_torque_share)
    for _ in range(int(g.max_close_s / dt_close)):  # close, each finger stops at its first contact
        poll()
        forces = pad_forces()
        for i in range(2):
            touching[i] = touching[i] or forces[i] >= g.contact_force_n
            if not touching[i]:
                q[2 * i] += g.close_speed_rad_s * dt_close
                q[2 * i + 1] = a0 - q[2 * i]
        if all(touching):
            break
        plant.command(q, stop_first=False)  # the grasp closes in one smooth move per command
        plant.advance(dt_close)
    else:
        return Stop(Termination.GRASP_FAILED, "the pads never touched the object")
    distal_abs = [a0, a0]  # the absolute distal angle each finger keeps while squeezing
    if limited:  # full current again, from where the stalled axes are
        plant.advance(g.settle_s)
        q = plant.joints().copy()
        distal_abs = [q[0] + q[1], q[2] + q[3]]
        plant.command(q, stop_first=False)
        plant.set_torque_share(1.0)

    released = False
    settled = 0
    support = plant.object_pose()
    squeeze_n = g.squeeze_force_n if g.squeeze_force_n is not None else ctrl.force_target_n  # F_d unless set
    for _ in range(g.max_squeeze_steps):
        poll()
        forces = pad_forces()
        if released:
            stop = fault(support)
            if stop is not None:
                return Stop(stop.termination, f"{stop.detail} (during the blind grasp)" if stop.detail
                            else "during the blind grasp")
        errors = [squeeze_n - f for f in forces]
        if g.balanced:  # both fingers by the mean error: pads that read differently do not fight
            errors = [0.5 * (errors[0] + errors[1])] * 2
            settled = settled + 1 if released and abs(errors[0]) < g.squeeze_tolerance_n else 0
            if settled >= g.settled_steps:
                return None
        elif released and all(abs(e) < g.squeeze_tolerance_n for e in errors):
            return None
        for i in range(2):
            q[2 * i] += g.squeeze_gain_rad_per_n * errors[i]
            q[2 * i + 1] = distal_abs[i] - q[2 * i]
        plant.command(q, stop_first=False)  # the grasp closes in one smooth move per command
        plant.advance(config.plant.motion_time_s)
        if not released and min(forces) > 0.5 * squeeze_n:
            plant.release_object()
            released = True
            plant.advance(g.settle_s)
    if not released:
        return Stop(Termination.GRASP_FAILED, "the grasp force never reached F_d / 2")
    return Stop(Termination.GRASP_FAILED, "the grasp force did not settle at F_d")
