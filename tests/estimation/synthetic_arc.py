"""A synthetic rolling arc for the pad-model estimator: exact kinematics, the DSA pads' response.

A circle of radius R turns about its fixed centre by gamma(t) between the two fingers; each
finger's pad stays tangent to it and rolls without slip, its surface pressed a known depth
(``compression_m``) into the circle (the pad rolls on the inner parallel circle of radius
R - compression). At every iteration the joints (rigid: no deflection) and the latest frame of
the simulated DSA pads (:class:`tactile_cli.plant.sdh2.dsa.DSAPads`, their response lag and creep,
static map, threshold, texel gains) make a :class:`~tactile_cli.model.records.Measurement`; the
contacts' true pad coordinate and the arc's curvature are known exactly.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
from scipy.optimize import fsolve

from tactile_cli.model.hand import FINGER_SIGN, HandGeometry, contact_w
from tactile_cli.model.pad import PadLayout
from tactile_cli.model.records import Measurement
from tactile_cli.plant.sdh2.dsa import DSAModel, DSAPads, PressureModel

HAND = HandGeometry()
LAYOUT = PadLayout()
PERIOD_S = 0.072
#: the DSA pad these tests simulate: fixed figures (a lower gain than the twin's, so that the
#: dead zone takes a larger share; more creep), not the profile's defaults, which its
#: calibration moves
PAD = DSAModel(gain_counts_per_pa=10.90e-3, spread_m=0.002, creep_rate_per_s=0.025, response_scale=0.375)


def _finger(finger: int, centre, rolling_radius: float, gamma: float, guess, s_prev=None, phi_prev=None):
    """(b, c, s) of a finger whose pad touches the circle (rolling radius) and, after the
    previous (s, phi), rolled without slip to the object's turn ``gamma``."""
    sigma = FINGER_SIGN[finger]

    def equations(v):
        b, c, s = v
        px, py, nx, ny = contact_w(HAND, finger, b, c, s)
        tangent = (px + rolling_radius * nx - centre[0], py + rolling_radius * ny - centre[1])
        if s_prev is None:
            return [*tangent, s - guess[2]]
        turn = (math.atan2(ny, nx) - gamma - phi_prev + math.pi) % (2 * math.pi) - math.pi  # f2's normal is near -x
        return [*tangent, (s - s_prev) + sigma * rolling_radius * turn]

    (b, c, s), info, ok, message = fsolve(equations, guess, xtol=1e-12, full_output=True)
    if max(abs(v) for v in info["fvec"]) > 1e-9:
        raise RuntimeError(f"the synthetic arc's kinematics did not solve ({message})")
    _, _, nx, ny = contact_w(HAND, finger, b, c, s)
    return (b, c, s), math.atan2(ny, nx) - gamma


def rolling_arc(radius_m=0.015, compression_m=0.0, amplitude_rad=math.radians(5.0), passes=3, seed=0,
                sensor: DSAModel | None = None, force_n=6.0, steps_per_pass=70):
    """Measurements of the arc (see the module docstring) and, per iteration, the true pad
    coordinates (n, 2). The object turns +amplitude, -amplitude, +amplitude, ... (``passes``
    sweeps), at one step per iteration."""
    sensor = sensor or PAD
    r_roll = radius_m - compression_m
    # the twin's grasp: nearly straight fingers, the contacts at s = 19 mm; the circle's centre
    # from f1's pad there, f2 placed to touch it at the same s
    s0 = 0.019
    px, py, nx, ny = contact_w(HAND, 0, 0.015, 0.067, s0)
    centre = (px + r_roll * nx, py + r_roll * ny)
    guesses = [(0.015, 0.067, s0)]

    def start(v):
        b, c = v
        qx, qy, mx, my = contact_w(HAND, 1, b, c, s0)
        return [qx + r_roll * mx - centre[0], qy + r_roll * my - centre[1]]

    b, c = fsolve(start, (0.015, 0.067), xtol=1e-12)
    guesses.append((b, c, s0))
    back = np.linspace(amplitude_rad, -amplitude_rad, 2 * steps_per_pass)[1:]
    forth = np.linspace(-amplitude_rad, amplitude_rad, 2 * steps_per_pass)[1:]
    sweep = np.concatenate([np.linspace(0, amplitude_rad, steps_per_pass)]
                           + [back if k % 2 == 0 else forth for k in range(passes - 1)])
    joints, s_true = [], []
    prev = [None, None]
    for gamma in sweep:
        q, s = [], []
        for finger in range(2):
            sp, pp = prev[finger] if prev[finger] is not None else (None, None)
            (b, c, sf), phi = _finger(finger, centre, r_roll, gamma, guesses[finger], sp, pp)
            guesses[finger] = (b, c, sf)
            prev[finger] = (sf, phi)
            q += [b, c]
            s.append(sf)
        joints.append(q)
        s_true.append(s)
    joints, s_true = np.array(joints), np.array(s_true)
    # the pads' frames on their own clock, the contact between two iterations interpolated
    pads, pressure = DSAPads(sensor, LAYOUT), PressureModel(sensor, LAYOUT)
    rng = np.random.default_rng(seed)
    t0 = 3.0
    stamps = t0 + PERIOD_S * np.arange(len(sweep))
    frames, frame_t = [], []
    t = t0 - 1.0 + sensor.frame_period_s * rng.uniform()
    while t <= stamps[-1]:
        s_now = [float(np.interp(t, stamps, s_true[:, i])) for i in range(2)]
        frames.append(pads.update(t, pressure.pair([(s_now[0], force_n)], [(s_now[1], force_n)]), rng))
        frame_t.append(t)
        t += sensor.frame_period_s
    frame_t = np.array(frame_t)
    out = []
    for k, stamp in enumerate(stamps):
        j = int(np.searchsorted(frame_t, stamp, side="right")) - 1
        out.append(Measurement(int(round(stamp * 1e9)), joints[k], frames[j][0], frames[j][1],
                               int(round(frame_t[j] * 1e9))))
    return out, s_true


def sensor_without(sensor: DSAModel | None = None, **changes) -> DSAModel:
    return replace(sensor or PAD, **changes)
