"""The perception half of Algorithm 1: contacts, F_k, d_k, gamma_k and the object-frame mapping.

``observe(state, measurement, params, hand, pad) -> (state, Observation | Stop)`` reads one
measurement (joint angles and the two tactile frames) into the quantities of lines 3-7 of
Algorithm 1 and the mapping of Section III-C, and keeps the controller's memory
(:class:`ControllerState`). :mod:`tactile_cli.controller.step` decides with them; ``tactile fit``
replays recordings through the same function. Pure; never sees the simulator.

The arithmetic is on floats, two-element vectors as pairs (numpy's per-call cost on arrays of
two dominated the loop); arrays are made only for the :class:`Observation`. The few dot
products stay numpy's (:func:`tactile_cli.model.geometry.dot2`) so that every result keeps its bits.

Frames: W and O as in :mod:`tactile_cli.model.records`. SI units and radians throughout.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from ..estimation.mapping import map_contacts_floats
from ..estimation.padrolling import PadState, pad_model, pad_update, restarted
from ..estimation.rolling import normal_angle_o, rolling_increment_floats
from ..estimation.window import push_window
from ..model.geometry import sum2
from ..model.hand import HandGeometry, contact_w_at, deflected_joints_at, profile_point
from ..model.outcomes import Stop, Termination
from ..model.pad import PadLayout, pad_reading
from .params import ControllerParams
from ..model.records import Measurement

Pair = tuple[float, float]


@dataclass(frozen=True)
class InitialGrasp:
    """What iteration 0 fixes: the references of gamma (Eq. 2), O and the rolled distances.

    Plain floats (tuples): the controller's own memory, read every iteration.
    """

    joints_rad: tuple[float, float, float, float]  # Q_0 (encoders)
    s_m: Pair  # contact pad coordinates s_i,0
    p_w: tuple[Pair, Pair]  # P_i,0 of the deflected links, W
    theta_rad: float  # direction of P1_0 -> P2_0 (E3)
    p2_o: Pair  # P2_0^o = P2_0 - P1_0
    psi_rad: Pair  # world angles of the pad normals at k = 0


@dataclass(frozen=True)
class ControllerState:
    """Everything the controller remembers between iterations (vectors as tuples of floats)."""

    k: int = 0
    initial: InitialGrasp | None = None
    gamma_rad: float = 0.0
    joints_rad: tuple[float, float, float, float] | None = None  # deflection-compensated, previous measurement
    s_m: Pair | None = None  # contact s of the previous measurement
    p1_o: Pair | None = None  # previous mapped point of f1
    p1_o_before: Pair | None = None  # the one before it
    windows: tuple[np.ndarray, np.ndarray] = (np.zeros((0, 2)), np.zeros((0, 2)))
    normal_windows: tuple[np.ndarray, np.ndarray] = (np.zeros((0, 2)), np.zeros((0, 2)))  # rows (s, phi)
    stamp_ns: int | None = None  # the previous usable measurement's stamp
    contact: int = 0  # the current contact: a contact gap starts the next (the windows restart)
    pad: PadState | None = None  # the online pad-model estimate's memory (fit method pad)
    lost: bool = False  # a pad lost contact since the previous usable measurement
    segment: int = -1
    segment_iterations: int = 0  # iterations of the current segment so far
    best_abs_eps: float = math.inf
    since_best: int = 0


#: the fields of :class:`ControllerState` that :func:`perceive` returns as its memory, in order
MEMORY_FIELDS = ("k", "initial", "gamma_rad", "joints_rad", "s_m", "p1_o", "p1_o_before", "windows", "normal_windows",
                 "stamp_ns", "contact", "pad", "lost")
_EMPTY = np.zeros((0, 2))


def contact_lost(state: ControllerState) -> ControllerState:
    """``state`` after a measurement without contact on a pad: the next contact's windows start afresh."""
    return state if state.lost else replace(state, lost=True)


def gamma_paper(params: ControllerParams, q0, q, d_m: float) -> float:
    """E1: Eq. (2) with its parentheses restored (roller approximation, radius R); q0, q (4,)."""
    f1 = sum2(float(q0[0]) - float(q[0]), float(q0[1]) - float(q[1]))
    f2 = sum2(float(q0[2]) - float(q[2]), float(q0[3]) - float(q[3]))
    return params.roller_radius_m / d_m * (f1 - f2)


@dataclass(frozen=True)
class Observation:
    """The perception half of an iteration (Algorithm 1, lines 3-7, and the mapping of III-C)."""

    k: int
    stamp_ns: int
    finger_force_n: np.ndarray  # (2,)
    force_n: float  # F_k
    s_m: np.ndarray  # (2,)
    p_w: np.ndarray  # (2, 2) P_i,k
    normal_w: np.ndarray  # (2, 2)
    d_m: float
    theta_rad: float
    gamma_rad: float
    gamma_paper_rad: float
    p_mapped_o: np.ndarray  # (2, 2)
    mapping_flagged: bool
    mapping_residual_m: float
    windows: tuple[np.ndarray, np.ndarray]
    normal_windows: tuple[np.ndarray, np.ndarray]
    initial: InitialGrasp
    restart: str = ""  # why the windows restarted at this measurement ("" when they did not)
    contact: int = 0  # the contact this measurement belongs to (0 until the first gap)
    pad: PadState | None = None  # the pad-model estimate's memory (fit method pad)


def observe(state: ControllerState, meas: Measurement, params: ControllerParams, hand: HandGeometry,
            pad: PadLayout) -> tuple[ControllerState, Observation | Stop]:
    """Contacts, F_k, d_k, gamma_k and the object-frame mapping of one measurement.

    Returns the updated state and the observation, or the state and a :class:`Stop` when
    the measurement cannot be used (lost contact, coincident contacts); after a lost contact
    the state is marked (:func:`contact_lost`) so that the windows restart at the next contact.
    The arithmetic is on floats (two-element vectors as pairs); arrays are made only for the
    :class:`Observation`.
    """
    perceived = perceive(state, meas, params, hand, pad)
    if isinstance(perceived, Stop):
        return (contact_lost(state) if perceived.termination is Termination.CONTACT_LOST else state), perceived
    obs, memory = perceived
    return ControllerState(*memory, segment=state.segment, segment_iterations=state.segment_iterations,
                           best_abs_eps=state.best_abs_eps, since_best=state.since_best), obs


def perceive(state: ControllerState, meas: Measurement, params: ControllerParams, hand: HandGeometry,
             pad: PadLayout) -> tuple[Observation, tuple] | Stop:
    """:func:`observe` without making the new state: ``(observation, memory)``, ``memory`` the
    new state's fields :data:`MEMORY_FIELDS` in :class:`ControllerState`'s order, or the
    :class:`Stop`. For a caller that sets the remaining fields itself (the controller's step,
    which then makes one state per iteration)."""
    q = tuple(np.asarray(meas.joints_rad, dtype=float).tolist())
    k = state.k
    # lines 3-5: contacts by FK + tactile barycenter, Eq. (1), F_k
    in1, f1, s1 = pad_reading(meas.texels1, pad, params.contact_threshold_n)
    in2, f2, s2 = pad_reading(meas.texels2, pad, params.contact_threshold_n)
    if not (in1 and in2):
        lost = " and ".join(f"pad {i + 1}" for i, c in enumerate((in1, in2)) if not c)
        return Stop(Termination.CONTACT_LOST, f"no contact on {lost}")
    s = (s1, s2)
    local = (profile_point(hand, s1), profile_point(hand, s2))  # the contacts' pad points, link frame
    p1x, p1y, n1x, n1y = contact_w_at(hand, 0, q[0], q[1], local[0])
    p2x, p2y, n2x, n2y = contact_w_at(hand, 1, q[2], q[3], local[1])
    lx, ly = p2x - p1x, p2y - p1y
    d = math.hypot(lx, ly)  # Eq. (1)
    if not (math.isfinite(d) and d > 1e-4):
        return Stop(Termination.DEGENERATE, f"contacts coincide (d = {d * 1e3:.3f} mm)")
    theta = math.atan2(ly, lx)

    # the links under load (compliance compensation): where the contacts really are
    q_link = deflected_joints_at(hand, q, local, (f1, f2), (n1x, n1y, n2x, n2y), params.stiffness)
    a1x, a1y, m1x, m1y = contact_w_at(hand, 0, q_link[0], q_link[1], local[0])
    a2x, a2y, m2x, m2y = contact_w_at(hand, 1, q_link[2], q_link[3], local[1])
    llx, lly = a2x - a1x, a2y - a1y
    d_link = math.hypot(llx, lly)
    theta_link = math.atan2(lly, llx)

    # line 6: gamma_k (E1)
    initial = state.initial
    if initial is None:
        initial = InitialGrasp(q, s, ((a1x, a1y), (a2x, a2y)), theta, (llx, lly),
                               (math.atan2(m1y, m1x), math.atan2(m2y, m2x)))
        gamma = 0.0
    elif params.estimator == "paper":
        gamma = gamma_paper(params, initial.joints_rad, q, d)
    else:
        gamma = state.gamma_rad + rolling_increment_floats(hand, state.joints_rad, q_link, state.s_m, s)
    g_paper = gamma_paper(params, initial.joints_rad, q, d)

    # a contact gap (a pad lost contact, or the readings far apart): the windows start afresh
    restart, contact = "", state.contact
    windows_before, normals_before, pad_before = state.windows, state.normal_windows, state.pad
    if state.stamp_ns is not None:
        gap_s = (meas.stamp_ns - state.stamp_ns) * 1e-9
        if state.lost or gap_s > params.max_gap_s:
            restart = (f"contact regained after {gap_s:.2f} s" if state.lost else
                       f"readings {gap_s:.2f} s apart") + ": curvature windows restarted"
            contact += 1
            windows_before = normals_before = (_EMPTY, _EMPTY)
            pad_before = restarted(state.pad)

    # object-frame mapping (E6) and the sliding windows (E7)
    if state.initial is None:
        mapped_p1, mapped_p2, flagged, residual = (0.0, 0.0), initial.p2_o, False, 0.0
    else:
        rolled1, rolled2 = abs(s1 - initial.s_m[0]), abs(s2 - initial.s_m[1])  # L_i,k = |s_i,k - s_i,0|
        first = k <= 1 or state.p1_o is None
        if first:  # predict with the measured displacement (both roots are L1 from the origin)
            c, sn = math.cos(-gamma), math.sin(-gamma)
            vx, vy = a1x - initial.p_w[0][0], a1y - initial.p_w[0][1]
            predicted = (c * vx - sn * vy, sn * vx + c * vy)
        elif state.p1_o_before is not None:  # extrapolate the mapped history: the roots are mirror images
            predicted = (2.0 * state.p1_o[0] - state.p1_o_before[0], 2.0 * state.p1_o[1] - state.p1_o_before[1])
        else:
            predicted = None
        x1, y1, x2, y2, flagged, residual = map_contacts_floats(d_link, theta_link, gamma, rolled1, rolled2,
                                                                *initial.p2_o, None if first else state.p1_o, predicted)
        mapped_p1, mapped_p2 = (x1, y1), (x2, y2)
    size = params.window
    windows = (push_window(windows_before[0], mapped_p1, size), push_window(windows_before[1], mapped_p2, size))
    normal_windows = (
        push_window(normals_before[0], (s1, normal_angle_o((m1x, m1y), gamma, initial.psi_rad[0])), size),
        push_window(normals_before[1], (s2, normal_angle_o((m2x, m2y), gamma, initial.psi_rad[1])), size),
    )
    pad_state = None
    if params.method == "pad":  # the pad-model estimate's memory (only where it is the controller's)
        pad_state = pad_update(pad_model(params.calibration, hand, pad), pad_before, meas.stamp_ns,
                               meas.frame_stamp_ns, meas.joints_rad, meas.texels1, meas.texels2, params.pad_window)
    obs = Observation(k, meas.stamp_ns, np.array((f1, f2)), sum2(f1, f2) / 2, np.array(s),
                      np.array(((p1x, p1y), (p2x, p2y))), np.array(((n1x, n1y), (n2x, n2y))), d, theta, gamma, g_paper,
                      np.array((mapped_p1, mapped_p2)), flagged, residual, windows, normal_windows, initial, restart,
                      contact, pad_state)
    return obs, (k + 1, initial, gamma, q_link, s, mapped_p1, state.p1_o, windows, normal_windows, meas.stamp_ns,
                 contact, pad_state, False)


__all__ = ["MEMORY_FIELDS", "ControllerState", "InitialGrasp", "Observation", "Pair", "contact_lost", "gamma_paper",
           "observe", "perceive"]
